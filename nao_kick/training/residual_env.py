"""``NaoKickResidual-v1``: NaoKick-v1 with the WBOSC inside — an action is a residual on its joint targets.

Each step the WBOSC computes its joint targets from the robot's observation; the action a ∈ [−1, 1]²⁵ adds
``scale_rad`` · a [rad] to them, clipped to the joint limits (``nao_kick.controllers.residual.ResidualKick``). The
observation is ``ResidualKick``'s: the robot's observation, the WBOSC's targets and its kick plan, the last
``history`` frames — never simulator state. The reward is v1's less ``residual_penalty`` × mean(a²)
(``info["reward_residual"]``): a residual that does not help costs. Training conditions by default: v1's
randomized robot, nominal noise and the fast ``vision_model`` ball (evaluate with rendered ``vision``).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from nao_kick.controllers.residual import ResidualConfig, ResidualKick
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.robot.lola import NUM_LOLA_JOINTS

DEFAULT_RESIDUAL_PENALTY = 0.5  # per unit mean square residual and step: a full ±1 residual costs 0.5 a step


class NaoKickResidualEnv(gym.Env):
    """NaoKick-v1 driven by the WBOSC plus the action as its residual.

    Args:
        residual: how the residual acts (``ResidualConfig`` or its fields as a dict: base balance, scale [rad],
            history).
        residual_penalty: the reward's cost of the residual's size.
        **env_kwargs: ``NaoKickEnv``'s (``ball_obs`` defaults to ``"vision_model"`` here).
    """

    metadata = NaoKickEnv.metadata

    def __init__(self, residual: ResidualConfig | dict | None = None,
                 residual_penalty: float = DEFAULT_RESIDUAL_PENALTY, **env_kwargs: Any) -> None:
        if isinstance(residual, dict):  # from a YAML config's env_kwargs
            residual = ResidualConfig(**residual)
        if not residual_penalty >= 0:
            raise ValueError(f"residual_penalty must be ≥ 0, got {residual_penalty!r}")
        self.env = NaoKickEnv(**{"ball_obs": "vision_model", **env_kwargs})
        self.kick = ResidualKick(self.env.robot_spec, residual)
        self.residual_penalty = float(residual_penalty)
        self.action_space = spaces.Box(-1.0, 1.0, (NUM_LOLA_JOINTS,), np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, (self.kick.observation_size,), np.float32)
        self.render_mode = self.env.render_mode

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        obs, info = self.env.reset(seed=seed, options=options)
        self.kick.reset(obs)
        return self.kick.observe(obs), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        obs, reward, terminated, truncated, info = self.env.step(self.kick.command(a))
        cost = self.residual_penalty * float(a @ a) / a.size
        info["reward_residual"] = -cost
        return self.kick.observe(obs), reward - cost, terminated, truncated, info

    def render(self) -> np.ndarray | None:
        return self.env.render()

    def close(self) -> None:
        self.env.close()
