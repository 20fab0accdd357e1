"""A Markdown table from evaluation records (``nao-kick report out/figures/*.json``): one row per record, rates
with their Wilson 95 % intervals, each row with the command that reproduces it."""

from __future__ import annotations

import json
import math
from pathlib import Path

COLUMNS = ("controller", "conditions", "episodes", "success", "falls", "direction error median", "peak tilt median",
           "final tilt median", "ball speed median", "command")


def _percent(rate: float, interval: list[float]) -> str:
    return f"{100 * rate:.0f} % [{100 * interval[0]:.0f}, {100 * interval[1]:.0f}]"


def _number(value: float | None, unit: str, digits: int = 1) -> str:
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
            _percent(agg["success_rate"], agg["success_rate_ci95"]), _percent(agg["fall_rate"], agg["fall_rate_ci95"]),
            _number(agg["direction_error_deg_median"], "°"),
            _number(agg["peak_tilt_deg_median"], "°"), _number(agg["final_tilt_deg_median"], "°"),
            _number(agg["ball_speed_mps_median"], "m/s", 2), f"`{command(config)}`"]


def markdown(paths: list[Path]) -> str:
    """The table of the records at ``paths`` (in that order)."""
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for path in paths:
        lines.append("| " + " | ".join(row(json.loads(Path(path).read_text()))) + " |")
    return "\n".join(lines)
