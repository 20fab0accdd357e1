"""Kick calibration: the strike speed that sends the ball a commanded distance, and the aim correction.

How far the ball rolls for a planned strike speed depends on the whole machine — servo saturation on the
torque–speed line, the kick foot's lag behind its reference, the foot–ball contact — which no closed form
captures, so it is measured. ``calibrate_kick`` kicks the ball straight ahead (noise off, oracle ball) from
both nominal spots, moved forward/back by each ball offset of a grid (how far the ball lies decides how much
room the swing has), at each strike speed of a grid, and records the rest distance [m] and the signed
direction offset [deg] (+ = left of the target). ``KickCalibration.strike_speed(d, dx)`` inverts the rising
part of each offset's curve (past its peak a faster plan only makes the foot lag more) and interpolates
between offsets; distances beyond the strongest kick get its strike speed. ``aim_offset_deg(foot)`` is the
mean direction offset of a foot: the planner aims that much the other way.

Stored per balance controller and timing preset in ``models/wbosc/kick_calibration_<balance>[_<timing>].json``
(a timing without its own file uses the 100 Hz v5 one); ``nao-kick calibrate-kick [--timing v6]`` regenerates
them (re-run it after changing the kick, the servo model or the ball).
"""

from __future__ import annotations

import json
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
from tqdm import tqdm

from nao_kick_env.jsonio import write_json_atomic

DEFAULT_SPEEDS = tuple(np.round(np.arange(0.4, 2.01, 0.1), 2))  # [m/s] strike speeds of the grid
DEFAULT_BALL_OFFSETS = (-0.10, -0.05, 0.0, 0.04)  # [m] ball x offsets from the nominal spot (the scenario's range)
CALIBRATION_DISTANCE = 2.0  # [m] the command given while calibrating (the strike speed overrides it)
MIN_TRAVEL_FOR_AIM = 0.3  # [m] kicks shorter than this do not count towards the aim offset


@dataclass
class KickCalibration:
    strike_speeds: list[float]  # [m/s], increasing
    ball_offsets_x: list[float]  # [m] ball offsets from the nominal spot (robot x), increasing
    rest_distances: list[list[float]]  # [m] per ball offset, per strike speed (mean of the two feet)
    direction_offsets_deg: dict[str, float]  # per foot: mean signed direction offset [deg]
    conditions: dict = field(default_factory=dict)  # what it was measured under (controller, timing, spots)

    def __post_init__(self) -> None:
        shape = (len(self.ball_offsets_x), len(self.strike_speeds))
        if np.shape(self.rest_distances) != shape or shape[1] < 2:
            raise ValueError(f"rest_distances must be {shape} (offsets × ≥ 2 strike speeds)")
        if np.any(np.diff(self.strike_speeds) <= 0) or np.any(np.diff(self.ball_offsets_x) <= 0):
            raise ValueError("strike speeds and ball offsets must increase")

    def _speed_for(self, row: np.ndarray, distance: float) -> float:
        """Invert one offset's curve on its rising part, made strictly increasing in distance."""
        speeds = np.asarray(self.strike_speeds)
        peak = int(np.argmax(row)) + 1
        envelope = np.maximum.accumulate(row[:peak])
        keep = np.concatenate(([True], np.diff(envelope) > 0))
        return float(np.interp(distance, envelope[keep], speeds[:peak][keep]))

    def max_distance(self, ball_offset_x: float = 0.0) -> float:
        """The farthest measured rest distance [m] at a ball offset (interpolated between offsets)."""
        peaks = np.max(np.asarray(self.rest_distances), axis=1)
        return float(np.interp(ball_offset_x, self.ball_offsets_x, peaks))

    def strike_speed(self, distance: float, ball_offset_x: float = 0.0) -> float:
        """Strike speed [m/s] for a rest distance [m], the ball ``ball_offset_x`` [m] ahead of the nominal spot."""
        per_offset = [self._speed_for(np.asarray(row), distance) for row in self.rest_distances]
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


def default_calibration_path(balance: str, timing: str = "v5") -> Path:
    """The shipped calibration of the WBOSC kick with balance controller ``balance`` ("cmm" | "cp") at the
    timing preset ``timing`` (v5: ``kick_calibration_<balance>.json``, else ``…_<balance>_<timing>.json``)."""
    name = f"kick_calibration_{balance}.json" if timing == "v5" else f"kick_calibration_{balance}_{timing}.json"
    return Path(str(resources.files("models") / "wbosc" / name))


def _kick_once(job: tuple[str, float, float, str, str]) -> tuple[str, float, float, float, float | None]:
    """One straight kick: (foot, ball offset, strike speed, rest distance, direction offset)."""
    from controllers.wbosc_kick import WboscConfig, WboscKickController
    from nao_kick_env.kick_env import NaoKickEnv
    from nao_kick_env.scenario import KickScenario, KickTask

    foot, offset, speed, balance, timing = job
    env = NaoKickEnv(noise="none", timing=timing)
    try:
        controller = WboscKickController(env, WboscConfig(balance=balance, strike_speed=speed,
                                                          aim_correction=False))
        ball = KickScenario().nominal_spot(foot) + np.array((offset, 0.0))
        obs, info = env.reset(seed=0, options={"task": KickTask(foot, ball, 0.0, CALIBRATION_DISTANCE)})
        controller.reset(obs, info)
        while True:
            obs, _, terminated, truncated, info = env.step(controller.act(obs))
            if terminated or truncated:
                break
    finally:
        env.close()
    return foot, offset, speed, float(info["ball_travel_m"]), info["direction_offset_deg"]


def calibrate_kick(speeds: tuple[float, ...] = DEFAULT_SPEEDS, offsets: tuple[float, ...] = DEFAULT_BALL_OFFSETS,
                   balance: str = "cmm", timing: str = "v5", workers: int = 1,
                   progress: bool = True) -> KickCalibration:
    """Run the calibration procedure (module docstring) on the simulator."""
    speeds = tuple(sorted(float(s) for s in speeds))
    offsets = tuple(sorted(float(o) for o in offsets))
    jobs = [(foot, o, s, balance, timing) for o in offsets for s in speeds for foot in ("left", "right")]
    bar = tqdm(total=len(jobs), desc=f"calibrate wbosc-{balance}", unit="kick", disable=not progress)
    results = []
    if workers == 1:
        for job in jobs:
            results.append(_kick_once(job))
            bar.update(1)
    else:
        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            for row in pool.map(_kick_once, jobs):
                results.append(row)
                bar.update(1)
    bar.close()
    distance = {(f, o, s): d for f, o, s, d, _ in results}
    aims = {foot: [a for f, _, _, d, a in results if f == foot and a is not None and d >= MIN_TRAVEL_FOR_AIM]
            for foot in ("left", "right")}
    return KickCalibration(
        strike_speeds=list(speeds),
        ball_offsets_x=list(offsets),
        rest_distances=[[0.5 * (distance[("left", o, s)] + distance[("right", o, s)]) for s in speeds]
                        for o in offsets],
        direction_offsets_deg={foot: float(np.mean(a)) if a else 0.0 for foot, a in aims.items()},
        conditions={"controller": f"wbosc-{balance}", "timing": timing, "noise": "none", "ball_obs": "oracle",
                    "spots": "nominal + ball_offsets_x, straight ahead", "command_distance_m": CALIBRATION_DISTANCE},
    )
