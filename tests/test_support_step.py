"""The support step before a kick: its trajectory, its checks, and when the WBOSC kick takes one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nao_kick.controllers.kick_planner import FEET_GAP, feet_clearance, footprint_separation, sole_footprint
from nao_kick.controllers.support_step import PRESS_DEPTH, STEP_HEIGHT, StepTiming, SupportStep
from nao_kick.controllers.wbosc_kick import WboscConfig, WboscKickController
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.scenario import KickTask
from nao_kick.robot import nao_v5 as nao

START = np.array((0.0, 0.05, 0.0))


def test_step_is_continuous_rises_and_lands_pressed_where_planned():
    step = SupportStep("left", START, np.array((0.02, 0.03)), StepTiming())
    times = np.linspace(0.0, step.t_done + 0.2, 2001)
    refs = [step.foot_reference(float(t)) for t in times]
    pos = np.array([r[0] for r in refs])
    vel = np.array([r[1] for r in refs])
    assert np.abs(np.diff(pos, axis=0)).max() < 1e-3  # no jumps at 0.15 ms sampling
    assert np.abs(np.diff(vel, axis=0)).max() < 0.02
    np.testing.assert_allclose(np.gradient(pos[:, 0], times)[5:-5], vel[5:-5, 0], atol=2e-3)
    assert pos[:, 2].max() == pytest.approx(STEP_HEIGHT, abs=2e-3)
    np.testing.assert_allclose(pos[-1], START + np.array((0.02, 0.03, -PRESS_DEPTH)), atol=1e-12)
    np.testing.assert_allclose(step.end, START + np.array((0.02, 0.03, 0.0)))
    assert not step.single_support(step.t_lift - 1e-6) and step.single_support(step.t_lift + 1e-6)
    assert not step.single_support(step.t_done)
    assert [step.phase(t) for t in (0.0, step.t_lift, step.t_done)] == ["step_shift", "step", "done"]


def test_a_step_into_the_ball_is_flagged():
    ball_ahead = np.array((0.0 + nao.SOLE_CENTER_X + nao.SOLE_SIZE[0] / 2 + 0.10, 0.05))
    short = SupportStep("left", START, np.array((0.02, 0.0)), StepTiming())
    long = SupportStep("left", START, np.array((0.06, 0.0)), StepTiming())
    assert short.ball_clearance(ball_ahead) > 0.0 > long.ball_clearance(ball_ahead)
    # the gap is the distance from the toe face to the ball's surface, less BALL_GAP (to < 2 % of the radius)
    gap = ball_ahead[0] - nao.BALL_RADIUS - (START[0] + 0.02 + nao.SOLE_CENTER_X + nao.SOLE_SIZE[0] / 2)
    assert short.ball_clearance(ball_ahead) == pytest.approx(gap - 0.01, abs=0.02 * nao.BALL_RADIUS)


def test_bad_steps_are_rejected():
    with pytest.raises(ValueError, match="foot"):
        SupportStep("middle", START, np.zeros(2), StepTiming())


def test_batched_clearance_equals_one_pose_at_a_time():
    rng = np.random.default_rng(0)
    soles = rng.uniform((-0.05, -0.15), (0.2, 0.05), size=(50, 2))
    yaws = rng.uniform(-0.6, 0.6, size=50)
    support = np.array((0.0, 0.05))
    batched = feet_clearance("right", soles, yaws, support)
    one_by_one = [float(feet_clearance("right", s, y, support)) for s, y in zip(soles, yaws, strict=True)]
    np.testing.assert_allclose(batched, one_by_one, atol=1e-12)
    assert (batched < 0).any() and (batched > 0).any()  # the sample spans both cases
    # two axis-aligned soles side by side: the separation is their gap
    a, b = sole_footprint("left", np.array((0.0, 0.05)), 0.0), sole_footprint("right", np.array((0.0, -0.05)), 0.0)
    assert float(footprint_separation(a, b)) == pytest.approx(0.1 - nao.SOLE_SIZE[1] + 2 * nao.SOLE_CENTER_Y_OUTBOARD)


@pytest.mark.parametrize("foot", ["left", "right"])
def test_the_closed_form_clearance_is_the_separating_axis_test_of_the_footprints(foot):
    """feet_clearance (closed form, the planner's hot path) against the general polygon test on the corners."""
    rng = np.random.default_rng(1)
    soles, yaws = rng.uniform((-0.15, -0.2), (0.25, 0.2), size=(5000, 2)), rng.uniform(-1.5, 1.5, size=5000)
    other = "right" if foot == "left" else "left"
    support = np.array((0.01, 0.05 if other == "left" else -0.05))
    reference = footprint_separation(sole_footprint(foot, soles, yaws), sole_footprint(other, support, 0.0)) - FEET_GAP
    clearance = feet_clearance(foot, soles, yaws, support)
    np.testing.assert_allclose(clearance, reference, atol=1e-12)
    assert (clearance < -0.05).any() and (clearance > 0.05).any()


STEPPING = WboscConfig(support_steps=((0.02, 0.0), (-0.03, 0.0)))  # (the default kick never steps)


def _planned(task: KickTask, config: WboscConfig = STEPPING):
    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none")
    ctrl = WboscKickController(env.robot_spec, config)
    obs, _info = env.reset(seed=0, options={"task": task})
    ctrl.reset(obs)
    return env, ctrl, obs


def _kick(env: NaoKickEnv, ctrl, obs: np.ndarray) -> dict:
    while True:
        obs, _, terminated, truncated, info = env.step(ctrl.act(obs))
        if terminated or truncated:
            return info


STEP_TASK = KickTask("right", np.array((0.2441, -0.0502)), math.radians(-17.4), 1.88)  # the planner steps first


def test_a_kick_that_does_not_fit_from_here_steps_first_and_kicks_from_there():
    """With support steps configured, a kick that does not fit standing has the support foot step 2 cm forward
    first; the kick starts when the step ends, from the displaced support foot, the CoM reference moves on
    without a jump, and the robot kicks the ball without falling."""
    env, ctrl, obs = _planned(STEP_TASK)
    step, plan = ctrl.step, ctrl.plan
    assert step is not None and step.displacement[0] > 0.0 and step.displacement[1] == 0.0
    support = "right" if plan.foot == "left" else "left"
    assert step.foot == support
    assert plan.t_start == pytest.approx(step.t_done)
    np.testing.assert_allclose(ctrl._feet_at(step.t_done)[support], ctrl._feet_at(0.0)[support] + step.displacement)
    times = np.linspace(0.0, plan.t_done, 3001)
    refs = np.array([ctrl.com_reference(float(t))[0] for t in times])
    assert np.abs(np.diff(refs, axis=0)).max() < 5e-4  # [m] per 1 ms: continuous through the hand-over
    info = _kick(env, ctrl, obs)
    assert not info["fell"] and info["ball_contacts"] == 1


def test_a_kick_within_reach_and_strength_is_made_standing():
    _, ctrl, _ = _planned(KickTask("right", np.array((0.25, -0.055)), 0.0, 1.5))  # (with steps configured)
    assert ctrl.step is None and ctrl.plan.t_start == 0.0


def test_a_ball_that_moves_during_the_step_remakes_the_kick_after_the_same_step():
    env, ctrl, obs = _planned(STEP_TASK)
    step = ctrl.step
    sl = {k: slice(*v) for k, v in env.observation_structure.items()}
    while env.sim.time < step.t_lift + 0.1:  # the support foot in the air
        obs, *_ = env.step(ctrl.act(obs))
    moved = obs.copy()
    moved[sl["ball_position"]] += (0.03, 0.0)
    ctrl.act(moved)
    assert ctrl.step is step and ctrl.plan.t_start == pytest.approx(step.t_done)
    np.testing.assert_allclose(ctrl.plan.ball_xy, obs[sl["ball_position"]] + (0.03, 0.0), atol=1e-6)
