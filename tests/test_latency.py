"""The latency probe: it reads the robot's extra command delay from its own wrist, and the kick uses what it read."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from nao_kick.controllers.kick_calibration import default_calibration_path
from nao_kick.controllers.kick_search import PlanRequest
from nao_kick.controllers.wbosc_kick import (
    BLACKBOX_MEASURED_SPEED_SHARE,
    WboscConfig,
    WboscKickController,
    calibration_paths,
)
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.randomization import DomainRandomization
from nao_kick.robot.latency import (
    MAX_EXTRA_CYCLES,
    PROBE_CYCLES,
    PROBE_RAD,
    PROBE_THRESHOLD_RAD,
    LatencyProbe,
)

MOVED, STILL = 1.0 + 2 * PROBE_THRESHOLD_RAD, 1.0 + 0.5 * PROBE_THRESHOLD_RAD  # [rad] readings; the start is 1.0


def _answer(probe: LatencyProbe, readings: list[float]) -> tuple[int | None, int | None]:
    """(the answer, the cycle after whose command it came) for ``readings`` after the commands 0, 1, …"""
    probe.start(1.0)
    for cycle, reading in enumerate(readings):
        answer = probe.observe(cycle, reading)
        if answer is not None:
            return answer, cycle
    return None, None


@pytest.mark.parametrize("round_trip", [2, 3])  # v5, v6
@pytest.mark.parametrize("extra", range(MAX_EXTRA_CYCLES + 1))
def test_the_probe_reads_the_extra_delay_from_the_first_reading_that_moved(round_trip, extra):
    first = round_trip - 1 + extra  # the first reading that shows the step
    readings = [MOVED] + [STILL] * (first - 1) + [MOVED] * 4  # a reading before the step can show is not looked at
    assert _answer(LatencyProbe(round_trip), readings) == (extra, first)


def test_a_later_answer_reads_as_the_most_and_no_answer_as_none():
    probe = LatencyProbe(2)
    assert _answer(probe, [STILL] * (1 + MAX_EXTRA_CYCLES + 1) + [MOVED]) == (MAX_EXTRA_CYCLES, 3)
    assert not probe.active and probe.observe(4, MOVED) is None  # it answers once
    never = LatencyProbe(2)
    answer, cycle = _answer(never, [STILL] * 20)
    assert answer == 0 and cycle == never.last_reading and cycle >= PROBE_CYCLES  # the step was surely visible by then


def test_the_probe_steps_its_joint_for_its_cycles_only_and_refuses_a_bad_round_trip():
    probe = LatencyProbe(2)
    assert [probe.target(k, 0.3) for k in range(PROBE_CYCLES + 2)] == pytest.approx(
        [0.3 + PROBE_RAD] * PROBE_CYCLES + [0.3, 0.3])
    with pytest.raises(ValueError, match="round_trip_cycles"):
        LatencyProbe(0)


def _robot(timing: str, extra: int, noise: str = "harsh") -> NaoKickEnv:
    robots = dataclasses.replace(DomainRandomization(), extra_command_delay=(extra, extra))
    return NaoKickEnv(timing=timing, noise=noise, ball_obs="oracle", randomize=robots)


@pytest.mark.parametrize("backend", ["python", "compiled"])
@pytest.mark.parametrize("timing", ["v5", "v6"])
@pytest.mark.parametrize("extra", [0, 1])
def test_the_kick_measures_the_robots_latency_and_feeds_forward_its_share(backend, timing, extra):
    """On randomized robots with harsh encoder noise the controller reads the extra delay the robot was built with
    within its first cycles; the Python backend's interface then feeds forward that delay's measured speed share
    (the compiled one's is the parity test's, tests/test_wbosc_core.py)."""
    env = _robot(timing, extra)
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        controller = WboscKickController(env.robot_spec, WboscConfig(backend=backend))
        controller.reset(obs)
        for _ in range(8):
            obs, *_ = env.step(controller.act(obs))
        assert controller.extra_delay == extra
        if backend == "python":
            assert controller.interface.alpha == BLACKBOX_MEASURED_SPEED_SHARE[timing][extra]
    env.close()


def test_a_robot_measured_late_is_replanned_with_its_delays_calibration_and_the_probe_can_be_off():
    env = _robot("v5", 1, noise="nominal")
    obs, _ = env.reset(seed=3)
    controller = WboscKickController(env.robot_spec)
    controller.reset(obs)
    first = controller.plan
    for _ in range(8):
        obs, *_ = env.step(controller.act(obs))
    assert controller.extra_delay == 1 and controller.calibration is controller.calibrations[1]
    expected = controller.search.plan(PlanRequest(first.ball_xy, obs[slice(*env.robot_spec.observation_layout[
        "command"])].astype(float), first.foot, None, first.t_start, 1), controller.pose)[1]
    assert controller.plan is not first and controller.plan.foot_speed == pytest.approx(expected.foot_speed)
    assert controller.plan.foot_speed != pytest.approx(first.foot_speed)  # the calibrations differ

    wrist = slice(*env.robot_spec.observation_layout["joint_position"])
    obs, _ = env.reset(seed=3)
    off = WboscKickController(env.robot_spec, WboscConfig(latency_probe=False))
    off.reset(obs)
    start = obs[wrist].copy()
    for _ in range(8):
        obs, *_ = env.step(off.act(obs))
    assert off.extra_delay == 0 and abs(obs[wrist][LatencyProbe.joint] - start[LatencyProbe.joint]) < 0.01
    env.close()


def test_each_extra_delay_has_its_calibration_and_a_custom_file_serves_them_all(tmp_path):
    shipped = calibration_paths(WboscConfig(), "v5")
    assert shipped == (default_calibration_path("cmm"), default_calibration_path("cmm", "v5", 1))
    v6 = calibration_paths(WboscConfig(balance="cp"), "v6")  # v6: one calibration of both kinds of robot
    assert v6 == (default_calibration_path("cp", "v6"),) * 2 and all(path.exists() for path in shipped + v6)
    # a timing of no preset feeds forward the measured speed at every delay: the 100 Hz kick of its own delay
    assert calibration_paths(WboscConfig(), "custom") == (default_calibration_path("cmm"),) * 2
    custom = str(tmp_path / "c.json")
    assert calibration_paths(WboscConfig(calibration_path=custom), "v6") == (tmp_path / "c.json",) * 2
    assert np.isclose(BLACKBOX_MEASURED_SPEED_SHARE["v5"][0], 1.0)  # v5 without the extra cycle: the measured speed


def test_a_controller_reused_for_a_robot_of_another_delay_kicks_as_a_fresh_one():
    """The runtime and the residual keep one controller from kick to kick: after a robot of one cycle more, the
    next robot's kick (no extra cycle) is commanded exactly as a fresh controller commands it (the compiled
    cycle's measured speed share and the calibration back to those of no extra delay)."""
    late, prompt = _robot("v5", 1, noise="nominal"), _robot("v5", 0, noise="nominal")
    reused = WboscKickController(late.robot_spec)
    obs, _ = late.reset(seed=4)
    reused.reset(obs)
    for _ in range(60):
        obs, *_ = late.step(reused.act(obs))
    assert reused.extra_delay == 1
    obs, _ = prompt.reset(seed=4)
    fresh = WboscKickController(prompt.robot_spec)
    reused.reset(obs)
    fresh.reset(obs)
    for _ in range(120):
        action = reused.act(obs)
        np.testing.assert_array_equal(action, fresh.act(obs))
        obs, *_ = prompt.step(action)
    assert reused.extra_delay == fresh.extra_delay == 0
    late.close()
    prompt.close()


def test_a_residual_leaves_the_probes_joint_to_the_wbosc_while_it_probes():
    from nao_kick.controllers.residual import ResidualKick
    from nao_kick.robot.action import action_to_targets

    env = _robot("v5", 0, noise="nominal")
    kick = ResidualKick(env.robot_spec, policy=lambda z: np.ones(25, np.float32))
    obs, _ = env.reset(seed=5)
    kick.reset(obs)
    wrist = LatencyProbe.joint
    for cycle in range(6):
        probing = kick.base.probing
        action = kick.act(obs)
        moved = action_to_targets(action.astype(float))[wrist] - kick.base_targets[wrist]
        assert moved == pytest.approx(0.0 if probing else kick.config.scale_rad, abs=1e-6), cycle
        obs, *_ = env.step(action)
    env.close()


@pytest.mark.parametrize("latency", [0, 10])  # the plan now, or 10 cycles after it was asked for (the robot's)
def test_where_every_robot_shares_one_calibration_the_probes_answer_asks_for_no_new_plan(latency):
    """At v6 one calibration serves both kinds of robot: a robot found one cycle slower keeps its plan (a still ball,
    no noise: nothing else asks for one), also when the first plan comes after the answer."""
    from nao_kick.controllers.planning import InlinePlanner

    env = _robot("v6", 1, noise="none")
    controller = WboscKickController(env.robot_spec, planner=InlinePlanner(latency))
    obs, _ = env.reset(seed=2)
    controller.reset(obs)
    plans = set()
    for _ in range(40):
        obs, *_ = env.step(controller.act(obs))
        plans.add(id(controller.plan))
    assert controller.extra_delay == 1 and controller.calibration is controller.calibrations[0]
    assert len(plans) == (1 if latency == 0 else 2)  # the first plan (after the waiting kick's) and no other
    env.close()
