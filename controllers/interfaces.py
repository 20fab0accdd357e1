"""Turning WBOSC torques into what the NAO accepts: joint position targets (and stiffness).

- ``BlackBoxInterface``: the servo is taken as a P(D) loop τ = K(q_des − q) − D·q̇, so
  q_des = q + (τ + D·q̇)/K. K and D per joint come from ``identify_servo_gains``, not from constants.
- ``IntegrationInterface``: the constrained forward dynamics under the WBOSC torque, integrated over one
  control period from the measured state (q⁺ = q + q̇·Δt + ½·q̈·Δt², q̇⁺ = q̇ + q̈·Δt, the velocity blended
  with the previous cycle's integrated one: drift correction), predicts where the joints will be when the
  command takes effect; the target is placed so the servo delivers τ there: q_des = q⁺ + (τ + D·q̇⁺)/K.
  (The seed report's pure form, q_des = q⁺, asks a position servo for no torque at all — it cannot hold
  the robot against gravity, which is why that variant drifted; ``pure=True`` keeps it for comparison.)

Identification procedure (``identify_servo_gains``): the simulated robot stands in ``home`` on the plain
floor; every joint's target is stepped by a small offset (well below saturation) twice, once while
static and once during a slow sinusoid; the servo torque (on the robot: measured current × torque
constant) is regressed on the position error and the joint speed: τ = K·e − D·q̇, least squares per joint.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from nao_kick_env.robot.lola import NUM_LOLA_JOINTS

IDENTIFICATION_OFFSET = 0.02  # [rad] target offset, 20 % of the saturation error


@dataclass
class ServoGains:
    """Identified servo gains per joint, LoLA order: K [N·m/rad], D [N·m·s/rad]."""

    K: list[float]
    D: list[float]

    def save(self, path: Path) -> None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(asdict(self), indent=1))

    @classmethod
    def load(cls, path: Path | None = None) -> ServoGains:
        path = Path(path) if path is not None else default_gains_path()
        if not path.exists():
            raise FileNotFoundError(f"no servo identification at {path}; run `nao-kick identify-servos`")
        return cls(**json.loads(path.read_text()))


def default_gains_path() -> Path:
    return Path(str(resources.files("models") / "wbosc" / "servo_gains.json"))


def identify_servo_gains(duration_s: float = 1.0) -> ServoGains:
    """Run the identification procedure (module docstring) on the simulator."""
    from nao_kick_env.sim.simulator import NaoSim
    from nao_kick_env.sim.timing import TIMING_PRESETS

    sim = NaoSim(TIMING_PRESETS["v5"], scene="scene")
    sim.reset()
    m, d = sim.model, sim.data
    dof = np.array([m.actuator_trnid[i, 0] for i in range(m.nu)])
    qadr, vadr = m.jnt_qposadr[dof], m.jnt_dofadr[dof]
    home = d.ctrl.copy()
    rows_e, rows_w, rows_t = [], [], []
    rng = np.random.default_rng(0)
    signs = rng.choice((-1.0, 1.0), NUM_LOLA_JOINTS)
    steps = round(duration_s / m.opt.timestep)
    for k in range(steps):
        t = k * m.opt.timestep
        d.ctrl[:] = home + IDENTIFICATION_OFFSET * signs * (1.0 + 0.5 * np.sin(2 * np.pi * 1.5 * t))
        mujoco.mj_step(m, d)
        if t > 0.2:  # after the step transient
            mujoco.mj_forward(m, d)
            rows_e.append(d.ctrl - d.qpos[qadr])
            rows_w.append(d.qvel[vadr].copy())
            rows_t.append(d.actuator_force.copy())
    e, w, tau = np.array(rows_e), np.array(rows_w), np.array(rows_t)
    K, D = np.zeros(NUM_LOLA_JOINTS), np.zeros(NUM_LOLA_JOINTS)
    for j in range(NUM_LOLA_JOINTS):
        a = np.column_stack((e[:, j], -w[:, j]))
        (K[j], D[j]), *_ = np.linalg.lstsq(a, tau[:, j], rcond=None)
    return ServoGains(K.tolist(), D.tolist())


class BlackBoxInterface:
    name = "blackbox"

    def __init__(self, gains: ServoGains) -> None:
        self.K, self.D = np.array(gains.K), np.array(gains.D)

    def reset(self) -> None:
        pass

    def targets(self, q: np.ndarray, qd: np.ndarray, torque: np.ndarray, qdd: np.ndarray, dt: float) -> np.ndarray:
        """Position targets (LoLA order) for joint angles ``q``, speeds ``qd`` and torques ``torque``."""
        return q + (torque + self.D * qd) / self.K


class IntegrationInterface:
    name = "integration"

    def __init__(self, gains: ServoGains, drift_correction: float = 0.5, lookahead_cycles: float = 1.0,
                 pure: bool = False) -> None:
        self.K, self.D = np.array(gains.K), np.array(gains.D)
        self.alpha, self.lookahead, self.pure = drift_correction, lookahead_cycles, pure
        self._qd: np.ndarray | None = None

    def reset(self) -> None:
        self._qd = None

    def targets(self, q: np.ndarray, qd: np.ndarray, torque: np.ndarray, qdd: np.ndarray, dt: float) -> np.ndarray:
        velocity = qd if self._qd is None else self.alpha * qd + (1 - self.alpha) * self._qd
        self._qd = velocity + qdd * dt
        h = self.lookahead * dt  # from the measurement to when the command acts
        qd_next = velocity + qdd * h
        q_next = q + velocity * h + 0.5 * qdd * h * h
        return q_next if self.pure else q_next + (torque + self.D * qd_next) / self.K
