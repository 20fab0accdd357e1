"""The robot's state estimate from what it senses: the one estimator the controllers and the camera pose
(vision) use.

- foot contact: each foot is down or up by its FSR load [kg] (``ContactEstimator``: touch-down above
  ``TOUCHDOWN_KG``, lift-off below ``LIFTOFF_KG``); the support foot is the one that carries the robot: it
  hands over to the other foot when that one carries ``SUPPORT_SHARE`` of the load;
- joint angles: encoder readings (RHipYawPitch = LHipYawPitch);
- joint velocities: differences of encoder readings, low-pass filtered (there is no velocity sensor);
- torso roll/pitch: the IMU ``Angles``; torso yaw and position: kinematics from the support foot, assumed
  flat and not slipping since it took over the support (it is put on the ground, flat, where the kinematics
  puts it then);
- torso angular velocity: the gyroscope; linear velocity: whatever keeps the support foot still.

Frame: the robot frame of the episode (torso ground projection and heading at reset, x forward).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from nao_kick.robot.dynamics import NaoDynamics

VELOCITY_FILTER = 0.5  # first-order low-pass weight of the newest encoder difference
TOUCHDOWN_KG = 0.4  # [kg] a foot whose FSRs read more than this is down (5 σ of the nominal FSR noise of 4 sensors)
LIFTOFF_KG = 0.15  # [kg] a down foot whose FSRs read less than this is up
SUPPORT_SHARE = 0.6  # the other foot takes over the support when it carries this share of the FSR load


def foot_loads(fsr: np.ndarray) -> tuple[float, float]:
    """The left and right feet's FSR loads [kg] (LoLA FSR order: 4 left, then 4 right)."""
    return float(fsr[0] + fsr[1] + fsr[2] + fsr[3]), float(fsr[4] + fsr[5] + fsr[6] + fsr[7])


class ContactEstimator:
    """Which feet are down and which one supports the robot, from the FSRs (hysteresis on both)."""

    def __init__(self) -> None:
        self.down = [True, True]
        self.support = 0

    def reset(self, fsr: np.ndarray) -> None:
        left, right = foot_loads(fsr)
        self.down = [left > TOUCHDOWN_KG, right > TOUCHDOWN_KG]
        self.support = 0 if left >= right else 1

    def update(self, fsr: np.ndarray) -> int:
        """New contact states from one FSR reading; returns the support foot (0 left, 1 right)."""
        loads = foot_loads(fsr)
        for k in (0, 1):
            self.down[k] = loads[k] > (LIFTOFF_KG if self.down[k] else TOUCHDOWN_KG)
        other = 1 - self.support
        if loads[other] > SUPPORT_SHARE * (loads[0] + loads[1]) and self.down[other]:
            self.support = other
        return self.support


def _rot_xyz(roll: float, pitch: float, yaw: float) -> np.ndarray:
    return pin.rpy.rpyToMatrix(roll, pitch, yaw)


class StateEstimator:
    def __init__(self, dyn: NaoDynamics, control_dt: float) -> None:
        self.dyn, self.dt = dyn, control_dt
        self.soles = (dyn.frame_id("l_sole"), dyn.frame_id("r_sole"))
        self.q = pin.neutral(dyn.model)
        self.v = np.zeros(dyn.nv)
        self.support = 0
        self.contacts = ContactEstimator()
        self._feet = [pin.SE3.Identity(), pin.SE3.Identity()]
        self._kin_data = dyn.model.createData()
        self._pose_data, self._posed = dyn.model.createData(), None  # frame_pose's kinematics and its q

    def _joint_config(self, encoders: np.ndarray, rotation: np.ndarray) -> np.ndarray:
        return self.dyn.configuration(np.zeros(3), rotation, encoders)

    def reset(self, encoders: np.ndarray, angles: np.ndarray, fsr: np.ndarray) -> None:
        """Robot frame defined now: torso above the origin, feet flat where kinematics puts them; the support
        foot the more loaded one."""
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
        self.contacts.reset(fsr)
        self.support = self.contacts.support

    def set_support(self, foot: int) -> None:
        """The foot that carries the robot (0 left, 1 right); its current pose becomes its ground pose."""
        if foot != self.support:
            self._put_down(foot)
            self.support = foot
        self.contacts.support = foot  # (a support set from outside holds until the FSRs hand it over)

    @property
    def down(self) -> list[bool]:
        """Whether each foot (left, right) is down."""
        return list(self.contacts.down)

    def ground_pose(self, foot: int) -> pin.SE3:
        """Where foot ``foot`` stands on the ground (flat: its yaw only), as it was when it last touched down
        or took over the support."""
        return self._feet[foot]

    def _put_down(self, foot: int) -> None:
        """Foot ``foot`` on the ground, flat, where the last estimate (the previous reading's) has it."""
        pin.framesForwardKinematics(self.dyn.model, self._kin_data, self.q)
        placement = self._kin_data.oMf[self.soles[foot]]
        yaw = math.atan2(placement.rotation[1, 0], placement.rotation[0, 0])
        pos = placement.translation.copy()
        pos[2] = 0.0
        self._feet[foot] = pin.SE3(_rot_xyz(0.0, 0.0, yaw), pos)

    def update_pose(self, encoders: np.ndarray, angles: np.ndarray, fsr: np.ndarray) -> np.ndarray:
        """New configuration q (torso pose in the robot frame and joint angles) from one reading: the feet's
        contacts and the support foot from the FSRs first, then the kinematics from the support foot."""
        was_down = list(self.contacts.down)
        support = self.contacts.update(fsr)
        for k in (0, 1):  # a foot that touched down stands where it is (as of the last estimate)
            if self.contacts.down[k] and not was_down[k] and k != self.support:
                self._put_down(k)
        self.set_support(support)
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
        self.q = q
        return q

    def update(self, encoders: np.ndarray, gyro: np.ndarray, angles: np.ndarray, fsr: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
        """New (q, v) estimate from one reading of every control cycle (``update_pose``, then the velocities)."""
        dyn = self.dyn
        q = self.update_pose(encoders, angles, fsr)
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
        self.v = v
        return q, v

    def frame_pose(self, frame_id: int) -> pin.SE3:
        """A frame's pose in the robot frame at the last estimate (``update`` or ``update_pose``)."""
        if self._posed is not self.q:  # one kinematics pass per estimate, on data of its own
            pin.framesForwardKinematics(self.dyn.model, self._pose_data, self.q)
            self._posed = self.q
        return self._pose_data.oMf[frame_id]
