"""Generate the MuJoCo model of the NAO (MJCF) from the parameter table in ``nao_v5``.

Outputs, Menagerie-style: ``nao.xml`` (robot only), ``scene.xml`` (robot on a plain floor) and
``scene_kick.xml`` (robot on the SPL field with goals and ball). Geometry is primitive (boxes, capsules,
spheres): the NAO meshes are CC BY-NC-ND and are not used.

Servos are MuJoCo ``dcmotor`` actuators in position mode, one per LoLA joint, in LoLA order: the on-board
controller turns the position error into a terminal voltage, clamped at the supply voltage, so the torque
follows the motor's torque–speed line τ_stall·(1 − ω/ω₀) when saturated, and ``forcerange``
(= stiffness × τ_stall, set each control cycle) is the current limit. See ``nao_kick.env.sim.servo``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from nao_kick.robot import nao_v5 as nao
from nao_kick.robot.lola import LOLA_FSRS, LOLA_JOINTS

SERVO_SATURATION_ERROR = nao.SERVO_SATURATION_ERROR
SUPPLY_VOLTAGE = 12.0  # [V] nominal motor voltage; only the ratios K/R matter for the joint-level model

# Contact bits: robot geoms collide with the environment and with the *other* leg, never with themselves.
_BIT_ROBOT, _BIT_ENV, _BIT_LEFT, _BIT_RIGHT = 1, 2, 4, 8

SENSOR_BALL_CONTACT = "ball_robot_contact"
BALL_BODY = "ball"
BALL_GEOM = "ball"
PROJECTILE_BODY = "projectile"  # the ball thrown at the robot (scene_kick_push)
# Where the projectile waits until it is thrown: off the carpet, beside the field, out of the cameras' view [m].
PROJECTILE_PARK_XY = (0.0, 6.0)
FLOOR_GEOM = "floor"
ROBOT_ROOT = "torso"
# Where the robot stands in scene_kick (world = field centre, x towards the opponent goal) [m].
KICK_SCENE_ROBOT_XY = (-2.0, 0.0)
# Ball rolling friction [m] (MuJoCo condim 6); tuned so a rolling ball decelerates ≈ 0.3 m/s² (test_ball).
BALL_ROLLING_FRICTION = 0.0021
# Contact time constant [s] and damping ratio of the foam ball (MuJoCo solref): a coefficient of restitution of
# 0.4–0.5 (0.39 at 1.4 m/s, 0.49 at 2.4 m/s impact; assumed, test_physics). The time constant spans several
# physics steps, so a strike is resolved over ≈ 10 ms; at 0.005 s one step's penetration decided the rebound,
# which created energy (e ≈ 1.3).
BALL_CONTACT_TIMECONST = 0.015
BALL_DAMPING_RATIO = 0.3


@dataclass(frozen=True)
class Primitive:
    """A collision/visual primitive in a link frame. ``kind`` is a MuJoCo geom type."""

    kind: str
    size: tuple[float, ...]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    fromto: tuple[float, ...] | None = None
    name: str | None = None


UPPER_FOOT_BACK_X = -0.03  # [m] back of the upper foot box, ankle frame


def _foot(side: float, prefix: str) -> tuple[Primitive, ...]:
    length, width = nao.SOLE_SIZE
    cy = side * nao.SOLE_CENTER_Y_OUTBOARD
    sole_half_z = 0.01
    front = nao.SOLE_CENTER_X + length / 2
    return (
        Primitive("box", (length / 2, width / 2, sole_half_z),
                  (nao.SOLE_CENTER_X, cy, -nao.FOOT_HEIGHT + sole_half_z), name=f"{prefix}_sole"),
        # The upper foot: the part that meets a 100 mm ball, whose centre is 50 mm above the ground. Its front
        # is flush with the sole's (one flat toe face, as the NAO's shell): a sole protruding ahead of it
        # would touch the ball first with its top edge, below the ball's equator, and chip it upwards.
        Primitive("box", (0.5 * (front - UPPER_FOOT_BACK_X), 0.036, 0.02),
                  (0.5 * (front + UPPER_FOOT_BACK_X), cy, -0.005), name=f"{prefix}_foot_upper"),
    )


# Collision geometry per link (assumed shapes fitted to the NAO's outline).
GEOMETRY: dict[str, tuple[Primitive, ...]] = {
    "torso": (Primitive("box", (0.045, 0.06, 0.08), (-0.005, 0.0, 0.035)),),
    "Head": (Primitive("sphere", (0.058,), (0.0, 0.0, 0.053)),),
    "LThigh": (Primitive("capsule", (0.032,), fromto=(0, 0, -0.015, 0, 0, -0.085)),),
    "RThigh": (Primitive("capsule", (0.032,), fromto=(0, 0, -0.015, 0, 0, -0.085)),),
    "LTibia": (Primitive("capsule", (0.03,), fromto=(0, 0, -0.015, 0, 0, -0.08)),),
    "RTibia": (Primitive("capsule", (0.03,), fromto=(0, 0, -0.015, 0, 0, -0.08)),),
    "l_ankle": _foot(+1.0, "l"),
    "r_ankle": _foot(-1.0, "r"),
    "LBicep": (Primitive("capsule", (0.025,), fromto=(0.015, 0, 0, 0.09, 0, 0)),),
    "RBicep": (Primitive("capsule", (0.025,), fromto=(0.015, 0, 0, 0.09, 0, 0)),),
    "LForeArm": (Primitive("capsule", (0.022,), fromto=(0, 0, 0, 0.05, 0, 0)),),
    "RForeArm": (Primitive("capsule", (0.022,), fromto=(0, 0, 0, 0.05, 0, 0)),),
    "l_wrist": (Primitive("capsule", (0.02,), fromto=(0.005, 0, 0, 0.07, 0, -0.01)),),
    "r_wrist": (Primitive("capsule", (0.02,), fromto=(0.005, 0, 0, 0.07, 0, -0.01)),),
}

_LEFT_LEG = {"LThigh", "LTibia", "l_ankle"}
_RIGHT_LEG = {"RThigh", "RTibia", "r_ankle"}


def _f(*values: float) -> str:
    return " ".join(f"{v:.10g}" for v in values)


def _contact_bits(link_name: str) -> tuple[int, int]:
    if link_name in _LEFT_LEG:
        return _BIT_ROBOT | _BIT_LEFT, _BIT_ENV | _BIT_RIGHT
    if link_name in _RIGHT_LEG:
        return _BIT_ROBOT | _BIT_RIGHT, _BIT_ENV | _BIT_LEFT
    return _BIT_ROBOT, _BIT_ENV


def _geom_xml(link_name: str, prim: Primitive, indent: str) -> str:
    contype, conaffinity = _contact_bits(link_name)
    cls = "foot" if link_name in ("l_ankle", "r_ankle") else "nao"
    attrs = [f'type="{prim.kind}"', f'size="{_f(*prim.size)}"', f'class="{cls}"',
             f'contype="{contype}"', f'conaffinity="{conaffinity}"']
    if prim.name:
        attrs.insert(0, f'name="{prim.name}"')
    if prim.fromto is not None:
        attrs.append(f'fromto="{_f(*prim.fromto)}"')
    else:
        attrs.append(f'pos="{_f(*prim.pos)}"')
    return f"{indent}<geom {' '.join(attrs)}/>\n"


def _inertial_xml(link_name: str, indent: str) -> str:
    lk = nao.link(link_name)
    ixx, ixy, ixz, iyy, iyz, izz = lk.inertia
    return (f'{indent}<inertial pos="{_f(*lk.com)}" mass="{lk.mass:.10g}" '
            f'fullinertia="{_f(ixx, iyy, izz, ixy, ixz, iyz)}"/>\n')


def _pitch_quat(pitch: float) -> str:
    return _f(math.cos(pitch / 2), 0.0, math.sin(pitch / 2), 0.0)


def _sites_xml(link_name: str, indent: str) -> str:
    out = []
    for frame, (parent, pos, pitch) in nao.FRAMES.items():
        if parent == link_name:
            out.append(f'{indent}<site name="{frame}" pos="{_f(*pos)}" quat="{_pitch_quat(pitch)}" '
                       f'size="0.005" group="4"/>\n')
    for cam, frame in (("CameraTop", "CameraTop_frame"), ("CameraBottom", "CameraBottom_frame")):
        parent, pos, pitch = nao.FRAMES[frame]
        if parent == link_name:
            # MuJoCo cameras look along −z with +y up: x_cam = −y_nao (image right), y_cam = up after pitch.
            s, c = math.sin(pitch), math.cos(pitch)
            out.append(f'{indent}<camera name="{cam}" pos="{_f(*pos)}" xyaxes="{_f(0, -1, 0, s, 0, c)}" '
                       f'fovy="{nao.CAMERA_FOVY_DEG:.10g}"/>\n')
    fsr_names = [f for f in nao.FSRS if f[1] == link_name]
    if fsr_names:
        out.extend(_fsr_sites_xml(link_name, indent))
    return "".join(out)


def _fsr_sites_xml(foot: str, indent: str) -> list[str]:
    """One box site per FSR covering its quadrant of the sole: a touch sensor sums the normal force there."""
    fsrs = [f for f in nao.FSRS if f[1] == foot]
    xc = sum(f[2] for f in fsrs) / 4.0
    yc = sum(f[3] for f in fsrs) / 4.0
    x_front, x_back, y_out = 0.13, -0.07, 0.07
    out = []
    for name, _, x, y in fsrs:
        x0, x1 = (xc, x_front) if x > xc else (x_back, xc)
        y0, y1 = (yc, y_out) if y > yc else (-y_out, yc)
        pos = ((x0 + x1) / 2, (y0 + y1) / 2, -nao.FOOT_HEIGHT)
        size = ((x1 - x0) / 2, (y1 - y0) / 2, 0.012)
        out.append(f'{indent}<site name="{name}" type="box" pos="{_f(*pos)}" size="{_f(*size)}" '
                   f'group="5" rgba="1 0.5 0 0.3"/>\n')
    return out


def _joint_xml(j: nao.Joint, indent: str) -> str:
    motor = nao.MOTOR_CLASSES[j.motor]
    armature = motor.armature
    if j.mimic or j.name in (m for jj in nao.JOINTS if (m := jj.mimic)):
        armature *= 0.5  # one motor drives both coupled joints: its reflected inertia is shared
    return (f'{indent}<joint name="{j.name}" axis="{_f(*j.axis)}" range="{_f(j.lower, j.upper)}" '
            f'armature="{armature:.6g}" damping="{motor.damping:.6g}"/>\n')


def _body_xml(link_name: str, depth: int) -> str:
    indent = "  " * depth
    out = []
    for j in nao.JOINTS:
        if j.parent != link_name:
            continue
        out.append(f'{indent}<body name="{j.child}" pos="{_f(*j.origin)}">\n')
        inner = indent + "  "
        out.append(_inertial_xml(j.child, inner))
        out.append(_joint_xml(j, inner))
        for prim in GEOMETRY.get(j.child, ()):
            out.append(_geom_xml(j.child, prim, inner))
        out.append(_sites_xml(j.child, inner))
        out.append(_body_xml(j.child, depth + 1))
        out.append(f"{indent}</body>\n")
    return "".join(out)


def servo_gain_defaults(joint_name: str) -> tuple[float, float]:
    """Default torque-space servo gains (kp [N·m/rad], kd [N·m·s/rad]) of a joint.

    kd equals the back-EMF slope τ_stall/ω₀, which makes the controller exactly the NAO's voltage-mode
    P loop (terminal voltage ∝ position error); kp saturates the motor at a 0.1 rad error (assumed).
    """
    motor = nao.MOTOR_CLASSES[nao.joint(joint_name).motor]
    return motor.design_stiffness, motor.back_emf_damping


def _actuator_xml() -> str:
    out = ["  <actuator>\n"]
    for name in LOLA_JOINTS:
        j = nao.joint(name)
        motor = nao.MOTOR_CLASSES[j.motor]
        kp, kd = servo_gain_defaults(name)
        out.append(
            f'    <dcmotor name="{name}" joint="{name}" input="pos" '
            f'nominal="{_f(SUPPLY_VOLTAGE, motor.stall_torque, motor.no_load_speed)}" '
            f'controller="{_f(kp, 0, kd, 0, 0, SUPPLY_VOLTAGE)}" '
            f'saturation="{_f(motor.stall_torque, 0, 0)}"/>\n')
    out.append("  </actuator>\n")
    return "".join(out)


def _sensor_xml() -> str:
    out = ["  <sensor>\n"]
    for name in LOLA_JOINTS:
        out.append(f'    <jointpos name="pos_{name}" joint="{name}"/>\n')
    out.append('    <gyro name="gyro" site="imu"/>\n')
    out.append('    <accelerometer name="accelerometer" site="imu"/>\n')
    out.append('    <framequat name="orientation" objtype="site" objname="imu"/>\n')
    for name in LOLA_FSRS:
        out.append(f'    <touch name="{name}" site="{name}"/>\n')
    out.append("  </sensor>\n")
    return "".join(out)


_OPTIONS = """  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic"/>
"""


def robot_xml() -> str:
    """The robot-only MJCF (``nao.xml``)."""
    torso_geoms = "".join(_geom_xml("torso", p, "      ") for p in GEOMETRY["torso"])
    return f"""<mujoco model="nao_v5_h25">
  <!-- Generated by nao_kick.env.mjcf from the parameter table nao_v5.py. Do not edit by hand. -->
{_OPTIONS}  <default>
    <default class="nao">
      <!-- grey plastic: never as bright as the ball's white nor as dark as its black patches -->
      <geom rgba="0.4 0.4 0.42 1" friction="0.7 0.005 0.0001" condim="3"/>
      <site group="4"/>
    </default>
    <default class="foot">
      <geom rgba="0.3 0.3 0.35 1" friction="0.7 0.005 0.0001" condim="3"/>
    </default>
  </default>
  <worldbody>
    <body name="{ROBOT_ROOT}" pos="0 0 0.333">
      <freejoint name="root"/>
{_inertial_xml("torso", "      ")}{torso_geoms}{_sites_xml("torso", "      ")}{_body_xml("torso", 3)}    </body>
  </worldbody>
  <equality>
    <joint name="hip_yaw_pitch_coupling" joint1="RHipYawPitch" joint2="LHipYawPitch" polycoef="0 1 0 0 0"
           solref="0.004 1"/>
  </equality>
{_actuator_xml()}{_sensor_xml()}</mujoco>
"""


_VISUAL = """  <visual>
    <quality offsamples="0" shadowsize="0" numslices="16" numstacks="10"/>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.6 0.6 0.6" specular="0 0 0"/>
  </visual>
"""


def _keyframe_xml(robot_qpos: list[float], extra_qpos: list[float]) -> str:
    qpos = _f(*(robot_qpos + extra_qpos))
    ctrl = _f(*(nao.HOME_POSE[name] for name in LOLA_JOINTS))
    return f'  <keyframe>\n    <key name="home" qpos="{qpos}" ctrl="{ctrl}"/>\n  </keyframe>\n'


def home_robot_qpos(standing_height: float, xy: tuple[float, float] = (0.0, 0.0)) -> list[float]:
    """Robot qpos (free joint wxyz quaternion, then joints in tree order) for the home posture [m, rad]."""
    return [xy[0], xy[1], standing_height, 1.0, 0.0, 0.0, 0.0] + [nao.HOME_POSE[j.name] for j in nao.JOINTS]


def scene_xml(standing_height: float) -> str:
    """Robot on a plain floor (``scene.xml``)."""
    return f"""<mujoco model="nao scene">
  <include file="nao.xml"/>
{_VISUAL}  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0"/>
  </asset>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="{FLOOR_GEOM}" type="plane" size="5 5 0.05" material="grid" contype="{_BIT_ENV}"
          conaffinity="{_BIT_ROBOT | _BIT_ENV}" friction="0.7 0.005 0.0001"/>
  </worldbody>
{_keyframe_xml(home_robot_qpos(standing_height), [])}</mujoco>
"""


STAND_HEIGHT = 0.5  # [m] torso height on the test stand


def scene_stand_xml(standing_height: float) -> str:
    """The robot on a test stand: torso welded in the air (``scene_stand.xml``), for servo identification and
    interface experiments without contacts."""
    qpos = home_robot_qpos(STAND_HEIGHT)
    return f"""<mujoco model="nao test stand">
  <include file="nao.xml"/>
{_VISUAL}  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="{FLOOR_GEOM}" type="plane" size="2 2 0.05" contype="{_BIT_ENV}" conaffinity="{_BIT_ROBOT | _BIT_ENV}"/>
  </worldbody>
  <equality>
    <weld name="stand" body1="{ROBOT_ROOT}" relpose="{_f(0, 0, -STAND_HEIGHT, 1, 0, 0, 0)}"/>
  </equality>
{_keyframe_xml(qpos, [])}</mujoco>
"""


def _field_lines_xml() -> str:
    """SPL field markings as thin, non-colliding boxes (world = field centre)."""
    hl, hw, lw = nao.FIELD_LENGTH / 2, nao.FIELD_WIDTH / 2, nao.LINE_WIDTH
    z, t = 0.0005, 0.0005
    boxes = [
        ((0, hw), (hl + lw / 2, lw / 2)), ((0, -hw), (hl + lw / 2, lw / 2)),  # touch lines
        ((hl, 0), (lw / 2, hw)), ((-hl, 0), (lw / 2, hw)), ((0, 0), (lw / 2, hw)),  # goal lines, halfway
    ]
    for sign in (1.0, -1.0):
        for depth, width in (nao.GOAL_AREA, nao.PENALTY_AREA):
            x_in = sign * (hl - depth)
            boxes.append(((x_in, 0), (lw / 2, width / 2)))
            boxes.append(((sign * (hl - depth / 2), width / 2), (depth / 2, lw / 2)))
            boxes.append(((sign * (hl - depth / 2), -width / 2), (depth / 2, lw / 2)))
        px = sign * (hl - nao.PENALTY_MARK_DISTANCE)
        boxes.append(((px, 0), (0.05, lw / 2)))
        boxes.append(((px, 0), (lw / 2, 0.05)))
    out = [f'    <geom type="box" pos="{_f(x, y, z)}" size="{_f(sx, sy, t)}" material="line" '
           f'contype="0" conaffinity="0"/>\n' for (x, y), (sx, sy) in boxes]
    r = nao.CENTER_CIRCLE_DIAMETER / 2
    for k in range(32):  # centre circle as 32 short segments
        a = 2 * math.pi * (k + 0.5) / 32
        out.append(f'    <geom type="box" pos="{_f(r * math.cos(a), r * math.sin(a), z)}" '
                   f'euler="0 0 {a:.6f}" size="{_f(lw / 2, r * math.pi / 32 + 0.005, t)}" material="line" '
                   f'contype="0" conaffinity="0"/>\n')
    return "".join(out)


def _goals_xml() -> str:
    hl, half_w = nao.FIELD_LENGTH / 2, nao.GOAL_INNER_WIDTH / 2
    r, h, d = nao.GOAL_POST_DIAMETER / 2, nao.GOAL_HEIGHT, nao.GOAL_DEPTH
    env = f'contype="{_BIT_ENV}" conaffinity="{_BIT_ROBOT | _BIT_ENV}"'
    out = []
    for sign in (1.0, -1.0):
        x = sign * (hl + r)
        for y in (half_w + r, -(half_w + r)):
            out.append(f'    <geom type="cylinder" pos="{_f(x, y, h / 2)}" size="{_f(r, h / 2)}" '
                       f'material="goal" {env}/>\n')
        out.append(f'    <geom type="cylinder" fromto="{_f(x, half_w + r, h, x, -(half_w + r), h)}" '
                   f'size="{r:.10g}" material="goal" {env}/>\n')
        back = sign * (hl + d)
        out.append(f'    <geom type="box" pos="{_f(back, 0, h / 2)}" size="{_f(0.005, half_w + r, h / 2)}" '
                   f'rgba="0.9 0.9 0.9 0.4" {env}/>\n')  # the net
    return "".join(out)


_KICK_BALL_QPOS = [KICK_SCENE_ROBOT_XY[0] + nao.KICK_SPOT[0], KICK_SCENE_ROBOT_XY[1] + nao.KICK_SPOT[1],
                   nao.BALL_RADIUS, 1.0, 0.0, 0.0, 0.0]


# the projectile is blue, so that the ball detector never takes it for the ball; it waits beside the field until
# NaoSim.throw_projectile
_PROJECTILE_MATERIAL = '    <material name="projectile" rgba="0.2 0.3 0.9 1"/>\n'


def _ball_body_xml(name: str, pos: tuple[float, ...], material: str) -> str:
    """A free SPL ball (body, free joint and geom all called ``name``): the kick's ball or the projectile."""
    return f"""    <body name="{name}" pos="{_f(*pos)}">
      <freejoint name="{name}"/>
      <geom name="{name}" type="sphere" size="{nao.BALL_RADIUS:.10g}" mass="{nao.BALL_MASS:.10g}"
            material="{material}" condim="6" priority="1" friction="0.7 0.005 {BALL_ROLLING_FRICTION:.10g}"
            contype="{_BIT_ENV}" conaffinity="{_BIT_ROBOT | _BIT_ENV}"
            solref="{BALL_CONTACT_TIMECONST:.10g} {BALL_DAMPING_RATIO:.10g}"/>
    </body>
"""


def _field_and_ball_xml(projectile: bool = False) -> str:
    """The SPL field (carpet, lines, goals), its light and the ball (and the projectile): the kick scene without
    the robot."""
    return f"""{_VISUAL}  <asset>
    <texture name="hall" type="skybox" builtin="gradient" rgb1="0.75 0.78 0.82" rgb2="0.45 0.47 0.5"
             width="64" height="64"/>
    <material name="carpet" rgba="0.18 0.5 0.2 1" reflectance="0" specular="0" shininess="0"/>
    <material name="line" rgba="0.95 0.95 0.95 1"/>
    <material name="goal" rgba="1 1 1 1"/>
    <texture name="ball" type="cube" builtin="checker" rgb1="0.97 0.97 0.97" rgb2="0.08 0.08 0.08"
             width="64" height="64"/>
    <material name="ball" texture="ball"/>
{_PROJECTILE_MATERIAL if projectile else ""}  </asset>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="{FLOOR_GEOM}" type="plane" size="{_f(nao.CARPET_LENGTH / 2, nao.CARPET_WIDTH / 2, 0.05)}"
          material="carpet" contype="{_BIT_ENV}" conaffinity="{_BIT_ROBOT | _BIT_ENV}" friction="0.7 0.005 0.0001"/>
{_field_lines_xml()}{_goals_xml()}{_ball_body_xml(BALL_BODY, _KICK_BALL_QPOS[:3], "ball")}\
{_ball_body_xml(PROJECTILE_BODY, (*PROJECTILE_PARK_XY, nao.BALL_RADIUS), "projectile") if projectile else ""}\
  </worldbody>
"""


def scene_kick_xml(standing_height: float, projectile: bool = False) -> str:
    """Robot on the SPL field with goals and the SPL ball (``scene_kick.xml``); with ``projectile`` also a second
    ball to throw at the robot (``scene_kick_push.xml``, the ``push`` disturbance)."""
    extra_qpos = _KICK_BALL_QPOS + ([*PROJECTILE_PARK_XY, nao.BALL_RADIUS, 1.0, 0.0, 0.0, 0.0] if projectile else [])
    name = "nao kick scene" + (" with a projectile" if projectile else "")
    return f"""<mujoco model="{name}">
  <include file="nao.xml"/>
{_field_and_ball_xml(projectile)}  <sensor>
    <contact name="{SENSOR_BALL_CONTACT}" body1="{BALL_BODY}" subtree2="{ROBOT_ROOT}" data="found"/>
  </sensor>
{_keyframe_xml(home_robot_qpos(standing_height, KICK_SCENE_ROBOT_XY), extra_qpos)}</mujoco>
"""


def ball_scene_xml() -> str:
    """The kick scene without the robot, with the robot model's options: where a kicked ball's roll is
    simulated to its end once the robot's part of an episode is over (``nao_kick.env.ball.BallRollout``).
    Not shipped: built at run time from the same pieces as ``scene_kick.xml``."""
    return f"""<mujoco model="nao kick scene, ball only">
{_OPTIONS}{_field_and_ball_xml()}</mujoco>
"""
