"""``nao-kick bench latency``: what breaks the WBOSC kick at the V6 timing, measured.

The same straight kicks under each variant: a fixed strike speed (``WboscConfig(strike_speed=v)``, no calibration,
no aim correction) from the nominal spot, both feet, on v1's randomized robot with nominal noise and the
``vision_model`` ball, seeds from ``SEED`` (the tuning range). The variants separate what the V6 preset changes
from the V5 (``robot/timing.py``):

- the timing: V5 (10 ms cycles, a one-cycle command delay), V6 (12 ms, one cycle of command and one of sensor
  delay), and the two halfway presets: 12 ms cycles without the sensor delay, 10 ms cycles with it;
- the WBOSC's state prediction horizon at V6 (``WboscConfig.prediction_horizon_s``; by default the command delay,
  one cycle): none, and the whole 24 ms from the reading to the command;
- the τ → position interface: the integration interface (``WboscConfig(interface="integration")``) at both timings.

Each row: the kicks that fell, and the medians of the ball's speed, its travel and the torso's peak tilt.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from nao_kick.robot.timing import PHYSICS_DT, TIMING_PRESETS, Timing

SEED = 5200  # tuning seeds (README, "Seeds"): no evaluation uses them
STRIKE_SPEED = 1.3  # [m/s] within every calibration's usable range at V5
KICKS_PER_FOOT = 8

V5, V6 = TIMING_PRESETS["v5"], TIMING_PRESETS["v6"]
# name → (timing, WboscConfig overrides)
VARIANTS: dict[str, tuple[Timing, dict]] = {
    "v5": (V5, {}),
    "v6": (V6, {}),
    "12 ms, no sensor delay": (Timing("v6", PHYSICS_DT, V6.control_dt, command_delay=1, sensor_delay=0), {}),
    "10 ms, 1-cycle sensor delay": (Timing("v5", PHYSICS_DT, V5.control_dt, command_delay=1, sensor_delay=1), {}),
    "v6, no prediction": (V6, {"prediction_horizon_s": 0.0}),
    "v6, prediction 24 ms": (V6, {"prediction_horizon_s": 2 * V6.control_dt}),
    "v5, integration interface": (V5, {"interface": "integration"}),
    "v6, integration interface": (V6, {"interface": "integration"}),
}

Job = tuple[str, str, int, float]  # variant, foot, seed, strike speed [m/s]


def _kick(job: Job) -> tuple[bool, float, float, float]:
    """One kick (the calibration's straight kick): (fell, ball speed [m/s], ball travel [m], peak tilt [deg])."""
    from nao_kick.calibration.kick import straight_kick
    from nao_kick.controllers.wbosc_kick import WboscConfig

    variant, foot, seed, speed = job
    timing, overrides = VARIANTS[variant]
    info = straight_kick(foot, 0.0, seed, timing, WboscConfig(strike_speed=speed, aim_correction=False, **overrides))
    return bool(info["fell"]), float(info["ball_speed_mps"]), float(info["ball_travel_m"]), \
        float(info["peak_tilt_deg"])


def run(variants: tuple[str, ...] = tuple(VARIANTS), kicks_per_foot: int = KICKS_PER_FOOT,
        strike_speed: float = STRIKE_SPEED, workers: int = 1) -> dict:
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown or kicks_per_foot < 1 or workers < 1:
        raise ValueError(f"variants must be among {list(VARIANTS)} (got {unknown}), kicks_per_foot and workers ≥ 1")
    jobs = [(v, foot, SEED + k, strike_speed) for v in variants for k in range(kicks_per_foot)
            for foot in ("left", "right")]
    if workers == 1:
        results = [_kick(job) for job in jobs]
    else:
        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            results = list(pool.map(_kick, jobs))
    rows = []
    for v in variants:
        mine = np.array([r for job, r in zip(jobs, results, strict=True) if job[0] == v], dtype=float)
        rows.append({"variant": v, "kicks": len(mine), "falls": int(mine[:, 0].sum()),
                     "ball_speed_mps_median": float(np.nanmedian(mine[:, 1])),
                     "ball_travel_m_median": float(np.nanmedian(mine[:, 2])),
                     "peak_tilt_deg_median": float(np.nanmedian(mine[:, 3]))})
    return {"benchmark": "latency", "strike_speed_mps": strike_speed, "seeds": [SEED, SEED + kicks_per_foot - 1],
            "conditions": "straight kicks from the nominal spot, both feet, randomized robot, nominal noise, "
                          "vision_model ball", "rows": rows}
