"""Kick planning: which foot, the phases, and a smooth kick-foot trajectory that sends the ball where asked.

Phases (durations [s] in ``KickTiming``): shift the weight onto the support foot (double support), lift and
retract the kick foot, swing through the ball, wrap up (decelerate), return the foot and put it down,
shift back to double support.

The trajectory is piecewise cubic Hermite through key poses (continuous position and velocity). At contact
the front face of the kick foot meets the ball on the side opposite the target, moving along the target
direction with the speed that carries the ball the commanded distance under the rolling model
(v_ball = √(2·a·d), v_foot = v_ball / ``transfer``). The plan is remade when the ball estimate moves before
the swing starts. Contact points the leg cannot reach are pulled back into reach (``reachable`` says so).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nao_kick_env.ball import speed_for_distance
from nao_kick_env.robot import nao_v5 as nao

LEG_REACH = 0.195  # [m] hip-to-ankle distance the leg can reach (thigh + tibia = 0.2029, minus margin)
TOE_X = 0.105  # [m] front face of the upper foot box, sole frame
FACE_Y = nao.SOLE_CENTER_Y_OUTBOARD  # [m] the upper box is centred this far outboard
CONTACT_HEIGHT = 0.022  # [m] sole height at contact: the front face (sole + 0.02…0.06 m) spans the ball centre
REPLAN_DISTANCE = 0.02  # [m] ball estimate change that triggers a new plan before the swing


@dataclass(frozen=True)
class KickTiming:
    shift: float = 0.8
    lift: float = 0.35
    swing: float = 0.35
    wrap: float = 0.2
    recover: float = 0.4
    place: float = 0.3
    unshift: float = 0.6


@dataclass
class HermiteSegment:
    t0: float
    t1: float
    p0: np.ndarray
    p1: np.ndarray
    v0: np.ndarray
    v1: np.ndarray

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        h = self.t1 - self.t0
        s = min(max((t - self.t0) / h, 0.0), 1.0)
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        d00, d10, d01, d11 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
        a00, a10, a01, a11 = 12 * s - 6, 6 * s - 4, -12 * s + 6, 6 * s - 2
        p = h00 * self.p0 + h10 * h * self.v0 + h01 * self.p1 + h11 * h * self.v1
        v = (d00 * self.p0 + d10 * h * self.v0 + d01 * self.p1 + d11 * h * self.v1) / h
        a = (a00 * self.p0 + a10 * h * self.v0 + a01 * self.p1 + a11 * h * self.v1) / (h * h)
        return p, v, a


def _smoothstep(s: float) -> float:
    s = min(max(s, 0.0), 1.0)
    return s * s * (3 - 2 * s)


class KickPlan:
    """A kick in the robot frame: ``foot_reference(t)`` gives the kick sole's position/velocity/acceleration
    and yaw; ``phase(t)`` names the phase; ``single_support(t)`` says whether the kick foot is off the ground."""

    def __init__(self, foot: str, sole_start: np.ndarray, ball_xy: np.ndarray, direction: float, distance: float,
                 hip: np.ndarray, timing: KickTiming, transfer: float) -> None:
        self.foot, self.timing, self.transfer = foot, timing, transfer
        self.sole_start = sole_start.copy()
        self.direction, self.distance = direction, distance
        self.ball_xy = ball_xy.copy()
        T = timing
        self.t_lift = T.shift
        self.t_retracted = self.t_lift + T.lift
        self.t_contact = self.t_retracted + T.swing
        self.t_wrapped = self.t_contact + T.wrap
        self.t_recovered = self.t_wrapped + T.recover
        self.t_placed = self.t_recovered + T.place
        self.t_done = self.t_placed + T.unshift
        d = np.array((math.cos(direction), math.sin(direction)))
        side = 1.0 if foot == "left" else -1.0
        lateral = np.array((-d[1], d[0])) * side * FACE_Y  # the face centre is outboard of the sole frame
        contact = ball_xy - nao.BALL_RADIUS * d - TOE_X * d - lateral
        # reachability: the ankle above the contact point must be within leg reach of the hip
        ankle_height = CONTACT_HEIGHT + nao.FOOT_HEIGHT
        horizontal = contact - hip[:2]
        max_horizontal = math.sqrt(max(LEG_REACH**2 - (hip[2] - ankle_height) ** 2, 0.0))
        self.reachable = bool(np.hypot(*horizontal) <= max_horizontal)
        if not self.reachable:
            contact = hip[:2] + horizontal * (max_horizontal / np.hypot(*horizontal))
        self.contact = contact
        self.foot_speed = speed_for_distance(distance) / transfer
        start = sole_start
        retract = np.array((*(start[:2] - 0.06 * d), 0.045))
        contact3 = np.array((*contact, CONTACT_HEIGHT))
        through = np.array((*(contact + 0.05 * d), CONTACT_HEIGHT + 0.02))
        above = np.array((start[0], start[1], 0.03))
        down = start.copy()
        zero = np.zeros(3)
        v_hit = np.array((*(self.foot_speed * d), 0.0))
        self.segments = [
            HermiteSegment(self.t_lift, self.t_retracted, start, retract, zero, zero),
            HermiteSegment(self.t_retracted, self.t_contact, retract, contact3, zero, v_hit),
            HermiteSegment(self.t_contact, self.t_wrapped, contact3, through, v_hit, zero),
            HermiteSegment(self.t_wrapped, self.t_recovered, through, above, zero, zero),
            HermiteSegment(self.t_recovered, self.t_placed, above, down, zero, zero),
        ]

    def phase(self, t: float) -> str:
        for name, end in (("shift", self.t_lift), ("lift", self.t_retracted), ("swing", self.t_contact),
                          ("wrap", self.t_wrapped), ("recover", self.t_recovered), ("place", self.t_placed),
                          ("unshift", self.t_done)):
            if t < end:
                return name
        return "done"

    def single_support(self, t: float) -> bool:
        return self.t_lift <= t < self.t_placed

    def foot_reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
        """Kick sole position, velocity, acceleration (robot frame) and yaw [rad], yaw rate [rad/s]."""
        if t < self.t_lift or t >= self.t_placed:
            z = np.zeros(3)
            return self.sole_start.copy(), z, z, 0.0, 0.0
        for seg in self.segments:
            if t < seg.t1:
                p, v, a = seg.evaluate(t)
                break
        # yaw: turn to the kick direction while lifting, hold to the wrap-up, turn back while recovering
        if t < self.t_retracted:
            s, rate_scale = (t - self.t_lift) / (self.t_retracted - self.t_lift), self.t_retracted - self.t_lift
            yaw, sgn = self.direction * _smoothstep(s), 1.0
        elif t < self.t_wrapped:
            return p, v, a, self.direction, 0.0
        else:
            rate_scale = self.t_recovered - self.t_wrapped
            s = (t - self.t_wrapped) / rate_scale
            yaw, sgn = self.direction * (1 - _smoothstep(s)), -1.0
        s = min(max(s, 0.0), 1.0)
        yaw_rate = sgn * self.direction * 6 * s * (1 - s) / rate_scale
        return p, v, a, yaw, yaw_rate

    def support_weight(self, t: float) -> float:
        """0 between the feet … 1 on the support foot."""
        if t < self.t_lift:
            return _smoothstep(t / self.timing.shift)
        if t < self.t_placed:
            return 1.0
        return 1.0 - _smoothstep((t - self.t_placed) / self.timing.unshift)

    def com_reference(self, t: float, support_xy: np.ndarray, middle_xy: np.ndarray) -> np.ndarray:
        """CoM ground reference: from between the feet onto the support foot and back."""
        return middle_xy + self.support_weight(t) * (support_xy - middle_xy)


def choose_foot(ball_xy: np.ndarray) -> str:
    """The foot on the ball's side kicks."""
    return "left" if ball_xy[1] >= 0.0 else "right"
