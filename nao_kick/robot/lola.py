"""LoLA conventions (``shared/reference/LOLA.md``): the canonical order of every per-joint array that crosses
the robot boundary, and the FSR order.

There is no RHipYawPitch in LoLA: the two hip-yaw-pitch joints share one motor, commanded through
``LHipYawPitch``.
"""

from __future__ import annotations

LOLA_JOINTS: tuple[str, ...] = (
    "HeadYaw", "HeadPitch",
    "LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll", "LWristYaw",
    "LHipYawPitch", "LHipRoll", "LHipPitch", "LKneePitch", "LAnklePitch", "LAnkleRoll",
    "RHipRoll", "RHipPitch", "RKneePitch", "RAnklePitch", "RAnkleRoll",
    "RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw",
    "LHand", "RHand",
)
NUM_LOLA_JOINTS = len(LOLA_JOINTS)  # 25

LOLA_FSRS: tuple[str, ...] = (
    "LFsrFL", "LFsrFR", "LFsrRL", "LFsrRR",
    "RFsrFL", "RFsrFR", "RFsrRL", "RFsrRR",
)

# The mechanically coupled joint and the LoLA joint that drives it.
COUPLED_JOINTS: dict[str, str] = {"RHipYawPitch": "LHipYawPitch"}
