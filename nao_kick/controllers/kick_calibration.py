"""Kick calibration: the strike speed that sends the ball a commanded distance, and the aim correction.

How far the ball rolls for a planned strike speed depends on the whole machine — servo saturation on the
torque–speed line, the kick foot's lag behind its reference, the foot–ball contact — which no closed form
captures, so it is measured. ``nao_kick.calibration.kick`` kicks the ball straight ahead from both nominal
spots, moved forward/back by each ball offset of a grid (how far the ball lies decides how much room the swing
has), at each strike speed of a grid, on randomized robots with nominal noise (seeds no evaluation uses), and
records the mean rest distance [m] and the signed direction offset [deg] (+ = left of the target).
``KickCalibration.strike_speed(d, dx)`` inverts the rising part of each offset's curve (past its peak a faster
plan only makes the foot lag more), below the first strike speed whose fall rate — estimated non-decreasing in the
strike speed (``nondecreasing_fit``) — exceeds ``MAX_FALL_RATE``, and interpolates between offsets; distances
beyond the strongest kick get its strike speed. ``aim_offset_deg(foot)`` is the mean direction offset of a foot: the
planner aims that much the other way.

Stored per balance controller and timing preset in ``nao_kick/models/wbosc/kick_calibration_<balance>[_<timing>].json``
and, at the timings of ``nao_kick.calibration.kick.DELAY_CALIBRATED_TIMINGS``, per extra command delay (robots one
control cycle slower than their timing kick differently; the controller measures it, ``nao_kick.robot.latency``):
``…_delay1.json`` for the slower robots (a timing without its own files uses the 100 Hz v5 ones; a delay without
its own, the timing's file); ``nao-kick calibrate-kick [--timing v6]`` regenerates them (re-run it after changing
the kick, the servo model or the ball).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from nao_kick.jsonio import write_json_atomic

DEFAULT_SPEEDS = tuple(np.round(np.arange(0.4, 2.01, 0.1), 2))  # [m/s] strike speeds of the grid
# [m] ball x offsets from the nominal spot (the scenario's range; 0.02: inside the ramp of the strike's CoM shift,
# kick_search.STRIKE_COM_FROM…FULL)
DEFAULT_BALL_OFFSETS = (-0.10, -0.05, 0.0, 0.02, 0.04)
CALIBRATION_DISTANCE = 2.0  # [m] the command given while calibrating (the strike speed overrides it)
MIN_TRAVEL_FOR_AIM = 0.3  # [m] kicks shorter than this do not count towards the aim offset
MAX_FALL_RATE = 0.3  # a strike speed whose estimated fall rate is higher is not planned, nor any faster one
# (The rate is fitted non-decreasing in the speed over each offset's whole grid: the raw rate of one grid point is 6
# kicks, and cutting at the first point where 2 of them fell capped wbosc-cp and the v6 kicks, whose falls do not grow
# with the speed, at 0.4–1.1 m/s at 5 of the 8 offsets, under 0.8 m of roll at half of them. The fit assumes falls
# grow with the speed: a lone point with 4 of 6 falls among points that stood is pooled with them (wbosc-cp's 0.8 m/s
# at the nominal spot). On v1's tuning seeds 5000–5399 with the vision_model ball the fit raised wbosc-cp from 0.75 %
# to 47.5 % success (falls 12 → 12.75 %) and wbosc-cmm at v6 (5000–5199) from 14.5 % to 27.5 % (falls 10.5 → 10 %),
# 24 → 60 % at noise none; wbosc-cmm at v5 is unchanged: none of its speeds was capped.)


@dataclass(frozen=True)
class KickCalibration:
    """A kick calibration (frozen: its curves are inverted at construction)."""

    strike_speeds: list[float]  # [m/s], increasing
    ball_offsets_x: list[float]  # [m] ball offsets from the nominal spot (robot x), increasing
    rest_distances: list[list[float]]  # [m] per ball offset, per strike speed (mean of the two feet)
    direction_offsets_deg: dict[str, float]  # per foot: mean signed direction offset [deg]
    conditions: dict = field(default_factory=dict)  # what it was measured under (controller, timing, spots)
    fall_rates: list[list[float]] | None = None  # per ball offset, per strike speed: the share of kicks that fell

    def __post_init__(self) -> None:
        shape = (len(self.ball_offsets_x), len(self.strike_speeds))
        if np.shape(self.rest_distances) != shape or shape[1] < 2:
            raise ValueError(f"rest_distances must be {shape} (offsets × ≥ 2 strike speeds)")
        if self.fall_rates is not None and np.shape(self.fall_rates) != shape:
            raise ValueError(f"fall_rates must be {shape} like rest_distances")
        if np.any(np.diff(self.strike_speeds) <= 0) or np.any(np.diff(self.ball_offsets_x) <= 0):
            raise ValueError("strike speeds and ball offsets must increase")
        # per offset, made once (a plan search asks for hundreds): the inverted curve and the strongest kick [m]
        object.__setattr__(self, "_curves", [self._curve(k) for k in range(len(self.ball_offsets_x))])
        object.__setattr__(self, "_peaks", [max(row[:self._usable(k)]) for k, row in enumerate(self.rest_distances)])

    def _usable(self, k: int) -> int:
        """How many of the strike speeds (from the slowest) offset ``k`` may use: those below the first whose fall
        rate, fitted non-decreasing in the speed, exceeds ``MAX_FALL_RATE`` — the slowest always (a kick needs a
        speed)."""
        if self.fall_rates is None:
            return len(self.strike_speeds)
        falls = np.flatnonzero(nondecreasing_fit(self.fall_rates[k]) > MAX_FALL_RATE)
        return max(int(falls[0]) if falls.size else len(self.strike_speeds), 1)

    def _curve(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Offset ``k``'s curve to invert, (rest distances [m], strike speeds [m/s]): its rising part within its
        usable speeds (``_usable``), made strictly increasing in distance."""
        speeds = np.asarray(self.strike_speeds)
        row = np.asarray(self.rest_distances[k])[:self._usable(k)]
        peak = int(np.argmax(row)) + 1
        envelope = np.maximum.accumulate(row[:peak])
        keep = np.concatenate(([True], np.diff(envelope) > 0))
        return envelope[keep], speeds[:peak][keep]

    def max_distance(self, ball_offset_x: float = 0.0) -> float:
        """The farthest measured rest distance [m] at a ball offset (interpolated between offsets)."""
        return float(np.interp(ball_offset_x, self.ball_offsets_x, self._peaks))

    def strike_speed(self, distance: float, ball_offset_x: float = 0.0) -> float:
        """Strike speed [m/s] for a rest distance [m], the ball ``ball_offset_x`` [m] ahead of the nominal spot."""
        per_offset = [float(np.interp(distance, *curve)) for curve in self._curves]
        return float(np.interp(ball_offset_x, self.ball_offsets_x, per_offset))

    def aim_offset_deg(self, foot: str) -> float:
        return float(self.direction_offsets_deg.get(foot, 0.0))

    def save(self, path: Path) -> Path:
        write_json_atomic(Path(path), asdict(self))
        return Path(path)

    @classmethod
    def load(cls, path: Path) -> KickCalibration:
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"no kick calibration at {path}; run `nao-kick calibrate-kick`")
        return cls(**json.loads(path.read_text()))


def nondecreasing_fit(values: list[float] | np.ndarray) -> np.ndarray:
    """The least-squares non-decreasing fit of equally weighted ``values`` (isotonic regression, by pooling adjacent
    violators): each run of values that decreases is replaced by its mean."""
    blocks: list[list[float]] = []  # [sum, count] of each pooled run
    for value in np.asarray(values, dtype=float):
        blocks.append([value, 1.0])
        while len(blocks) > 1 and blocks[-2][0] / blocks[-2][1] >= blocks[-1][0] / blocks[-1][1]:
            total, count = blocks.pop()
            blocks[-1][0] += total
            blocks[-1][1] += count
    return np.concatenate([np.full(int(count), total / count) for total, count in blocks]) if blocks else np.empty(0)


def default_calibration_path(balance: str, timing: str = "v5", extra_delay: int = 0) -> Path:
    """The shipped calibration of the WBOSC kick with balance controller ``balance`` ("cmm" | "cp") at the
    timing preset ``timing`` on robots of ``extra_delay`` cycles more command delay (v5, none:
    ``kick_calibration_<balance>.json``, else ``…_<balance>[_<timing>][_delay<k>].json``)."""
    name = "_".join([f"kick_calibration_{balance}"] + ([timing] if timing != "v5" else [])
                    + ([f"delay{extra_delay}"] if extra_delay else []))
    return Path(str(resources.files("nao_kick.models") / "wbosc" / f"{name}.json"))
