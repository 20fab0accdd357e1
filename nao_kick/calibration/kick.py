"""``nao-kick calibrate-kick``: measure the WBOSC kick's rest distance per strike speed and ball offset, and
each foot's mean direction offset (``nao_kick.controllers.kick_calibration`` describes the file).

Measured under v1's conditions, on seeds no evaluation uses: the randomized robot (``DomainRandomization``
defaults; at the timings of ``DELAY_CALIBRATED_TIMINGS`` but for the extra command delay: a calibration each for
robots of 0 and of 1 cycle more than the timing's, and the kick controller measures the robot's own at the kick's
start), nominal sensor noise and the ``vision_model`` ball (the rendered vision's fitted error model, fast),
every grid point kicked ``repeats`` times with each foot on seeds from ``CALIBRATION_SEED`` (each kick its own
robot, noise and ball error); the rest distance is the mean over those kicks, the ball's simulated rest point.
"""

from __future__ import annotations

import dataclasses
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
Job = tuple[str, float, float, str, str, int | None, int]  # foot, ball offset [m], strike speed [m/s], balance,
# timing, extra command delay [cycles] (None: the randomization's), seed
# The timings whose kicks are calibrated per extra command delay. At v5 a calibration of its own for the robots of
# one cycle more (and the black box's measured speed share for them, wbosc_kick.BLACKBOX_MEASURED_SPEED_SHARE) took
# v1's defaults on the tuning seeds 5000–5399 (vision_model) from 59.75 % to 67.5 % success (51 kicks won, 20 lost,
# exact McNemar p = 3·10⁻⁴; the delayed robots 51.9 → 65.4 %, the others 68.2 → 69.8 %), falls 0.75 → 0.25 %. At v6
# it lost: 50.5 → 46 % (the delayed robots 45.2 → 37.5 %: their own curves peak at 1.1–2.4 m; with 12 kicks a grid
# point, 47 %, both kinds of robot worse than on the shared calibration), so v6 keeps one of both kinds of robot.
DELAY_CALIBRATED_TIMINGS = ("v5",)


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
    from nao_kick.env.randomization import DomainRandomization

    foot, offset, speed, balance, timing, extra_delay, seed = job
    robots = DomainRandomization() if extra_delay is None else dataclasses.replace(
        DomainRandomization(), extra_command_delay=(extra_delay, extra_delay))
    info = straight_kick(foot, offset, seed, timing, WboscConfig(balance=balance, strike_speed=speed,
                                                                 aim_correction=False), robots)
    return foot, offset, speed, float(info["ball_travel_m"]), float(info["direction_offset_deg"]), bool(info["fell"])


def calibration_jobs(speeds: tuple[float, ...], offsets: tuple[float, ...], balance: str, timing: str,
                     repeats: int, extra_delay: int | None = None) -> list[Job]:
    """Every (foot, offset, speed) kicked ``repeats`` times, each on its own seed."""
    grid = [(foot, o, s) for o in offsets for s in speeds for foot in ("left", "right") for _ in range(repeats)]
    return [(foot, o, s, balance, timing, extra_delay, CALIBRATION_SEED + k) for k, (foot, o, s) in enumerate(grid)]


def calibrate_kick(speeds: tuple[float, ...] = DEFAULT_SPEEDS, offsets: tuple[float, ...] = DEFAULT_BALL_OFFSETS,
                   balance: str = "cmm", timing: str = "v5", repeats: int = 3, workers: int = 1,
                   progress: bool = True, extra_delay: int | None = None) -> KickCalibration:
    """Run the calibration procedure (module docstring) on the simulator, on robots of ``extra_delay`` cycles more
    command delay than ``timing``'s (None: of both, as the randomization draws them)."""
    from nao_kick.controllers.wbosc_kick import WboscConfig
    from nao_kick.robot.latency import MAX_EXTRA_CYCLES

    if repeats < 1:
        raise ValueError(f"repeats must be ≥ 1, got {repeats}")
    if extra_delay is not None and not 0 <= extra_delay <= MAX_EXTRA_CYCLES:
        raise ValueError(f"extra_delay must be 0…{MAX_EXTRA_CYCLES} cycles or None, got {extra_delay}")
    speeds = tuple(sorted(float(s) for s in speeds))
    offsets = tuple(sorted(float(o) for o in offsets))
    jobs = calibration_jobs(speeds, offsets, balance, timing, repeats, extra_delay)
    robots = "any delay" if extra_delay is None else f"+{extra_delay} cycle"
    bar = tqdm(total=len(jobs), desc=f"calibrate wbosc-{balance} ({timing}, {robots})", unit="kick",
               disable=not progress)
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
                    "extra_command_delay": "randomized" if extra_delay is None else extra_delay,
                    "support_cop_margin": measured.support_cop_margin, "strike_com_shift": measured.strike_com_shift,
                    **CONDITIONS, "repeats": repeats,
                    "seeds": [CALIBRATION_SEED, CALIBRATION_SEED + len(jobs) - 1],
                    "spots": "nominal + ball_offsets_x, straight ahead", "command_distance_m": CALIBRATION_DISTANCE},
    )
