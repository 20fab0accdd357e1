"""A step of the support foot before a kick: the robot stands where the kick fits.

From where the robot stands some kicks are cramped or weak: a ball far ahead, or an angled kick that needs
the kick foot near the support foot, is met at the end of the leg's reach, too slowly. Moving the support
foot first (weight onto the kick foot, lift, put down displaced — forward, as the WBOSC kick uses it) brings
the ball into the strong part of the leg's range, the way a walking robot places its support foot before it
kicks.

Phases (durations [s] in ``StepTiming``): ``step_shift`` (the weight onto the kick foot, double support),
``step`` (the support foot in the air, a smooth arc of continuous velocity to its new place); then the kick
plan starts with its weight shift onto the displaced foot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nao_kick.controllers.kick_planner import (
    PRESS_DEPTH,
    HermiteSegment,
    footprint_separation,
    smoothstep,
    sole_footprint,
)
from nao_kick.robot import nao_v5 as nao

STEP_HEIGHT = 0.02  # [m] sole height at the top of the step
BALL_GAP = 0.01  # [m] the least gap between the stepping sole and the ball


@dataclass(frozen=True)
class StepTiming:
    shift: float = 0.5
    lift: float = 0.2
    place: float = 0.25
    settle: float = 0.15  # the landed foot pressed down flat under its task, before it takes weight


class SupportStep:
    """The support foot ``foot`` moves by ``displacement`` (robot frame, xy [m]) from its sole position
    ``start`` (xyz [m]) while the robot stands on the other foot. Times [s] from the kick command; the step
    starts (its weight shift) at ``t_start``."""

    def __init__(self, foot: str, start: np.ndarray, displacement: np.ndarray, timing: StepTiming,
                 t_start: float = 0.0) -> None:
        if foot not in ("left", "right"):
            raise ValueError(f"foot must be 'left' or 'right', got {foot!r}")
        self.foot, self.timing = foot, timing
        self.start = np.asarray(start, dtype=float).copy()
        self.displacement = np.asarray(displacement, dtype=float).copy()
        self.end = self.start + np.array((*self.displacement, 0.0))  # where the sole stands afterwards
        landing = self.end - np.array((0.0, 0.0, PRESS_DEPTH))
        self.t_start = t_start
        self.t_lift = t_start + timing.shift
        self.t_apex = self.t_lift + timing.lift
        self.t_landed = self.t_apex + timing.place
        self.t_done = self.t_landed + timing.settle
        apex = np.array((*(self.start[:2] + 0.5 * self.displacement), self.start[2] + STEP_HEIGHT))
        v_apex = np.array((*(self.displacement / (timing.lift + timing.place)), 0.0))
        zero = np.zeros(3)
        self.segments = (HermiteSegment(self.t_lift, self.t_apex, self.start, apex, zero, v_apex),
                         HermiteSegment(self.t_apex, self.t_landed, apex, landing, v_apex, zero))

    def phase(self, t: float) -> str:
        return "step_shift" if t < self.t_lift else "step" if t < self.t_done else "done"

    def single_support(self, t: float) -> bool:
        return self.t_lift <= t < self.t_done

    def support_weight(self, t: float) -> float:
        """0 between the feet … 1 on the kick foot (the stance of the step)."""
        return smoothstep((t - self.t_start) / self.timing.shift)

    def foot_reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
        """Stepping sole position, velocity, acceleration (robot frame) and yaw [rad], yaw rate [rad/s]
        (the sole keeps its heading)."""
        zero = np.zeros(3)
        if t < self.t_lift:
            return self.start.copy(), zero, zero, 0.0, 0.0
        p, v, a = self.segments[0 if t < self.t_apex else 1].evaluate(t)
        return p, v, a, 0.0, 0.0

    def ball_clearance(self, ball_xy: np.ndarray) -> float:
        """Least gap [m] between the stepping sole's footprint (along the straight line of the step) and the
        ball, less ``BALL_GAP``: ≥ 0 means the step keeps clear of the ball."""
        path = self.start[:2] + np.linspace(0.0, 1.0, 6)[:, None] * self.displacement
        separation = footprint_separation(sole_footprint(self.foot, path, np.zeros(len(path))),
                                          _ball_polygon(np.asarray(ball_xy, dtype=float)))
        return float(separation.min()) - BALL_GAP


def _ball_polygon(ball_xy: np.ndarray, sides: int = 16) -> np.ndarray:
    """The ball's ground footprint as a polygon around its circle (conservative by < 2 %)."""
    r = nao.BALL_RADIUS / math.cos(math.pi / sides)
    angles = np.linspace(0.0, 2 * math.pi, sides, endpoint=False)
    return ball_xy + r * np.column_stack((np.cos(angles), np.sin(angles)))
