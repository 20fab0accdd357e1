"""``nao-kick bench push``: the seed report's balance experiment — standing on one foot, a ball strikes the torso.

The WBOSC lifts the kick foot and holds it (the kick plan's lift phase is made long), the CoM above the support
sole's centre (the kick itself puts it further forward, for reach); 0.6 s after the foot leaves the ground a ball
of the SPL ball's size and mass (44 g) is thrown at the torso from the side of the support foot, at chest height,
with speed v: the env's ``Push`` disturbance (``nao_kick.env.disturbances``) with fixed draws. A trial survives
when the robot has not fallen 2 s after the strike. Balance on: the controller as shipped; balance off: the same
controller without the balance task (joint posture and the lifted foot only). Seeds 0…n−1.
"""

from __future__ import annotations

import numpy as np

from nao_kick.controllers.kick_planner import KickTiming
from nao_kick.controllers.wbosc_kick import WboscConfig, WboscKickController
from nao_kick.env.disturbances import Push
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.scenario import KickTask
from nao_kick.robot import nao_v5 as nao

STANCE_COM_X = nao.SOLE_CENTER_X  # [m] standing on one foot: the CoM above the sole's centre (the kick
# moves it forward for reach)
STRIKE_AFTER_LIFT_S = 0.6
OBSERVE_S = 2.0


def trial(speed: float, balance: bool, seed: int, balance_kind: str = "cmm", noise: str = "nominal") -> bool:
    """True if the robot survives a strike at ``speed`` [m/s]."""
    timing = KickTiming(lift=STRIKE_AFTER_LIFT_S + OBSERVE_S + 1.0)
    push = Push(speed_mps=(speed, speed), delay_s=(STRIKE_AFTER_LIFT_S, STRIKE_AFTER_LIFT_S), sides=("left",))
    env = NaoKickEnv(noise=noise, ball_obs="oracle", randomize=False, disturbance=push,
                     max_episode_s=timing.shift + STRIKE_AFTER_LIFT_S + OBSERVE_S)
    ctrl = WboscKickController(env.robot_spec, WboscConfig(balance=balance_kind, balance_enabled=balance, timing=timing,
                                                support_com_x=STANCE_COM_X))
    # the ball lies far away; the right foot lifts and the "kick" is never executed
    obs, info = env.reset(seed=seed, options={"task": KickTask("right", np.array((1.5, -0.3)), 0.0, 1.0)})
    ctrl.reset(obs)
    while True:
        obs, _, terminated, truncated, info = env.step(ctrl.act(obs))
        if terminated or truncated:
            break
    env.close()
    return not info["fell"]


def run(speeds: tuple[float, ...] = (4.0, 8.0, 12.0, 16.0, 20.0), trials: int = 10, balance_kind: str = "cmm",
        noise: str = "nominal") -> dict:
    rows = []
    for v in speeds:
        on = [trial(v, True, s, balance_kind, noise) for s in range(trials)]
        off = [trial(v, False, s, balance_kind, noise) for s in range(trials)]
        rows.append({"speed_mps": v, "impulse_Ns_max": 0.044 * v * 2.0, "survive_balance_on": float(np.mean(on)),
                     "survive_balance_off": float(np.mean(off))})
    return {"benchmark": "push", "balance": balance_kind, "noise": noise, "trials": trials, "results": rows}
