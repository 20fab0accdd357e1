"""Kick metrics and their aggregation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nao_kick.env.ball import rest_position, speed_for_distance
from nao_kick.env.kick_metrics import KickTracker
from nao_kick.env.scenario import KickScenario, KickTask
from nao_kick.eval.metrics import aggregate, missed_clauses, wilson_interval


def _tracker(direction_deg=0.0, distance=2.0):
    task = KickTask("left", np.array((0.27, 0.055)), np.deg2rad(direction_deg), distance)
    return KickTracker(task, np.eye(2), np.zeros(2))


def test_a_perfect_kick_succeeds():
    tr = _tracker(20.0, 3.0)
    v = speed_for_distance(3.0) * np.array((np.cos(np.deg2rad(20)), np.sin(np.deg2rad(20))))
    tr.update(0.5, True, v)
    m = tr.metrics(rest_position(np.zeros(2), v), fell=False)
    assert m["is_success"] and m["direction_error_deg"] == pytest.approx(0, abs=1e-6)
    assert m["rest_distance_to_target_m"] == pytest.approx(0, abs=1e-9)
    assert m["time_to_contact_s"] == 0.5 and m["ball_contacts"] == 1
    assert m["ball_speed_mps"] == pytest.approx(1.342, 1e-3)


@pytest.mark.parametrize(("angle", "length", "fell", "success"), [
    (9.0, 2.0, False, True), (11.0, 2.0, False, False), (0.0, 2.6, False, False), (0.0, 2.4, False, True),
    (0.0, 2.0, True, False),
])
def test_success_thresholds(angle, length, fell, success):
    tr = _tracker(0.0, 2.0)
    tr.update(0.1, True, np.zeros(2))
    rest = length * np.array((np.cos(np.deg2rad(angle)), np.sin(np.deg2rad(angle))))
    assert tr.metrics(rest, fell)["is_success"] is success


@pytest.mark.parametrize("offset_deg", [-25.0, -3.0, 4.0, 40.0])
def test_direction_offset_is_signed_left_positive(offset_deg):
    tr = _tracker(30.0, 2.0)  # target 30° left of the robot's x axis
    angle = np.deg2rad(30.0 + offset_deg)
    m = tr.metrics(1.5 * np.array((np.cos(angle), np.sin(angle))), fell=False)
    assert m["direction_offset_deg"] == pytest.approx(offset_deg, abs=1e-9)
    assert m["direction_error_deg"] == pytest.approx(abs(offset_deg), abs=1e-9)


def test_touches_are_debounced_and_a_second_touch_voids():
    tr = _tracker()
    for t in (0.50, 0.502, 0.51, 0.55):  # chatter within one strike
        tr.update(t, True, np.ones(2))
    assert tr.contacts == 1
    tr.update(0.9, True, np.ones(2))
    assert tr.contacts == 2
    assert not tr.metrics(2.0 * np.array((1.0, 0.0)), False)["is_success"]


def _row(success, fell, direction, speed, contact_time, contacts, moved=True, peak=8.0, final=2.0, rest=0.3):
    return {"is_success": success, "fell": fell, "direction_error_deg": direction, "direction_offset_deg": -direction,
            "target_distance_m": 2.0, "ball_speed_mps": speed,
            "time_to_contact_s": contact_time, "ball_contacts": contacts, "ball_moved": moved,
            "rest_distance_to_target_m": rest, "peak_tilt_deg": peak, "final_tilt_deg": final,
            "physics_error": False}


def test_aggregate():
    nan = float("nan")
    rows = [_row(True, False, 2.0, 1.5, 0.4, 1),
            _row(False, True, nan, 0.0, nan, 0, moved=False, peak=60.0, final=60.0, rest=2.0),
            _row(False, False, 6.0, 0.5, 0.6, 2, rest=0.5)]
    agg = aggregate(rows)
    assert agg["episodes"] == 3
    assert agg["success_rate"] == pytest.approx(1 / 3) and agg["fall_rate"] == pytest.approx(1 / 3)
    assert agg["direction_error_deg_median"] == 4.0 and agg["ball_speed_mps_median"] == 1.0  # moved / touched only
    assert agg["direction_error_deg_p90"] == pytest.approx(5.6)
    assert agg["time_to_contact_s_median"] == 0.5 and agg["rest_distance_to_target_m_median"] == 0.4
    assert agg["peak_tilt_deg_median"] == 8.0 and agg["final_tilt_deg_median"] == 2.0
    low, high = agg["success_rate_ci95"]
    assert low < 1 / 3 < high
    assert aggregate([*rows, {**rows[1], "physics_error": True}])["missed_one_touch_rate"] == pytest.approx(2 / 4)
    # the clauses missed: the fall misses all (no direction, 2 m from the target, untouched, tilted); the third
    # kick's direction (6°) and rest point (0.5 m ≤ 25 % of 2 m) pass, its second touch does not
    assert agg["missed_one_touch_rate"] == pytest.approx(2 / 3)
    for clause in ("direction", "distance", "standing", "peak_tilt", "final_tilt"):
        assert agg[f"missed_{clause}_rate"] == pytest.approx(1 / 3)
    with pytest.raises(ValueError):
        aggregate([])


def test_the_missed_clauses_are_the_success_rule():
    """A row misses no clause exactly when the tracker called it a success, and misses those its values break."""
    rng = np.random.default_rng(0)
    for _ in range(300):
        distance = rng.uniform(1.0, 4.0)
        tr = _tracker(0.0, distance)
        for k in range(int(rng.integers(0, 3))):
            tr.update(0.2 * (k + 1), True, np.zeros(2), tilt=rng.uniform(0.0, 30.0))
        tr.update(2.0, False, np.zeros(2), tilt=rng.uniform(0.0, 14.0))
        angle = np.deg2rad(rng.uniform(-15.0, 15.0))
        fell = bool(rng.random() < 0.1)
        reach = 0.0 if rng.random() < 0.1 else rng.uniform(0.6, 1.4)  # sometimes the ball stays: no direction
        m = tr.metrics(distance * reach * np.array((np.cos(angle), np.sin(angle))), fell)
        missed = missed_clauses({**m, "target_distance_m": distance})
        assert (not missed) is m["is_success"]
        assert ("direction" in missed) is (not m["direction_error_deg"] <= 10.0)  # NaN misses it
        assert ("distance" in missed) is (m["rest_distance_to_target_m"] > 0.25 * distance)
        assert ("one_touch" in missed) is (m["ball_contacts"] != 1) and ("standing" in missed) is fell
        assert ("peak_tilt" in missed) is (m["peak_tilt_deg"] > 25.0)
        assert ("final_tilt" in missed) is (m["final_tilt_deg"] > 10.0)


@pytest.mark.parametrize(("successes", "n", "low", "high"), [(0, 10, 0.0, 0.2775), (10, 10, 0.7225, 1.0),
                                                             (5, 10, 0.2366, 0.7634), (75, 100, 0.6570, 0.8245)])
def test_wilson_intervals_match_the_textbook_values(successes, n, low, high):
    assert wilson_interval(successes, n) == pytest.approx((low, high), abs=1e-4)
    assert (wilson_interval(successes, n)[0] == 0.0) == (successes == 0)  # exactly, not a rounding residue
    assert (wilson_interval(successes, n)[1] == 1.0) == (successes == n)


def test_the_success_rule_holds_the_torso_tilt_to_25_and_10_degrees():
    for peak, final, success in ((24.0, 9.0, True), (26.0, 5.0, False), (20.0, 11.0, False)):
        tr = _tracker(0.0, 2.0)
        tr.update(0.1, True, np.zeros(2), tilt=peak)
        tr.update(0.2, False, np.zeros(2), tilt=final)
        m = tr.metrics(np.array((2.0, 0.0)), fell=False)
        assert m["is_success"] is success and m["peak_tilt_deg"] == peak and m["final_tilt_deg"] == final


def test_a_ball_that_did_not_move_has_no_direction():
    m = _tracker().metrics(np.zeros(2), fell=False)
    assert math.isnan(m["direction_error_deg"]) and math.isnan(m["direction_offset_deg"])
    assert not m["ball_moved"] and not m["ball_touched"] and math.isnan(m["time_to_contact_s"])


def test_scenario_draws_the_standard_ranges():
    sc = KickScenario()
    rng = np.random.default_rng(0)
    tasks = [sc.sample(rng) for _ in range(500)]
    for t in tasks:
        off = t.ball_xy - sc.nominal_spot(t.foot)
        assert -0.1 <= off[0] <= 0.04 and -0.04 <= off[1] <= 0.04
        assert abs(np.degrees(t.direction)) <= 30 and 1 <= t.distance <= 4
    assert {t.foot for t in tasks} == {"left", "right"}
    with pytest.raises(ValueError, match="foot"):
        KickScenario(foot="both")
