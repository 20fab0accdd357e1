"""Balance controllers, both as a task for the WBOSC.

- ``CapturePointBalance`` (Pratt et al.): the instantaneous capture point ξ = c + ċ/ω of the linear inverted
  pendulum (ω = √(g/z_c)) is driven to a reference inside the support polygon by placing the desired CoP
  p* = ξ + (k_ξ/ω)(ξ − ξ_ref), clipped to the (shrunk) support polygon; the CoM then follows
  c̈ = ω²(c − p*) in x-y, with a PD on the CoM height.
- ``CentroidalMomentumBalance`` (Orin & Goswami): desired centroidal momentum rate — linear
  m·(kp(c_ref − c) − kd·ċ), angular −k_ang·k_G — through the centroidal momentum matrix (h = A_G v).

Both are momentum tasks (rows of A_G): the linear rows carry the balance law; of the angular momentum both
damp the yaw by default. Roll and pitch are left to the torso-upright task right below balance (the WBOSC kick's
default): damping them as well made the two tasks nearly dependent (the torso's rotation is most of the
centroidal angular momentum), and the torso then leaned 26–40° back in every kick with nothing to bring it
back. ``angular_axes`` and ``swing_free_axes`` (axes left free while the kick leg swings) choose otherwise:
(0, 1, 2) and (1,) are the earlier controller's.
"""

from __future__ import annotations

import math

import numpy as np

from nao_kick.controllers.tasks import MomentumTask, Task
from nao_kick.robot.dynamics import NaoDynamics

GRAVITY = 9.81


def capture_point(com: np.ndarray, com_velocity: np.ndarray) -> np.ndarray:
    """Instantaneous capture point (x, y) [m] of the LIPM at the CoM height."""
    omega = math.sqrt(GRAVITY / com[2])
    return com[:2] + com_velocity[:2] / omega


def clip_to_polygon(p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Clip a point to an axis-aligned support rectangle [lo, hi] (robot frame)."""
    return np.minimum(np.maximum(p, lo), hi)


class _MomentumBalance:
    """A balance law on the linear momentum rows of A_G, plus the angular momentum damped (−k·k_G) about
    ``angular_axes`` (0 roll, 1 pitch, 2 yaw) except the ``swing_free_axes`` while the kick leg swings."""

    def __init__(self, k_angular: float, angular_axes: tuple[int, ...], swing_free_axes: tuple[int, ...]) -> None:
        if not set(angular_axes) <= {0, 1, 2} or not set(swing_free_axes) <= {0, 1, 2}:
            raise ValueError("angular_axes and swing_free_axes must be among 0, 1, 2, "
                             f"got {angular_axes}, {swing_free_axes}")
        self.k_angular = k_angular
        # the damped angular rows of the centroidal momentum, standing (False) and while the leg swings (True)
        self.angular_rows = {False: [3 + a for a in sorted(set(angular_axes))],
                              True: [3 + a for a in sorted(set(angular_axes) - set(swing_free_axes))]}
        self._tasks = {swinging: MomentumTask("balance", rows=(0, 1, 2, *rows))
                       for swinging, rows in self.angular_rows.items()}

    def _linear_rate(self, dyn: NaoDynamics, reference_xy: np.ndarray, com_height: float,
                     polygon: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        """Desired linear momentum rate m·c̈* [N]."""
        raise NotImplementedError

    def update(self, dyn: NaoDynamics, reference_xy: np.ndarray, com_height: float,
               polygon: tuple[np.ndarray, np.ndarray], swinging: bool = False) -> Task:
        task = self._tasks[swinging]
        task.acceleration_ref = np.concatenate((self._linear_rate(dyn, reference_xy, com_height, polygon),
                                                -self.k_angular * dyn.hg[self.angular_rows[swinging]]))
        return task


class CapturePointBalance(_MomentumBalance):
    """The CoM law of the capture point; like ``CentroidalMomentumBalance`` it also damps the angular
    momentum, so the two differ in the linear balance law only."""

    name = "capture_point"

    def __init__(self, k_xi: float = 24.0, kp_z: float = 100.0, kd_z: float = 20.0, k_angular: float = 2.0,
                 angular_axes: tuple[int, ...] = (2,), swing_free_axes: tuple[int, ...] = ()) -> None:
        super().__init__(k_angular, angular_axes, swing_free_axes)
        self.k_xi = k_xi
        self.kp_z, self.kd_z = kp_z, kd_z

    def _linear_rate(self, dyn: NaoDynamics, reference_xy: np.ndarray, com_height: float,
                     polygon: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        c, cd = dyn.com, dyn.com_velocity
        omega = math.sqrt(GRAVITY / max(c[2], 0.05))
        xi = c[:2] + cd[:2] / omega
        self.cop = clip_to_polygon(xi + (self.k_xi / omega) * (xi - reference_xy), *polygon)
        acc = np.empty(3)
        acc[:2] = omega**2 * (c[:2] - self.cop)
        acc[2] = self.kp_z * (com_height - c[2]) - self.kd_z * cd[2]
        return dyn.mass * acc


class CentroidalMomentumBalance(_MomentumBalance):
    """Linear momentum m·(kp(c_ref − c) − kd·ċ); the angular momentum about ``angular_axes`` (0 x roll, 1 y pitch,
    2 z yaw; yaw by default) is damped with ``k_angular``, except about ``swing_free_axes`` while the kick leg
    swings."""

    name = "centroidal_momentum"

    def __init__(self, kp: float = 60.0, kd: float = 15.0, k_angular: float = 2.0,
                 angular_axes: tuple[int, ...] = (2,), swing_free_axes: tuple[int, ...] = ()) -> None:
        super().__init__(k_angular, angular_axes, swing_free_axes)
        self.kp, self.kd = kp, kd

    def _linear_rate(self, dyn: NaoDynamics, reference_xy: np.ndarray, com_height: float,
                     polygon: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        ref = np.array((*clip_to_polygon(reference_xy, *polygon), com_height))
        return dyn.mass * (self.kp * (ref - dyn.com) - self.kd * dyn.com_velocity)


BALANCE_CONTROLLERS = {"cp": CapturePointBalance, "cmm": CentroidalMomentumBalance}
