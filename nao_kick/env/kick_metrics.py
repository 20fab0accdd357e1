"""Kick metrics of one episode: touches, timing, ball speed, where the ball stops, and the torso's tilt.

Touches are counted from the robot–ball contact sensor at every physics step: a new touch starts when
contact begins after at least ``TOUCH_SEPARATION_S`` without contact (a foam ball chatters for a few ms
when struck; that is one touch).

Success (v1) = the direction error ≤ ``DIRECTION_TOLERANCE_DEG``, the rest point within
``DISTANCE_TOLERANCE`` × the target distance of the target, exactly one touch, no fall, the torso's peak
tilt during the episode ≤ ``PEAK_TILT_DEG`` and its tilt at the end ≤ ``FINAL_TILT_DEG`` (a NAO leaning 30°
back is not ready to play). Every metric is a number: NaN where it is undefined, with its flag
(``ball_touched``, ``ball_moved``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from nao_kick.env.scenario import KickTask

TOUCH_SEPARATION_S = 0.1
DIRECTION_TOLERANCE_DEG = 10.0
DISTANCE_TOLERANCE = 0.25  # rest distance to target ≤ 25 % of the target distance
MIN_TRAVEL_FOR_DIRECTION_M = 0.05  # a ball that moved less has no direction
PEAK_TILT_DEG = 25.0  # [deg] the most the torso may tilt from upright at any time of a successful episode
FINAL_TILT_DEG = 10.0  # [deg] the most it may tilt at the end
METRIC_KEYS = ("is_success", "direction_error_deg", "direction_offset_deg", "ball_speed_mps", "ball_travel_m",
               "rest_distance_to_target_m", "fell", "time_to_contact_s", "ball_contacts", "ball_touched",
               "ball_moved", "peak_tilt_deg", "final_tilt_deg")


SUCCESS_CLAUSES = ("direction", "distance", "one_touch", "standing", "peak_tilt", "final_tilt")  # v1's rule, in order


def success_checks(direction_offset_deg: float, rest_distance_to_target_m: float, target_distance_m: float,
                   ball_contacts: int, fell: bool, peak_tilt_deg: float, final_tilt_deg: float) -> tuple[bool, ...]:
    """v1's success rule clause by clause (``SUCCESS_CLAUSES``' order), each True where the episode meets it; a
    success meets all. NaN (a ball that did not move has no direction) meets nothing it is compared in."""
    return (abs(direction_offset_deg) <= DIRECTION_TOLERANCE_DEG,
            rest_distance_to_target_m <= DISTANCE_TOLERANCE * target_distance_m,
            ball_contacts == 1, not fell, peak_tilt_deg <= PEAK_TILT_DEG, final_tilt_deg <= FINAL_TILT_DEG)


def tilt_deg(up_z: float) -> float:
    """Angle [deg] between the torso's z axis and the vertical, from that axis' vertical component ``up_z``
    (R[2, 2] of the world-from-torso rotation; 1 upright)."""
    return math.degrees(math.acos(min(max(up_z, -1.0), 1.0)))


class KickTracker:
    """Accumulates an episode's kick metrics (world frame inputs; the task is in the robot frame)."""

    def __init__(self, task: KickTask, world_from_robot: np.ndarray, ball_start_xy: np.ndarray) -> None:
        self.task = task
        rot = world_from_robot[:2, :2]
        self.direction_world = rot @ np.array((np.cos(task.direction), np.sin(task.direction)))
        self.ball_start = np.asarray(ball_start_xy, dtype=float).copy()
        self.target_world = self.ball_start + task.distance * self.direction_world
        # the same as Python floats: metrics() runs every control cycle
        self._start, self._direction, self._target = (tuple(v.tolist()) for v in
                                                      (self.ball_start, self.direction_world, self.target_world))
        self.contacts = 0
        self.first_contact_time = math.nan
        self._last_contact_time = -math.inf
        self.peak_speed = 0.0
        self.peak_tilt = 0.0
        self.tilt = 0.0

    def move_ball(self, ball_start_xy: Sequence[float]) -> None:
        """The ball was moved (``nao_kick.env.disturbances.MovingBall``) before any touch: its start is now
        ``ball_start_xy`` (world) [m] and the target moves with it."""
        if self.contacts:
            raise RuntimeError("the ball was moved after it was touched")
        self.ball_start = np.asarray(ball_start_xy, dtype=float).copy()
        self.target_world = self.ball_start + self.task.distance * self.direction_world
        self._start, self._target = tuple(self.ball_start.tolist()), tuple(self.target_world.tolist())

    def update(self, time: float, touched: bool, ball_v_xy: Sequence[float], tilt: float = 0.0) -> bool:
        """Record one control cycle (``tilt`` [deg]: the torso's now); returns True when a new touch started."""
        new_touch = False
        if touched:
            if time - self._last_contact_time > TOUCH_SEPARATION_S:
                self.contacts += 1
                new_touch = True
                if self.contacts == 1:
                    self.first_contact_time = time
            self._last_contact_time = time
        if self.contacts:
            self.peak_speed = max(self.peak_speed, math.hypot(ball_v_xy[0], ball_v_xy[1]))
        self.tilt = tilt
        self.peak_tilt = max(self.peak_tilt, tilt)
        return new_touch

    def rest_to_target(self, rest_xy: Sequence[float]) -> float:
        """Distance [m] from a ball rest point (world) to the target."""
        return math.hypot(rest_xy[0] - self._target[0], rest_xy[1] - self._target[1])

    def metrics(self, rest_xy: Sequence[float], fell: bool) -> dict[str, float | int | bool]:
        """The episode's kick metrics if it ended now, given where the ball will stop (world)."""
        rx, ry = float(rest_xy[0]), float(rest_xy[1])
        dx, dy = rx - self._start[0], ry - self._start[1]
        travel = math.hypot(dx, dy)
        moved = travel >= MIN_TRAVEL_FOR_DIRECTION_M
        if moved:
            ux, uy = self._direction
            along = dx * ux + dy * uy
            left = ux * dy - uy * dx
            direction_offset = math.degrees(math.atan2(left, along))
        else:
            direction_offset = math.nan
        rest_to_target = self.rest_to_target((rx, ry))
        success = all(success_checks(direction_offset, rest_to_target, self.task.distance, self.contacts, fell,
                                     self.peak_tilt, self.tilt))
        return {
            "is_success": bool(success),
            "direction_error_deg": abs(direction_offset),
            "direction_offset_deg": direction_offset,  # signed, + = left of the target direction
            "ball_speed_mps": self.peak_speed,  # the ball's peak speed after the first touch (0 untouched)
            "ball_travel_m": travel,
            "rest_distance_to_target_m": rest_to_target,
            "fell": bool(fell),
            "time_to_contact_s": self.first_contact_time,
            "ball_contacts": self.contacts,
            "ball_touched": self.contacts > 0,
            "ball_moved": moved,
            "peak_tilt_deg": self.peak_tilt,
            "final_tilt_deg": self.tilt,
        }
