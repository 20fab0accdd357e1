"""Aggregating per-episode kick metrics: rates with Wilson 95 % intervals, medians where defined."""

from __future__ import annotations

import math
from collections.abc import Sequence

from nao_kick.env.kick_metrics import SUCCESS_CLAUSES, success_checks

WILSON_Z = 1.959963984540054  # the two-sided 95 % normal quantile
AGGREGATE_KEYS = ("episodes", "success_rate", "success_rate_ci95", "fall_rate", "fall_rate_ci95",
                  "direction_error_deg_median", "direction_error_deg_p90", "rest_distance_to_target_m_median",
                  "ball_speed_mps_median", "time_to_contact_s_median", "peak_tilt_deg_median",
                  "final_tilt_deg_median", "physics_error_rate", *(f"missed_{c}_rate" for c in SUCCESS_CLAUSES))


def wilson_interval(successes: int, n: int, z: float = WILSON_Z) -> tuple[float, float]:
    """The Wilson score interval of a binomial rate (95 % by default): honest at 0 % and 100 % and for small n."""
    if n <= 0 or not 0 <= successes <= n:
        raise ValueError(f"wilson_interval needs 0 ≤ successes ≤ n and n ≥ 1, got {successes}, {n}")
    p = successes / n
    denominator = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denominator
    # (exactly 0 with no success and 1 with no failure: the formula leaves rounding there)
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    return low, 1.0 if successes == n else min(1.0, centre + half)


def quantile(values: Sequence[float | None], q: float) -> float:
    """The q-quantile (linear interpolation) of the finite values; NaN when there are none."""
    finite = sorted(v for v in values if v is not None and math.isfinite(v))
    if not finite:
        return math.nan
    position = q * (len(finite) - 1)
    low = math.floor(position)
    high = min(low + 1, len(finite) - 1)
    return finite[low] + (position - low) * (finite[high] - finite[low])


def _number(value: float | None) -> float:
    return math.nan if value is None else float(value)  # records write NaN as null


def missed_clauses(row: dict) -> list[str]:
    """The clauses of v1's success rule (``SUCCESS_CLAUSES``) an episode's row misses; none for a success."""
    checks = success_checks(_number(row["direction_offset_deg"]), _number(row["rest_distance_to_target_m"]),
                            row["target_distance_m"], row["ball_contacts"], row["fell"],
                            _number(row["peak_tilt_deg"]), _number(row["final_tilt_deg"]))
    return [clause for clause, met in zip(SUCCESS_CLAUSES, checks, strict=True) if not met]


def aggregate(rows: Sequence[dict]) -> dict[str, float | int | list[float]]:
    """Rates over all episodes (with Wilson 95 % intervals); medians over the episodes where the metric is
    defined (NaN elsewhere): direction error and rest distance over balls that moved, ball speed and time to
    contact over touched balls, tilts over all episodes. NaN when no episode qualifies. ``missed_<clause>_rate``:
    the share of the episodes that miss that clause of the success rule (a failed episode may miss several; an
    episode whose physics failed has no metrics and counts in ``physics_error_rate`` only)."""
    n = len(rows)
    if n == 0:
        raise ValueError("aggregate() needs at least one episode")
    successes = sum(bool(r["is_success"]) for r in rows)
    falls = sum(bool(r["fell"]) for r in rows)
    moved = [r for r in rows if r.get("ball_moved")]
    touched = [r for r in rows if r["ball_contacts"] > 0]
    misses = [missed_clauses(r) for r in rows if not r.get("physics_error")]  # those have physics_error_rate
    return {
        "episodes": n,
        "success_rate": successes / n,
        "success_rate_ci95": list(wilson_interval(successes, n)),
        "fall_rate": falls / n,
        "fall_rate_ci95": list(wilson_interval(falls, n)),
        "direction_error_deg_median": quantile([r["direction_error_deg"] for r in moved], 0.5),
        "direction_error_deg_p90": quantile([r["direction_error_deg"] for r in moved], 0.9),
        "rest_distance_to_target_m_median": quantile([r["rest_distance_to_target_m"] for r in moved], 0.5),
        "ball_speed_mps_median": quantile([r["ball_speed_mps"] for r in touched], 0.5),
        "time_to_contact_s_median": quantile([r["time_to_contact_s"] for r in touched], 0.5),
        "peak_tilt_deg_median": quantile([r["peak_tilt_deg"] for r in rows], 0.5),
        "final_tilt_deg_median": quantile([r["final_tilt_deg"] for r in rows], 0.5),
        "physics_error_rate": sum(bool(r.get("physics_error")) for r in rows) / n,
        **{f"missed_{clause}_rate": sum(clause in missed for missed in misses) / n for clause in SUCCESS_CLAUSES},
    }
