"""The robot's state estimate from what it senses (never MuJoCo's true state unless ``oracle_state``).

- joint angles: encoder readings (RHipYawPitch = LHipYawPitch);
- joint velocities: differences of encoder readings, low-pass filtered (there is no velocity sensor);
- torso roll/pitch: the IMU ``Angles``; torso yaw and position: kinematics from the support foot (the foot
  with more FSR load), assumed flat and not slipping since it was last put down;
- torso angular velocity: the gyroscope; linear velocity: whatever keeps the support foot still.

Frame: the robot frame of the episode (torso ground projection and heading at reset, x forward).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from controllers.dynamics import NaoDynamics

VELOCITY_FILTER = 0.5  # first-order low-pass weight of the newest encoder difference


def _rot_xyz(roll: float, pitch: float, yaw: float) -> np.ndarray:
    return pin.rpy.rpyToMatrix(roll, pitch, yaw)


class StateEstimator:
    def __init__(self, dyn: NaoDynamics, control_dt: float) -> None:
        self.dyn, self.dt = dyn, control_dt
        self.soles = (dyn.frame_id("l_sole"), dyn.frame_id("r_sole"))
        self.q = pin.neutral(dyn.model)
        self.v = np.zeros(dyn.nv)
        self.support = 0
        self._feet = [pin.SE3.Identity(), pin.SE3.Identity()]
        self._kin_data = dyn.model.createData()

    def _joint_config(self, encoders: np.ndarray, rotation: np.ndarray) -> np.ndarray:
        return self.dyn.configuration(np.zeros(3), rotation, encoders)

    def reset(self, encoders: np.ndarray, angles: np.ndarray) -> None:
        """Robot frame defined now: torso above the origin, feet flat where kinematics puts them."""
        rot = _rot_xyz(float(angles[0]), float(angles[1]), 0.0)
        q = self._joint_config(encoders, rot)
        pin.framesForwardKinematics(self.dyn.model, self._kin_data, q)
        heights = [self._kin_data.oMf[f].translation[2] for f in self.soles]
        for k, f in enumerate(self.soles):
            placement = self._kin_data.oMf[f]
            yaw = math.atan2(placement.rotation[1, 0], placement.rotation[0, 0])
            pos = placement.translation.copy()
            pos[2] -= min(heights)
            self._feet[k] = pin.SE3(_rot_xyz(0.0, 0.0, yaw), pos)
        q[2] = -min(heights)
        self.q, self.v = q, np.zeros(self.dyn.nv)
        self._last_encoders = encoders.copy()

    def set_support(self, foot: int) -> None:
        """The foot that carries the robot (0 left, 1 right); its current pose becomes its ground pose."""
        if foot != self.support:
            pin.framesForwardKinematics(self.dyn.model, self._kin_data, self.q)
            placement = self._kin_data.oMf[self.soles[foot]]
            yaw = math.atan2(placement.rotation[1, 0], placement.rotation[0, 0])
            pos = placement.translation.copy()
            pos[2] = 0.0
            self._feet[foot] = pin.SE3(_rot_xyz(0.0, 0.0, yaw), pos)
            self.support = foot

    def update(self, encoders: np.ndarray, gyro: np.ndarray, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """New (q, v) estimate from one sensor reading."""
        dyn = self.dyn
        # torso orientation: roll/pitch from the IMU, yaw from the support foot
        rot_rp = _rot_xyz(float(angles[0]), float(angles[1]), 0.0)
        q = self._joint_config(encoders, rot_rp)
        pin.framesForwardKinematics(dyn.model, self._kin_data, q)
        foot_now = self._kin_data.oMf[self.soles[self.support]]
        foot_ground = self._feet[self.support]
        yaw_err = math.atan2(foot_now.rotation[1, 0], foot_now.rotation[0, 0]) - math.atan2(
            foot_ground.rotation[1, 0], foot_ground.rotation[0, 0])
        rot = _rot_xyz(0.0, 0.0, -yaw_err) @ rot_rp
        q[3:7] = pin.Quaternion(rot).coeffs()
        pin.framesForwardKinematics(dyn.model, self._kin_data, q)
        q[:3] = foot_ground.translation - self._kin_data.oMf[self.soles[self.support]].translation
        # velocities
        v = np.zeros(dyn.nv)
        raw = (encoders - self._last_encoders) / self.dt
        self._last_encoders = encoders.copy()
        joint_v = VELOCITY_FILTER * raw + (1 - VELOCITY_FILTER) * self.v[dyn.lola_v]
        v[dyn.lola_v] = joint_v
        for _, v_child, _, v_parent in dyn.coupled:
            v[v_child] = v[v_parent]
        v[3:6] = gyro
        # linear base velocity keeping the support foot still: J_lin[:, :3] v_lin = −J_lin[:, 3:] v_rest
        pin.computeJointJacobians(dyn.model, self._kin_data, q)
        J = pin.getFrameJacobian(dyn.model, self._kin_data, self.soles[self.support], pin.LOCAL_WORLD_ALIGNED)[:3]
        v[:3] = np.linalg.solve(J[:, :3], -(J[:, 3:] @ v[3:]))
        self.q, self.v = q, v
        return q, v
