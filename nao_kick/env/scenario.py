"""Kick episodes: where the ball lies and what the robot is asked to do.

The *robot frame* is fixed for an episode: origin at the torso's ground projection at reset, x forward
(the torso heading), y left, z up. The nominal kick spot of the left foot is (0.27, +0.055) m, of the
right foot (0.27, −0.055) m: the ball centre 0.27 m ahead of the torso, i.e. ≈ 0.11 m ahead of the toe.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nao_kick.robot import nao_v5 as nao

KICK_FEET = ("left", "right")


@dataclass(frozen=True)
class KickTask:
    """One episode's kick: ball position and the command, in the robot frame."""

    foot: str  # the foot whose kick spot the ball was placed at ("left" | "right")
    ball_xy: np.ndarray  # (2,) [m] ball centre, robot frame
    direction: float  # [rad] target direction, robot frame (0 = straight ahead)
    distance: float  # [m] target distance from the ball's start

    @property
    def target_xy(self) -> np.ndarray:
        """Target point, robot frame [m]."""
        return self.ball_xy + self.distance * np.array((np.cos(self.direction), np.sin(self.direction)))


@dataclass(frozen=True)
class KickScenario:
    """The distribution episodes are drawn from (defaults: the ``standard`` protocol's ranges)."""

    kick_spot_x: float = nao.KICK_SPOT[0]  # [m]
    kick_spot_y: float = nao.KICK_SPOT[1]  # [m] left foot; mirrored for the right
    offset_x: tuple[float, float] = (-0.10, 0.04)  # [m] B-Human's in-walk kick tolerance
    offset_y: tuple[float, float] = (-0.04, 0.04)  # [m]
    direction_deg: tuple[float, float] = (-30.0, 30.0)
    distance_m: tuple[float, float] = (1.0, 4.0)
    foot: str = "any"  # "left", "right" or "any" (drawn 50/50)

    def __post_init__(self) -> None:
        if self.foot not in (*KICK_FEET, "any"):
            raise ValueError(f"foot must be 'left', 'right' or 'any', got {self.foot!r}")
        for name in ("offset_x", "offset_y", "direction_deg", "distance_m"):
            lo, hi = getattr(self, name)
            if lo > hi:
                raise ValueError(f"{name}: lower bound {lo} is above upper bound {hi}")
        if self.distance_m[0] <= 0:
            raise ValueError(f"distance_m must be positive, got {self.distance_m}")

    def nominal_spot(self, foot: str) -> np.ndarray:
        side = 1.0 if foot == "left" else -1.0
        return np.array((self.kick_spot_x, side * self.kick_spot_y))

    def sample(self, rng: np.random.Generator) -> KickTask:
        foot = self.foot if self.foot != "any" else KICK_FEET[int(rng.integers(2))]
        offset = np.array((rng.uniform(*self.offset_x), rng.uniform(*self.offset_y)))
        return KickTask(
            foot=foot,
            ball_xy=self.nominal_spot(foot) + offset,
            direction=float(np.deg2rad(rng.uniform(*self.direction_deg))),
            distance=float(rng.uniform(*self.distance_m)),
        )
