"""``nao-kick calibrate-kick``: measure the WBOSC kick's rest distance per strike speed and ball offset, and
each foot's mean direction offset (``nao_kick.controllers.kick_calibration`` describes the file).

Measured under v1's conditions, on seeds no evaluation uses: the randomized robot (``DomainRandomization``
defaults), nominal sensor noise and the ``vision_model`` ball (the rendered vision's fitted error model, fast),
every grid point kicked ``repeats`` times with each foot on seeds from ``CALIBRATION_SEED`` (each kick its own
robot, noise and ball error); the rest distance is the mean over those kicks, the ball's simulated rest point.
"""

from __future__ import annotations

import math
import multiprocessing
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from typing import TYPE_CHECKING

import numpy as np
from tqdm import tqdm

from nao_kick.controllers.kick_calibration import (
    CALIBRATION_DISTANCE,
    DEFAULT_BALL_OFFSETS,
    DEFAULT_SPEEDS,
    MIN_TRAVEL_FOR_AIM,
    KickCalibration,
)

if TYPE_CHECKING:
    from nao_kick.controllers.wbosc_kick import WboscConfig, WboscKickController
    from nao_kick.env.randomization import DomainRandomization
    from nao_kick.robot.timing import Timing

# Calibration seeds start here: the evaluations and protocols use seeds below 100 000 (README, "Seeds").
CALIBRATION_SEED = 900_000
CONDITIONS = {"noise": "nominal", "ball_obs": "vision_model", "randomize": True}
Job = tuple[str, float, float, str, str, int]  # foot, ball offset [m], strike speed [m/s], balance, timing, seed


def straight_kick(foot: str, ball_offset_x: float, seed: int, timing: str | Timing, config: WboscConfig,
                  randomization: DomainRandomization | None = None,
                  observer: Callable[[np.ndarray, WboscKickController], None] | None = None) -> dict:
    """One straight kick of ``WboscKickController(config)`` with ``foot`` from its nominal spot + ``ball_offset_x``
    [m], commanded ``CALIBRATION_DISTANCE`` straight ahead, under ``CONDITIONS`` at ``timing`` (the robot
    randomized within ``randomization``'s ranges where given): the last step's info. ``observer(obs, controller)``
    sees every step's observation (the terminating step's too, not the reset's) after the controller acted on the
    one before."""
    from nao_kick.controllers.wbosc_kick import WboscKickController
    from nao_kick.env.kick_env import NaoKickEnv
    from nao_kick.env.scenario import KickScenario, KickTask

    conditions = CONDITIONS if randomization is None else {**CONDITIONS, "randomize": randomization}
    env = NaoKickEnv(timing=timing, **conditions)
    try:
        controller = WboscKickController(env.robot_spec, config)
        ball = KickScenario().nominal_spot(foot) + np.array((ball_offset_x, 0.0))
        obs, info = env.reset(seed=seed, options={"task": KickTask(foot, ball, 0.0, CALIBRATION_DISTANCE)})
        controller.reset(obs)
        while True:
            obs, _, terminated, truncated, info = env.step(controller.act(obs))
            if observer is not None:
                observer(obs, controller)
            if terminated or truncated:
                return info
    finally:
        env.close()


def _kick_once(job: Job) -> tuple[str, float, float, float, float, bool]:
    """One straight kick: (foot, ball offset, strike speed, rest distance [m], direction offset [deg], fell)."""
    from nao_kick.controllers.wbosc_kick import WboscConfig

    foot, offset, speed, balance, timing, seed = job
    info = straight_kick(foot, offset, seed, timing, WboscConfig(balance=balance, strike_speed=speed,
                                                                 aim_correction=False))
    return foot, offset, speed, float(info["ball_travel_m"]), float(info["direction_offset_deg"]), bool(info["fell"])


def calibration_jobs(speeds: tuple[float, ...], offsets: tuple[float, ...], balance: str, timing: str,
                     repeats: int) -> list[Job]:
    """Every (foot, offset, speed) kicked ``repeats`` times, each on its own seed."""
    grid = [(foot, o, s) for o in offsets for s in speeds for foot in ("left", "right") for _ in range(repeats)]
    return [(foot, o, s, balance, timing, CALIBRATION_SEED + k) for k, (foot, o, s) in enumerate(grid)]


def calibrate_kick(speeds: tuple[float, ...] = DEFAULT_SPEEDS, offsets: tuple[float, ...] = DEFAULT_BALL_OFFSETS,
                   balance: str = "cmm", timing: str = "v5", repeats: int = 3, workers: int = 1,
                   progress: bool = True) -> KickCalibration:
    """Run the calibration procedure (module docstring) on the simulator."""
    from nao_kick.controllers.wbosc_kick import WboscConfig

    if repeats < 1:
        raise ValueError(f"repeats must be ≥ 1, got {repeats}")
    speeds = tuple(sorted(float(s) for s in speeds))
    offsets = tuple(sorted(float(o) for o in offsets))
    jobs = calibration_jobs(speeds, offsets, balance, timing, repeats)
    bar = tqdm(total=len(jobs), desc=f"calibrate wbosc-{balance} ({timing})", unit="kick", disable=not progress)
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
    distances: dict[tuple[float, float], list[float]] = {}
    falls: dict[tuple[float, float], list[bool]] = {}
    for _, o, s, d, _, fell in results:
        distances.setdefault((o, s), []).append(d)
        falls.setdefault((o, s), []).append(fell)
    aims = {foot: [a for f, _, _, d, a, fell in results
                   if f == foot and math.isfinite(a) and d >= MIN_TRAVEL_FOR_AIM and not fell]
            for foot in ("left", "right")}
    measured = WboscConfig(balance=balance)  # the kicks' configuration (less their fixed strike speed and aim)
    return KickCalibration(
        strike_speeds=list(speeds),
        ball_offsets_x=list(offsets),
        rest_distances=[[float(np.mean(distances[(o, s)])) for s in speeds] for o in offsets],
        direction_offsets_deg={foot: float(np.mean(a)) if a else 0.0 for foot, a in aims.items()},
        fall_rates=[[float(np.mean(falls[(o, s)])) for s in speeds] for o in offsets],
        conditions={"controller": f"wbosc-{balance}", "timing": timing,
                    "support_cop_margin": measured.support_cop_margin, "strike_com_shift": measured.strike_com_shift,
                    **CONDITIONS, "repeats": repeats,
                    "seeds": [CALIBRATION_SEED, CALIBRATION_SEED + len(jobs) - 1],
                    "spots": "nominal + ball_offsets_x, straight ahead", "command_distance_m": CALIBRATION_DISTANCE},
    )
