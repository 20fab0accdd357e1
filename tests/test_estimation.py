"""The robot's one state estimator: feet contacts and the support foot from the FSRs, for the controllers and the
camera pose alike; the kick follows the sensed touchdown, early or late, not the plan's clock."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nao_kick.controllers import make_controller
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.scenario import KickTask
from nao_kick.env.vision.camera import default_cameras
from nao_kick.env.vision.projection import CameraPoseEstimator
from nao_kick.robot.action import HOME
from nao_kick.robot.dynamics import NaoDynamics
from nao_kick.robot.estimation import LIFTOFF_KG, TOUCHDOWN_KG, StateEstimator

ZERO_ANGLES = np.zeros(2)


def _fsr(left_kg: float, right_kg: float) -> np.ndarray:
    return np.array([left_kg / 4] * 4 + [right_kg / 4] * 4)


def test_contacts_and_support_follow_the_fsrs_with_hysteresis():
    est = StateEstimator(NaoDynamics(), 0.01)
    est.reset(HOME, ZERO_ANGLES, _fsr(2.7, 2.6))
    assert est.down == [True, True] and est.support == 0
    est.update_pose(HOME, ZERO_ANGLES, _fsr(5.2, 0.5 * (TOUCHDOWN_KG + LIFTOFF_KG)))  # between the thresholds
    assert est.down == [True, True]  # still down: lift-off needs less than LIFTOFF_KG
    est.update_pose(HOME, ZERO_ANGLES, _fsr(5.3, 0.0))
    assert est.down == [True, False] and est.support == 0
    est.update_pose(HOME, ZERO_ANGLES, _fsr(5.0, 0.5 * (TOUCHDOWN_KG + LIFTOFF_KG)))
    assert est.down == [True, False]  # not down yet: touch-down needs more than TOUCHDOWN_KG
    est.update_pose(HOME, ZERO_ANGLES, _fsr(1.5, 3.8))  # the right foot down and carrying 72 %
    assert est.down == [True, True] and est.support == 1


def test_a_foot_that_touches_down_stands_where_it_touched():
    est = StateEstimator(NaoDynamics(), 0.01)
    est.reset(HOME, ZERO_ANGLES, _fsr(2.7, 2.6))
    start = est.ground_pose(1).translation.copy()
    est.update_pose(HOME, ZERO_ANGLES, _fsr(5.3, 0.0))  # the right foot lifts …
    moved = HOME.copy()
    moved[[13, 14]] += (0.05, -0.2)  # … and is put down elsewhere (RHipRoll, RHipPitch: outboard and forward)
    est.update_pose(moved, ZERO_ANGLES, _fsr(5.3, 0.0))
    np.testing.assert_array_equal(est.ground_pose(1).translation, start)  # in the air: not placed yet
    est.update_pose(moved, ZERO_ANGLES, _fsr(4.0, 1.3))  # touch-down
    placed = est.ground_pose(1).translation
    assert placed[2] == 0.0 and placed[0] > start[0] + 0.02 and abs(placed[1] - start[1]) > 0.005


def test_frame_poses_are_the_same_after_a_full_update_and_a_pose_update():
    dyn = NaoDynamics()
    full, pose_only = StateEstimator(dyn, 0.01), StateEstimator(NaoDynamics(), 0.01)
    for est in (full, pose_only):
        est.reset(HOME, ZERO_ANGLES, _fsr(2.7, 2.6))
    bent = HOME.copy()
    bent[[9, 10]] += (-0.1, 0.2)  # LHipPitch, LKneePitch
    full.update(bent, np.zeros(3), np.array((0.01, -0.02)), _fsr(5.3, 0.0))
    pose_only.update_pose(bent, np.array((0.01, -0.02)), _fsr(5.3, 0.0))
    for frame in ("l_sole", "r_sole", "CameraBottom_frame", "torso"):
        f = dyn.frame_id(frame)
        np.testing.assert_allclose(full.frame_pose(f).homogeneous, pose_only.frame_pose(f).homogeneous, atol=1e-12)
    assert full.frame_pose(dyn.frame_id("l_sole")).translation[2] == pytest.approx(0.0, abs=1e-12)  # the support


def test_the_camera_pose_comes_from_the_same_estimator():
    assert isinstance(CameraPoseEstimator(default_cameras()).estimator, StateEstimator)


def _kick_with_edited_fsrs(window, load_kg: float) -> tuple[object, list[float], bool, list[float]]:
    """The nominal right-foot kick (noise off) with the kick foot's FSR readings set to ``load_kg`` over the
    episode times ``window(plan)`` = (start, stop) [s]; returns the plan, the plan's delay [s] after each cycle,
    fell, and the kick foot's FSR load [kg] the controller was given at each cycle."""
    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none", max_episode_s=5.0)
    ctrl = make_controller("wbosc-cmm", env.robot_spec)
    obs, _ = env.reset(seed=0, options={"task": KickTask("right", np.array((0.27, -0.055)), 0.0, 1.5)})
    ctrl.reset(obs)
    plan = ctrl.plan
    start, stop = window(plan)
    right_fsrs = slice(env.observation_structure["fsr"][0] + 4, env.observation_structure["fsr"][1])
    delays, seen, k = [], [], 0
    while True:
        if start <= k * env.dt < stop:
            obs = obs.copy()
            obs[right_fsrs] = load_kg / 4
        seen.append(float(obs[right_fsrs].sum()))
        obs, _, terminated, truncated, info = env.step(ctrl.act(obs))
        delays.append(ctrl.plan_delay)
        k += 1
        if terminated or truncated:
            return plan, delays, info["fell"], seen


def test_a_late_touchdown_holds_the_plan_until_the_fsrs_feel_the_foot():
    late = 0.3  # [s] the FSRs feel nothing until this long after the planned end of single support
    plan, delays, fell, seen = _kick_with_edited_fsrs(lambda plan: (plan.t_recovered, plan.t_placed + late), 0.0)
    assert not fell
    dt = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none").dt
    masked_until = math.ceil((plan.t_placed + late) / dt - 1e-9)  # the first cycle whose FSRs are not edited
    # the plan held at the end of single support all the while the FSRs felt nothing: it fell behind cycle by cycle
    assert delays[masked_until - 1] == pytest.approx(late, abs=1.5 * dt)
    np.testing.assert_allclose(np.diff(delays[round(plan.t_placed / dt) + 1:masked_until]), dt, atol=1e-6)
    # … and went on in the first cycle the FSRs felt the foot (more than TOUCHDOWN_KG), not before, not after
    felt = masked_until + int(np.argmax(np.asarray(seen[masked_until:]) > TOUCHDOWN_KG))
    assert seen[felt] > TOUCHDOWN_KG and delays[felt - 1] > delays[felt - 2] + 0.5 * dt  # still waiting before it
    assert delays[felt] == pytest.approx(delays[felt - 1]) and delays[-1] == pytest.approx(delays[felt])


def test_an_early_touchdown_skips_to_the_settling():
    early = 0.05  # [s] the FSRs feel the foot this long into its put-down
    plan, delays, fell, _ = _kick_with_edited_fsrs(lambda plan: (plan.t_recovered + early, plan.t_landed), 1.0)
    assert not fell
    assert min(delays) == pytest.approx(-(plan.t_landed - plan.t_recovered - early), abs=0.02)  # jumped ahead


def _clock_over_a_put_down(backend: str, step: bool, first_felt_after_s: float | None):
    """Plan times over one put-down fed to the plan clock with synthetic FSR contacts: the moving foot (the kick
    foot, or with ``step`` the support foot stepping before the kick) is not felt until ``first_felt_after_s`` after
    the put-down's planned end, then felt every third cycle (None: never). Returns (times, taus, end, first)."""
    from nao_kick.controllers import compiled
    from nao_kick.controllers.wbosc_kick import WboscConfig, WboscKickController

    if backend == "compiled" and not compiled.available():
        pytest.skip("the compiled core is not built")
    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none")
    steps = ((0.02, 0.0), (-0.03, 0.0)) if step else ()
    ctrl = WboscKickController(env.robot_spec, WboscConfig(backend=backend, support_steps=steps))
    task = (KickTask("right", np.array((0.2441, -0.0502)), math.radians(-17.4), 1.88) if step  # it steps first
            else KickTask("right", np.array((0.27, -0.055)), 0.0, 1.5))
    obs, _ = env.reset(seed=0, options={"task": task})
    ctrl.reset(obs)
    motion = ctrl.step if step else ctrl.plan
    assert motion is not None, "the task no longer makes the planner step"
    begin, end = (motion.t_apex, motion.t_done) if step else (motion.t_recovered, motion.t_placed)
    moving = 0 if motion.foot == "left" else 1
    plan_time = ctrl.cycle.plan_time if backend == "compiled" else ctrl._plan_time
    dt = env.dt
    times = np.arange(round(begin / dt) + 1, round((end + 1.5) / dt)) * dt
    first = len(times) if first_felt_after_s is None else int(np.argmax(times >= end + first_felt_after_s))
    taus = []
    for k, t in enumerate(times):
        down = [True, True]
        down[moving] = k >= first and (k - first) % 3 == 0
        taus.append(plan_time(float(t), down))
    env.close()
    return times, np.array(taus), end, first


@pytest.mark.parametrize("step", [False, True], ids=["kick", "support-step"])
@pytest.mark.parametrize("backend", ["python", "compiled"])
def test_a_foot_felt_and_then_not_is_waited_for_once(backend, step):
    """The plan waits at the end of single support for a late foot until the FSRs first feel it — once per
    put-down, the support step's as the kick's: a foot that is felt and then not (it bounces, or carries too
    little weight to be felt) neither holds the clock again nor turns it back. (Before, each flicker restarted the
    wait: at v6 with a cycle more latency the clock stood at the start of the unshift for seconds and the robot
    fell, half shifted; and the support step's foot was never waited for.)"""
    times, taus, end, first = _clock_over_a_put_down(backend, step, 0.2)
    dt = times[1] - times[0]
    assert np.all(np.diff(taus) >= -1e-12)  # the clock never runs back
    held = taus < end
    assert held.any() and times[held].max() == pytest.approx(times[first - 1])  # held until first felt, not after
    np.testing.assert_allclose(np.diff(taus[first:]), dt, atol=1e-9)  # then it runs with the episode's clock


@pytest.mark.parametrize("backend", ["python", "compiled"])
def test_a_foot_never_felt_is_waited_for_max_touchdown_wait_then_the_plan_goes_on(backend):
    from nao_kick.controllers.wbosc_kick import MAX_TOUCHDOWN_WAIT

    times, taus, end, _ = _clock_over_a_put_down(backend, False, None)
    dt = times[1] - times[0]
    held = times[taus < end]
    assert held.max() - end == pytest.approx(MAX_TOUCHDOWN_WAIT, abs=1.5 * dt)
    after = times > held.max()
    np.testing.assert_allclose(np.diff(taus[after]), dt, atol=1e-9)  # never held again
