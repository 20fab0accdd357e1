"""The kick calibration: inversion of the measured curve, validation, and the shipped file against the sim."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from nao_kick.controllers.kick_calibration import (
    DEFAULT_BALL_OFFSETS,
    DEFAULT_SPEEDS,
    KickCalibration,
    default_calibration_path,
    nondecreasing_fit,
)


def _calibration() -> KickCalibration:
    speeds = [0.4, 0.8, 1.2, 1.6, 2.0]
    return KickCalibration(
        strike_speeds=speeds,
        ball_offsets_x=[-0.1, 0.0],
        rest_distances=[[0.3, 1.0, 2.0, 3.0, 4.0],  # rising all the way
                        [0.3, 0.9, 1.5, 1.4, 1.0]],  # peaks at 1.2 m/s: faster only lags more
        direction_offsets_deg={"left": -6.0, "right": 6.0},
    )


def test_strike_speed_inverts_the_measured_curve():
    cal = _calibration()
    assert cal.strike_speed(2.0, -0.1) == pytest.approx(1.2)
    assert cal.strike_speed(2.5, -0.1) == pytest.approx(1.4)
    assert cal.strike_speed(0.9, 0.0) == pytest.approx(0.8)


def test_beyond_the_peak_the_strongest_strike_is_used_not_a_faster_one():
    cal = _calibration()
    assert cal.strike_speed(3.0, 0.0) == pytest.approx(1.2)  # the peak, not the 1.6/2.0 m/s lagging kicks
    assert cal.max_distance(0.0) == pytest.approx(1.5) and cal.max_distance(-0.1) == pytest.approx(4.0)


def test_between_ball_offsets_the_speed_is_interpolated_and_outside_clamped():
    cal = _calibration()
    assert cal.strike_speed(1.0, -0.05) == pytest.approx(0.5 * (0.8 + (0.8 + 0.4 * 0.1 / 0.6)))
    assert cal.strike_speed(1.0, 0.3) == pytest.approx(cal.strike_speed(1.0, 0.0))


@pytest.mark.parametrize("bad", [
    {"strike_speeds": [1.0, 0.5]},
    {"rest_distances": [[1.0, 2.0]]},
    {"ball_offsets_x": [0.0, -0.1]},
])
def test_malformed_calibrations_are_rejected(bad):
    fields = {"strike_speeds": [0.5, 1.0], "ball_offsets_x": [-0.1, 0.0], "rest_distances": [[0.3, 1.0], [0.2, 0.8]],
              "direction_offsets_deg": {}} | bad
    with pytest.raises(ValueError):
        KickCalibration(**fields)


def test_a_missing_calibration_names_the_command(tmp_path):
    with pytest.raises(FileNotFoundError, match="calibrate-kick"):
        KickCalibration.load(tmp_path / "none.json")


def test_round_trip(tmp_path):
    cal = _calibration()
    assert KickCalibration.load(cal.save(tmp_path / "c.json")) == cal


def test_the_controller_uses_its_timing_calibration_or_the_100_hz_one():
    from nao_kick.controllers.wbosc_kick import WboscKickController
    from nao_kick.env.kick_env import NaoKickEnv
    from nao_kick.robot.timing import TIMING_PRESETS

    v6 = WboscKickController(NaoKickEnv(ball_obs="oracle", randomize=False, timing="v6").robot_spec)
    assert v6.calibration == KickCalibration.load(default_calibration_path("cmm", "v6"))
    custom_timing = replace(TIMING_PRESETS["v5"], name="custom", command_delay=0)
    custom = WboscKickController(NaoKickEnv(ball_obs="oracle", randomize=False, timing=custom_timing).robot_spec)
    assert custom.calibration == KickCalibration.load(default_calibration_path("cmm"))


@pytest.mark.slow
@pytest.mark.parametrize(("timing", "extra_delay"), [("v5", 0), ("v5", 1), ("v6", None)])
@pytest.mark.parametrize("balance", ["cmm", "cp"])
def test_shipped_calibration_matches_the_simulator(balance, timing, extra_delay):
    """Re-measure one grid point (both feet, every repeat, on the calibration's own seeds and robots of its extra
    command delay, or of both at v6): the shipped file must describe today's kick (re-run ``nao-kick
    calibrate-kick [--timing v6]`` after changing the kick, the servos or the ball)."""
    from nao_kick.calibration.kick import _kick_once, calibration_jobs

    cal = KickCalibration.load(default_calibration_path(balance, timing, extra_delay or 0))
    assert (tuple(cal.strike_speeds), tuple(cal.ball_offsets_x)) == (DEFAULT_SPEEDS, DEFAULT_BALL_OFFSETS)
    assert cal.conditions["extra_command_delay"] == ("randomized" if extra_delay is None else extra_delay)
    row, col = cal.ball_offsets_x.index(0.0), len(cal.strike_speeds) // 3
    jobs = [job for job in calibration_jobs(DEFAULT_SPEEDS, DEFAULT_BALL_OFFSETS, balance, timing,
                                            cal.conditions["repeats"], extra_delay)
            if job[1] == 0.0 and job[2] == cal.strike_speeds[col]]
    measured = np.mean([_kick_once(job)[3] for job in jobs])
    assert measured == pytest.approx(cal.rest_distances[row][col], rel=1e-6)


def test_speeds_whose_fitted_fall_rate_is_too_high_are_never_planned():
    cal = replace(_calibration(), fall_rates=[[0.0, 0.2, 0.0, 0.5, 0.67], [0.0] * 5])  # 0.2: within MAX_FALL_RATE
    assert cal.max_distance(-0.1) == pytest.approx(2.0)  # 3.0 and 4.0 m came from 1.6 and 2.0 m/s: they fell
    assert cal.strike_speed(3.5, -0.1) == pytest.approx(1.2)
    assert cal.strike_speed(0.9, 0.0) == pytest.approx(0.8)  # the other offset never fell


def test_a_lone_fall_among_faster_kicks_that_stood_caps_nothing():
    """2 of 6 kicks falling at one slow speed and none at the faster ones is noise, not a speed that falls: the fall
    rate is fitted non-decreasing in the speed (0.34 pooled with the zeros after it) before it is compared. So is a
    lone 4 of 6 among points that stood (0.67 pooled with four zeros: 0.13) — the rule assumes falls grow with the
    speed (the shipped wbosc-cp calibration has one such point, 0.8 m/s at the nominal spot)."""
    cal = replace(_calibration(), fall_rates=[[0.0, 0.34, 0.0, 0.0, 0.0], [0.0] * 5])
    assert cal.max_distance(-0.1) == pytest.approx(4.0) and cal.strike_speed(3.5, -0.1) == pytest.approx(1.8)
    lone_many = replace(_calibration(), fall_rates=[[0.0, 0.67, 0.0, 0.0, 0.0], [0.0] * 5])
    assert lone_many.max_distance(-0.1) == pytest.approx(4.0)
    rising = replace(_calibration(), fall_rates=[[0.0, 0.17, 0.34, 0.34, 0.5], [0.0] * 5])  # falls that stay: they cap
    assert rising.max_distance(-0.1) == pytest.approx(1.0)


@pytest.mark.parametrize("values", [[0.0, 0.2, 0.0, 0.5, 0.0], [0.5, 0.4, 0.3, 0.2], [0.1, 0.2, 0.3], [0.3],
                                    [0.3, 0.5, 0.0], [0.5, 0.0], [0.0, 0.5, 0.5, 0.1, 0.6, 0.0, 0.2],
                                    [0.17, 0.0, 0.33, 0.33, 0.0, 0.67, 0.17], []])
def test_nondecreasing_fit_is_the_isotonic_regression(values):
    """Against the closed form of the least-squares non-decreasing fit: fit[i] = max over a ≤ i of min over b ≥ i of
    mean(values[a..b]) (a run that decreases is pooled, and pools cascade: [0.3, 0.5, 0.0] is 0.267 throughout)."""
    v = np.asarray(values, dtype=float)
    expected = [max(min(v[a:b + 1].mean() for b in range(i, v.size)) for a in range(i + 1)) for i in range(v.size)]
    np.testing.assert_allclose(nondecreasing_fit(values), expected, atol=1e-12)
    assert nondecreasing_fit([0.3, 0.5, 0.0]) == pytest.approx([0.8 / 3] * 3)


def test_calibrate_kick_cli_passes_the_grid_and_writes_the_file(tmp_path, monkeypatch, capsys):
    """``nao-kick calibrate-kick --speeds … --offsets …`` measures on that grid (the procedure itself is stubbed:
    the real one takes minutes) and writes where ``--out`` says."""
    import nao_kick.calibration.kick as procedure
    from nao_kick.cli import main

    asked = {}

    def fake(speeds, offsets, balance, timing, repeats, workers, extra_delay):
        asked.update(speeds=speeds, offsets=offsets, balance=balance, timing=timing, extra_delay=extra_delay)
        return replace(_calibration(), strike_speeds=sorted(speeds), ball_offsets_x=sorted(offsets),
                       rest_distances=[[0.3, 1.0, 2.0, 3.0, 4.0]] * len(offsets))

    monkeypatch.setattr(procedure, "calibrate_kick", fake)
    out = tmp_path / "cal.json"
    assert main(["calibrate-kick", "--balance", "cmm", "--speeds", "2.0", "0.4", "0.8", "1.2", "1.6",
                 "--offsets", "0.04", "-0.1", "0.0", "--extra-delay", "1", "--out", str(out)]) == 0
    assert asked == {"speeds": (2.0, 0.4, 0.8, 1.2, 1.6), "offsets": (0.04, -0.1, 0.0), "balance": "cmm",
                     "timing": "v5", "extra_delay": 1}
    assert KickCalibration.load(out).ball_offsets_x == [-0.1, 0.0, 0.04]
    assert "wrote" in capsys.readouterr().out
    assert main(["calibrate-kick", "--balance", "cmm", "--out", str(out)]) == 2  # --out, and both delays
    assert "one --extra-delay" in capsys.readouterr().err
    assert main(["calibrate-kick", "--balance", "cmm", "--timing", "v6", "--extra-delay", "0"]) == 2
    assert "one calibration of every robot" in capsys.readouterr().err  # v6: no calibration per delay
    assert main(["calibrate-kick", "--balance", "cmm", "--speeds", "0.4", "0.8", "1.2", "1.6", "2.0", "--timing",
                 "v6", "--out", str(out)]) == 0
    assert asked["timing"] == "v6" and asked["extra_delay"] is None  # of both kinds of robot
