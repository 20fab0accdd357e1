"""Where and when the kick's plan search runs (``controllers/planning.py``): a fixed plan latency, the same kick
inline and in a planner process, re-plans that come too late dropped, failures reported."""

from __future__ import annotations

import signal

import numpy as np
import pytest

from nao_kick.controllers.kick_search import WAITING_START, PlanRequest
from nao_kick.controllers.planning import InlinePlanner, PlannerError, ProcessPlanner
from nao_kick.controllers.wbosc_kick import WboscKickController
from nao_kick.env.kick_env import NaoKickEnv


def _kick(env: NaoKickEnv, controller: WboscKickController, seed: int, steps: int | None = None) -> np.ndarray:
    """The actions of one episode (or its first ``steps``)."""
    obs, _ = env.reset(seed=seed)
    controller.reset(obs)
    actions = []
    while steps is None or len(actions) < steps:
        actions.append(controller.act(obs))
        obs, _, terminated, truncated, _ = env.step(actions[-1])
        if terminated or truncated:
            break
    return np.array(actions)


def test_a_planner_process_commands_the_inline_kick_of_its_latency():
    """Moving balls make the kick re-plan; the process planner (waiting for late plans) gives the very actions of
    the inline planner with the same latency, and both differ from planning without latency."""
    env = NaoKickEnv(noise="nominal", ball_obs="vision_model", disturbance="moving-ball")
    inline = WboscKickController(env.robot_spec, planner=InlinePlanner(6))
    process = ProcessPlanner(6, block=True)
    try:
        beside = WboscKickController(env.robot_spec, planner=process)  # its search in the planner process
        for seed in (5002, 5005):  # balls that move before the foot lifts: three re-plans each
            a, b = _kick(env, inline, seed), _kick(env, beside, seed)
            np.testing.assert_array_equal(a, b)
        assert process.stats.searches == inline.planner.stats.searches >= 6
        assert len(process.stats.search_s) == process.stats.searches and min(process.stats.search_s) > 0
    finally:
        process.close()
    immediate = _kick(env, WboscKickController(env.robot_spec), 5005)
    assert immediate.shape != a.shape or not np.array_equal(immediate, a)


def test_the_first_plan_takes_effect_latency_cycles_after_the_ball_is_seen():
    env = NaoKickEnv(noise="none", ball_obs="oracle", randomize=False)
    controller = WboscKickController(env.robot_spec, planner=InlinePlanner(7))
    obs, _ = env.reset(seed=5000)
    controller.reset(obs)  # the oracle ball is seen at once: asked for in cycle 0
    assert controller.plan.t_start == WAITING_START and controller.planner.pending
    starts = []
    for _ in range(9):
        obs, *_ = env.step(controller.act(obs))
        starts.append(controller.plan.t_start)
    dt = env.robot_spec.control_dt
    assert starts[:7] == [WAITING_START] * 7 and starts[7] == pytest.approx(7 * dt) and starts[8] == starts[7]


def test_the_waiting_kick_skips_the_clearance_search_and_waits_as_the_full_plan_would():
    """The kick a controller with a plan latency holds until its first plan is due is made in the control cycle,
    so cheaply: its path is not pushed clear of the support foot (the full plan had to push it). Until it would
    start it stands as the full plan does and carries the plan features the residual sees."""
    import math

    from nao_kick.controllers.kick_search import LOOK_SPOT

    env = NaoKickEnv(noise="none", ball_obs="oracle", randomize=False)
    controller = WboscKickController(env.robot_spec, planner=InlinePlanner(7))
    obs, _ = env.reset(seed=5000)
    controller.reset(obs)
    waiting = controller.plan
    cos_d, sin_d, distance = obs[slice(*env.robot_spec.observation_layout["command"])]
    kept = controller.search._plan_for(controller.pose, np.array(LOOK_SPOT), math.atan2(sin_d, cos_d),
                                       float(distance), None, None, WAITING_START)[1]
    assert waiting.t_start == kept.t_start == WAITING_START
    assert math.isnan(waiting.clearance) and not waiting.reachable  # not measured
    assert kept.clearance >= 0.0 and any(  # the full plan had to push its path outboard
        not np.array_equal(kept._key_poses[k], waiting._key_poses[k]) for k in ("retract", "stop"))
    assert (waiting.foot, waiting.foot_speed, waiting.direction) == (kept.foot, kept.foot_speed, kept.direction)
    for t in (0.0, 1.0, 10.0):
        assert waiting.phase(t) == kept.phase(t)
        for a, b in zip(waiting.foot_reference(t), kept.foot_reference(t), strict=True):
            np.testing.assert_array_equal(a, b)
    features = [controller.plan_features(t) for t in (0.0, 0.5)]
    controller._set_plan(controller.step, kept)
    np.testing.assert_array_equal(features, [controller.plan_features(t) for t in (0.0, 0.5)])


def test_a_replan_due_after_the_foot_has_lifted_is_dropped():
    """With a latency of 1 s the moved ball's re-plan comes after the lift: the kick goes on as first planned."""
    env = NaoKickEnv(noise="none", ball_obs="oracle", randomize=False, disturbance="moving-ball")
    controller = WboscKickController(env.robot_spec, planner=InlinePlanner(100))
    obs, _ = env.reset(seed=5002)
    controller.reset(obs)
    plans = []
    for _ in range(220):  # 2.2 s: the lift is due at 1.8 s, the re-plan asked for after 1 s at 2 s
        obs, *_ = env.step(controller.act(obs))
        plans.append(controller.plan)
    first = plans[100]
    assert plans[99].t_start == WAITING_START and first.t_start == pytest.approx(1.0)
    assert all(plan is first for plan in plans[100:])
    assert controller.planner.stats.searches == 2  # the first plan, and the re-plan it dropped
    ball = obs[slice(*env.robot_spec.observation_layout["ball_position"])]
    assert np.hypot(*(ball - first.ball_xy)) > 0.02  # the ball did move away from where the kick aims


def test_a_failing_search_is_reported_and_a_stale_answer_dropped():
    planner = ProcessPlanner(1, block=True)
    env = NaoKickEnv(noise="none", ball_obs="oracle", randomize=False)
    controller = WboscKickController(env.robot_spec)
    obs, _ = env.reset(seed=5000)
    controller.reset(obs)
    request = PlanRequest(np.array((0.25, 0.05)), np.array((1.0, 0.0, 2.0)))
    try:
        planner.start(controller.search)  # no pose sent: the search fails in the planner process
        planner.submit(request, 0)
        assert planner.take(0) is None  # not due yet
        with pytest.raises(PlannerError, match="search failed"):
            planner.take(1)
        assert not planner.pending
        planner.reset(controller.pose)
        planner.submit(PlanRequest(np.array((0.22, -0.06)), np.array((1.0, 0.0, 2.0))), 0)
        planner.reset(controller.pose)  # drops the request in flight: its answer is not taken
        planner.submit(request, 5)
        taken, (_, plan) = planner.take(6)
        assert taken is request and planner.stats.searches == 1
        np.testing.assert_array_equal(plan.ball_xy, request.ball_xy)  # the answer to this request, not the stale one
    finally:
        planner.close()
    with pytest.raises(ValueError, match="latency"):
        ProcessPlanner(0)


def test_a_controller_whose_planner_process_dies_keeps_commanding():
    env = NaoKickEnv(noise="none", ball_obs="oracle", randomize=False)
    planner = ProcessPlanner(3, block=True)
    controller = WboscKickController(env.robot_spec, planner=planner)
    try:
        obs, _ = env.reset(seed=5000)
        # stopped first, the process cannot answer the first sight's search before it dies (a loaded machine gave it
        # the ≈ 10 ms it needs between the request and the kill)
        planner._process.send_signal(signal.SIGSTOP)
        controller.reset(obs)  # the first sight's search is in flight
        planner._process.kill()
        planner._process.wait()
        for _ in range(10):
            action = controller.act(obs)
            assert np.isfinite(action).all()
            obs, *_ = env.step(action)
        assert controller.planner_errors >= 2 and controller.plan.t_start == WAITING_START  # it stands and asks
    finally:
        planner.close()


def test_an_evaluation_with_a_plan_latency_plans_as_the_runtime_does():
    from nao_kick.eval.runner import EvalConfig, play, run_episode

    config = EvalConfig(controller="wbosc-cmm", noise="none", ball_obs="oracle", randomize=False, plan_latency=10)
    env = config.make_env()
    by_hand = play(env, WboscKickController(env.robot_spec, planner=InlinePlanner(10)), 5003)
    assert run_episode(config, 5003, env) == by_hand
    assert run_episode(EvalConfig(**{**config.__dict__, "plan_latency": 0}), 5003, env) != by_hand
    with pytest.raises(ValueError, match="no plan search"):
        EvalConfig(controller="stand", plan_latency=10).make_controller(env.robot_spec)
    with pytest.raises(ValueError, match="plan_latency"):
        EvalConfig(plan_latency=-1)
