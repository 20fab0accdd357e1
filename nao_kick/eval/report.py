"""Markdown tables from evaluation records (``nao-kick report out/figures/*.json``): one row per record, rates
with their Wilson 95 % intervals, each row with the command that reproduces it; with ``by`` (``--by angle`` or
``--by distance``) one table per record, its episodes binned by the target's angle or distance: where a controller
fails and how (the success rule's clauses missed, the signed direction offset, how far the ball went)."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from nao_kick.eval.metrics import missed_clauses, quantile, wilson_interval

COLUMNS = ("controller", "conditions", "episodes", "success", "falls", "direction error median", "peak tilt median",
           "final tilt median", "ball speed median", "command")


def format_rate(rate: float, interval: list[float]) -> str:
    """``12 % [8, 19]``: a rate and its interval, in percent."""
    return f"{100 * rate:.0f} % [{100 * interval[0]:.0f}, {100 * interval[1]:.0f}]"


def format_number(value: float | None, unit: str, digits: int = 1) -> str:
    """A value with its unit, ``–`` where it is undefined."""
    return "–" if value is None or not math.isfinite(value) else f"{value:.{digits}f} {unit}"


def command(config: dict) -> str:
    """The ``nao-kick eval`` command line of a record's configuration."""
    return (f"nao-kick eval --controller {config['controller']} --episodes {config['episodes']} "
            f"--seed {config['seed']} --noise {config['noise']} --ball-obs {config['ball_obs']} "
            f"--timing {config['timing']} {'--randomize' if config['randomize'] else '--no-randomize'}")


def conditions(config: dict) -> str:
    """``nominal noise, vision, randomized robot, v5``: a record's conditions in words."""
    return (f"{config['noise']} noise, {config['ball_obs']}, {'randomized' if config['randomize'] else 'nominal'}"
            f" robot, {config['timing']}")


def row(record: dict) -> list[str]:
    """A record's row of the table (``COLUMNS``)."""
    config, agg = record["config"], record["aggregate"]
    return [config["controller"], conditions(config), str(agg["episodes"]),
            format_rate(agg["success_rate"], agg["success_rate_ci95"]),
            format_rate(agg["fall_rate"], agg["fall_rate_ci95"]),
            format_number(agg["direction_error_deg_median"], "°"),
            format_number(agg["peak_tilt_deg_median"], "°"), format_number(agg["final_tilt_deg_median"], "°"),
            format_number(agg["ball_speed_mps_median"], "m/s", 2), f"`{command(config)}`"]


def load_record(path: Path) -> dict:
    """An evaluation record (``nao-kick eval --json``); ValueError for any other JSON."""
    try:
        record = json.loads(Path(path).read_text())
    except json.JSONDecodeError as error:
        raise ValueError(f"{path} is not JSON ({error})") from None
    if not isinstance(record, dict) or not {"config", "aggregate", "episodes"} <= set(record):
        raise ValueError(f"{path} is not an evaluation record (nao-kick eval --json writes those)")
    return record


def _table(columns: tuple[str, ...], rows: list[list[str]]) -> list[str]:
    """A Markdown table's lines."""
    return ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns),
            *("| " + " | ".join(cells) + " |" for cells in rows)]


def markdown(paths: list[Path], by: str | None = None) -> str:
    """The table of the records at ``paths`` (in that order); with ``by`` (a ``BREAKDOWNS`` key) each record's
    breakdown instead."""
    records = [load_record(path) for path in paths]
    if by is None:
        return "\n".join(_table(COLUMNS, [row(record) for record in records]))
    return "\n\n".join(breakdown_markdown(record, by) for record in records)


def outward_sign(episode: dict) -> float:
    """+1 where the ball lay at the left foot (left is outwards), −1 at the right: robot-frame angles [deg] times
    this count + outwards, away from the other foot."""
    return 1.0 if episode["foot"] == "left" else -1.0


def outward_angle_deg(episode: dict) -> float:
    """The target's direction [deg] from straight ahead, + outwards for the foot the ball was placed at: a ball at
    the left foot sent 20° left is +20, one at the right foot sent 20° left −20."""
    return outward_sign(episode) * episode["target_direction_deg"]


@dataclass(frozen=True)
class Breakdown:
    label: str  # the first column's heading
    width: float  # bin width, in the value's unit
    value: Callable[[dict], float]  # an episode row's value


BREAKDOWNS: dict[str, Breakdown] = {
    "angle": Breakdown("target angle, + outwards [deg]", 10.0, outward_angle_deg),
    "distance": Breakdown("target distance [m]", 1.0, lambda episode: episode["target_distance_m"]),
}
BREAKDOWN_COLUMNS = ("episodes", "success", "falls", "missed direction", "missed distance",
                     "direction offset median, + outwards", "travel / target median")


def breakdown(record: dict, by: str) -> list[tuple[float, float, list[dict]]]:
    """A record's episodes binned by ``by`` (a ``BREAKDOWNS`` key): (low, high, rows) per non-empty bin
    [low, high) of the breakdown's width, in increasing order."""
    if by not in BREAKDOWNS:
        raise ValueError(f"breakdown must be one of {sorted(BREAKDOWNS)}, got {by!r}")
    spec = BREAKDOWNS[by]
    bins: dict[int, list[dict]] = {}
    for episode in record["episodes"]:
        bins.setdefault(math.floor(spec.value(episode) / spec.width), []).append(episode)
    return [(k * spec.width, (k + 1) * spec.width, bins[k]) for k in sorted(bins)]


def breakdown_markdown(record: dict, by: str) -> str:
    """A record's heading (controller, conditions, command) and its table binned by ``by``: per bin the rates
    (Wilson 95 %) of success, falls and the direction and distance clauses missed, the median signed direction
    offset (+ outwards, as the angle) and the median ball travel over the target distance (balls that moved). An
    episode whose physics failed counts in its bin's size and misses no clause (it has no metrics)."""
    bins = breakdown(record, by)
    lines: list[list[str]] = []
    for low, high, rows in bins:
        n = len(rows)
        missed = [missed_clauses(r) for r in rows if not r.get("physics_error")]
        moved = [r for r in rows if r.get("ball_moved")]
        offsets = [outward_sign(r) * r["direction_offset_deg"] for r in moved]  # a moved ball has both
        travel = [r["ball_travel_m"] / r["target_distance_m"] for r in moved]
        counts = (sum(bool(r["is_success"]) for r in rows), sum(bool(r["fell"]) for r in rows),
                  sum("direction" in m for m in missed), sum("distance" in m for m in missed))
        rates = [format_rate(k / n, list(wilson_interval(k, n))) for k in counts]
        lines.append([f"[{low:g}, {high:g})", str(n), *rates, format_number(quantile(offsets, 0.5), "°"),
                      format_number(quantile(travel, 0.5), "×", 2)])
    config = record["config"]
    head = f"**{config['controller']}**, {conditions(config)}: `{command(config)}`"
    return "\n".join([head, "", *_table((BREAKDOWNS[by].label, *BREAKDOWN_COLUMNS), lines)])
