"""The NAO servo: a position loop on the motor board driving a DC motor through a gearbox.

Per joint, MuJoCo's ``dcmotor`` actuator computes τ_cmd = kp·(q_des − q) − kd·q̇ and the drive voltage
v = (R/K)·τ_cmd + K·q̇, clamped at the supply. With kd = τ_stall/ω₀ (the default) the voltage is exactly
proportional to the position error, as in the NAO's voltage-mode P loop, and the torque is

    τ = clip(τ_cmd, τ_stall·(−1 − ω/ω₀), τ_stall·(1 − ω/ω₀))  then  clip(τ, −s·τ_stall, s·τ_stall),

i.e. the torque–speed envelope τ_max(ω) = τ_stall·(1 − |ω|/ω₀) whenever the motor drives (τ·ω ≥ 0), and the
current limit s·τ_stall (stiffness s ∈ [0, 1]) always. Braking against the motion is limited by current
only, as in a real DC motor; a joint forced beyond ω₀ is braked at the current limit. Stiffness 0 leaves
the joint free (only armature and gearbox damping).
"""

from __future__ import annotations

import mujoco
import numpy as np

from nao_kick.robot import nao_v5 as nao
from nao_kick.robot.lola import LOLA_JOINTS

# Where MuJoCo's dcmotor keeps its controller gains in ``actuator_gainprm`` (checked by tests/test_servo.py).
GAINPRM_KP = 4
GAINPRM_KD = 6

STALL_TORQUE = np.array([nao.MOTOR_CLASSES[nao.joint(n).motor].stall_torque for n in LOLA_JOINTS])
NO_LOAD_SPEED = np.array([nao.MOTOR_CLASSES[nao.joint(n).motor].no_load_speed for n in LOLA_JOINTS])


def torque_envelope(omega: np.ndarray, stiffness: np.ndarray | float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest joint torque [N·m] the servo can give at joint speed ``omega`` [rad/s], LoLA order."""
    limit = np.asarray(stiffness) * STALL_TORQUE
    hi = np.clip(STALL_TORQUE * (1.0 - omega / NO_LOAD_SPEED), -limit, limit)
    lo = np.clip(STALL_TORQUE * (-1.0 - omega / NO_LOAD_SPEED), -limit, limit)
    return lo, hi


class ServoBank:
    """The 25 servos of a compiled model (actuators in LoLA order): stiffness and gains."""

    def __init__(self, model: mujoco.MjModel) -> None:
        names = tuple(model.actuator(i).name for i in range(model.nu))
        if names != LOLA_JOINTS:
            raise ValueError("model actuators are not the 25 LoLA joints in LoLA order")
        self._model = model
        self.nominal_kp = model.actuator_gainprm[:, GAINPRM_KP].copy()
        self.nominal_kd = model.actuator_gainprm[:, GAINPRM_KD].copy()

    def set_stiffness(self, stiffness: np.ndarray) -> None:
        """Current limit s·τ_stall per joint; ``stiffness`` in [0, 1], LoLA order."""
        limit = stiffness * STALL_TORQUE
        self._model.actuator_forcerange[:, 0] = -limit
        self._model.actuator_forcerange[:, 1] = limit

    def set_gain_scale(self, kp_scale: np.ndarray | float, kd_scale: np.ndarray | float = 1.0) -> None:
        """Scale the position and damping gains relative to their nominal values (domain randomization)."""
        self._model.actuator_gainprm[:, GAINPRM_KP] = self.nominal_kp * kp_scale
        self._model.actuator_gainprm[:, GAINPRM_KD] = self.nominal_kd * kd_scale
