"""Balance controllers, both as a task for the WBOSC.

- ``CapturePointBalance`` (Pratt et al.): the instantaneous capture point ξ = c + ċ/ω of the linear inverted
  pendulum (ω = √(g/z_c)) is driven to a reference inside the support polygon by placing the desired CoP
  p* = ξ + (k_ξ/ω)(ξ − ξ_ref), clipped to the (shrunk) support polygon; the CoM then follows
  c̈ = ω²(c − p*) in x-y, with a PD on the CoM height.
- ``CentroidalMomentumBalance`` (Orin & Goswami): desired centroidal momentum rate — linear
  m·(kp(c_ref − c) − kd·ċ), angular −k_ang·k_G — through the centroidal momentum matrix (h = A_G v).
"""

from __future__ import annotations

import math

import numpy as np

from controllers.dynamics import NaoDynamics
from controllers.tasks import ComTask, MomentumTask, Task

GRAVITY = 9.81


def capture_point(com: np.ndarray, com_velocity: np.ndarray) -> np.ndarray:
    """Instantaneous capture point (x, y) [m] of the LIPM at the CoM height."""
    omega = math.sqrt(GRAVITY / com[2])
    return com[:2] + com_velocity[:2] / omega


def clip_to_polygon(p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Clip a point to an axis-aligned support rectangle [lo, hi] (robot frame)."""
    return np.minimum(np.maximum(p, lo), hi)


class CapturePointBalance:
    name = "capture_point"

    def __init__(self, k_xi: float = 3.0, kp_z: float = 100.0, kd_z: float = 20.0) -> None:
        self.k_xi = k_xi
        self.task = ComTask("balance", axes=(0, 1, 2), kp=0.0, kd=0.0)
        self.kp_z, self.kd_z = kp_z, kd_z

    def update(self, dyn: NaoDynamics, reference_xy: np.ndarray, com_height: float,
               polygon: tuple[np.ndarray, np.ndarray]) -> Task:
        c, cd = dyn.com, dyn.com_velocity
        omega = math.sqrt(GRAVITY / max(c[2], 0.05))
        xi = c[:2] + cd[:2] / omega
        cop = clip_to_polygon(xi + (self.k_xi / omega) * (xi - reference_xy), *polygon)
        acc = np.empty(3)
        acc[:2] = omega**2 * (c[:2] - cop)
        acc[2] = self.kp_z * (com_height - c[2]) - self.kd_z * cd[2]
        self.task.target = c.copy()
        self.task.velocity_ref = dyn.Jcom @ dyn.v  # kd = 0: no damping term; the acceleration is all
        self.task.acceleration_ref = acc
        self.cop = cop
        return self.task


class CentroidalMomentumBalance:
    """``k_angular=None`` regulates the linear momentum only: a kicking leg's swing then need not be matched
    by a counter-rotating torso (which a strict angular-momentum task forces), and a torso-upright task below
    balance keeps the body straight."""

    name = "centroidal_momentum"

    def __init__(self, kp: float = 60.0, kd: float = 15.0, k_angular: float | None = 2.0) -> None:
        self.kp, self.kd, self.k_angular = kp, kd, k_angular
        self.task = MomentumTask("balance", rows=(0, 1, 2) if k_angular is None else tuple(range(6)))

    def update(self, dyn: NaoDynamics, reference_xy: np.ndarray, com_height: float,
               polygon: tuple[np.ndarray, np.ndarray]) -> Task:
        c, cd = dyn.com, dyn.com_velocity
        ref = np.array((*clip_to_polygon(reference_xy, *polygon), com_height))
        linear = dyn.mass * (self.kp * (ref - c) - self.kd * cd)
        if self.k_angular is None:
            self.task.acceleration_ref = linear
        else:
            self.task.acceleration_ref = np.concatenate((linear, -self.k_angular * dyn.hg[3:]))
        return self.task


BALANCE_CONTROLLERS = {"cp": CapturePointBalance, "cmm": CentroidalMomentumBalance}
