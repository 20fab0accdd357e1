"""From a ball in an image to a ball on the ground, through the camera pose the robot *estimates*.

The robot frame is the episode's frame (torso ground projection at reset, x forward). The torso pose is the
robot's state estimate (``nao_kick.robot.estimation``, the one the controllers use): roll/pitch from the IMU's
``Angles``, yaw and position from the kinematics of the support foot, which the FSRs choose and which is
assumed not to slip while it supports. Camera poses follow from the head-chain kinematics of the encoder
readings.

A ball's distance is measured twice: where the ray through the ball centre meets the plane of ball centres
(z = radius), and from the ball's apparent size; the two are fused by their variances (the ray is precise
near the robot, the size far away) unless they disagree by more than 3σ, when the ray alone is used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nao_kick.env.sensors.sensors import SensorReading
from nao_kick.env.vision.camera import CameraSpec, sphere_from_image
from nao_kick.env.vision.detector import Detection
from nao_kick.robot import nao_v5 as nao
from nao_kick.robot.dynamics import NaoDynamics
from nao_kick.robot.estimation import StateEstimator

ANGLE_STD = 0.01  # [rad] assumed uncertainty of the camera's depression angle (IMU + encoders)
RADIUS_STD_PX = 0.5  # [px] assumed uncertainty of the fitted radius


@dataclass
class CameraPose:
    rotation: np.ndarray  # robot frame from NAO camera frame
    position: np.ndarray  # [m] robot frame


class CameraPoseEstimator:
    """Camera poses in the robot frame from what the robot senses: the robot's own state estimator
    (``nao_kick.robot.estimation.StateEstimator``, the controllers' one: the support foot and its ground pose
    from the FSRs) and the head chain's kinematics from the encoders."""

    def __init__(self, cameras: dict[str, CameraSpec], control_dt: float = 0.01) -> None:
        self.cameras = cameras
        self.estimator = StateEstimator(NaoDynamics(), control_dt)
        self._camera_frames = {name: self.estimator.dyn.frame_id(spec.frame) for name, spec in cameras.items()}

    def reset(self, reading: SensorReading) -> None:
        """Define the robot frame: torso above the origin, feet on the ground where they are now."""
        self.estimator.reset(reading.position, reading.angles, reading.fsr)
        self.update(reading)

    def update(self, reading: SensorReading) -> None:
        """New pose estimate from one sensor reading (at the camera's frames; velocities are not needed)."""
        self.estimator.update_pose(reading.position, reading.angles, reading.fsr)

    def camera_pose(self, camera: str) -> CameraPose:
        pose = self.estimator.frame_pose(self._camera_frames[camera])
        return CameraPose(pose.rotation.copy(), pose.translation.copy())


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
