"""Turning WBOSC torques into what the NAO accepts: joint position targets (and stiffness).

- ``BlackBoxInterface``: the servo is taken as a P(D) loop τ = K(q_des − q) − D·q̇, so
  q_des = q + (τ + D·q̇)/K. K and D per joint come from ``identify_servo_gains``, not from constants. The
  q̇ fed forward may be the measured one blended with the previous cycle's, advanced by the WBOSC's q̈, as the
  integration interface's velocity: v_k = α·q̇_k + (1 − α)·(v_{k−1} + q̈_{k−1}·Δt), α = ``drift_correction`` (the
  measured share, 1 by default) — a complementary filter: the measured speed low-passed, the model's acceleration
  passed. The measured speed, a round trip late, fed forward at the servo's D made the V6 robot with an extra cycle
  of latency chatter on its feet (``nao-kick bench latency``; the kick controller's share per timing:
  ``wbosc_kick.BLACKBOX_MEASURED_SPEED_SHARE``). After a solve that fails the interface is not called: the next
  blend starts from the last integrated speed (both backends).
- ``IntegrationInterface``: the constrained forward dynamics under the WBOSC torque, integrated over one
  control period from the measured state (q⁺ = q + q̇·Δt + ½·q̈·Δt², q̇⁺ = q̇ + q̈·Δt, the velocity blended
  with the previous cycle's integrated one: drift correction), predicts where the joints will be when the
  command takes effect; the target is placed so the servo delivers τ there: q_des = q⁺ + (τ + D·q̇⁺)/K.
  (The seed report's pure form, q_des = q⁺, asks a position servo for no torque at all — it cannot hold
  the robot against gravity, which is why that variant drifted; ``pure=True`` keeps it for comparison.)

K and D come from ``nao_kick.calibration.servos`` (``nao-kick identify-servos``): static holds and sinusoids,
from the targets, encoders and FSRs and the rigid-body model alone; that module says how and how well.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from importlib import resources
from pathlib import Path

import numpy as np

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
    return Path(str(resources.files("nao_kick.models") / "wbosc" / "servo_gains.json"))


def blended_velocity(measured: np.ndarray, integrated: np.ndarray | None, measured_share: float) -> np.ndarray:
    """The joint speeds [rad/s] an interface feeds forward: ``measured_share`` of the measured ones, the rest the
    previous cycle's integrated ones (the measured alone before there are any)."""
    if integrated is None or measured_share == 1.0:
        return measured
    return measured_share * measured + (1 - measured_share) * integrated


class BlackBoxInterface:
    name = "blackbox"

    def __init__(self, gains: ServoGains, drift_correction: float = 1.0) -> None:
        if not 0.0 < drift_correction <= 1.0:
            raise ValueError(f"drift_correction must be in (0, 1], got {drift_correction}")
        self.K, self.D = np.array(gains.K), np.array(gains.D)
        self.alpha = drift_correction
        self._qd: np.ndarray | None = None

    def reset(self) -> None:
        self._qd = None

    def targets(self, q: np.ndarray, qd: np.ndarray, torque: np.ndarray, qdd: np.ndarray, dt: float) -> np.ndarray:
        """Position targets (LoLA order) for joint angles ``q`` [rad], speeds ``qd`` [rad/s] and torques ``torque``
        [N·m], the WBOSC's joint accelerations ``qdd`` [rad/s²] integrated over the period ``dt`` [s]."""
        velocity = blended_velocity(qd, self._qd, self.alpha)
        self._qd = velocity + qdd * dt
        return q + (torque + self.D * velocity) / self.K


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
        velocity = blended_velocity(qd, self._qd, self.alpha)
        self._qd = velocity + qdd * dt
        h = self.lookahead * dt  # from the measurement to when the command acts
        qd_next = velocity + qdd * h
        q_next = q + velocity * h + 0.5 * qdd * h * h
        return q_next if self.pure else q_next + (torque + self.D * qd_next) / self.K
