"""``nao-kick bench latency``: what breaks the WBOSC kick at the V6 timing, measured.

The same straight kicks under each variant: a fixed strike speed (``WboscConfig(strike_speed=v)``, no calibration,
no aim correction) from the nominal spot, both feet, on v1's randomized robot with nominal noise and the
``vision_model`` ball, seeds from ``SEED`` (the tuning range). The variants separate what the V6 preset changes
from the V5 (``robot/timing.py``):

- the timing: V5 (10 ms cycles, a one-cycle command delay), V6 (12 ms, one cycle of command and one of sensor
  delay), and the two halfway presets: 12 ms cycles without the sensor delay, 10 ms cycles with it;
- the WBOSC's state prediction horizon at V6 (``WboscConfig.prediction_horizon_s``; by default the command delay,
  one cycle): none, and the whole 24 ms from the reading to the command;
- the τ → position interface: the integration interface (``WboscConfig(interface="integration")``) at both timings;
- the randomization's extra cycle of command delay (``DomainRandomization.extra_command_delay``, drawn 0 or 1 per
  robot in every other row) held at 0 or at 1, at both timings;
- the black box's fed-forward speed at v6: the measured one alone (``drift_correction`` 1, as at v5) instead of
  ``wbosc_kick.BLACKBOX_MEASURED_SPEED_SHARE``'s blend — the share is chosen by the timing's name and the extra delay
  the kick's latency probe measures (``WboscConfig.latency_probe``), so the halfway presets above run with their
  name's (12 ms without the sensor delay: v6's; 10 ms with it: v5's; the probe counts a preset's sensor delay in its
  round trip, so it reads no extra cycle there).

Each row: the kicks that fell, the medians of the ball's speed, its travel and the torso's peak tilt, and how the
robot stands once the kick is over, over the kicks that did not fall (from the plan's end to the episode's): the
medians of each kick's share of control cycles in which a sole's FSRs read less than a foot on the ground
(``TOUCHDOWN_KG``: a foot chattering on the carpet) and of each kick's gyroscope RMS [rad/s] (the RMS of the angular
rate's norm), and how many kicks they are over.
"""

from __future__ import annotations

import math
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from typing import TYPE_CHECKING

import numpy as np

from nao_kick.env.randomization import DomainRandomization
from nao_kick.robot.estimation import TOUCHDOWN_KG, foot_loads
from nao_kick.robot.timing import PHYSICS_DT, TIMING_PRESETS, Timing

if TYPE_CHECKING:
    from nao_kick.controllers.wbosc_kick import WboscKickController

SEED = 5200  # tuning seeds (README, "Seeds"): no evaluation uses them
STRIKE_SPEED = 1.3  # [m/s] within every calibration's usable range at V5
KICKS_PER_FOOT = 8

V5, V6 = TIMING_PRESETS["v5"], TIMING_PRESETS["v6"]


def _held(extra_cycles: int) -> DomainRandomization:
    """v1's randomization with its extra command delay held at ``extra_cycles``."""
    return DomainRandomization(extra_command_delay=(extra_cycles, extra_cycles))


# name → (timing, WboscConfig overrides, the robot's randomization: None for v1's)
VARIANTS: dict[str, tuple[Timing, dict, DomainRandomization | None]] = {
    "v5": (V5, {}, None),
    "v6": (V6, {}, None),
    "12 ms, no sensor delay": (Timing("v6", PHYSICS_DT, V6.control_dt, command_delay=1, sensor_delay=0), {}, None),
    "10 ms, 1-cycle sensor delay": (Timing("v5", PHYSICS_DT, V5.control_dt, command_delay=1, sensor_delay=1), {},
                                    None),
    "v6, no prediction": (V6, {"prediction_horizon_s": 0.0}, None),
    "v6, prediction 24 ms": (V6, {"prediction_horizon_s": 2 * V6.control_dt}, None),
    "v5, integration interface": (V5, {"interface": "integration"}, None),
    "v6, integration interface": (V6, {"interface": "integration"}, None),
    "v5, extra delay 0": (V5, {}, _held(0)),
    "v5, extra delay +1 cycle": (V5, {}, _held(1)),
    "v6, extra delay 0": (V6, {}, _held(0)),
    "v6, extra delay +1 cycle": (V6, {}, _held(1)),
    "v6, measured speed": (V6, {"interface_options": {"drift_correction": 1.0}}, None),
    "v6, extra delay +1 cycle, measured speed": (V6, {"interface_options": {"drift_correction": 1.0}}, _held(1)),
}

Job = tuple[str, str, int, float]  # variant, foot, seed, strike speed [m/s]


class StandingMonitor:
    """How the robot stands after the kick: an observer of ``straight_kick`` that, from the plan's end
    (``KickPlan.t_done`` on the plan's clock, as of the controller's last cycle) on, counts the cycles in which a
    sole's FSRs sum to less than ``TOUCHDOWN_KG`` and accumulates the gyroscope's squared norm [rad²/s²]."""

    def __init__(self) -> None:
        self.cycles = self.unloaded = 0
        self.gyro_sq_sum = 0.0

    def __call__(self, obs: np.ndarray, controller: WboscKickController) -> None:
        layout = controller.spec.observation_layout
        t = float(obs[layout["time"][0]])
        if t - controller.plan_delay < controller.plan.t_done:
            return
        fsr = obs[slice(*layout["fsr"])]
        self.cycles += 1
        self.unloaded += int(min(foot_loads(fsr)) < TOUCHDOWN_KG)
        self.gyro_sq_sum += float(np.sum(np.square(obs[slice(*layout["gyroscope"])])))

    @property
    def unloaded_share(self) -> float:
        """The share of the standing cycles with a sole unloaded (NaN before any)."""
        return self.unloaded / self.cycles if self.cycles else math.nan

    @property
    def gyro_rms(self) -> float:
        """The gyroscope's RMS [rad/s] over the standing cycles (NaN before any)."""
        return math.sqrt(self.gyro_sq_sum / self.cycles) if self.cycles else math.nan


def _kick(job: Job) -> tuple[bool, float, float, float, float, float]:
    """One kick (the calibration's straight kick): (fell, ball speed [m/s], ball travel [m], peak tilt [deg],
    unloaded share, gyro RMS [rad/s] standing after it)."""
    from nao_kick.calibration.kick import straight_kick
    from nao_kick.controllers.wbosc_kick import WboscConfig

    variant, foot, seed, speed = job
    timing, overrides, randomization = VARIANTS[variant]
    standing = StandingMonitor()
    info = straight_kick(foot, 0.0, seed, timing, WboscConfig(strike_speed=speed, aim_correction=False, **overrides),
                         randomization, standing)
    return bool(info["fell"]), float(info["ball_speed_mps"]), float(info["ball_travel_m"]), \
        float(info["peak_tilt_deg"]), standing.unloaded_share, standing.gyro_rms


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
        stood = mine[(mine[:, 0] == 0) & np.isfinite(mine[:, 4])]  # standing measured, no fall
        rows.append({"variant": v, "kicks": len(mine), "falls": int(mine[:, 0].sum()),
                     "ball_speed_mps_median": _nanmedian(mine[:, 1]),
                     "ball_travel_m_median": _nanmedian(mine[:, 2]),
                     "peak_tilt_deg_median": _nanmedian(mine[:, 3]),
                     "standing_kicks": len(stood),
                     "standing_unloaded_share_median": _nanmedian(stood[:, 4]),
                     "standing_gyro_rms_median": _nanmedian(stood[:, 5])})
    return {"benchmark": "latency", "strike_speed_mps": strike_speed, "seeds": [SEED, SEED + kicks_per_foot - 1],
            "conditions": "straight kicks from the nominal spot, both feet, randomized robot, nominal noise, "
                          "vision_model ball", "rows": rows}


def _nanmedian(values: np.ndarray) -> float:
    """The median of the finite values (NaN where there are none, e.g. no kick of the row stood to its plan's
    end)."""
    finite = values[np.isfinite(values)]
    return float(np.median(finite)) if finite.size else math.nan
