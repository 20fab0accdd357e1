"""Aggregating per-episode kick metrics."""

from __future__ import annotations

import statistics
from collections.abc import Sequence

AGGREGATE_KEYS = ("episodes", "success_rate", "fall_rate", "direction_error_deg_median", "ball_speed_mps_median",
                  "time_to_contact_s_median", "physics_error_rate")


def _median(values: Sequence[float | None]) -> float | None:
    present = [v for v in values if v is not None]
    return float(statistics.median(present)) if present else None


def aggregate(rows: Sequence[dict]) -> dict[str, float | int | None]:
    """Rates over all episodes; medians over the episodes where the metric exists.

    ``direction_error_deg_median`` and ``ball_speed_mps_median`` are over episodes whose ball was touched;
    ``time_to_contact_s_median`` over episodes with a contact. ``None`` when no episode qualifies.
    """
    n = len(rows)
    if n == 0:
        raise ValueError("aggregate() needs at least one episode")
    touched = [r for r in rows if r["ball_contacts"] > 0]
    return {
        "episodes": n,
        "success_rate": sum(bool(r["is_success"]) for r in rows) / n,
        "fall_rate": sum(bool(r["fell"]) for r in rows) / n,
        "direction_error_deg_median": _median([r["direction_error_deg"] for r in touched]),
        "ball_speed_mps_median": _median([r["ball_speed_mps"] for r in touched]),
        "time_to_contact_s_median": _median([r["time_to_contact_s"] for r in rows]),
        "physics_error_rate": sum(r.get("physics_error") is not None for r in rows) / n,
    }
