"""``nao-kick bench env``: NaoKick-v1 steps/s with a standing action, against bare physics in the same run.

``physics_only_steps_per_s`` steps the same compiled model with ``mj_step`` over the same control periods
(``substeps`` physics steps per control step, the servo targets fixed), so the ratio is what sensors,
observation, reward and bookkeeping cost on top of physics. The machines are noisy: both are measured in
many short rounds, alternately, and ``ratio`` compares the best round of each; ``ratio_pairwise_median`` is the
median over the rounds of env/physics measured side by side (less optimistic, as noisy).
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from nao_kick.env.kick_env import NaoKickEnv


def run(steps: int = 250, repeats: int = 20, timing: str = "v5", noise: str = "nominal",
        ball_obs: str = "oracle", randomize: bool = True) -> dict:
    env = NaoKickEnv(timing=timing, noise=noise, ball_obs=ball_obs, randomize=randomize, max_episode_s=1e6)
    action = np.zeros(env.action_space.shape, np.float32)
    model, data = env.sim.model, env.sim.data
    substeps = env.timing.substeps
    env_rates, physics_rates = [], []
    env.reset(seed=0)
    for _ in range(steps):  # warm-up (first-call costs)
        env.step(action)
    for r in range(repeats):
        env.reset(seed=r)
        t0 = time.perf_counter()
        for _ in range(steps):
            env.step(action)
        env_rates.append(steps / (time.perf_counter() - t0))
        env.reset(seed=r)
        t0 = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(model, data, substeps)
        physics_rates.append(steps / (time.perf_counter() - t0))
    env.close()
    env_best, physics_best = max(env_rates), max(physics_rates)
    return {
        "benchmark": "env",
        "timing": timing,
        "noise": noise,
        "ball_obs": ball_obs,
        "randomize": randomize,
        "physics_dt_s": env.timing.physics_dt,
        "control_dt_s": env.timing.control_dt,
        "steps_per_round": steps,
        "rounds": repeats,
        "env_steps_per_s": env_best,
        "physics_only_steps_per_s": physics_best,
        "ratio": env_best / physics_best,
        "ratio_pairwise_median": float(np.median(np.array(env_rates) / np.array(physics_rates))),
        "env_steps_per_s_all": env_rates,
        "physics_only_steps_per_s_all": physics_rates,
    }
