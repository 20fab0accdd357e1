"""Disturbances after the kick command: the ball moved (displaced or rolling) and a ball thrown at the torso."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nao_kick.controllers import make_controller
from nao_kick.env.disturbances import DISTURBANCES, BallMove, MovingBall, Push, Throw
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.eval.protocols import Condition, Protocol, protocol


def _env(**kwargs) -> NaoKickEnv:
    return NaoKickEnv(**{"ball_obs": "oracle", "randomize": False, "noise": "none", **kwargs})


def _hold_until(env: NaoKickEnv, controller, time_s: float) -> None:
    obs = env._obs
    while env.sim.time < time_s - 1e-9:
        obs, _, terminated, truncated, _ = env.step(controller.act(obs))
        assert not (terminated or truncated)


@pytest.mark.parametrize("mode", ["displaced", "rolling"])
def test_the_ball_moves_to_its_drawn_rest_point_and_the_target_moves_with_it(mode):
    env = _env(disturbance=MovingBall(delay_s=(0.3, 0.3), modes=(mode,)))
    stand = make_controller("stand", env.robot_spec)
    obs, info = env.reset(seed=3)
    stand.reset(obs)
    move = info["disturbance"]
    assert isinstance(move, BallMove) and move.mode == mode and move.time_s == 0.3
    start = env.sim.ball_xy_and_velocity()[0]
    rest_world = env._robot_origin + env._robot_rot @ move.rest_xy
    assert np.linalg.norm(rest_world - start) >= MovingBall().min_move_m
    target_offset = env.tracker.target_world - env.tracker.ball_start

    _hold_until(env, stand, 0.3)
    assert not env._disturbed and np.allclose(env.sim.ball_xy_and_velocity()[0], start)
    _hold_until(env, stand, 0.31)
    assert env._disturbed
    p, v = env.sim.ball_xy_and_velocity()
    if mode == "displaced":
        assert np.linalg.norm(p - rest_world) < 1e-3 and np.linalg.norm(v) < 0.05
    else:  # still near the start, rolling towards the rest point
        assert np.linalg.norm(p - start) < 0.01 and np.dot(v, rest_world - start) > 0
        anchor = env.tracker.ball_start.copy()  # the simulated roll's end
        assert np.linalg.norm(anchor - rest_world) < 0.005
        _hold_until(env, stand, 3.0)
        assert np.linalg.norm(env.sim.ball_xy_and_velocity()[0] - anchor) < 0.002  # it stops there
        rest_world = anchor
    assert np.allclose(env.tracker.ball_start, rest_world)
    assert np.allclose(env.tracker.target_world - env.tracker.ball_start, target_offset)  # relative to the ball


def test_a_disturbance_draws_from_its_own_stream():
    """The same seed gives the same task and the same first observation with and without a disturbance."""
    plain, moved, pushed = _env(), _env(disturbance="moving-ball"), _env(disturbance="push")
    obs0, info0 = plain.reset(seed=11)
    for env in (moved, pushed):
        obs, info = env.reset(seed=11)
        task, task0 = info["task"], info0["task"]
        assert (task.foot, task.direction, task.distance) == (task0.foot, task0.direction, task0.distance)
        assert np.array_equal(task.ball_xy, task0.ball_xy)
        assert np.array_equal(obs, obs0)
    assert info0["disturbance"] is None and isinstance(pushed.reset(seed=11)[1]["disturbance"], Throw)


def test_a_thrown_ball_pushes_the_torso_its_way_during_single_support():
    """The wbosc kick lifts a foot; the throw comes ``delay`` later and moves the torso sideways, away from the
    thrower, compared with the same episode unpushed."""
    def torso_after_throw(side: str | None):
        push = Push(speed_mps=(10.0, 10.0), delay_s=(0.1, 0.1), sides=(side or "left",))
        env = _env(disturbance=push if side else None)
        ctrl = make_controller("wbosc-cmm", env.robot_spec)
        obs, _ = env.reset(seed=2)
        ctrl.reset(obs)
        lifted = math.inf
        while env.sim.time < lifted + 0.1 + 0.08:
            obs, _, terminated, truncated, info = env.step(ctrl.act(obs))
            assert not (terminated or truncated)
            if lifted == math.inf and not all(env._feet_down):
                lifted = env.sim.time
        env.close()
        lateral = env._robot_rot.T @ env.sim.data.qvel[:2]
        return float(lateral[1]), info["disturbed"], env.sim.projectile_position() if side else None

    v_none, disturbed_none, _ = torso_after_throw(None)
    v_left, disturbed_left, ball_left = torso_after_throw("left")
    v_right, _, _ = torso_after_throw("right")
    assert not disturbed_none and disturbed_left
    # from the left pushes right (−y), from the right left (the support foot's side resists more: smaller)
    assert v_left < v_none - 0.03 and v_right > v_none + 0.015, (v_left, v_none, v_right)
    assert ball_left[2] < 0.6  # it was really thrown (no longer parked far away)


def test_a_robot_that_never_lifts_a_foot_is_never_pushed():
    env = _env(disturbance="push", max_episode_s=1.5)
    stand = make_controller("stand", env.robot_spec)
    obs, _ = env.reset(seed=0)
    stand.reset(obs)
    while True:
        obs, _, terminated, truncated, info = env.step(stand.act(obs))
        if terminated or truncated:
            break
    assert not info["disturbed"]
    assert np.allclose(env.sim.projectile_position()[:2], (0.0, 6.0))


def test_bad_disturbances_are_refused_with_the_choices():
    with pytest.raises(ValueError, match="moving-ball"):
        _env(disturbance="earthquake")
    with pytest.raises(ValueError, match="delay_s"):
        MovingBall(delay_s=(1.0, 0.5))
    with pytest.raises(ValueError, match="speed_mps"):
        Push(speed_mps=(-1.0, 2.0))
    with pytest.raises(ValueError, match="sides"):
        Push(sides=("above",))
    with pytest.raises(ValueError, match="no projectile"):
        _env().sim.throw_projectile(np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match="unknown disturbance"):
        Protocol("x", 1, (Condition("c", disturbance="earthquake"),), episodes=1)


def test_disturbance_protocols_name_their_disturbance_and_hash_it():
    for name in ("moving-ball", "push"):
        proto = protocol(name)
        (condition,) = proto.conditions
        assert condition.disturbance == name and condition.disturbance in DISTURBANCES
        assert proto.definition()["disturbances"][name]["kind"] == type(DISTURBANCES[name]).__name__
    # a condition without one has no such field: the protocols published before disturbances keep their digest
    assert "disturbance" not in Condition("plain").fields()
    assert "disturbances" not in protocol("standard").definition()


def test_a_thrown_ball_that_hits_the_resting_ball_is_no_touch_of_the_robot():
    """The projectile may move the kick ball: in the push scene a ball set moving is not taken for a robot touch
    (the contact sensor watches the ball against the robot only)."""
    env = _env(disturbance="push")  # the scene with the projectile; standing, the robot never starts its throw
    env.reset(seed=1)
    ball = env.sim.ball_position()
    env.sim.throw_projectile(ball + np.array((0.0, 0.3, 0.0)), np.array((0.0, -2.0, 0.0)))  # along the ground
    controller = make_controller("stand", env.robot_spec)
    obs = env._obs
    for _ in range(60):
        obs, _, _, _, info = env.step(controller.act(obs))
    assert np.linalg.norm(env.sim.ball_position()[:2] - ball[:2]) > 0.05  # it was hit
    assert info["ball_contacts"] == 0 and not info["ball_touched"]
