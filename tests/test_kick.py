"""The kick planner's trajectory and the WBOSC kick in closed loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers import CONTROLLERS, make_controller
from controllers.kick_planner import TOE_X, KickPlan, KickTiming, choose_foot
from nao_kick_env.ball import speed_for_distance
from nao_kick_env.kick_env import NaoKickEnv
from nao_kick_env.robot import nao_v5 as nao
from nao_kick_env.scenario import KickTask


def _plan(direction=0.2, distance=2.0, ball=(0.27, -0.05)):
    return KickPlan("right", np.array((0.0, -0.05, 0.0)), np.array(ball), direction, distance,
                    np.array((0.0, -0.05, 0.20)), KickTiming(), transfer=1.3, support_y=0.05)


def test_foot_trajectory_is_continuous_in_position_and_velocity():
    plan = _plan()
    for seg in plan.segments:
        for t in (seg.t0, seg.t1):
            before, after = plan.foot_reference(t - 1e-7), plan.foot_reference(t + 1e-7)
            np.testing.assert_allclose(before[0], after[0], atol=1e-5)
            np.testing.assert_allclose(before[1], after[1], atol=1e-3)


def test_contact_meets_the_ball_along_the_target_direction_at_the_planned_speed():
    plan = _plan(direction=0.2, distance=2.0)
    pos, vel, _, yaw, _ = plan.foot_reference(plan.t_contact - 1e-9)
    d = np.array((math.cos(0.2), math.sin(0.2)))
    np.testing.assert_allclose(vel[:2] / np.linalg.norm(vel[:2]), d, atol=1e-6)
    assert np.linalg.norm(vel[:2]) == pytest.approx(speed_for_distance(2.0) / 1.3, rel=1e-6)
    assert yaw == pytest.approx(0.2)
    face = pos[:2] + TOE_X * d  # the front face centre (up to the outboard offset) touches the ball
    assert abs(np.dot(plan.ball_xy - face, d) - nao.BALL_RADIUS) < 0.01
    assert plan.reachable


def test_unreachable_balls_are_flagged_and_pulled_into_reach():
    near, far = _plan(ball=(0.25, -0.05)), _plan(ball=(0.6, -0.05))
    assert near.reachable and not far.reachable
    assert np.linalg.norm(far.contact - np.array((0.0, -0.05))) < 0.2


def test_foot_choice_follows_the_ball_side():
    assert choose_foot(np.array((0.27, 0.05))) == "left"
    assert choose_foot(np.array((0.27, -0.05))) == "right"


def test_wbosc_controllers_are_registered():
    make_controller("stand", NaoKickEnv())  # loads the built-ins
    assert {"stand", "wbosc-cmm", "wbosc-cp"} <= set(CONTROLLERS)


def test_wbosc_kicks_a_ball_at_the_nominal_spot_straight_without_falling():
    env = NaoKickEnv(noise="none")
    ctrl = make_controller("wbosc-cmm", env)
    obs, info = env.reset(seed=0, options={"task": KickTask("right", np.array((0.27, -0.055)), 0.0, 1.0)})
    ctrl.reset(obs, info)
    lifted = 0.0
    while True:
        obs, _, terminated, truncated, info = env.step(ctrl.act(obs))
        lifted = max(lifted, env.sim.sole_positions()[1, 2])
        if terminated or truncated:
            break
    assert lifted > 0.02, "the kick foot never left the ground"
    assert not info["fell"]
    assert info["ball_contacts"] == 1
    assert info["direction_error_deg"] < 10.0


def test_keyframe_mirror_is_an_involution_and_keeps_the_symmetric_home():
    from controllers.keyframe import mirror
    from nao_kick_env.action import HOME

    rng = np.random.default_rng(0)
    posture = HOME + rng.normal(0, 0.2, len(HOME))
    np.testing.assert_allclose(mirror(mirror(posture)), posture)
    np.testing.assert_allclose(mirror(HOME), HOME, atol=1e-12)


def test_keyframe_kick_replays_open_loop_and_touches_the_nominal_ball():
    env = NaoKickEnv(noise="none")
    ctrl = make_controller("keyframe", env)
    spot = np.array((0.27, -0.055))  # the nominal right-foot spot the keyframes were recorded at
    obs, info = env.reset(seed=0, options={"task": KickTask("right", spot, 0.0, 2.5)})
    ctrl.reset(obs, info)
    while True:
        obs, _, terminated, truncated, info = env.step(ctrl.act(obs))
        if terminated or truncated:
            break
    assert not info["fell"] and info["ball_contacts"] == 1
