"""Atomic JSON output: a partial file never replaces a good one; NaN and ±inf are written as ``null`` (strict
JSON has no NaN, and readers such as jq reject it)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any


def strict_json(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (recursively through dicts, lists and tuples)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict_json(v) for v in value]
    return value


def write_json_atomic(path: Path | str, payload: dict, indent: int = 2) -> Path:
    """Write ``payload`` to ``path`` via a sibling temporary file and an atomic rename; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(strict_json(payload), indent=indent, allow_nan=False))
    tmp.replace(path)
    return path
