"""``keyframe``: the open-loop kick — joint keyframes replayed whatever the ball does.

The keyframes are recorded once from the WBOSC kick at the nominal ball spot of the right foot, straight
ahead, 2.5 m, without noise (``nao-kick record-keyframes``), and mirrored for the left foot. Being open-loop,
it is tuned for that spot: on offset balls it misses, which is the point of the baseline.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np

from controllers.registry import register_controller
from nao_kick_env.action import action_to_targets, targets_to_action
from nao_kick_env.kick_env import NaoKickEnv
from nao_kick_env.robot.lola import LOLA_JOINTS
from nao_kick_env.scenario import KickScenario, KickTask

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
    return Path(str(resources.files("models") / "keyframes" / "kick_right.json"))


def record_keyframes(path: Path | None = None) -> Path:
    """Run the WBOSC kick at the nominal right-foot spot and store its joint targets every 50 ms."""
    from controllers.wbosc_kick import WboscKickController

    env = NaoKickEnv(noise="none")
    ctrl = WboscKickController(env)
    spot = KickScenario().nominal_spot("right")
    obs, info = env.reset(seed=0, options={"task": KickTask("right", spot, 0.0, RECORDED_DISTANCE_M)})
    ctrl.reset(obs, info)
    every = round(KEYFRAME_PERIOD_S / env.dt)
    frames, k = [], 0
    while True:
        action = ctrl.act(obs)
        if k % every == 0:
            frames.append(action_to_targets(action[: len(LOLA_JOINTS)]).tolist())
        obs, _, terminated, truncated, info = env.step(action)
        k += 1
        if terminated or truncated or ctrl.plan.phase(env.sim.time) == "done":
            break
    env.close()
    path = Path(path) if path is not None else default_keyframes_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"period_s": KEYFRAME_PERIOD_S, "joints": LOLA_JOINTS, "frames": frames,
                                "recorded": {"foot": "right", "ball_xy": spot.tolist(), "direction": 0.0,
                                             "distance_m": RECORDED_DISTANCE_M, "fell": bool(info["fell"]),
                                             "ball_contacts": info["ball_contacts"]}}, indent=1))
    return path


class KeyframeKick:
    def __init__(self, env: NaoKickEnv, path: Path | None = None) -> None:
        data = json.loads((Path(path) if path is not None else default_keyframes_path()).read_text())
        if tuple(data["joints"]) != LOLA_JOINTS:
            raise ValueError("keyframe file joints are not in LoLA order")
        self.period = float(data["period_s"])
        self.right = np.array(data["frames"])
        self.left = np.array([mirror(f) for f in self.right])
        self._slice = slice(*env.observation_structure["time"])
        self._ball = slice(*env.observation_structure["ball_position"])
        n = env.action_space.shape[0]
        self._stiffness = np.ones(n - len(LOLA_JOINTS), np.float32) if env.control_stiffness else None

    def reset(self, obs: np.ndarray, info: dict) -> None:
        self.frames = self.left if obs[self._ball][1] >= 0 else self.right

    def act(self, obs: np.ndarray) -> np.ndarray:
        t = float(obs[self._slice][0])
        s = t / self.period
        i = min(int(s), len(self.frames) - 1)
        j = min(i + 1, len(self.frames) - 1)
        frac = min(max(s - i, 0.0), 1.0)
        target = (1 - frac) * self.frames[i] + frac * self.frames[j]
        action = targets_to_action(target).astype(np.float32)
        return action if self._stiffness is None else np.concatenate((action, self._stiffness))


@register_controller("keyframe", "open-loop keyframe kick recorded at the nominal ball spot")
def make_keyframe(env: NaoKickEnv) -> KeyframeKick:
    return KeyframeKick(env)
