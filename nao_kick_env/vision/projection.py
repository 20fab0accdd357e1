"""From a ball in an image to a ball on the ground, through the camera pose the robot *estimates*.

The robot frame is the episode's frame (torso ground projection at reset, x forward). The torso orientation
comes from the IMU's roll/pitch estimate (``Angles``; yaw is taken as 0: the robot does not turn), its
position from the kinematics of the support foot (the foot that carries more than ``SUPPORT_SWITCH_SHARE`` of
the FSR load, else the previous one), assumed not to slip while it supports; a foot that takes over the
support (after a step, or put down again after a kick) is placed on the ground where the kinematics puts it
then. Camera poses follow from the head-chain kinematics of the encoder readings.

A ball's distance is measured twice: where the ray through the ball centre meets the plane of ball centres
(z = radius), and from the ball's apparent size; the two are fused by their variances (the ray is precise
near the robot, the size far away) unless they disagree by more than 3σ, when the ray alone is used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nao_kick_env.robot import nao_v5 as nao
from nao_kick_env.robot.kinematics import TorsoKinematics
from nao_kick_env.sensors.sensors import SensorReading
from nao_kick_env.vision.camera import CameraSpec, sphere_from_image
from nao_kick_env.vision.detector import Detection

SUPPORT_SWITCH_SHARE = 0.6  # the other foot becomes the support when it carries this share of the FSR load
ANGLE_STD = 0.01  # [rad] assumed uncertainty of the camera's depression angle (IMU + encoders)
RADIUS_STD_PX = 0.5  # [px] assumed uncertainty of the fitted radius


def _rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array(((1, 0, 0), (0, c, -s), (0, s, c)))


def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array(((c, 0, s), (0, 1, 0), (-s, 0, c)))


@dataclass
class CameraPose:
    rotation: np.ndarray  # robot frame from NAO camera frame
    position: np.ndarray  # [m] robot frame


class CameraPoseEstimator:
    """Estimates camera poses in the robot frame from what the robot senses."""

    def __init__(self, cameras: dict[str, CameraSpec]) -> None:
        self.cameras = cameras
        self.kin = TorsoKinematics()
        self._camera_frames = {name: self.kin.frame_id(spec.frame) for name, spec in cameras.items()}
        self._soles = (self.kin.frame_id("l_sole"), self.kin.frame_id("r_sole"))
        self._feet_ground = np.zeros((2, 3))
        self._support = 0
        self.torso_rotation = np.eye(3)
        self.torso_position = np.zeros(3)

    def reset(self, reading: SensorReading) -> None:
        """Define the robot frame: torso above the origin, feet on the ground where they are now."""
        self._update_kinematics(reading)
        feet = np.array([self.torso_rotation @ self.kin.pose(f)[1] for f in self._soles])
        feet[:, 2] = 0.0  # the torso stands above the origin at the height its feet give
        self._feet_ground = feet
        self._support = 0 if reading.fsr[:4].sum() >= reading.fsr[4:].sum() else 1
        self.update(reading)

    def _update_kinematics(self, reading: SensorReading) -> None:
        self.kin.update(reading.position)
        roll, pitch = float(reading.angles[0]), float(reading.angles[1])
        self.torso_rotation = _rot_y(pitch) @ _rot_x(roll)

    def update(self, reading: SensorReading) -> None:
        """New torso pose estimate from one sensor reading."""
        self._update_kinematics(reading)
        loads = np.array((reading.fsr[:4].sum(), reading.fsr[4:].sum()))
        self.torso_position = self._torso_above(self._support)
        other = 1 - self._support
        if loads[other] > SUPPORT_SWITCH_SHARE * max(float(loads.sum()), 1e-9):  # the other foot takes over
            landed = self.torso_position + self.torso_rotation @ self.kin.pose(self._soles[other])[1]
            self._feet_ground[other] = (landed[0], landed[1], 0.0)
            self._support = other
            self.torso_position = self._torso_above(other)

    def _torso_above(self, foot: int) -> np.ndarray:
        """Torso position [m] (robot frame) from the kinematics of foot ``foot`` (0 left, 1 right) on the ground."""
        return self._feet_ground[foot] - self.torso_rotation @ self.kin.pose(self._soles[foot])[1]

    def camera_pose(self, camera: str) -> CameraPose:
        rot, pos = self.kin.pose(self._camera_frames[camera])
        return CameraPose(self.torso_rotation @ rot, self.torso_position + self.torso_rotation @ pos)


def expected_radius_px(spec: CameraSpec, pose: CameraPose, u: float, v: float) -> float | None:
    """Image radius [px] of a ball on the ground seen at pixel (u, v); ``None`` above the horizon.
    (Scalar arithmetic: it runs for every candidate of every frame.)"""
    f = spec.focal_px
    ry, rz = -(u - spec.width / 2) / f, -(v - spec.height / 2) / f  # ray (1, ry, rz) in the camera frame
    r20, r21, r22 = pose.rotation[2].tolist()
    dz = (r20 + r21 * ry + r22 * rz) / math.sqrt(1.0 + ry * ry + rz * rz)
    height = float(pose.position[2]) - nao.BALL_RADIUS
    if dz >= -1e-3 or height <= 0:
        return None
    return f * nao.BALL_RADIUS / max(height / -dz, nao.BALL_RADIUS * 1.01)


def ball_on_ground(det: Detection, spec: CameraSpec, pose: CameraPose) -> np.ndarray | None:
    """Ball centre (x, y) [m] in the robot frame from a detection; ``None`` if it cannot lie on the ground."""
    direction_cam, d_size = sphere_from_image(spec, det.u, det.v, det.radius, nao.BALL_RADIUS)
    d = pose.rotation @ direction_cam
    height = pose.position[2] - nao.BALL_RADIUS
    var_size = (d_size * RADIUS_STD_PX / max(det.radius, 1e-3)) ** 2
    if d[2] < -1e-3 and height > 0:
        d_ray = height / -d[2]
        var_ray = (d_ray * d_ray * ANGLE_STD / height) ** 2
        if (d_ray - d_size) ** 2 > 9.0 * (var_ray + var_size):
            distance = d_ray  # the apparent size is off (a line or an occluder on the outline): trust the ray
        else:
            distance = (d_ray / var_ray + d_size / var_size) / (1 / var_ray + 1 / var_size)
    else:
        distance = d_size
    p = pose.position + distance * d
    if not np.isfinite(p).all():
        return None
    return p[:2]
