"""The SPL ball's rolling model: where a rolling ball comes to rest.

A rolling ball on the carpet decelerates at a constant ``ROLLING_DECELERATION`` (MuJoCo rolling friction
tuned to it; tests/test_ball.py measures it in the simulation). To reach a target ``d`` metres away the ball
needs v = √(2·a·d) at the start: 1.55 m/s for 4 m.
"""

from __future__ import annotations

import math

import numpy as np

ROLLING_DECELERATION = 0.3  # [m/s²] on the SPL carpet (B-Human measure 0.35)


def rest_position(p_xy: np.ndarray, v_xy: np.ndarray, deceleration: float = ROLLING_DECELERATION) -> np.ndarray:
    """Where a ball at ``p_xy`` [m] rolling at ``v_xy`` [m/s] stops, under constant deceleration [m/s²]."""
    speed = math.hypot(v_xy[0], v_xy[1])
    return p_xy + v_xy * (speed / (2.0 * deceleration))


def speed_for_distance(distance: float, deceleration: float = ROLLING_DECELERATION) -> float:
    """Initial rolling speed [m/s] that carries the ball ``distance`` [m]."""
    return math.sqrt(2.0 * deceleration * max(distance, 0.0))
