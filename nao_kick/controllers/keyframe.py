"""``keyframe``: the open-loop kick — joint keyframes replayed whatever the ball does.

The keyframes are recorded once from the WBOSC kick at the nominal ball spot of the right foot, straight
ahead, 2.5 m, without noise (``nao-kick record-keyframes``, ``nao_kick.calibration.keyframes``), and mirrored
for the left foot. Being open-loop, it is tuned for that spot: on offset balls it misses, which is the point
of the baseline. The foot is chosen at the ball's first sight (the side it lies on); until then the robot
holds the first keyframe.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np

from nao_kick.controllers.registry import register_controller
from nao_kick.robot.action import targets_to_action
from nao_kick.robot.lola import LOLA_JOINTS, NUM_LOLA_JOINTS
from nao_kick.robot.spec import RobotSpec

KEYFRAME_PERIOD_S = 0.05
RECORDED_DISTANCE_M = 2.5


def mirror(positions: np.ndarray) -> np.ndarray:
    """Left↔right mirror image of a posture (LoLA order): sides swapped, roll and yaw angles negated."""
    out = np.empty_like(positions)
    for i, name in enumerate(LOLA_JOINTS):
        other = {"L": "R", "R": "L"}.get(name[0], "") + name[1:] if name[0] in "LR" else name
        # LHipYawPitch has no right twin in LoLA: one motor for both sides keeps its value
        value = positions[LOLA_JOINTS.index(other)] if other in LOLA_JOINTS else positions[i]
        sign = -1.0 if ("Roll" in name or ("Yaw" in name and "YawPitch" not in name)) else 1.0
        out[i] = sign * value
    return out


def default_keyframes_path() -> Path:
    return Path(str(resources.files("nao_kick.models") / "keyframes" / "kick_right.json"))


class KeyframeKick:
    def __init__(self, spec: RobotSpec, path: Path | None = None) -> None:
        data = json.loads((Path(path) if path is not None else default_keyframes_path()).read_text())
        if tuple(data["joints"]) != LOLA_JOINTS:
            raise ValueError("keyframe file joints are not in LoLA order")
        self.period = float(data["period_s"])
        self.right = np.array(data["frames"])
        self.left = np.array([mirror(f) for f in self.right])
        self._time = spec.observation_layout["time"][0]
        self._ball = spec.index("ball_position")
        self._visible = spec.observation_layout["ball_visible"][0]
        self._stiffness = np.ones(spec.action_size - NUM_LOLA_JOINTS, np.float32)
        self.frames: np.ndarray | None = None

    def reset(self, obs: np.ndarray) -> None:
        self.frames = None
        self._choose_foot(obs)

    def _choose_foot(self, obs: np.ndarray) -> None:
        if self.frames is None and obs[self._visible] > 0:  # the ball seen: the foot on its side
            self.frames = self.left if obs[self._ball][1] >= 0 else self.right

    def act(self, obs: np.ndarray) -> np.ndarray:
        self._choose_foot(obs)
        if self.frames is None:  # the ball not seen yet
            target = self.right[0]
        else:
            s = float(obs[self._time]) / self.period
            i = min(int(s), len(self.frames) - 1)
            j = min(i + 1, len(self.frames) - 1)
            frac = min(max(s - i, 0.0), 1.0)
            target = (1 - frac) * self.frames[i] + frac * self.frames[j]
        return np.concatenate((targets_to_action(target).astype(np.float32), self._stiffness))


@register_controller("keyframe", "open-loop keyframe kick recorded at the nominal ball spot")
def make_keyframe(spec: RobotSpec) -> KeyframeKick:
    return KeyframeKick(spec)
