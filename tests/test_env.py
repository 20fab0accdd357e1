"""NaoKick-v1 as a Gymnasium env: API checks, determinism, bad input, physics failures, pickling."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import nao_kick.env  # noqa: F401  (registers NaoKick-v1)
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.kick_metrics import METRIC_KEYS
from nao_kick.robot import nao_v5 as nao
from nao_kick.robot.action import HOME, action_to_targets, targets_to_action
from nao_kick.robot.lola import LOLA_JOINTS


def _rollout(env: NaoKickEnv, seed: int, steps: int, rng_seed: int = 0) -> np.ndarray:
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(rng_seed)
    out = [obs]
    for _ in range(steps):
        obs, *_ = env.step(rng.uniform(-0.2, 0.2, env.action_space.shape).astype(np.float32))
        out.append(obs)
    return np.array(out)


class _NanAsText(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Gymnasium's checker compares infos with ``==``, for which NaN ≠ NaN: it sees the env's NaN metrics (an
    untouched ball has no direction) as non-determinism. This wrapper writes them as the text "nan" for it."""

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)

    @staticmethod
    def _text(info: dict) -> dict:
        return {k: "nan" if isinstance(v, float) and v != v else v for k, v in info.items()}

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return obs, self._text(info)

    def step(self, action):
        *out, info = self.env.step(action)
        return (*out, self._text(info))


def test_gymnasium_check_env_with_render():
    env = gym.make("NaoKick-v1", render_mode="rgb_array", ball_obs="oracle").unwrapped
    check_env(_NanAsText(env), skip_render_check=False)
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8 and frame.std() > 5
    env.close()


def test_sb3_check_env():
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    sb3_check_env(NaoKickEnv(ball_obs="oracle", randomize=False, control_stiffness=True), warn=True)


def test_same_seed_same_trajectory_and_different_seed_differs():
    a = _rollout(NaoKickEnv(ball_obs="oracle", randomize=True), seed=5, steps=40)
    b = _rollout(NaoKickEnv(ball_obs="oracle", randomize=True), seed=5, steps=40)
    c = _rollout(NaoKickEnv(ball_obs="oracle", randomize=True), seed=6, steps=40)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_nan_and_inf_actions_raise_clear_errors():
    env = NaoKickEnv(ball_obs="oracle", randomize=False)
    env.reset(seed=0)
    bad = np.zeros(25, np.float32)
    bad[3] = np.nan
    with pytest.raises(ValueError, match="NaN or inf at indices \\[3\\]"):
        env.step(bad)
    bad[3] = np.inf
    with pytest.raises(ValueError, match="NaN or inf"):
        env.step(bad)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(24))
    assert np.isfinite(env.sim.data.qpos).all()


def test_out_of_range_actions_are_clipped():
    big = np.full(25, 5.0, np.float32)
    env1 = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none")
    env2 = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none")
    env1.reset(seed=0)
    env2.reset(seed=0)
    for _ in range(5):
        o1, *_ = env1.step(big)
        o2, *_ = env2.step(np.ones(25, np.float32))
    np.testing.assert_array_equal(o1, o2)


@pytest.mark.parametrize("cycles_before", [0, 7])
def test_physics_blow_up_ends_episode_with_physics_error(cycles_before):
    env = NaoKickEnv(ball_obs="oracle", randomize=False)
    env.reset(seed=0)
    for _ in range(cycles_before):
        env.step(np.zeros(25, np.float32))
    env.sim.data.qvel[:] = 1e30  # a state MuJoCo rejects
    obs, reward, terminated, truncated, info = env.step(np.zeros(25, np.float32))
    assert terminated and not truncated and reward == -env.reward_weights["fall"]  # a lost state costs a fall
    assert info["physics_error"] is True and "MuJoCo warning" in info["physics_error_message"]
    assert set(METRIC_KEYS) <= set(info) and not info["is_success"]  # the full record, failed
    assert {f"reward_{k}" for k in env.reward_weights} <= set(info)
    assert np.isfinite(obs).all()
    env.reset(seed=1)  # the env is usable again
    _, _, terminated, _, info = env.step(np.zeros(25, np.float32))
    assert not terminated and info["physics_error"] is False and "physics_error_message" not in info


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"noise": "loud"}, "noise"), ({"timing": "v7"}, "timing"), ({"ball_obs": "sonar"}, "ball_obs"),
    ({"max_episode_s": 0}, "max_episode_s"), ({"still_s": -1.0}, "still_s"),
    ({"reward_weights": {"speed": 1.0}}, "reward_weights"),
    ({"render_mode": "ascii"}, "render_mode"), ({"randomize": "yes"}, "randomize"),
    ({"fall_tilt_deg": 200}, "fall_tilt_deg"), ({"scenario": {"foot": "left"}}, "scenario"),
])
def test_bad_constructor_arguments_fail_at_construction(kwargs, name):
    with pytest.raises(ValueError, match=name):
        NaoKickEnv(**{"ball_obs": "oracle", "randomize": False, **kwargs})


def test_pickles_for_subprocess_vec_envs():
    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="harsh", timing="v6")
    clone = pickle.loads(pickle.dumps(env))
    assert clone.timing.name == "v6" and clone.noise.name == "harsh"
    np.testing.assert_array_equal(_rollout(env, 3, 10), _rollout(clone, 3, 10))


def test_observation_structure_matches_the_observation():
    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none")
    obs, info = env.reset(seed=2)
    layout = env.observation_structure
    assert max(e for _, e in layout.values()) == obs.size
    task = info["task"]

    def part(name):
        return obs[slice(*layout[name])]

    np.testing.assert_allclose(part("ball_position"), task.ball_xy, atol=1e-5)
    np.testing.assert_allclose(part("command"), (np.cos(task.direction), np.sin(task.direction), task.distance),
                               rtol=1e-6)
    # servo steady-state error under gravity (a P loop) stays within a few encoder counts of 0.1 rad saturation
    np.testing.assert_allclose(part("joint_position"), [nao.HOME_POSE[n] for n in LOLA_JOINTS], atol=0.02)
    assert part("accelerometer")[2] == pytest.approx(-9.81, abs=0.1)  # LoLA sign
    assert part("ball_visible")[0] == 1.0 and part("time")[0] == 0.0


def test_reset_info_and_reward_terms_in_info():
    env = NaoKickEnv(ball_obs="oracle", randomize=False)
    _, info = env.reset(seed=0)
    assert info and "task" in info
    _, reward, _, _, info = env.step(np.zeros(25, np.float32))
    terms = {k: v for k, v in info.items() if k.startswith("reward_")}
    assert set(terms) == {f"reward_{k}" for k in env.reward_weights}
    assert reward == pytest.approx(sum(terms.values()))
    for key in METRIC_KEYS:
        assert key in info
    assert info["rest_simulated"] is False and info["physics_error"] is False


def test_action_mapping_round_trip():
    np.testing.assert_allclose(action_to_targets(np.zeros(25)), HOME)
    lower = np.array([nao.joint(n).lower for n in LOLA_JOINTS])
    upper = np.array([nao.joint(n).upper for n in LOLA_JOINTS])
    np.testing.assert_allclose(action_to_targets(-np.ones(25)), lower)
    np.testing.assert_allclose(action_to_targets(np.ones(25)), upper)
    a = np.random.default_rng(0).uniform(-1, 1, 25)
    np.testing.assert_allclose(targets_to_action(action_to_targets(a)), a, atol=1e-12)


@pytest.mark.parametrize(("timing", "cycles"), [("v5", 2), ("v6", 3)])
def test_command_visible_in_measurements_after_round_trip(timing, cycles):
    env = NaoKickEnv(ball_obs="oracle", randomize=False, timing=timing, noise="none")
    obs, _ = env.reset(seed=0)
    assert env.dt == pytest.approx({"v5": 0.010, "v6": 0.012}[timing])
    sl = slice(*env.observation_structure["joint_position"])
    head = LOLA_JOINTS.index("HeadYaw")
    start = obs[sl][head]
    action = np.zeros(25, np.float32)
    action[head] = 0.3
    moved_at = None
    for k in range(1, 8):
        obs, *_ = env.step(action)
        if moved_at is None and abs(obs[sl][head] - start) > 1e-3:
            moved_at = k
    assert moved_at == cycles == env.timing.round_trip_cycles


def test_ball_world_xy_places_the_robot_behind_a_ball_anywhere_on_the_field():
    from nao_kick.env.scenario import KickScenario, KickTask

    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none")
    task = KickTask("left", KickScenario().nominal_spot("left"), 0.0, 3.9)
    obs, _ = env.reset(seed=0, options={"task": task, "ball_world_xy": (-3.9, 0.0)})
    np.testing.assert_allclose(env.sim.ball_position()[:2], (-3.9, 0.0), atol=1e-9)
    np.testing.assert_allclose(env.sim.torso_position()[:2], np.array((-3.9, 0.0)) - task.ball_xy, atol=2e-3)
    ball = env.observation_structure["ball_position"]
    np.testing.assert_allclose(obs[ball[0]:ball[1]], task.ball_xy, atol=2e-3)  # the robot frame moved with it
