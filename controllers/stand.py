"""``stand``: hold the home posture at full stiffness. The trivial baseline that tests the runner end to end."""

from __future__ import annotations

import numpy as np

from controllers.registry import register_controller
from nao_kick_env.kick_env import NaoKickEnv


class StandController:
    """Always commands the home posture (action 0) and, if the env takes stiffness, stiffness 1."""

    def __init__(self, env: NaoKickEnv) -> None:
        n = env.action_space.shape[0]
        self._action = np.zeros(n, np.float32)
        if env.control_stiffness:
            self._action[n // 2:] = 1.0

    def reset(self, obs: np.ndarray, info: dict) -> None:
        pass

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self._action


@register_controller("stand", "hold the home posture (no kick)")
def make_stand(env: NaoKickEnv) -> StandController:
    return StandController(env)
