"""``nao-kick record-keyframes``: the open-loop keyframe kick, recorded from the WBOSC kick."""

from __future__ import annotations

import json
from pathlib import Path

from nao_kick.controllers.keyframe import KEYFRAME_PERIOD_S, RECORDED_DISTANCE_M, default_keyframes_path
from nao_kick.controllers.wbosc_kick import WboscConfig, WboscKickController
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.scenario import KickScenario, KickTask
from nao_kick.robot.action import action_to_targets
from nao_kick.robot.lola import LOLA_JOINTS


def record_keyframes(path: Path | None = None) -> Path:
    """Run the WBOSC kick at the nominal right-foot spot and store its joint targets every 50 ms."""
    env = NaoKickEnv(noise="none", randomize=False, ball_obs="oracle")
    ctrl = WboscKickController(env.robot_spec, WboscConfig(latency_probe=False))  # (the wrist's step: not a keyframe)
    spot = KickScenario().nominal_spot("right")
    obs, info = env.reset(seed=0, options={"task": KickTask("right", spot, 0.0, RECORDED_DISTANCE_M)})
    ctrl.reset(obs)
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
