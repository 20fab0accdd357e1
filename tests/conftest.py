"""Shared fixtures. Tests are offline and headless (``MUJOCO_GL=egl`` is set by ``nao_kick.env``).

Two switches make CI strict where a developer's machine may skip (``.ci/run`` sets both where it can):
``NAO_KICK_REQUIRE_REFERENCE=1`` fails, instead of skipping, the comparisons with the public reference files of
``../shared`` (or ``NAO_KICK_SHARED``) when they are missing; ``NAO_KICK_REQUIRE_COMPILED=1`` fails the compiled
WBOSC core's tests, instead of skipping them, when the core did not build.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import nao_kick.env  # noqa: F401  (sets MUJOCO_GL=egl before any test module imports mujoco)

SHARED = Path(os.environ.get("NAO_KICK_SHARED", Path(__file__).resolve().parents[2] / "shared"))
REFERENCE_URDF = SHARED / "reference/nao/naoV50_generated_urdf/nao.urdf"


def required(name: str) -> bool:
    """Whether the strict switch ``NAO_KICK_REQUIRE_<name>`` is on."""
    return os.environ.get(f"NAO_KICK_REQUIRE_{name}") == "1"


@pytest.fixture(scope="session")
def reference_urdf() -> Path:
    """The public V5 URDF beside the checkout; skipped cleanly when ../shared is absent (failed when required)."""
    if not REFERENCE_URDF.exists():
        message = f"reference URDF not found at {REFERENCE_URDF}"
        if required("REFERENCE"):
            pytest.fail(message + " (NAO_KICK_REQUIRE_REFERENCE=1)")
        pytest.skip(message)
    return REFERENCE_URDF
