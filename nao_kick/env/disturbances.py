"""Disturbances after the kick command: the ball moves (``MovingBall``) or a ball is thrown at the robot
(``Push``). The leaderboard's ``moving-ball`` and ``push`` protocols; ``NaoKickEnv(disturbance=…)``.

An episode's disturbance is drawn at reset from its own seed stream (``SEED_STREAMS``' ``disturbance``), so the
same seed gives the same task, robot and noise with and without it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nao_kick.env.ball import ROLLING_DECELERATION, speed_for_distance
from nao_kick.env.scenario import KickScenario, KickTask

# The throw (the seed report's balance experiment): the projectile's centre at chest height, released this far
# to the torso's side, aimed at the torso centre; it rises so that it arrives at STRIKE_HEIGHT after flying
# IMPACT_GAP (to the torso's side).
STRIKE_HEIGHT = 0.36  # [m] above the ground
START_DISTANCE = 0.3  # [m] from the torso centre when released (clear of the arm)
IMPACT_GAP = 0.17  # [m]
_GRAVITY = 9.81  # [m/s²]


def _check_range(name: str, bounds: tuple[float, float], lowest: float) -> None:
    lo, hi = bounds
    if not lowest <= lo <= hi:
        raise ValueError(f"{name} must be a range (lo, hi) with {lowest} ≤ lo ≤ hi, got {bounds!r}")


@dataclass(frozen=True)
class MovingBall:
    """The ball moves after the command: ``delay_s`` after it, the ball is either displaced (put down elsewhere,
    as if nudged) or set rolling, with equal chance, to a new rest point drawn uniformly from the scenario's
    ball box of the task's foot, at least ``min_move_m`` from where it lay. A roll starts at the speed that
    stops it there on the carpet (``ROLLING_DECELERATION``). The command is relative to the ball: the target
    moves with it (the kick metrics are re-anchored at the new rest point)."""

    delay_s: tuple[float, float] = (0.2, 1.0)  # [s] after the command (episode start)
    min_move_m: float = 0.02  # [m]
    modes: tuple[str, ...] = ("displaced", "rolling")

    def __post_init__(self) -> None:
        _check_range("delay_s", self.delay_s, 0.0)
        if not self.min_move_m >= 0 or not self.modes or not set(self.modes) <= {"displaced", "rolling"}:
            raise ValueError(f"MovingBall: min_move_m ≥ 0 and modes from ('displaced', 'rolling'), got "
                             f"{self.min_move_m!r}, {self.modes!r}")


@dataclass(frozen=True)
class Push:
    """A ball (the SPL ball's size and mass, blue) is thrown at the torso during the first single support:
    ``delay_s`` after a foot first leaves the ground, from the robot's left or right (``sides``, drawn 50/50; the
    robot frame of the episode's start) at chest height in a flat arc, at a speed drawn from ``speed_mps``. A robot
    that never lifts a foot is never pushed."""

    speed_mps: tuple[float, float] = (4.0, 10.0)  # [m/s]
    delay_s: tuple[float, float] = (0.05, 0.4)  # [s] after the first foot leaves the ground
    sides: tuple[str, ...] = ("left", "right")

    def __post_init__(self) -> None:
        _check_range("speed_mps", self.speed_mps, 1e-3)
        _check_range("delay_s", self.delay_s, 0.0)
        if not self.sides or not set(self.sides) <= {"left", "right"}:
            raise ValueError(f"Push: sides from ('left', 'right'), got {self.sides!r}")


Disturbance = MovingBall | Push
DISTURBANCES: dict[str, Disturbance] = {"moving-ball": MovingBall(), "push": Push()}


def definition(disturbance: Disturbance) -> dict:
    """A disturbance's fields and the constants it stands on, as plain values (part of a protocol's definition)."""
    from dataclasses import asdict

    if isinstance(disturbance, Push):
        constants = {"strike_height_m": STRIKE_HEIGHT, "start_distance_m": START_DISTANCE, "impact_gap_m": IMPACT_GAP}
    else:
        constants = {"rolling_deceleration_mps2": ROLLING_DECELERATION}
    return {"kind": type(disturbance).__name__, **asdict(disturbance), **constants}


def disturbance_preset(value: str | Disturbance | None) -> Disturbance | None:
    """A disturbance by name (``DISTURBANCES``), as given, or None."""
    if value is None or isinstance(value, MovingBall | Push):
        return value
    if value not in DISTURBANCES:
        raise ValueError(f"disturbance must be one of {list(DISTURBANCES)}, a MovingBall, a Push or None, "
                         f"got {value!r}")
    return DISTURBANCES[value]


@dataclass(frozen=True)
class BallMove:
    """One episode's ``MovingBall`` draw (robot frame)."""

    time_s: float  # [s] when the ball moves
    mode: str  # "displaced" | "rolling"
    rest_xy: np.ndarray  # (2,) [m] where it comes to rest, robot frame

    def velocity(self, from_xy: np.ndarray) -> np.ndarray:
        """The rolling start velocity [m/s] (robot frame) from ``from_xy`` that stops at ``rest_xy``."""
        d = self.rest_xy - from_xy
        length = float(np.hypot(*d))
        return d / length * speed_for_distance(length, ROLLING_DECELERATION) if length > 0 else np.zeros(2)


@dataclass(frozen=True)
class Throw:
    """One episode's ``Push`` draw."""

    delay_s: float  # [s] after the first foot leaves the ground
    speed_mps: float  # [m/s]
    side: str  # "left" | "right": where the ball comes from, robot frame

    def release(self, torso_world: np.ndarray, world_from_robot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The projectile's start position [m] and velocity [m/s] (world, 3 each) for a torso at ``torso_world``."""
        lateral = world_from_robot @ np.array((0.0, 1.0 if self.side == "left" else -1.0))
        p = np.array((*(torso_world[:2] + START_DISTANCE * lateral), STRIKE_HEIGHT))
        # a parabola back to chest height at impact (the flight over IMPACT_GAP takes IMPACT_GAP / v)
        v = np.array((*(-self.speed_mps * lateral), 0.5 * _GRAVITY * IMPACT_GAP / self.speed_mps))
        return p, v


def draw(disturbance: Disturbance, task: KickTask, scenario: KickScenario, rng: np.random.Generator) \
        -> BallMove | Throw:
    """One episode's draw of ``disturbance`` for ``task``."""
    if isinstance(disturbance, Push):
        return Throw(float(rng.uniform(*disturbance.delay_s)), float(rng.uniform(*disturbance.speed_mps)),
                     disturbance.sides[int(rng.integers(len(disturbance.sides)))])
    time_s = float(rng.uniform(*disturbance.delay_s))
    mode = disturbance.modes[int(rng.integers(len(disturbance.modes)))]
    spot = scenario.nominal_spot(task.foot)
    for _ in range(1000):
        rest = spot + np.array((rng.uniform(*scenario.offset_x), rng.uniform(*scenario.offset_y)))
        if math.hypot(*(rest - task.ball_xy)) >= disturbance.min_move_m:
            return BallMove(time_s, mode, rest)
    raise ValueError(f"MovingBall: the scenario's ball box has no point {disturbance.min_move_m} m from the ball")
