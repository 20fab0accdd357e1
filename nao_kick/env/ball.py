"""Where a rolling SPL ball comes to rest: the rolling model (a prediction) and the ball-only simulation.

A rolling ball on the carpet decelerates at a constant ``ROLLING_DECELERATION`` (MuJoCo rolling friction
tuned to it; tests/test_physics.py measures it in the simulation). To reach a target ``d`` metres away the ball
needs v = √(2·a·d) at the start: 1.55 m/s for 4 m.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from nao_kick.robot.nao_v5 import BALL_RADIUS as _BALL_RADIUS

ROLLING_DECELERATION = 0.3  # [m/s²] on the SPL carpet (B-Human measure 0.35)


def rest_position(p_xy: Sequence[float], v_xy: Sequence[float],
                  deceleration: float = ROLLING_DECELERATION) -> tuple[float, float]:
    """Where a ball at ``p_xy`` [m] rolling at ``v_xy`` [m/s] stops, under constant deceleration [m/s²] (x, y)."""
    vx, vy = v_xy[0], v_xy[1]
    k = math.hypot(vx, vy) / (2.0 * deceleration)
    return p_xy[0] + k * vx, p_xy[1] + k * vy


def speed_for_distance(distance: float, deceleration: float = ROLLING_DECELERATION) -> float:
    """Initial rolling speed [m/s] that carries the ball ``distance`` [m]."""
    return math.sqrt(2.0 * deceleration * max(distance, 0.0))


REST_SPEED = 0.002  # [m/s] a ball slower than this has come to rest
MAX_ROLL_S = 60.0  # [s] the longest roll simulated (a ball still rolling then rests where it is)


class BallRollout:
    """Where the ball comes to rest, by simulation: the ball alone (the kick scene without the robot,
    ``mjcf.ball_scene_xml``) is stepped from the ball's state in a full simulation until it stops.

    The robot's episode ends before a kicked ball stops (a 4 m kick rolls ≈ 5 s); stepping the ball alone
    finishes its roll for ≈ 10 µs per physics step. The full and the ball-only simulation are the same
    physics as long as the robot does not touch the ball again (the ball's contacts with the floor and the
    goals are its only constraints; tests/test_episode.py compares the two to ≤ 1 cm). The model's ball mass,
    ball and field friction and time step are copied from the full simulation (domain randomization
    changes them)."""

    def __init__(self, full_model: mujoco.MjModel) -> None:
        from nao_kick.env import mjcf

        self.model = mujoco.MjModel.from_xml_string(mjcf.ball_scene_xml())
        self.data = mujoco.MjData(self.model)
        self._full_ball = full_model.body(mjcf.BALL_BODY).id
        self._ball = self.model.body(mjcf.BALL_BODY).id
        # the scene's own geoms (world and ball bodies) in the same order in both models
        self._full_geoms = _scene_geoms(full_model, self._full_ball)
        self._geoms = _scene_geoms(self.model, self._ball)
        if len(self._full_geoms) != len(self._geoms):
            raise ValueError("the ball-only scene's geoms do not match the kick scene's")
        joint = full_model.joint("ball")
        self._full_qpos = slice(joint.qposadr[0], joint.qposadr[0] + 7)
        self._full_qvel = slice(joint.dofadr[0], joint.dofadr[0] + 6)

    def rest_point(self, full_model: mujoco.MjModel, full_data: mujoco.MjData) -> np.ndarray:
        """The ball's rest point (world x, y) [m] from its state in ``full_data``."""
        m, d = self.model, self.data
        m.opt.timestep = full_model.opt.timestep
        m.body_mass[self._ball] = full_model.body_mass[self._full_ball]
        m.body_inertia[self._ball] = full_model.body_inertia[self._full_ball]
        m.geom_friction[self._geoms] = full_model.geom_friction[self._full_geoms]
        mujoco.mj_resetData(m, d)
        d.qpos[:] = full_data.qpos[self._full_qpos]
        d.qvel[:] = full_data.qvel[self._full_qvel]
        check = max(1, round(0.05 / m.opt.timestep))  # test for rest every 50 ms
        for _ in range(round(MAX_ROLL_S / m.opt.timestep / check)):
            if math.hypot(d.qvel[0], d.qvel[1]) < REST_SPEED and d.qpos[2] < 2 * _BALL_RADIUS:
                break
            mujoco.mj_step(m, d, check)
        return d.qpos[:2].copy()


def _scene_geoms(model: mujoco.MjModel, ball_body: int) -> np.ndarray:
    return np.flatnonzero((model.geom_bodyid == 0) | (model.geom_bodyid == ball_body))
