"""Operational tasks for the WBOSC, in the shape of mink/pink: a task computes its error, its Jacobian and its
drift (J̇v), and carries its gains; the solver turns its desired acceleration into torques.

desired acceleration ẍ* = a_ref + kp·e + kd·(v_ref − J v)   [task units / s²]
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
import pinocchio as pin

from nao_kick.robot.dynamics import NaoDynamics


class TaskError(ValueError):
    """A task was configured with invalid values."""


class Task(ABC):
    """One level of the hierarchy. ``kp`` [1/s²], ``kd`` [1/s] act on the task error and its rate."""

    def __init__(self, name: str, dim: int, kp: float, kd: float) -> None:
        if kp < 0 or kd < 0:
            raise TaskError(f"task {name!r}: gains must be ≥ 0, got kp={kp}, kd={kd}")
        self.name, self.dim, self.kp, self.kd = name, dim, float(kp), float(kd)
        self.velocity_ref = np.zeros(dim)
        self.acceleration_ref = np.zeros(dim)

    @abstractmethod
    def compute_error(self, dyn: NaoDynamics) -> np.ndarray:
        """Reference minus current, task coordinates."""

    @abstractmethod
    def compute_jacobian(self, dyn: NaoDynamics) -> np.ndarray:
        """dim × nv Jacobian of the task coordinates."""

    @abstractmethod
    def compute_drift(self, dyn: NaoDynamics) -> np.ndarray:
        """J̇v: the task acceleration at q̈ = 0."""

    def desired_acceleration(self, dyn: NaoDynamics, jacobian: np.ndarray) -> np.ndarray:
        return (self.acceleration_ref + self.kp * self.compute_error(dyn)
                + self.kd * (self.velocity_ref - jacobian @ dyn.v))


class FrameTask(Task):
    """6-D pose of a frame (position [m], orientation as a rotation vector [rad]; world axes)."""

    def __init__(self, name: str, frame: str, dyn: NaoDynamics, kp: float = 400.0, kd: float = 40.0) -> None:
        super().__init__(name, 6, kp, kd)
        self.frame_id = dyn.frame_id(frame)
        self.target = pin.SE3.Identity()

    def set_target(self, position: np.ndarray, rotation: np.ndarray, velocity: np.ndarray | None = None,
                   acceleration: np.ndarray | None = None) -> None:
        self.target = pin.SE3(rotation, position)
        self.velocity_ref = np.zeros(6) if velocity is None else np.asarray(velocity, float)
        self.acceleration_ref = np.zeros(6) if acceleration is None else np.asarray(acceleration, float)

    def compute_error(self, dyn: NaoDynamics) -> np.ndarray:
        current = dyn.frame_pose(self.frame_id)
        return np.concatenate((self.target.translation - current.translation,
                               pin.log3(self.target.rotation @ current.rotation.T)))

    def compute_jacobian(self, dyn: NaoDynamics) -> np.ndarray:
        return dyn.frame_jacobian(self.frame_id)

    def compute_drift(self, dyn: NaoDynamics) -> np.ndarray:
        return dyn.frame_drift(self.frame_id)


class OrientationTask(Task):
    """Orientation of a frame (rotation vector [rad], world axes), all three axes or a subset (``axes``: 0 roll
    about x, 1 pitch about y, 2 yaw about z), e.g. the torso kept upright in roll and pitch."""

    def __init__(self, name: str, frame: str, dyn: NaoDynamics, kp: float = 200.0, kd: float = 30.0,
                 axes: tuple[int, ...] = (0, 1, 2)) -> None:
        if not axes or not set(axes) <= {0, 1, 2} or len(set(axes)) != len(axes):
            raise TaskError(f"task {name!r}: axes must be distinct values among 0, 1, 2, got {axes}")
        super().__init__(name, len(axes), kp, kd)
        self.frame_id = dyn.frame_id(frame)
        self.axes = list(axes)
        self.rows = [3 + a for a in axes]  # of the frame's 6-D Jacobian and drift
        self.target = np.eye(3)

    def compute_error(self, dyn: NaoDynamics) -> np.ndarray:
        return pin.log3(self.target @ dyn.frame_pose(self.frame_id).rotation.T)[self.axes]

    def compute_jacobian(self, dyn: NaoDynamics) -> np.ndarray:
        return dyn.frame_jacobian(self.frame_id)[self.rows]

    def compute_drift(self, dyn: NaoDynamics) -> np.ndarray:
        return dyn.frame_drift(self.frame_id)[self.rows]


class ComTask(Task):
    """Centre of mass position [m] (world), all three axes or a subset (``axes``)."""

    def __init__(self, name: str = "com", axes: tuple[int, ...] = (0, 1, 2), kp: float = 100.0,
                 kd: float = 20.0) -> None:
        super().__init__(name, len(axes), kp, kd)
        self.axes = list(axes)
        self.target = np.zeros(len(axes))

    def compute_error(self, dyn: NaoDynamics) -> np.ndarray:
        return self.target - dyn.com[self.axes]

    def compute_jacobian(self, dyn: NaoDynamics) -> np.ndarray:
        return dyn.Jcom[self.axes]

    def compute_drift(self, dyn: NaoDynamics) -> np.ndarray:
        return dyn.com_drift[self.axes]


class MomentumTask(Task):
    """Centroidal momentum rate (linear [N], angular [N·m]) via the centroidal momentum matrix A_G (h = A_G v);
    ``rows`` selects components (0–2 linear, 3–5 angular).

    The balance controller sets the desired rate directly (``acceleration_ref``); kp acts on nothing, kd
    damps the momentum toward ``velocity_ref`` (the momentum reference)."""

    def __init__(self, name: str = "momentum", kd: float = 0.0, rows: tuple[int, ...] = tuple(range(6))) -> None:
        super().__init__(name, len(rows), 0.0, kd)
        self.rows = list(rows)

    def compute_error(self, dyn: NaoDynamics) -> np.ndarray:
        return np.zeros(self.dim)

    def compute_jacobian(self, dyn: NaoDynamics) -> np.ndarray:
        return dyn.Ag[self.rows]

    def compute_drift(self, dyn: NaoDynamics) -> np.ndarray:
        return dyn.hg_drift[self.rows]


class PostureTask(Task):
    """The 25 actuated joints (LoLA order) toward a reference posture [rad]."""

    def __init__(self, dyn: NaoDynamics, kp: float = 100.0, kd: float = 20.0) -> None:
        super().__init__("posture", dyn.U.shape[0], kp, kd)
        self._jacobian = dyn.U
        self._lola_q = dyn.lola_q
        self.target = dyn.q[dyn.lola_q].copy()

    def compute_error(self, dyn: NaoDynamics) -> np.ndarray:
        return self.target - dyn.q[self._lola_q]

    def compute_jacobian(self, dyn: NaoDynamics) -> np.ndarray:
        return self._jacobian

    def compute_drift(self, dyn: NaoDynamics) -> np.ndarray:
        return np.zeros(self.dim)
