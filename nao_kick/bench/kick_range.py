"""``nao-kick bench kick-range``: what limits the WBOSC kick's range, measured.

Straight kicks with the left foot from its nominal spot (± ``ball_offsets_x``), the strike speed fixed by
``WboscConfig(strike_speed=v)`` over ``speeds`` (the calibration's grid reaches 2 m/s), on the ideal robot (noise
none, the oracle ball, not randomized: the limits even there). Each kick records, from the simulation:

- ``foot_speed_mps``: the kick sole frame's peak horizontal speed over the control cycles of the swing and strike
  before the first ball contact (sampled at the cycles' ends, so a little low; the planned strike speed is what the
  foot was asked for);
- ``ball_speed_mps`` and their ratio (contact: restitution and the effective mass behind the foot);
- the kick leg's pitch joints (hip, knee, ankle) during the swing and strike: the peak joint speed as a share of
  the motor's no-load speed ω₀, and the share of those cycles in which a joint's torque sat on the torque–speed
  envelope (``servo.torque_envelope``, within 2 %, at the cycle's last physics step);
- the rest distance (simulated to the end), the rolling speed it implies (``ball.speed_for_distance``: the
  carpet's rolling deceleration) and its share of the ball's peak speed: a ball struck at its centre's height
  leaves with little spin and slides, friction spinning it up, until it rolls — a solid sphere struck without spin
  then keeps 5/7 of its speed; and whether the robot fell.

``needed_peak_speed_mps``: the ball's peak speed each SPL Best Kick target asks for at the median measured share
(rolling speed / peak) — what the foot must give the ball.

The numbers say which limit binds: a foot slower than asked at no saturation is the controller's tracking; at
saturation it is the motors; a ball slower than ~1.2× the foot is the contact; falls at high speed are balance.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from nao_kick.controllers.wbosc_kick import WboscConfig, WboscKickController
from nao_kick.env.ball import speed_for_distance
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.scenario import KickScenario, KickTask
from nao_kick.env.sim.servo import torque_envelope
from nao_kick.eval.protocols import PROTOCOLS
from nao_kick.robot import nao_v5 as nao
from nao_kick.robot.lola import LOLA_JOINTS

DEFAULT_SPEEDS = (1.0, 1.4, 1.8, 2.2, 2.6, 3.0)  # [m/s] planned strike speeds
DEFAULT_OFFSETS = (-0.05, 0.0)  # [m] ball x from the nominal spot
LEG_PITCH = ("LHipPitch", "LKneePitch", "LAnklePitch")
SATURATED = 0.98  # a torque at ≥ this share of its envelope bound counts as saturated
COMMAND_DISTANCE = 4.0  # [m] (the fixed strike speed overrides the calibration; the aim is straight)


def _kick(speed: float, offset: float, seed: int, timing: str) -> dict:
    env = NaoKickEnv(timing=timing, noise="none", ball_obs="oracle", randomize=False)
    controller = WboscKickController(env.robot_spec, WboscConfig(strike_speed=speed))
    spot = KickScenario().nominal_spot("left") + np.array((offset, 0.0))
    obs, info = env.reset(seed=seed, options={"task": KickTask("left", spot, 0.0, COMMAND_DISTANCE)})
    controller.reset(obs)
    model, data = env.sim.model, env.sim.data
    site = model.site("l_sole").id
    joints = [LOLA_JOINTS.index(n) for n in LEG_PITCH]
    dofs = [int(model.jnt_dofadr[model.joint(n).id]) for n in LEG_PITCH]
    omega0 = np.array([nao.MOTOR_CLASSES[nao.joint(n).motor].no_load_speed for n in LEG_PITCH])
    all_dofs = [int(model.jnt_dofadr[model.joint(n).id]) for n in LOLA_JOINTS]
    time_index = env.robot_spec.observation_layout["time"][0]
    velocity = np.zeros(6)
    foot_speed, peak, saturated, swing_cycles = 0.0, np.zeros(3), 0, 0
    while True:
        obs, _, terminated, truncated, info = env.step(controller.act(obs))
        plan = controller.plan
        tau = float(obs[time_index]) - controller.plan_delay
        if plan.t_retracted <= tau < plan.t_through:  # the swing and the strike
            qd = data.qvel[dofs]
            peak = np.maximum(peak, np.abs(qd) / omega0)
            lo, hi = torque_envelope(data.qvel[all_dofs])
            force = data.actuator_force[joints]
            bound = np.where(force >= 0, hi[joints], lo[joints])
            saturated += bool(np.any(np.abs(force) >= SATURATED * np.abs(bound)))
            swing_cycles += 1
            if not info["ball_contacts"]:
                mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, site, velocity, 0)  # world frame
                foot_speed = max(foot_speed, float(np.hypot(velocity[3], velocity[4])))
        if terminated or truncated:
            break
    env.close()
    ball, travel = float(info["ball_speed_mps"]), float(info["ball_travel_m"])
    rolling = speed_for_distance(travel)
    return {"strike_speed_mps": speed, "ball_offset_m": offset, "foot_speed_mps": foot_speed,
            "ball_speed_mps": ball, "ball_to_foot": ball / foot_speed if foot_speed > 0 else math.nan,
            "peak_joint_speed_share": dict(zip(LEG_PITCH, peak.round(3).tolist(), strict=True)),
            "saturated_share": saturated / swing_cycles if swing_cycles else math.nan,
            "ball_travel_m": travel, "rolling_speed_mps": rolling,
            "roll_to_peak": rolling / ball if ball > 0 else math.nan, "fell": bool(info["fell"]),
            "peak_tilt_deg": float(info["peak_tilt_deg"])}


def run(speeds: tuple[float, ...] = DEFAULT_SPEEDS, offsets: tuple[float, ...] = DEFAULT_OFFSETS, seed: int = 0,
        timing: str = "v5") -> dict:
    rows = [_kick(v, dx, seed, timing) for dx in offsets for v in speeds]
    shares = [row["roll_to_peak"] for row in rows if row["ball_speed_mps"] > 0]
    share = float(np.median(shares)) if shares else math.nan
    needed = {target.label: {"distance_m": target.distance_m,
                             "peak_speed_mps": speed_for_distance(target.distance_m) / share if share > 0 else math.nan}
              for target in PROTOCOLS["spl-best-kick"].targets}
    return {"benchmark": "kick-range", "timing": timing, "seed": seed, "conditions": "noise none, oracle ball, not "
            "randomized, left foot, straight", "rows": rows, "roll_to_peak_median": share,
            "needed_peak_speed_mps": needed}
