"""``nao-kick bench training``: the residual's training throughput against the env with the WBOSC alone, one run.

``env_steps_per_s_with_wbosc``: ``NaoKickResidual-v1`` under the training config's conditions (its ``env_kwargs``:
the randomized robot, nominal noise, the ``vision_model`` ball), one env in this process, a zero residual (the
WBOSC's own command), ``env_steps`` control steps over as many episodes as they take. ``training_steps_per_s``:
``nao-kick train --config CONFIG --timesteps T`` right after, in the same run (the config's ``n_envs`` workers,
VecNormalize, the updates; ``vec_env`` and ``num_threads`` as ``nao-kick train`` takes them; the evaluation and
the checkpoints are set beyond ``T``, so none runs; a one-rollout run before it pays the one-off costs): the env steps
per second of ``model.learn`` including the updates, as the run's ``run.json`` records them. ``ratio`` is the
second over the first (the residual issue's goal: ≥ 0.5).
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

import numpy as np

from nao_kick.training.train import load_config, make_registered, train


def run(env_steps: int = 2000, timesteps: int = 8192, config: str = "ppo", vec_env: str | None = None,
        num_threads: int | None = 1) -> dict:
    if env_steps < 1 or timesteps < 1:
        raise ValueError(f"env_steps and timesteps must be ≥ 1, got {env_steps}, {timesteps}")
    algo, env_id, hyper = load_config(config)
    env = make_registered(env_id, **(hyper.get("env_kwargs") or {}))
    action = np.zeros(env.action_space.shape, np.float32)
    env.reset(seed=0)
    episodes = 1
    start = time.perf_counter()
    for _ in range(env_steps):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset(seed=episodes)
            episodes += 1
    env_rate = env_steps / (time.perf_counter() - start)
    env.close()
    with tempfile.TemporaryDirectory() as out:
        # a first short run pays the one-off costs (PyTorch's optimizer imports its compiler on its first step, 2–3 s)
        never = 10**9  # steps: no evaluation, no checkpoint
        train(config, seed=0, timesteps=1, out=Path(out) / "warm-up", eval_freq=never, checkpoint_freq=never,
              progress=False, vec_env="dummy", num_threads=num_threads)
        run_dir = train(config, seed=0, timesteps=timesteps, out=out, eval_freq=never, checkpoint_freq=never,
                        progress=False, command="nao-kick bench training",
                        vec_env=vec_env, num_threads=num_threads)
        record = json.loads((Path(run_dir) / "run.json").read_text())
    segment = record["segments"][-1]
    return {"benchmark": "training", "config": config, "algo": algo, "env_id": env_id,
            "env_kwargs": hyper.get("env_kwargs"), "n_envs": int(hyper.get("n_envs", 1)), "vec_env": record["vec_env"],
            "num_threads": record["num_threads"],
            "env_steps": env_steps, "env_episodes": episodes, "env_steps_per_s_with_wbosc": env_rate,
            "training_timesteps": int(segment["to_steps"] - segment["from_steps"]),
            "training_wall_s": float(segment["wall_time_s"]),
            "training_steps_per_s": float(segment["env_steps_per_s"]),
            "ratio": float(segment["env_steps_per_s"]) / env_rate, "machine": record["machine"]}
