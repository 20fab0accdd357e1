"""``stand``: hold the home posture at full stiffness. The trivial baseline that tests the runner end to end."""

from __future__ import annotations

import numpy as np

from nao_kick.controllers.registry import register_controller
from nao_kick.robot.lola import NUM_LOLA_JOINTS
from nao_kick.robot.spec import RobotSpec


class StandController:
    """Always commands the home posture (action 0) and, if the action has stiffness entries, stiffness 1."""

    def __init__(self, spec: RobotSpec) -> None:
        self._action = np.zeros(spec.action_size, np.float32)
        self._action[NUM_LOLA_JOINTS:] = 1.0

    def reset(self, obs: np.ndarray) -> None:
        pass

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self._action.copy()


@register_controller("stand", "hold the home posture (no kick)")
def make_stand(spec: RobotSpec) -> StandController:
    return StandController(spec)
