"""Atomic JSON output: a partial file never replaces a good one."""

from __future__ import annotations

import json
from pathlib import Path


def write_json_atomic(path: Path | str, payload: dict, indent: int = 2) -> Path:
    """Write ``payload`` to ``path`` via a sibling temporary file and an atomic rename; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(payload, indent=indent))
    tmp.replace(path)
    return path
