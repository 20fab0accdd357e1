"""NaoKick-v1's episode: when it ends, where the ball comes to rest, the seeds, the reward and the info."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import nao_kick.env  # noqa: F401  (registers NaoKick-v1)
from nao_kick.controllers import make_controller
from nao_kick.controllers.wbosc_kick import WboscConfig, WboscKickController
from nao_kick.env.ball import BallRollout
from nao_kick.env.kick_env import DEFAULT_REWARD_WEIGHTS, EPISODE_CAP_S, STILL_S, NaoKickEnv
from nao_kick.env.kick_metrics import METRIC_KEYS
from nao_kick.env.scenario import KickScenario, KickTask
from nao_kick.env.sim.simulator import CycleResult, NaoSim
from nao_kick.robot.action import HOME
from nao_kick.robot.timing import TIMING_PRESETS


def _oracle_env(**kwargs) -> NaoKickEnv:
    return NaoKickEnv(**{"ball_obs": "oracle", "randomize": False, **kwargs})


def _run(env: NaoKickEnv, controller, seed: int, task: KickTask | None = None) -> tuple[dict, float, int, bool]:
    """One episode: its last info, its return, its steps and whether it terminated (else truncated)."""
    obs, _ = env.reset(seed=seed, options=None if task is None else {"task": task})
    controller.reset(obs)
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(controller.act(obs))
        total += reward
        steps += 1
        if terminated or truncated:
            return info, total, steps, terminated


def test_v1_is_registered_with_its_cap_and_v0_is_gone():
    spec = gym.spec("NaoKick-v1")
    assert spec.max_episode_steps == round(EPISODE_CAP_S / TIMING_PRESETS["v5"].control_dt)
    with pytest.raises(gym.error.DeprecatedEnv, match="NaoKick-v1"):
        gym.make("NaoKick-v0")


def test_a_kick_episode_ends_once_the_robot_has_stood_still_after_it():
    env = _oracle_env(noise="none")
    ctrl = make_controller("wbosc-cmm", env.robot_spec)
    info, _, steps, terminated = _run(env, ctrl, 0, KickTask("right", np.array((0.27, -0.055)), 0.0, 2.0))
    assert terminated and not info["fell"] and info["ball_contacts"] == 1
    duration = steps * env.dt
    assert ctrl.plan.t_done + STILL_S <= duration + 1e-9 < EPISODE_CAP_S, duration  # over, and it waited 1 s
    assert info["rest_simulated"]


def test_without_a_kick_the_episode_runs_to_the_cap():
    env = _oracle_env(noise="none", max_episode_s=1.5)
    info, _, steps, terminated = _run(env, make_controller("stand", env.robot_spec), 0)
    assert not terminated and steps == round(1.5 / env.dt) and info["ball_contacts"] == 0


def test_a_touch_while_standing_still_ends_the_episode_only_a_still_second_after_it():
    """A ball rolled into the feet of a robot that stands still all along: the touch starts the 1 s, not the
    robot's stillness before it."""
    env = _oracle_env(noise="none")
    controller = make_controller("stand", env.robot_spec)
    obs, _ = env.reset(seed=0, options={"task": KickTask("right", np.array((0.6, -0.055)), 0.0, 2.0)})
    controller.reset(obs)
    ball = env._robot_origin + env._robot_rot @ np.array((0.6, -0.055))
    env.sim.place_ball(ball, env._robot_rot @ np.array((-1.0, 0.0)))  # rolling back at the right foot
    steps = 0
    while True:
        _, _, terminated, truncated, info = env.step(controller.act(obs))
        steps += 1
        if terminated or truncated:
            break
    assert terminated and info["ball_contacts"] >= 1 and not info["fell"]
    assert steps * env.dt >= info["time_to_contact_s"] + STILL_S - 1e-9


class _StandThenCollapse:
    """Stands stiff, then sets every stiffness to 0 at ``at_s``: a robot that falls after a kick's old 3 s."""

    def __init__(self, at_s: float) -> None:
        self.at_s, self.t = at_s, 0.0

    def reset(self, obs: np.ndarray) -> None:
        self.t = 0.0

    def act(self, obs: np.ndarray) -> np.ndarray:
        self.t += 0.01
        return np.concatenate((np.zeros(25), np.full(25, 1.0 if self.t < self.at_s else -1.0))).astype(np.float32)


def test_a_robot_that_falls_after_the_old_three_seconds_counts_as_fallen():
    env = _oracle_env(noise="none", control_stiffness=True)
    info, total, steps, terminated = _run(env, _StandThenCollapse(3.5), 0)
    assert terminated and info["fell"] and 3.5 < steps * env.dt < EPISODE_CAP_S
    assert total < -DEFAULT_REWARD_WEIGHTS["fall"] + 0.5  # the fall, and the stiffness step's action-rate cost
    assert not info["is_success"]


def test_the_simulated_rest_point_matches_a_long_full_simulation():
    """The ball alone (BallRollout), from its state 0.3 s into a roll, stops within 1 cm of where the full
    simulation (robot standing, servos on) leaves it after 12 s."""
    sim = NaoSim(TIMING_PRESETS["v5"])
    sim.reset()
    torso = sim.torso_position()[:2]
    sim.place_ball(torso + np.array((0.4, 0.05)), np.array((1.9, 0.35)))  # a 4–5 m roll
    ones = np.ones(25)
    for _ in range(30):
        sim.step(HOME, ones, watch_ball=False)
    predicted = BallRollout(sim.model).rest_point(sim.model, sim.data)
    for _ in range(1170):
        sim.step(HOME, ones, watch_ball=False)
    rest, velocity = sim.ball_xy_and_velocity()
    assert np.linalg.norm(velocity) < 1e-3, "the full simulation's ball is still rolling"
    assert np.linalg.norm(predicted - rest) < 0.01, (predicted, rest)
    assert np.linalg.norm(rest - torso) > 3.0


@pytest.mark.parametrize("switches", [{"randomize": True}, {"noise": "harsh"}, {"ball_obs": "vision_model"},
                                      {"timing": "v6"}])
def test_the_same_seed_gives_the_same_task_whatever_the_switches(switches):
    plain = _oracle_env(noise="none")
    other = NaoKickEnv(**{"ball_obs": "oracle", "randomize": False, "noise": "none", **switches})
    for seed in (0, 7, 123):
        _, a = plain.reset(seed=seed)
        _, b = other.reset(seed=seed)
        assert a["task"].foot == b["task"].foot and a["task"].distance == b["task"].distance
        np.testing.assert_array_equal(a["task"].ball_xy, b["task"].ball_xy)
        assert a["task"].direction == b["task"].direction


def test_a_seeded_episode_repeats_exactly():
    runs = []
    for _ in range(2):
        env = NaoKickEnv(ball_obs="vision_model", randomize=True, noise="nominal", max_episode_s=2.0)
        ctrl = make_controller("wbosc-cmm", env.robot_spec)
        obs, _ = env.reset(seed=11)
        ctrl.reset(obs)
        trace = [obs]
        for _ in range(120):
            obs, *_ = env.step(ctrl.act(obs))
            trace.append(obs)
        runs.append(np.array(trace))
    np.testing.assert_array_equal(*runs)


def test_the_action_is_copied_on_entry():
    env = _oracle_env(noise="none")
    obs, _ = env.reset(seed=0)
    action = np.full(25, 0.1, np.float32)
    obs, *_ = env.step(action)
    action[:] = 0.9  # the caller reuses its array
    prev = slice(*env.observation_structure["previous_action"])
    np.testing.assert_allclose(obs[prev], 0.1, rtol=1e-6)
    np.testing.assert_allclose(env._prev_action, 0.1, rtol=1e-6)


def test_every_info_metric_is_a_number_and_nan_where_undefined():
    env = _oracle_env(noise="none", max_episode_s=0.3, still_s=0.1)
    _, info = env.reset(seed=0)
    for key in METRIC_KEYS:
        assert isinstance(info[key], bool | int | float), (key, info[key])
    _, _, _, _truncated, info = env.step(np.zeros(25, np.float32))
    assert not info["ball_touched"] and not info["ball_moved"]
    assert math.isnan(info["direction_error_deg"]) and math.isnan(info["time_to_contact_s"])
    assert info["physics_error"] is False


def test_a_successful_kick_returns_clearly_more_than_standing_still_and_a_fall_less():
    """The reward's ordering on real episodes: a kick that succeeds ≫ standing still (0) > a kick that falls.
    (2.5 m: the nominal robot kicks farther than the randomized robots the calibration measured, 2.6 m for 2 m.)"""
    task = KickTask("right", np.array((0.27, -0.055)), 0.0, 2.5)
    env = _oracle_env(noise="none")
    stand = _run(env, make_controller("stand", env.robot_spec), 0, task)[1]
    kick_info, kick, _, _ = _run(env, make_controller("wbosc-cmm", env.robot_spec), 0, task)
    assert kick_info["is_success"], {k: kick_info[k] for k in METRIC_KEYS}
    assert stand == pytest.approx(0.0, abs=1e-3)  # (the toes settle by micrometres: approach ≈ 0)
    assert kick > stand + 10.0
    # the same kick, but the robot goes limp 0.3 s after the touch (the ball well on its way): it falls
    limp_env = _oracle_env(noise="none", control_stiffness=True)
    kicker = make_controller("wbosc-cmm", limp_env.robot_spec)

    class CollapseAfterTouch:  # a test harness: it reads the env to know when the ball was touched
        def reset(self, obs):
            kicker.reset(obs)

        def act(self, obs):
            action = kicker.act(obs)
            touched = limp_env.tracker.first_contact_time
            if touched == touched and limp_env.sim.time > touched + 0.3:  # (NaN until the touch)
                action[25:] = -1.0
            return action

    fall_info, fall, _, _ = _run(limp_env, CollapseAfterTouch(), 0, task)
    assert fall_info["fell"] and fall_info["ball_contacts"] == 1 and fall_info["ball_travel_m"] > 1.0
    assert fall < stand


def test_no_kick_that_falls_can_return_more_than_standing_still():
    """Whatever the ball does: the shaping terms add up to at most w_progress (the rest point on the target)
    plus w_approach × the toe's first distance to the ball, and the fall costs more than both."""
    w = DEFAULT_REWARD_WEIGHTS
    farthest_toe_to_ball = 0.35  # [m] > the toe's distance to any ball of the standard scenario at reset
    assert w["fall"] > w["progress"] + w["approach"] * farthest_toe_to_ball
    assert w["alive"] == 0.0  # a positive alive term would pay for never finishing the kick
    env = _oracle_env(noise="none")
    for seed in range(20):
        env.reset(seed=seed)
        assert env._toe_distance < farthest_toe_to_ball


def test_every_plan_of_the_standard_scenario_ends_inside_the_episode():
    """The plans the WBOSC kick makes over the standard ranges, standing and with a support step, are over —
    and the robot has stood its still_s after them — before the episode's cap."""
    env = _oracle_env(noise="none")
    steps_seen = 0
    for config in (WboscConfig(), WboscConfig(support_steps=((0.02, 0.0), (-0.03, 0.0)))):
        ctrl = WboscKickController(env.robot_spec, config)
        for seed in range(60):
            obs, _ = env.reset(seed=seed)
            ctrl.reset(obs)
            steps_seen += ctrl.step is not None
            assert ctrl.plan.t_done + STILL_S < EPISODE_CAP_S - 1.0, (seed, ctrl.plan.t_done)
    assert steps_seen > 0, "no plan with a support step was made"
    assert KickScenario().distance_m == (1.0, 4.0)


def test_the_kick_ends_standing_upright_and_the_robot_stays_up_long_after():
    """Nominal noise, 20 seeds of the standard scenario: 10 s after each kick plan ends the robot still stands,
    its torso within 10° of upright."""
    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="nominal", max_episode_s=14.0, still_s=13.9)
    ctrl = make_controller("wbosc-cmm", env.robot_spec)
    for seed in range(20):
        obs, _ = env.reset(seed=seed)
        ctrl.reset(obs)
        while True:
            obs, _, terminated, truncated, info = env.step(ctrl.act(obs))
            t = env.sim.time
            if terminated or truncated or t >= ctrl.plan.t_done + ctrl.plan_delay + 10.0:
                break
        assert not info["fell"], seed
        assert t >= ctrl.plan.t_done + ctrl.plan_delay + 10.0 - 1e-6, seed
        assert info["final_tilt_deg"] <= 10.0, (seed, info["final_tilt_deg"])


def test_touches_of_a_resting_ball_are_those_the_per_physics_step_watch_counts(monkeypatch):
    """While the ball rests, a cycle runs its physics steps in one call and a ball moving afterwards counts as
    touched, even where the contact sensor at the cycle's end no longer sees the touch (masked here): the kick's
    touches and its whole record are those of watching the sensor at every physics step (REST_SPEED = 0: the
    ball never counts as resting)."""
    import nao_kick.env.kick_env as kick_env

    def episode(watched: list[bool] | None = None) -> dict:
        env = _oracle_env(noise="none")
        if watched is not None:
            step = env.sim.step

            def unwatched_misses_the_touch(q, k, watch_ball=True):
                watched.append(watch_ball)
                result = step(q, k, watch_ball)
                return result if watch_ball else CycleResult(False, result.physics_error)

            env.sim.step = unwatched_misses_the_touch
        info, *_ = _run(env, make_controller("wbosc-cmm", env.robot_spec), 3)
        return info

    watched: list[bool] = []
    shortcut = episode(watched)
    monkeypatch.setattr(kick_env, "REST_SPEED", 0.0)
    watched_always = episode()
    assert shortcut["ball_contacts"] >= 1 and shortcut["ball_moved"]
    keys = [k for k in METRIC_KEYS if isinstance(shortcut[k], bool | int) or not math.isnan(shortcut[k])]
    assert {k: shortcut[k] for k in keys} == {k: watched_always[k] for k in keys}
    assert not any(watched[:50]) and any(watched)  # standing at the resting ball: unwatched; rolling: watched
