"""NAO V5 H25 parameter table: the one source of truth for every robot model the project builds.

All values are physical facts with their sources in ``shared/reference/nao/FACTS.md`` (section numbers
below), except where a row says *assumed*. Frames: x forward, y left, z up; every joint frame is parallel
to the torso at q = 0. Lengths [m], masses [kg], inertias about the CoM in link axes [kg·m²], angles [rad],
torques [N·m], speeds [rad/s].

The MuJoCo MJCF (``mjcf.py``) and the URDF that Pinocchio loads (``urdf.py``) are both generated from
this module, so the two models agree by construction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

Vec3 = tuple[float, float, float]

MODEL_VERSION = "1.1.0"  # of the generated models (models/nao/CHANGELOG.md); bump when a value below changes
MODEL_DATE = "2026-12-12"  # ISO date of that version

_S = 1.0 / math.sqrt(2.0)  # the hip-yaw-pitch axes are at 45° (FACTS §3.1); the URDF rounds to 0.707106


SERVO_SATURATION_ERROR = 0.1  # [rad] position error at which the servo's drive voltage saturates (assumed)
ENCODER_BITS = 12  # joint encoders (FACTS §6)
ENCODER_RESOLUTION = 2.0 * math.pi / 2**ENCODER_BITS  # [rad] one count


@dataclass(frozen=True)
class MotorClass:
    """A motor + gearbox class, joint-level values (FACTS §6, V3.x joint-level table; V6 for wrist/hand).

    ``stall_torque`` and ``no_load_speed`` define the torque–speed line τ_stall·(1 − ω/ω₀) at full voltage.
    ``rotor_inertia`` and ``damping`` are *assumed* (no public value); the reflected armature is
    rotor_inertia·ratio². Gearbox friction is viscous: Coulomb friction would add one constraint row per
    joint to every physics step (≈ 12 % of its cost) for an effect the servo gains absorb.
    """

    name: str
    gear_ratio: float
    stall_torque: float  # [N·m] at the joint
    no_load_speed: float  # [rad/s] at the joint
    rotor_inertia: float  # [kg·m²] at the motor, assumed
    damping: float  # [N·m·s/rad] gearbox viscous friction at the joint, assumed

    @property
    def armature(self) -> float:
        """Reflected rotor inertia at the joint [kg·m²]."""
        return self.rotor_inertia * self.gear_ratio**2

    @property
    def back_emf_damping(self) -> float:
        """Slope of the torque–speed line, τ_stall/ω₀ [N·m·s/rad]."""
        return self.stall_torque / self.no_load_speed

    @property
    def design_stiffness(self) -> float:
        """The servo's position gain by design [N·m/rad]: the motor saturates at ``SERVO_SATURATION_ERROR``."""
        return self.stall_torque / SERVO_SATURATION_ERROR


MOTOR_CLASSES: dict[str, MotorClass] = {
    # RE-Max 24 × 201.3: 4.16 rad/s, 11.97 N·m (FACTS §6.1, [TUD-motor])
    "leg_a": MotorClass("leg_a", 201.3, 11.97, 4.16, 1.0e-7, 0.05),
    # RE-Max 24 × 130.85: 6.40 rad/s, 7.78 N·m
    "leg_b": MotorClass("leg_b", 130.85, 7.78, 6.40, 1.0e-7, 0.05),
    # RE-Max 17 × 150.27: 8.27 rad/s, 2.27 N·m
    "arm_a": MotorClass("arm_a", 150.27, 2.27, 8.27, 2.0e-8, 0.02),
    # RE-Max 17 × 173.22: 7.19 rad/s, 2.61 N·m
    "arm_b": MotorClass("arm_b", 173.22, 2.61, 7.19, 2.0e-8, 0.02),
    # V6 type 2 × 50.61 (WristYaw): 17.4 rad/s, 0.48 N·m (FACTS §6.1, derived V6 table)
    "wrist": MotorClass("wrist", 50.61, 0.48, 17.4, 5.0e-9, 0.005),
    # V6 type 2 × 36.24 (Hand): 24.3 rad/s, 0.34 N·m. Rotor inertia raised to keep the massless hand
    # placeholder numerically stable at 1 kHz (assumed).
    "hand": MotorClass("hand", 36.24, 0.34, 24.3, 8.0e-8, 0.005),
}


@dataclass(frozen=True)
class Link:
    """A rigid body: mass [kg], CoM in the link frame [m], inertia about the CoM (ixx, ixy, ixz, iyy, iyz, izz)."""

    name: str
    mass: float
    com: Vec3
    inertia: tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class Joint:
    """A revolute joint from ``parent`` to ``child`` at ``origin`` (parent frame, rpy = 0) about unit ``axis``."""

    name: str
    parent: str
    child: str
    axis: Vec3
    origin: Vec3
    lower: float
    upper: float
    effort: float  # [N·m] Aldebaran model value from the URDF (informational; the servo uses MotorClass)
    velocity: float  # [rad/s] URDF value
    motor: str  # key of MOTOR_CLASSES
    mimic: str | None = None  # the joint this one is mechanically tied to (same angle)


# FACTS §4 (V5 URDF), placeholders (2 µg) dropped except the two grippers that carry the hand joints.
LINKS: tuple[Link, ...] = (
    Link("torso", 1.04956, (-0.00413, 0.0, 0.04342),
         (0.00308361, 1.43116e-05, -3.30211e-05, 0.0028835, -2.70793e-05, 0.0015924)),
    Link("Neck", 0.07842, (-1e-05, 0.0, -0.02742),
         (1.60324e-05, 1.57e-09, 3.16276e-09, 1.70394e-05, -5.295e-08, 5.53372e-06)),
    Link("Head", 0.60533, (-0.00112, 0.0, 0.05258),
         (0.000957766, 8.78814e-06, 5.33702e-06, 0.000816836, -2.99579e-05, 0.000984976)),
    Link("LPelvis", 0.06981, (-0.00781, -0.01114, 0.02661),
         (2.3407e-05, 1.07922e-06, -1.76003e-06, 4.76355e-05, 2.76058e-06, 4.97021e-05)),
    Link("LHip", 0.14053, (-0.01549, 0.00029, -0.00515),
         (2.38445e-05, -6.53605e-07, 7.12893e-06, 6.08246e-05, -2.14072e-07, 5.43691e-05)),
    Link("LThigh", 0.38968, (0.00138, 0.00221, -0.05373),
         (0.000509844, 2.11296e-06, 5.64129e-05, 0.000465358, -7.91029e-06, 0.000301098)),
    Link("LTibia", 0.30142, (0.00453, 0.00225, -0.04936),
         (0.000446171, 3.70584e-06, -3.09008e-05, 0.000388084, 6.01953e-06, 0.000185516)),
    Link("LAnklePitch", 0.13416, (0.00045, 0.00029, 0.00685),
         (3.22034e-05, -8.83212e-09, 4.27549e-06, 6.7943e-05, 2.84849e-07, 5.48269e-05)),
    Link("l_ankle", 0.17184, (0.02542, 0.0033, -0.03239),
         (8.72911e-05, 8.71925e-06, -2.10563e-06, 0.000353024, 3.73459e-07, 0.000412846)),
    Link("RPelvis", 0.06981, (-0.00781, 0.01114, 0.02661),
         (3.18766e-05, -1.07152e-06, -1.77295e-06, 5.18361e-05, -7.00664e-06, 5.39657e-05)),
    Link("RHip", 0.14053, (-0.01549, -0.00029, -0.00515),
         (2.38475e-05, 6.12085e-07, 7.10235e-06, 6.0824e-05, 2.12392e-07, 5.43727e-05)),
    Link("RThigh", 0.38968, (0.00138, -0.00221, -0.05373),
         (0.000510607, -2.02799e-06, 5.69893e-05, 0.0004665, 7.09563e-06, 0.000301333)),
    Link("RTibia", 0.30142, (0.00453, -0.00225, -0.04936),
         (0.000446921, -3.96872e-06, -3.94009e-05, 0.000387711, -5.00034e-06, 0.000183741)),
    Link("RAnklePitch", 0.13416, (0.00045, -0.00029, 0.00685),
         (3.22017e-05, 4.68321e-08, 4.28821e-06, 6.79885e-05, -2.71089e-07, 5.48747e-05)),
    Link("r_ankle", 0.17184, (0.02542, -0.0033, -0.03239),
         (8.71513e-05, -8.53992e-06, -2.35184e-06, 0.000352156, -4.81708e-07, 0.000412125)),
    Link("LShoulder", 0.09304, (-0.00165, -0.02663, 0.00014),
         (1.83025e-05, 2.06011e-06, 1.88776e-09, 1.39005e-05, -3.66592e-07, 2.01862e-05)),
    Link("LBicep", 0.15777, (0.02455, 0.00563, 0.0033),
         (8.7181e-05, -2.53381e-05, -1.4213e-05, 0.000274712, 4.71439e-07, 0.000241812)),
    Link("LElbow", 0.06483, (-0.02744, 0.0, -0.00014),
         (5.59588e-06, 4.21e-09, 2.92241e-07, 2.66179e-05, -1.84e-09, 2.76294e-05)),
    Link("LForeArm", 0.07761, (0.02556, 0.00281, 0.00076),
         (2.46746e-05, 3.23152e-06, 1.58221e-06, 3.83837e-05, 1.39194e-07, 3.59708e-05)),
    Link("l_wrist", 0.18533, (0.03434, -0.00088, 0.00308),
         (6.86477e-05, 1.15465e-07, -2.87254e-06, 0.000135756, 2.67539e-06, 0.000133228)),
    Link("l_gripper", 2e-06, (0.0, 0.0, 0.0), (1.1e-09, 0.0, 0.0, 1.1e-09, 0.0, 1.1e-09)),
    Link("RShoulder", 0.09304, (-0.00165, 0.02663, 0.00014),
         (1.83025e-05, -2.06011e-06, 1.88776e-09, 1.39005e-05, 3.66592e-07, 2.01862e-05)),
    Link("RBicep", 0.15777, (0.02455, -0.00563, 0.0033),
         (0.000103401, 5.48849e-05, -1.32643e-05, 0.00027077, 9.16707e-06, 0.000254529)),
    Link("RElbow", 0.06483, (-0.02744, 0.0, -0.00014),
         (5.59588e-06, 4.21e-09, 2.92241e-07, 2.66179e-05, -1.84e-09, 2.76294e-05)),
    Link("RForeArm", 0.07761, (0.02556, -0.00281, 0.00076),
         (2.47331e-05, -3.2418e-06, 9.06451e-07, 3.84719e-05, -1.38804e-07, 3.59319e-05)),
    Link("r_wrist", 0.18533, (0.03434, 0.00088, 0.00308),
         (6.86477e-05, 1.13165e-05, -2.87254e-06, 0.000135756, 3.68003e-06, 0.000133228)),
    Link("r_gripper", 2e-06, (0.0, 0.0, 0.0), (1.1e-09, 0.0, 0.0, 1.1e-09, 0.0, 1.1e-09)),
)

# FACTS §3 (V5 URDF). Tree order (parents before children), as MuJoCo and Pinocchio need it.
JOINTS: tuple[Joint, ...] = (
    Joint("HeadYaw", "torso", "Neck", (0, 0, 1), (0, 0, 0.1265), -2.08567, 2.08567, 1.547, 8.26797, "arm_a"),
    Joint("HeadPitch", "Neck", "Head", (0, 1, 0), (0, 0, 0), -0.671952, 0.514872, 1.532, 7.19407, "arm_b"),
    Joint("LHipYawPitch", "torso", "LPelvis", (0, _S, -_S), (0, 0.05, -0.085),
          -1.14529, 0.740718, 3.348, 4.16174, "leg_a"),
    Joint("LHipRoll", "LPelvis", "LHip", (1, 0, 0), (0, 0, 0), -0.379435, 0.79046, 3.348, 4.16174, "leg_a"),
    Joint("LHipPitch", "LHip", "LThigh", (0, 1, 0), (0, 0, 0), -1.53589, 0.48398, 3.023, 6.40239, "leg_b"),
    Joint("LKneePitch", "LThigh", "LTibia", (0, 1, 0), (0, 0, -0.1),
          -0.0923279, 2.11255, 3.023, 6.40239, "leg_b"),
    Joint("LAnklePitch", "LTibia", "LAnklePitch", (0, 1, 0), (0, 0, -0.1029),
          -1.18944, 0.922581, 3.023, 6.40239, "leg_b"),
    Joint("LAnkleRoll", "LAnklePitch", "l_ankle", (1, 0, 0), (0, 0, 0),
          -0.397761, 0.768992, 3.348, 4.16174, "leg_a"),
    Joint("RHipYawPitch", "torso", "RPelvis", (0, _S, _S), (0, -0.05, -0.085),
          -1.14529, 0.740718, 3.348, 4.16174, "leg_a", mimic="LHipYawPitch"),
    Joint("RHipRoll", "RPelvis", "RHip", (1, 0, 0), (0, 0, 0), -0.79046, 0.379435, 3.348, 4.16174, "leg_a"),
    Joint("RHipPitch", "RHip", "RThigh", (0, 1, 0), (0, 0, 0), -1.53589, 0.48398, 3.0226, 6.40239, "leg_b"),
    Joint("RKneePitch", "RThigh", "RTibia", (0, 1, 0), (0, 0, -0.1),
          -0.0923279, 2.11255, 3.0226, 6.40239, "leg_b"),
    Joint("RAnklePitch", "RTibia", "RAnklePitch", (0, 1, 0), (0, 0, -0.1029),
          -1.1863, 0.932006, 3.0226, 6.40239, "leg_b"),
    Joint("RAnkleRoll", "RAnklePitch", "r_ankle", (1, 0, 0), (0, 0, 0),
          -0.768992, 0.397761, 3.348, 4.16174, "leg_a"),
    Joint("LShoulderPitch", "torso", "LShoulder", (0, 1, 0), (0, 0.098, 0.1),
          -2.08567, 2.08567, 1.329, 8.26797, "arm_a"),
    Joint("LShoulderRoll", "LShoulder", "LBicep", (0, 0, 1), (0, 0, 0), -0.314159, 1.32645, 1.7835, 7.19407, "arm_b"),
    Joint("LElbowYaw", "LBicep", "LElbow", (1, 0, 0), (0.105, 0.015, 0), -2.08567, 2.08567, 1.547, 8.26797, "arm_a"),
    Joint("LElbowRoll", "LElbow", "LForeArm", (0, 0, 1), (0, 0, 0), -1.54462, -0.0349066, 1.532, 7.19407, "arm_b"),
    Joint("LWristYaw", "LForeArm", "l_wrist", (1, 0, 0), (0.05595, 0, 0), -1.82387, 1.82387, 0.4075, 24.6229, "wrist"),
    Joint("LHand", "l_wrist", "l_gripper", (1, 0, 0), (0.05775, 0, -0.01231), 0.0, 1.0, 0.292, 8.33, "hand"),
    Joint("RShoulderPitch", "torso", "RShoulder", (0, 1, 0), (0, -0.098, 0.1),
          -2.08567, 2.08567, 1.329, 8.26797, "arm_a"),
    Joint("RShoulderRoll", "RShoulder", "RBicep", (0, 0, 1), (0, 0, 0), -1.32645, 0.314159, 1.783, 7.19407, "arm_b"),
    Joint("RElbowYaw", "RBicep", "RElbow", (1, 0, 0), (0.105, -0.015, 0), -2.08567, 2.08567, 1.547, 8.26797, "arm_a"),
    Joint("RElbowRoll", "RElbow", "RForeArm", (0, 0, 1), (0, 0, 0), 0.0349066, 1.54462, 1.532, 7.19407, "arm_b"),
    Joint("RWristYaw", "RForeArm", "r_wrist", (1, 0, 0), (0.05595, 0, 0), -1.82387, 1.82387, 0.4075, 24.6229, "wrist"),
    Joint("RHand", "r_wrist", "r_gripper", (1, 0, 0), (0.05775, 0, -0.01213), 0.0, 1.0, 0.292, 8.33, "hand"),
)

FOOT_HEIGHT = 0.04511  # ankle-roll axis above the sole plane [m] (URDF value, FACTS §3 note)

# Fixed frames: name -> (parent link, offset [m], pitch about y [rad]) (FACTS §5).
FRAMES: dict[str, tuple[str, Vec3, float]] = {
    "CameraTop_frame": ("Head", (0.05871, 0.0, 0.06364), 0.0209435),
    "CameraBottom_frame": ("Head", (0.05071, 0.0, 0.01774), 0.692896),
    "l_sole": ("l_ankle", (0.0, 0.0, -FOOT_HEIGHT), 0.0),
    "r_sole": ("r_ankle", (0.0, 0.0, -FOOT_HEIGHT), 0.0),
    "imu": ("torso", (-0.008, 0.00606, 0.027), 0.0),  # accelerometer frame; the gyro is 2 mm above
}

# FSRs in LoLA order (FACTS §5, LOLA.md): (name, foot link, x, y) in the ankle frame, on the sole plane.
FSRS: tuple[tuple[str, str, float, float], ...] = (
    ("LFsrFL", "l_ankle", 0.07025, 0.0299),
    ("LFsrFR", "l_ankle", 0.07025, -0.0231),
    ("LFsrRL", "l_ankle", -0.03025, 0.0299),
    ("LFsrRR", "l_ankle", -0.02965, -0.0191),
    ("RFsrFL", "r_ankle", 0.07025, 0.0231),
    ("RFsrFR", "r_ankle", 0.07025, -0.0299),
    ("RFsrRL", "r_ankle", -0.03025, 0.0191),
    ("RFsrRR", "r_ankle", -0.02965, -0.0299),
)

# Sole box 160 × 88 mm centred (+30, ±5.6) mm from the ankle, outboard (FACTS §5 recommendation, [IDX-dim]).
SOLE_SIZE = (0.160, 0.088)
SOLE_CENTER_X = 0.030
SOLE_CENTER_Y_OUTBOARD = 0.0056

# Cameras (FACTS §7, V4/V5 MT9M114): vertical FOV; the horizontal 60.9° follows from a 4:3 image.
CAMERA_FOVY_DEG = 47.6
CAMERA_FOVX_DEG = 60.9
CAMERA_RATE_HZ = 30.0

# Standing "home" posture (knees bent, arms down), joint name -> angle [rad]; assumed, NAO-like.
HOME_POSE: dict[str, float] = {
    "HeadYaw": 0.0, "HeadPitch": 0.25,
    "LHipYawPitch": 0.0, "LHipRoll": 0.0, "LHipPitch": -0.45, "LKneePitch": 0.9,
    "LAnklePitch": -0.45, "LAnkleRoll": 0.0,
    "RHipYawPitch": 0.0, "RHipRoll": 0.0, "RHipPitch": -0.45, "RKneePitch": 0.9,
    "RAnklePitch": -0.45, "RAnkleRoll": 0.0,
    "LShoulderPitch": 1.45, "LShoulderRoll": 0.15, "LElbowYaw": -1.2, "LElbowRoll": -0.5,
    "LWristYaw": 0.0, "LHand": 0.25,
    "RShoulderPitch": 1.45, "RShoulderRoll": -0.15, "RElbowYaw": 1.2, "RElbowRoll": 0.5,
    "RWristYaw": 0.0, "RHand": 0.25,
}

# SPL ball and field (FACTS §8).
# The nominal kick spot (the project's convention, not a NAO fact): the ball centre this far ahead of the torso
# and beside it, left foot (+y) or right (−y), i.e. ≈ 0.11 m ahead of the toe [m]
KICK_SPOT = (0.27, 0.055)
BALL_RADIUS = 0.05
BALL_MASS = 0.044
FIELD_LENGTH = 9.0
FIELD_WIDTH = 6.0
CARPET_LENGTH = 10.4
CARPET_WIDTH = 7.4
LINE_WIDTH = 0.05
GOAL_INNER_WIDTH = 1.5
GOAL_POST_DIAMETER = 0.10
GOAL_HEIGHT = 0.8
GOAL_DEPTH = 0.5
GOAL_AREA = (0.6, 2.2)
PENALTY_AREA = (1.65, 4.0)
PENALTY_MARK_DISTANCE = 1.3
CENTER_CIRCLE_DIAMETER = 1.5


def total_mass() -> float:
    """Sum of link masses [kg]."""
    return sum(link.mass for link in LINKS)


def joint(name: str) -> Joint:
    """The joint called ``name``; ``KeyError`` naming it otherwise."""
    for j in JOINTS:
        if j.name == name:
            return j
    raise KeyError(f"no joint named {name!r}")


def link(name: str) -> Link:
    """The link called ``name``."""
    for lk in LINKS:
        if lk.name == name:
            return lk
    raise KeyError(f"no link named {name!r}")
