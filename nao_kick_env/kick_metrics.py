"""Kick metrics of one episode: touches, timing, ball speed, and where the ball will stop.

Touches are counted from the robot–ball contact sensor at every physics step: a new touch starts when
contact begins after at least ``TOUCH_SEPARATION_S`` without contact (a foam ball chatters for a few ms
when struck; that is one touch).
"""

from __future__ import annotations

import math

import numpy as np

from nao_kick_env.scenario import KickTask

TOUCH_SEPARATION_S = 0.1
DIRECTION_TOLERANCE_DEG = 10.0
DISTANCE_TOLERANCE = 0.25  # rest distance to target ≤ 25 % of the target distance
MIN_TRAVEL_FOR_DIRECTION_M = 0.05


class KickTracker:
    """Accumulates an episode's kick metrics (world frame inputs; the task is in the robot frame)."""

    def __init__(self, task: KickTask, world_from_robot: np.ndarray, ball_start_xy: np.ndarray) -> None:
        self.task = task
        rot = world_from_robot[:2, :2]
        self.direction_world = rot @ np.array((np.cos(task.direction), np.sin(task.direction)))
        self.ball_start = np.asarray(ball_start_xy, dtype=float).copy()
        self.target_world = self.ball_start + task.distance * self.direction_world
        self.contacts = 0
        self.first_contact_time: float | None = None
        self._last_contact_time = -np.inf
        self.peak_speed = 0.0

    def update(self, time: float, touched: bool, ball_v_xy: np.ndarray) -> bool:
        """Record one control cycle; returns True when a new touch started."""
        new_touch = False
        if touched:
            if time - self._last_contact_time > TOUCH_SEPARATION_S:
                self.contacts += 1
                new_touch = True
                if self.first_contact_time is None:
                    self.first_contact_time = time
            self._last_contact_time = time
        if self.first_contact_time is not None:
            self.peak_speed = max(self.peak_speed, math.hypot(ball_v_xy[0], ball_v_xy[1]))
        return new_touch

    def rest_to_target(self, rest_xy: np.ndarray) -> float:
        """Distance [m] from a ball rest point (world) to the target."""
        return math.hypot(rest_xy[0] - self.target_world[0], rest_xy[1] - self.target_world[1])

    def metrics(self, rest_xy: np.ndarray, fell: bool) -> dict[str, float | int | bool | None]:
        """The episode's kick metrics, given where the ball will stop (world, e.g. from ``rest_position``)."""
        dx, dy = rest_xy[0] - self.ball_start[0], rest_xy[1] - self.ball_start[1]
        travel = math.hypot(dx, dy)
        if travel >= MIN_TRAVEL_FOR_DIRECTION_M:
            along = dx * self.direction_world[0] + dy * self.direction_world[1]
            left = self.direction_world[0] * dy - self.direction_world[1] * dx
            direction_offset = math.degrees(math.atan2(left, along))
            direction_error = abs(direction_offset)
        else:
            direction_offset, direction_error = None, 180.0
        rest_to_target = self.rest_to_target(rest_xy)
        success = (direction_error <= DIRECTION_TOLERANCE_DEG
                   and rest_to_target <= DISTANCE_TOLERANCE * self.task.distance
                   and not fell and self.contacts == 1)
        return {
            "is_success": bool(success),
            "direction_error_deg": direction_error,
            "direction_offset_deg": direction_offset,  # signed, + = left of the target direction; None: no travel
            "ball_speed_mps": self.peak_speed,
            "ball_travel_m": travel,
            "rest_distance_to_target_m": rest_to_target,
            "fell": bool(fell),
            "time_to_contact_s": self.first_contact_time,
            "ball_contacts": self.contacts,
        }
