"""A Markdown table from evaluation records (``nao-kick report out/figures/*.json``): one row per record, rates
with their Wilson 95 % intervals, each row with the command that reproduces it."""

from __future__ import annotations

import json
import math
from pathlib import Path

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


def row(record: dict) -> list[str]:
    config, agg = record["config"], record["aggregate"]
    conditions = (f"{config['noise']} noise, {config['ball_obs']}, {'randomized' if config['randomize'] else 'nominal'}"
                  f" robot, {config['timing']}")
    return [config["controller"], conditions, str(agg["episodes"]),
            format_rate(agg["success_rate"], agg["success_rate_ci95"]),
            format_rate(agg["fall_rate"], agg["fall_rate_ci95"]),
            format_number(agg["direction_error_deg_median"], "°"),
            format_number(agg["peak_tilt_deg_median"], "°"), format_number(agg["final_tilt_deg_median"], "°"),
            format_number(agg["ball_speed_mps_median"], "m/s", 2), f"`{command(config)}`"]


def markdown(paths: list[Path]) -> str:
    """The table of the records at ``paths`` (in that order)."""
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for path in paths:
        record = json.loads(Path(path).read_text())
        if not {"config", "aggregate"} <= set(record):
            raise ValueError(f"{path} is not an evaluation record (nao-kick eval --json writes those)")
        lines.append("| " + " | ".join(row(record)) + " |")
    return "\n".join(lines)
