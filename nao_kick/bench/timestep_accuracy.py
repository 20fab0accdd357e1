"""``nao-kick bench timestep``: is 500 Hz physics as accurate as 1 kHz?

The same scripted 2 s run (standing; 1–2 Hz sinusoids of ±0.3 rad on head and arm joints, a 1 Hz squat of
±0.1 rad hip / ±0.2 rad knee / ±0.1 rad ankle; the ball rolled away at 2 m/s) is simulated at 500 Hz,
1 kHz and a 4 kHz reference. Reported: RMS and max joint-angle error [rad] against the reference (compare
the 12-bit encoder count, 1.53e-3 rad), the torso position error [m] and the ball position error [m].
"""

from __future__ import annotations

import numpy as np

from nao_kick.env.sim.simulator import NaoSim
from nao_kick.robot.action import HOME
from nao_kick.robot.lola import LOLA_JOINTS
from nao_kick.robot.timing import Timing

CONTROL_DT = 0.01
DURATION_S = 2.0
# joint → (amplitude [rad], frequency [Hz])
_MOVES = {"HeadYaw": (0.3, 2.0), "LShoulderPitch": (0.3, 1.0), "RElbowRoll": (0.3, 2.0),
          "LHipPitch": (-0.1, 1.0), "RHipPitch": (-0.1, 1.0), "LKneePitch": (0.2, 1.0), "RKneePitch": (0.2, 1.0),
          "LAnklePitch": (-0.1, 1.0), "RAnklePitch": (-0.1, 1.0)}


def simulate(physics_dt: float) -> dict[str, np.ndarray]:
    """Joint angles (steps, 25), torso positions (steps, 3) and the final ball position (2,)."""
    sim = NaoSim(Timing(f"dt{physics_dt}", physics_dt, CONTROL_DT, 0, 0))
    sim.reset()
    torso = sim.torso_position()
    sim.place_ball(torso[:2] + np.array((0.6, 0.0)), np.array((2.0, 0.0)))
    idx = {name: LOLA_JOINTS.index(name) for name in _MOVES}
    stiffness = np.ones(len(LOLA_JOINTS))
    joints, torsos = [], []
    for k in range(round(DURATION_S / CONTROL_DT)):
        t = k * CONTROL_DT
        target = HOME.copy()
        for name, (amplitude, hz) in _MOVES.items():
            target[idx[name]] += amplitude * np.sin(2 * np.pi * hz * t)
        sim.step(target, stiffness)
        joints.append(sim.joint_positions())
        torsos.append(sim.torso_position())
    return {"joints": np.array(joints), "torso": np.array(torsos), "ball": sim.ball_position()[:2]}


def run(physics_dts: tuple[float, ...] = (0.002, 0.001), reference_dt: float = 0.00025) -> dict:
    ref = simulate(reference_dt)
    rows = {}
    for dt in physics_dts:
        out = simulate(dt)
        rows[f"{1 / dt:.0f}Hz"] = {
            "joint_rms_error_rad": float(np.sqrt(np.mean((out["joints"] - ref["joints"]) ** 2))),
            "joint_max_error_rad": float(np.max(np.abs(out["joints"] - ref["joints"]))),
            "torso_max_error_m": float(np.max(np.linalg.norm(out["torso"] - ref["torso"], axis=1))),
            "ball_final_error_m": float(np.linalg.norm(out["ball"] - ref["ball"])),
        }
    return {"benchmark": "timestep", "reference_hz": 1 / reference_dt, "duration_s": DURATION_S,
            "encoder_resolution_rad": 2 * np.pi / 4096, "results": rows}
