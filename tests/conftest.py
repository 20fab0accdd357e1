"""Shared fixtures. Tests are offline and headless (``MUJOCO_GL=egl`` is set by ``nao_kick_env``)."""

from __future__ import annotations

from pathlib import Path

import pytest

import nao_kick_env  # noqa: F401  (sets MUJOCO_GL=egl before any test module imports mujoco)

REFERENCE_URDF = Path(__file__).resolve().parents[2] / "shared/reference/nao/naoV50_generated_urdf/nao.urdf"


@pytest.fixture(scope="session")
def reference_urdf() -> Path:
    """The public V5 URDF beside the checkout; the test is skipped cleanly when ../shared is absent."""
    if not REFERENCE_URDF.exists():
        pytest.skip(f"reference URDF not found at {REFERENCE_URDF}")
    return REFERENCE_URDF
