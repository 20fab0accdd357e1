"""``nao-kick report``: the records' table and its breakdowns by the target's angle and distance."""

from __future__ import annotations

import json

import pytest

from nao_kick.cli import main
from nao_kick.eval.metrics import aggregate, wilson_interval
from nao_kick.eval.report import breakdown, breakdown_markdown, format_rate, outward_angle_deg

CONFIG = {"controller": "wbosc-cmm", "episodes": 4, "seed": 7, "noise": "none", "ball_obs": "oracle", "timing": "v5",
          "randomize": False}


def episode(foot: str, direction_deg: float, distance: float, offset_deg: float, travel: float,
            fell: bool = False) -> dict:
    """An episode row as ``nao-kick eval`` records it, its success decided by v1's rule."""
    rest = abs(travel - distance)  # the ball on the target line
    row = {"foot": foot, "target_direction_deg": direction_deg, "target_distance_m": distance,
           "direction_offset_deg": offset_deg, "direction_error_deg": abs(offset_deg), "ball_travel_m": travel,
           "rest_distance_to_target_m": rest, "ball_contacts": 1, "ball_touched": True, "ball_moved": True,
           "fell": fell, "peak_tilt_deg": 10.0, "final_tilt_deg": 3.0, "ball_speed_mps": 1.5,
           "time_to_contact_s": 1.2, "physics_error": False}
    row["is_success"] = not fell and abs(offset_deg) <= 10.0 and rest <= 0.25 * distance
    return row


def record(rows: list[dict]) -> dict:
    return {"config": {**CONFIG, "episodes": len(rows)}, "aggregate": aggregate(rows), "episodes": rows}


def test_the_angle_counts_outwards_of_the_balls_foot():
    assert outward_angle_deg({"foot": "left", "target_direction_deg": 20.0}) == 20.0  # sent left, away from the right
    assert outward_angle_deg({"foot": "right", "target_direction_deg": 20.0}) == -20.0  # sent left, across
    assert outward_angle_deg({"foot": "right", "target_direction_deg": -5.0}) == 5.0


def test_episodes_fall_into_half_open_bins_in_order():
    rows = [episode("left", 15.0, 2.0, -12.0, 2.0), episode("right", -10.0, 3.5, 2.0, 2.0),
            episode("left", -25.0, 1.2, 1.0, 1.2), episode("right", 25.0, 2.5, 0.0, 2.4)]
    bins = breakdown(record(rows), "angle")
    assert [(low, high) for low, high, _ in bins] == [(-30.0, -20.0), (10.0, 20.0)]  # 10° (right, −10) is outwards
    assert [len(b[2]) for b in bins] == [2, 2]
    by_distance = breakdown(record(rows), "distance")
    assert [(low, high, len(r)) for low, high, r in by_distance] == [(1.0, 2.0, 1), (2.0, 3.0, 2), (3.0, 4.0, 1)]
    with pytest.raises(ValueError, match=r"breakdown must be one of \['angle', 'distance'\], got 'foot'"):
        breakdown(record(rows), "foot")


def test_a_bins_row_gives_its_rates_misses_offset_and_travel():
    rows = [episode("left", 15.0, 2.0, -12.0, 2.0),  # direction missed (12° short of the outward target)
            episode("right", -18.0, 2.0, 6.0, 1.0),  # outwards for the right foot: −6° outwards; distance missed
            episode("left", 12.0, 2.0, -2.0, 1.3),  # distance missed too
            episode("left", 11.0, 2.0, 1.0, 2.1),  # a success
            episode("left", 5.0, 2.0, 0.0, 2.0, fell=True)]  # another bin
    table = breakdown_markdown(record(rows), "angle")
    lines = table.splitlines()
    assert lines[0].startswith("**wbosc-cmm**, none noise, oracle, nominal robot, v5: `nao-kick eval")
    row_10 = next(line for line in lines if line.startswith("| [10, 20) |")).split(" | ")
    def rate(k: int) -> str:
        return format_rate(k / 4, list(wilson_interval(k, 4)))

    assert row_10[1:6] == ["4", rate(1), rate(0), rate(1), rate(2)]  # success, falls, direction, distance missed
    assert row_10[6] == "-4.0 °"  # the median of −12, −6 (the right foot's +6 turned outwards-positive), −2, +1
    assert row_10[7].rstrip(" |") == "0.82 ×"  # travel / target: 1.0, 0.5, 0.65, 1.05
    row_0 = next(line for line in lines if line.startswith("| [0, 10) |")).split(" | ")
    assert row_0[1] == "1" and row_0[2].startswith("0 %") and row_0[3].startswith("100 %")


def test_cli_report_by_angle_and_its_errors(tmp_path, capsys):
    path = tmp_path / "record.json"
    path.write_text(json.dumps(record([episode("left", 15.0, 2.0, -12.0, 2.0), episode("left", -3.0, 2.0, 0.0, 2.0)])))
    assert main(["report", "--by", "angle", str(path)]) == 0
    out = capsys.readouterr().out
    assert "| target angle, + outwards [deg] | episodes | success |" in out and "| [-10, 0) | 1 |" in out
    assert main(["report", "--by", "distance", str(path)]) == 0 and "| [2, 3) | 2 |" in capsys.readouterr().out
    other = tmp_path / "bench.json"
    other.write_text(json.dumps({"benchmark": "env"}))
    assert main(["report", "--by", "angle", str(other)]) == 2
    assert "not an evaluation record" in capsys.readouterr().err
    broken = tmp_path / "broken.json"
    broken.write_text("{")
    assert main(["report", str(broken)]) == 2 and "broken.json is not JSON" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:  # argparse: not a breakdown
        main(["report", "--by", "foot", str(path)])
    assert exit_info.value.code == 2
