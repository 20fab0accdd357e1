"""The WBOSC kick: state estimation → kick plan → prioritized tasks → torques → joint targets.

Priorities (highest first): the support contact (a constraint, stabilized towards where the feet stand), balance,
the torso upright, the kick-foot trajectory, the joint posture (whose head targets keep the ball in the bottom
camera); ``balance_first=False`` puts the foot above balance. The kick starts at the ball's first sight; its
plan's clock follows the feet the FSRs feel (it waits for a late touchdown, skips ahead after an early one).
The strike speed and the aim come from the kick calibration. Where configured (``support_steps``) and the kick
does not fit from where the robot stands, the support foot steps first (``support_step.py``; during the step the
kick foot carries the robot). Registered as ``wbosc-cp`` and ``wbosc-cmm``. The controller is built from a
``RobotSpec`` and sees observations only.

The plan search (``kick_search.py``) is Python on both backends and runs on the controller's planner
(``planning.py``: inline by default; in a process of its own on the robot, the plan taking effect a fixed number of
cycles after it was asked for); the compiled backend runs the rest of each cycle (estimate, plan clock,
references, gaze, balance, tasks, solve, interface, action) in C++ (``kick_cycle.hpp``), this module's
``_python_cycle`` and ``_solve_at`` being its reference; ``act`` holds the position joints after either.
"""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from nao_kick.controllers import compiled
from nao_kick.controllers.balance import BALANCE_CONTROLLERS, CapturePointBalance
from nao_kick.controllers.interfaces import BlackBoxInterface, IntegrationInterface, ServoGains, default_gains_path
from nao_kick.controllers.kick_calibration import KickCalibration, default_calibration_path
from nao_kick.controllers.kick_planner import REPLAN_DISTANCE, KickPlan, KickTiming, smoothstep
from nao_kick.controllers.kick_search import (
    WAITING_START,
    KickSearch,
    PlanRequest,
    StandingPose,
    other_foot,
    side_sign,
)
from nao_kick.controllers.planning import InlinePlanner, Planner, PlannerError
from nao_kick.controllers.registry import register_controller
from nao_kick.controllers.support_step import StepTiming, SupportStep
from nao_kick.controllers.tasks import FrameTask, OrientationTask, PostureTask
from nao_kick.controllers.wbosc import solve
from nao_kick.robot import nao_v5 as nao
from nao_kick.robot.action import HOME, LOWER, UPPER, action_to_targets, targets_to_action
from nao_kick.robot.dynamics import NaoDynamics
from nao_kick.robot.estimation import StateEstimator
from nao_kick.robot.latency import MAX_EXTRA_CYCLES, LatencyProbe
from nao_kick.robot.lola import LOLA_JOINTS, NUM_LOLA_JOINTS
from nao_kick.robot.spec import RobotSpec

MAX_SUPPORT_STEP = 0.06  # [m] the longest support step a config may ask for (about a NAO walking step)
STEP_COM_INWARD = 0.015  # [m] see _step_com_xy
KICK_PHASES = ("shift", "lift", "swing", "strike", "wrap", "recover", "place", "settle", "unshift", "done")
# WboscKickController.plan_features: what the kick plan says of a control cycle (a residual policy's input)
PLAN_FEATURES = (*(f"phase_{p}" for p in KICK_PHASES), "stepping", "kick_foot", "strike_speed_mps", "aim_rad",
                 "kick_clock_s")
SWING_PHASES = ("swing", "strike", "wrap")  # the kick leg swings (balance's swing_free_axes, torso_swing_gains)
SUPPORT_MARGIN = 0.015  # [m] the desired CoP stays this far inside the sole
COP_MARGIN_RANGE = (-0.05, 0.03)  # [m] WboscConfig.support_cop_margin's range: 5 cm outside the sole's edges to 3 cm
# inside them (the sole is 8.8 cm wide: a box at least 2.8 cm wide)
MAX_TORSO_LEAN = 0.5  # [rad] the most a config may ask the torso to lean before the strike
MAX_TOUCHDOWN_WAIT = 0.5  # [s] the longest the plan waits for a late foot to touch down
# The black-box interface's measured share of the joint speed it feeds forward (interfaces.BlackBoxInterface), per
# timing preset; the rest is the previous cycle's fed-forward speed advanced by the WBOSC's q̈. At v6 the measured
# speed, a 36–48 ms round trip late, fed forward at the servo's damping made the robots drawn an extra cycle of
# latency chatter on their feet and fall (`nao-kick bench latency`); blended, v1's defaults on the tuning seeds
# 5000–5099 at v6 went from 30 % success, 14 % falls to 46 % / 6 % (share 0.35; 0.5: 38 % / 3 %; 0.2: 41 % / 11 %),
# recalibrated. At v5 the blend fell more (0.35: 46 % / 6 %, 0.5: 50 % / 5 % against the measured speed's 45 % / 0 %):
# there it stays 1. (0.35 for the most success; tuned with wbosc-cmm, applied to wbosc-cp too.) Per extra cycle of
# command delay (the latency probe's answer, WboscConfig.latency_probe): at v5 a robot of one cycle more kicked a third
# less far on the measured speed (straight kicks at a 1.4 m/s plan, the nominal spot, noise none, seeds 5000–5059: 1.65
# against 2.48 m; with 0.35 2.68 m, 0.6 1.97 m) — with 0.6 and a calibration of its own v1's defaults on the tuning
# seeds 5000–5199 (vision_model, the true delay given) went from 61 % success, 1 % falls to 72.5 % / 0 % (0.35: 69 %
# / 0 %), the delayed robots from 50.5 % to 70.5 %. Keyed by the timing's name, as the kick calibrations are: a Timing
# of another name feeds forward the measured speed.
BLACKBOX_MEASURED_SPEED_SHARE = {"v5": (1.0, 0.6), "v6": (0.35, 0.35)}  # per extra command delay: 0, 1 cycles
POSITION_JOINTS = ("LElbowYaw", "RElbowYaw", "LWristYaw", "RWristYaw", "LHand", "RHand")  # see WboscConfig
CROUCH = 0.025  # [m] the CoM is lowered this much on one leg: the lower hip gives the kick leg its reach
# Each balance controller's kick timing (WboscConfig.timing None). The centroidal-momentum balance shifts the weight
# in 0.5 s: command → contact 1.16 s median, against 1.61 s with the 0.8 s shift, 0.35 s lift and 0.35 s swing of
# before (v1 defaults, seeds 5000–5199, the old calibration: success 33 % [27, 40] against 22.5 % [17, 29], falls
# 2.5 % both; noise none: 45.5 % [39, 52] against 35 %, no fall). Capture-point balance fell in 30 % of those kicks
# with the 0.5 s shift (16 % with 0.8 s): it keeps 0.8 s and takes the shorter lift and swing (falls 13.5 %).
KICK_TIMINGS = {"cmm": KickTiming(shift=0.5), "cp": KickTiming()}
# the strike's CoM shift for a far ball (WboscConfig.strike_com_shift) [m]: wbosc-cp, its calibration measured with
# 0.02 m, fell in 50–100 % of the kicks from 2 and 4 cm beyond the nominal spot at every strike speed (0–33 % without)
STRIKE_COM_SHIFTS = {"cmm": 0.02, "cp": 0.0}


@dataclass
class CycleReferences:
    """What the plans ask of one control cycle at time t (``WboscKickController.references``)."""

    stance: str  # the foot that carries the robot
    single: bool  # one foot in the air
    swinging: bool  # the kick leg swings (swing, strike, wrap-up)
    striking: bool  # from the middle of the swing to the end of the strike (``strike_gains``)
    feet: dict[str, np.ndarray]  # soles' ground positions (robot frame, xy [m])
    com_xy: np.ndarray  # CoM ground reference [m]
    crouch: float  # 0…1 of CROUCH
    foot: str  # the foot in the air (the kick foot, or the support foot while it steps)
    p: np.ndarray  # that sole's position [m], velocity [m/s], acceleration [m/s²] (if single)
    v: np.ndarray
    a: np.ndarray
    yaw: float  # [rad]
    yaw_rate: float  # [rad/s]
    torso_pitch: float  # [rad] the torso-upright task's pitch (forward +)
    pitch: float = 0.0  # [rad] the kick sole's pitch (toe down +; KickPlan.sole_pitch), 0 while stepping
    pitch_rate: float = 0.0  # [rad/s]
    pitch_acceleration: float = 0.0  # [rad/s²]


@dataclass(frozen=True)
class WboscConfig:
    balance: str = "cmm"  # "cp" (capture point) | "cmm" (centroidal momentum)
    interface: str = "blackbox"  # "blackbox" | "integration"
    balance_first: bool = True
    balance_enabled: bool = True  # False: no balance task (the push experiment's "balance off")
    timing: KickTiming | None = None  # the kick's phase durations; None: its balance controller's (KICK_TIMINGS)
    step_timing: StepTiming = field(default_factory=StepTiming)
    support_steps: tuple[tuple[float, float], ...] = ()  # [m] (forward, outward)
    # support-foot steps tried, in this order, where the kick does not fit standing (see KickSearch.plan); () never
    # steps
    support_com_x: float = 0.065  # [m] CoM reference ahead of the support ankle on one leg: far forward in the
    # sole (it ends at 0.11 m), so the hip moves forward and gives the kick leg reach
    strike_com_shift: float | None = None  # [m] farther forward for the strike of a ball beyond the nominal spot, back
    # by the end of the recovery (kick_search.STRIKE_COM_FROM/FULL: where it starts and is whole); 0: never; None: its
    # balance controller's (STRIKE_COM_SHIFTS)
    strike_speed: float | None = None  # [m/s] fixed strike speed; None: from the kick calibration
    aim_correction: bool = True  # aim against the calibration's mean direction offset of the kick foot
    calibration_path: str | None = None  # None: the shipped calibration of this balance controller
    kick_gains: tuple[float, float] = (400.0, 40.0)
    strike_gains: tuple[float, float] | None = (900.0, 60.0)  # the kick-foot task's gains from the middle of the
    # swing to the end of the strike: the lagging foot's speed at the ball is the kick (a third farther at the
    # nominal spot); stiff throughout, the swing and the recovery fell on the randomized robot; None: kick_gains
    posture_gains: tuple[float, float] = (60.0, 12.0)
    torso_gains: tuple[float, float] | None = (80.0, 16.0)  # the torso-upright task (roll and pitch); None: off
    torso_swing_gains: tuple[float, float] | None = None  # its gains while the kick leg swings (None: torso_gains;
    # a torso left to swing back against the leg kicks farther but fell more on the randomized robot)
    torso_lean: float = 0.1  # [rad] the torso leans forward this far by the end of the retraction and is back
    # upright at the end of the recovery: the swing then tilts it back from forward, not from upright
    torso_below_kick: bool = False  # the torso-upright task below the kick foot (else right below balance)
    support_cop_margin: float | None = -0.03  # [m] on one foot, the solve keeps the support sole's CoP this far
    # inside its edges (negative: outside; wbosc.solve's cop_box); None: the CoP is free — in the randomized robot's
    # kicks the solve then asked for CoPs up to 0.5 m outside the sole, the foot tipped onto an edge, and every fall
    # of v1's default conditions on the tuning seeds 5000–5199 came after a support foot tipped > 30°. The model's
    # CoP is not the body's: bounded at the edge (0) the kick fell in 13 % of those episodes, at −0.01 m in 1 %, at
    # −0.02 / −0.03 / −0.04 m in 0 / 0.25 / 1 % of 5000–5399 (free 3.25 %), success 44–50 % throughout (free 49 %)
    contact_gains: tuple[float, float] = (100.0, 20.0)  # [1/s², 1/s] the feet on the ground held to where they
    # stand (flat, where they touched down): the support constraint's stabilization (see _contact_accelerations)
    interface_options: dict = field(default_factory=dict)  # keyword arguments of the interface (the black box's
    # drift_correction: BLACKBOX_MEASURED_SPEED_SHARE of the timing and the measured latency unless given)
    latency_probe: bool = True  # measure the robot's command latency at the kick's start (nao_kick.robot.latency:
    # a wrist yaw stepped for up to 4 cycles) and kick as calibrated for it: the black box's measured speed share and
    # the kick calibration of that many extra cycles; False: the timing's nominal latency throughout
    damping_compensation: float = 0.7  # the share of the identified servo damping D the interface feeds forward
    # (q_des = q + (τ + c·D·q̇)/K). With all of it the kick fell in 16 % of v1's default episodes (seeds
    # 5000–5079), with 0.85 / 0.7 / 0.5 in 6 / 3 / 4 %, success 21 / 25 / 23 / 20 % (the velocity feed-forward
    # acts a command delay late); the simulator's own kd (the gains before the identification) amounts to ≈ 0.9
    position_joints: tuple[str, ...] = POSITION_JOINTS  # held where they were measured at the reset, not driven
    # through the interface: what they turn is so light (forearm about its axis 5e-4 kg·m², hand 7e-5, fingers ≈ 0)
    # that the WBOSC asks them for almost no torque and the interface's q_des ≈ q + c·D·q̇/K has the servo chase
    # its own delayed, noisy reading (at v6 the hands swung between their limits every cycle); () drives every
    # joint through the interface
    predict_state: bool = True  # run the WBOSC on the state predicted for when the command takes effect
    prediction_horizon_s: float | None = None  # [s] how far ahead (with the last cycle's q̈); None: the command
    # delay (one cycle), the horizon the kick was tuned at; `nao-kick bench latency` shows it falling with more or less
    backend: str = "auto"  # "compiled" (the control cycle in C++: kick_cycle.hpp) | "python" (the reference
    # modules) | "auto": compiled where it is built; both command the same kick (tests/test_wbosc_core.py)

    def __post_init__(self) -> None:
        if self.balance not in BALANCE_CONTROLLERS:
            raise ValueError(f"balance must be one of {sorted(BALANCE_CONTROLLERS)}, got {self.balance!r}")
        if self.timing is None:
            object.__setattr__(self, "timing", KICK_TIMINGS[self.balance])
        if self.strike_com_shift is None:
            object.__setattr__(self, "strike_com_shift", STRIKE_COM_SHIFTS[self.balance])
        if self.backend not in ("auto", "compiled", "python"):
            raise ValueError(f"backend must be 'auto', 'compiled' or 'python', got {self.backend!r}")
        for name in ("timing", "step_timing"):
            for phase, duration in dataclasses.asdict(getattr(self, name)).items():
                if not (math.isfinite(duration) and duration > 0.0):
                    raise ValueError(f"{name}.{phase} must be a duration > 0 s, got {duration}")
        if not abs(self.torso_lean) <= MAX_TORSO_LEAN:
            raise ValueError(f"torso_lean must be within ±{MAX_TORSO_LEAN} rad, got {self.torso_lean}")
        if not 0.0 <= self.damping_compensation <= 1.5:
            raise ValueError(f"damping_compensation must be in [0, 1.5], got {self.damping_compensation}")
        for name in ("kick_gains", "strike_gains", "posture_gains", "torso_gains", "torso_swing_gains",
                     "contact_gains"):
            gains = getattr(self, name)
            if gains is not None and (len(gains) != 2 or min(gains) < 0):
                raise ValueError(f"{name} must be two gains (kp, kd) ≥ 0, got {gains}")
        if self.interface not in INTERFACES:
            raise ValueError(f"interface must be one of {sorted(INTERFACES)}, got {self.interface!r}")
        unknown = [name for name in self.position_joints if name not in LOLA_JOINTS]
        if unknown:
            raise ValueError(f"position_joints: {unknown} are not LoLA joints")
        if self.prediction_horizon_s is not None and not 0.0 <= self.prediction_horizon_s <= 0.1:
            raise ValueError(f"prediction_horizon_s must be in [0, 0.1] s, got {self.prediction_horizon_s}")
        if self.strike_speed is not None and not self.strike_speed > 0:
            raise ValueError(f"strike_speed must be > 0 m/s, got {self.strike_speed}")
        if self.support_cop_margin is not None and not (
                COP_MARGIN_RANGE[0] <= self.support_cop_margin <= COP_MARGIN_RANGE[1]):
            raise ValueError(f"support_cop_margin must be in [{COP_MARGIN_RANGE[0]}, {COP_MARGIN_RANGE[1]}] m "
                             f"(negative: outside the sole's edges), got {self.support_cop_margin}")
        for step in self.support_steps:
            if len(step) != 2 or not (abs(step[0]) <= MAX_SUPPORT_STEP and 0.0 <= step[1] <= MAX_SUPPORT_STEP):
                raise ValueError(f"support_steps: each a (forward, outward ≥ 0) pair within {MAX_SUPPORT_STEP} m, "
                                 f"got {step}")
        sole_back, sole_front = nao.SOLE_CENTER_X - nao.SOLE_SIZE[0] / 2, nao.SOLE_CENTER_X + nao.SOLE_SIZE[0] / 2
        if not sole_back + SUPPORT_MARGIN <= self.support_com_x <= sole_front - SUPPORT_MARGIN:
            raise ValueError(f"support_com_x must lie inside the sole ({sole_back + SUPPORT_MARGIN:.3f}…"
                             f"{sole_front - SUPPORT_MARGIN:.3f} m), got {self.support_com_x}")
        most = sole_front - SUPPORT_MARGIN - self.support_com_x
        if not 0.0 <= self.strike_com_shift <= most:
            raise ValueError(f"strike_com_shift must be in [0, {most:.3f}] m (support_com_x + it inside the sole), "
                             f"got {self.strike_com_shift}")


INTERFACES = {"blackbox": BlackBoxInterface, "integration": IntegrationInterface}  # WboscConfig.interface


def interface_arguments(config: WboscConfig, timing: str, extra_delay: int = 0) -> dict:
    """The τ → position interface's keyword arguments at the timing preset named ``timing`` on a robot of
    ``extra_delay`` cycles more command delay, every one resolved: its defaults, the black box's
    ``BLACKBOX_MEASURED_SPEED_SHARE`` of the timing and delay (1 for a timing of no preset), then
    ``config.interface_options``."""
    parameters = list(inspect.signature(INTERFACES[config.interface]).parameters.values())[1:]  # after the gains
    arguments = {p.name: p.default for p in parameters}
    if config.interface == "blackbox":
        shares = BLACKBOX_MEASURED_SPEED_SHARE.get(timing, (1.0,))
        arguments["drift_correction"] = shares[min(extra_delay, len(shares) - 1)]
    unknown = sorted(set(config.interface_options) - set(arguments))
    if unknown:
        raise ValueError(f"interface_options: {unknown} are not arguments of the {config.interface} interface "
                         f"({sorted(arguments)})")
    return {**arguments, **config.interface_options}


def calibration_paths(config: WboscConfig, timing: str) -> tuple[Path, ...] | None:
    """The kick calibrations the controller loads at the timing preset ``timing``, one per extra command delay
    (0 … ``MAX_EXTRA_CYCLES``): ``config.calibration_path`` for every delay, else the shipped one of its balance
    controller, timing and delay, else its timing's one (of both kinds of robot: v6); a timing of no preset (which
    feeds forward the measured speed at every delay) the 100 Hz one of no extra delay for every delay; None where
    the config needs none (a fixed strike speed, no aim correction)."""
    if config.strike_speed is not None and not config.aim_correction:
        return None
    if config.calibration_path:
        return (Path(config.calibration_path),) * (MAX_EXTRA_CYCLES + 1)

    own = default_calibration_path(config.balance, timing)
    if not own.exists():  # a timing of no preset: the 100 Hz kick as measured on robots of its own delay
        return (default_calibration_path(config.balance),) * (MAX_EXTRA_CYCLES + 1)
    delayed = [default_calibration_path(config.balance, timing, extra) for extra in range(MAX_EXTRA_CYCLES + 1)]
    return tuple(path if path.exists() else own for path in delayed)


def base_fingerprint(config: WboscConfig, timing: str) -> dict:
    """What the WBOSC kick computes from besides its code, JSON-valued: the configuration, the interface's arguments
    at the timing preset ``timing`` per extra command delay (``interface_arguments``), and the SHA-256 of the servo
    identification and of the kick calibrations it loads (one per extra delay). A residual holds only on the base it
    was trained on: policy cards and robot bundles record this, and what runs them compares it (``check_base``)."""
    paths = calibration_paths(config, timing)
    fields = dataclasses.asdict(config)
    del fields["calibration_path"]  # where the file lies is no matter: its hash is recorded
    per_delay = [interface_arguments(config, timing, extra) for extra in range(MAX_EXTRA_CYCLES + 1)]
    fingerprint = {"config": fields, "timing": timing,
                   "interface": {"kind": config.interface, **per_delay[0]},
                   "interface_with_extra_delay": per_delay[1:],
                   "servo_gains_sha256": hashlib.sha256(default_gains_path().read_bytes()).hexdigest(),
                   "kick_calibration_sha256": None if paths is None else [
                       hashlib.sha256(path.read_bytes()).hexdigest() for path in paths]}
    return json.loads(json.dumps(fingerprint, default=_json_scalar))


def _json_scalar(value: object) -> object:
    """A numpy scalar as its Python value; anything else JSON cannot hold is an error (not its str)."""
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"the base fingerprint cannot hold {value!r} ({type(value).__name__})")


def check_base(recorded: dict, current: dict, what: str, remedy: str) -> None:
    """``ValueError`` naming every entry in which a recorded ``base_fingerprint`` (of a policy card or bundle, ``what``)
    differs from the one this code builds, and what to do (``remedy``); nothing if they agree."""
    changed = fingerprint_differences(recorded, current)
    if changed:
        raise ValueError(f"{what} was made on another base WBOSC than this code builds ({remedy}): "
                         + "; ".join(changed))


def fingerprint_differences(recorded: dict, current: dict, prefix: str = "") -> list[str]:
    """The entries in which two ``base_fingerprint``s differ, one line each (``key.path: recorded → current``)."""
    lines = []
    for key in sorted(set(recorded) | set(current), key=str):
        a, b, name = recorded.get(key), current.get(key), f"{prefix}{key}"
        if isinstance(a, dict) and isinstance(b, dict):
            lines += fingerprint_differences(a, b, f"{name}.")
        elif a != b:
            lines.append(f"{name}: {a!r} → {b!r}")
    return lines


_SOLE_HALF = np.array(nao.SOLE_SIZE) / 2 - SUPPORT_MARGIN  # [m] half the sole, less the CoP margin


def sole_cop_box(side: float, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """The CoP box (lo, hi) [m] of a sole in its own frame (x forward, y left), ``margin`` inside its edges;
    ``side`` +1 left, −1 right."""
    middle = np.array((nao.SOLE_CENTER_X, side * nao.SOLE_CENTER_Y_OUTBOARD))
    half = np.array(nao.SOLE_SIZE) / 2 - margin
    return middle - half, middle + half


def _sole_box(center: np.ndarray, side: float) -> tuple[np.ndarray, np.ndarray]:
    """The balance law's support box (lo, hi) [m] of a flat sole whose frame stands at ``center`` (robot frame, its
    yaw ignored), ``SUPPORT_MARGIN`` inside its edges."""
    lo, hi = sole_cop_box(side, SUPPORT_MARGIN)
    return center[:2] + lo, center[:2] + hi


class WboscKickController:
    """The WBOSC kick for the robot ``spec``; ``planner`` runs its plan search (default: ``InlinePlanner()``, in
    the control cycle that asks for the plan; the robot's runtime passes a ``ProcessPlanner``)."""

    def __init__(self, spec: RobotSpec, config: WboscConfig | None = None, planner: Planner | None = None) -> None:
        self.spec, self.config = spec, config or WboscConfig()
        self.dyn = NaoDynamics()  # planning, and the hot path of the python backend
        use_core = self.config.backend == "compiled" or (self.config.backend == "auto" and compiled.available())
        self.backend = "compiled" if use_core else "python"
        self.core = compiled.make_core(self.dyn, spec.control_dt) if use_core else None
        self.estimator = (compiled.CompiledEstimator(self.core) if use_core
                          else StateEstimator(self.dyn, spec.control_dt))
        self.balance = BALANCE_CONTROLLERS[self.config.balance]()
        identified = ServoGains.load()
        gains = ServoGains(identified.K, [self.config.damping_compensation * d for d in identified.D])
        self.interface = INTERFACES[self.config.interface](gains, **interface_arguments(self.config, spec.timing))
        self.torso = (OrientationTask("torso", "torso", self.dyn, *self.config.torso_gains, axes=(0, 1))
                      if self.config.torso_gains is not None else None)
        self.posture = PostureTask(self.dyn, *self.config.posture_gains)
        self.posture.target = np.array([nao.HOME_POSE[n] for n in LOLA_JOINTS])
        # an index array: a list is converted on every use (≈ 5 µs a cycle, cold, against ≈ 1 µs)
        self._position_joints = np.array([LOLA_JOINTS.index(name) for name in self.config.position_joints], np.intp)
        self._gaze_camera = self.dyn.frame_id("CameraBottom_frame")
        self._head = [LOLA_JOINTS.index("HeadYaw"), LOLA_JOINTS.index("HeadPitch")]
        self._head_q = np.asarray(self.dyn.lola_q)[self._head]
        self._head_limits = (LOWER[self._head].tolist(), UPPER[self._head].tolist())
        self.kick_tasks = {side: FrameTask(f"kick_{side}", f"{side[0]}_sole", self.dyn, *self.config.kick_gains)
                           for side in ("left", "right")}
        self.soles = {"left": self.dyn.frame_id("l_sole"), "right": self.dyn.frame_id("r_sole")}
        self.hips = {"left": self.dyn.frame_id("LThigh"), "right": self.dyn.frame_id("RThigh")}
        self._slices = {k: slice(*v) for k, v in spec.observation_layout.items()}
        self._time_index = self._slices["time"].start
        self._visible_index = self._slices["ball_visible"].start
        self._ball_index = self._slices["ball_position"].start
        paths = calibration_paths(self.config, spec.timing)
        loaded = {path: KickCalibration.load(path) for path in dict.fromkeys(paths or ())}  # a file shared: once
        self.calibrations = tuple(loaded[path] for path in paths) if paths is not None else None
        self.search = KickSearch(self.config, self.calibrations)
        # the black box's measured speed share per extra command delay (None: the interface's own, throughout)
        self._shares = (tuple(interface_arguments(self.config, spec.timing, e)["drift_correction"]
                              for e in range(MAX_EXTRA_CYCLES + 1))
                        if self.config.interface == "blackbox" and self.config.latency_probe else None)
        self._probe_index = self._slices["joint_position"].start + LatencyProbe.joint
        self.extra_delay = 0  # [cycles] the robot's command delay beyond its timing's (the probe's answer)
        self.planner = planner if planner is not None else InlinePlanner()
        self.planner.start(self.search)
        self._stiffness_action = np.ones(spec.action_size - NUM_LOLA_JOINTS) if spec.control_stiffness else None
        self.cycle = compiled.make_kick_cycle(self.core, **self._cycle_settings()) if use_core else None

    def _cop_boxes(self) -> list[np.ndarray]:
        """Each sole's CoP box (lo_x, lo_y, hi_x, hi_y) [m] on one foot (``sole_cop_box``); [] if the CoP is free."""
        margin = self.config.support_cop_margin
        return [] if margin is None else [np.concatenate(sole_cop_box(side, margin)) for side in (1.0, -1.0)]

    def _cycle_settings(self) -> dict:
        """The compiled cycle's constants (``CycleConfig`` in kick_cycle.hpp): this controller's."""
        c, b, i, s = self.config, self.balance, self.interface, self.spec.observation_layout
        gains = {"k_xi": b.k_xi, "kp_z": b.kp_z, "kd_z": b.kd_z} if isinstance(b, CapturePointBalance) else {
            "kp": b.kp, "kd": b.kd}
        swing = c.torso_swing_gains or c.torso_gains
        torso = {"torso": True, "torso_frame": self.torso.frame_id, "torso_kp": c.torso_gains[0],
                 "torso_kd": c.torso_gains[1], "torso_swing_kp": swing[0], "torso_swing_kd": swing[1],
                 "torso_lean": c.torso_lean} if self.torso is not None else {}
        integration = {"lookahead": i.lookahead, "pure": i.pure} if isinstance(i, IntegrationInterface) else {}
        return {"obs_time": self._time_index, "obs_joints": s["joint_position"][0], "obs_gyro": s["gyroscope"][0],
                "obs_angles": s["torso_angles"][0], "obs_fsr": s["fsr"][0], "obs_ball_visible": self._visible_index,
                "obs_ball": self._ball_index, "dt": self.spec.control_dt,
                "command_delay": self.prediction_horizon,
                "predict_state": c.predict_state,
                "balance_enabled": c.balance_enabled, "balance_first": c.balance_first,
                "capture_point": isinstance(b, CapturePointBalance), **gains, "k_angular": b.k_angular,
                "angular_rows_standing": b.angular_rows[False], "angular_rows_swinging": b.angular_rows[True],
                **torso, "torso_below_kick": c.torso_below_kick, "kick_kp": c.kick_gains[0], "kick_kd": c.kick_gains[1],
                "strike_kp": (c.strike_gains or c.kick_gains)[0], "strike_kd": (c.strike_gains or c.kick_gains)[1],
                "posture_kp": self.posture.kp, "posture_kd": self.posture.kd, "posture_target": self.posture.target,
                "contact_kp": c.contact_gains[0], "contact_kd": c.contact_gains[1],
                "max_touchdown_wait": MAX_TOUCHDOWN_WAIT,
                "camera_frame": self._gaze_camera, "head_joints": self._head, "head_q": self._head_q.tolist(),
                "head_lower": self._head_limits[0], "head_upper": self._head_limits[1],
                "ball_radius": nao.BALL_RADIUS, "soles": [self.soles["left"], self.soles["right"]],
                "crouch": CROUCH, "step_com_inward": STEP_COM_INWARD,
                "sole_center_x": nao.SOLE_CENTER_X, "sole_center_y_outboard": nao.SOLE_CENTER_Y_OUTBOARD,
                "sole_half": _SOLE_HALF, "cop_boxes": self._cop_boxes(),
                "integration": isinstance(i, IntegrationInterface), "drift_correction": i.alpha, **integration,
                "K": i.K, "D": i.D, "home": HOME, "lower": LOWER, "upper": UPPER,
                "stiffness_actions": 0 if self._stiffness_action is None else len(self._stiffness_action)}

    # ------------------------------------------------------------------ API
    def use_planner(self, planner: Planner) -> None:
        """Run the plan search on ``planner`` from now on (the one before is closed; a search it had in flight is
        lost, and asked for again where still needed)."""
        self.planner.close()
        self.planner = planner
        planner.start(self.search)
        if hasattr(self, "pose"):  # in an episode
            planner.reset(self.pose)

    @property
    def calibration(self) -> KickCalibration | None:
        """The kick calibration of the robot's measured latency (``extra_delay``)."""
        return self.search.calibration_for(self.extra_delay)

    @property
    def probing(self) -> bool:
        """Whether the latency probe still steps its joint (``nao_kick.robot.latency``)."""
        return self._probe is not None and self._probe.active

    def _use_latency(self, extra_delay: int) -> None:
        """Kick as calibrated for ``extra_delay`` extra cycles of command delay from this cycle on: the black box's
        measured speed share now, the kick calibration from the next plan (``_replan`` asks for one while the plan in
        effect was made with another calibration and the foot has not lifted)."""
        self.extra_delay = extra_delay
        self._plan_made_for(self._plan_extra_delay)
        if self._shares is not None:
            self.interface.alpha = self._shares[extra_delay]  # (the python cycle's; the compiled one's is its own)
            if self.cycle is not None:
                self.cycle.set_drift_correction(self._shares[extra_delay])

    def _plan_made_for(self, extra_delay: int) -> None:
        """The plan in effect was made with the calibration of ``extra_delay`` extra cycles: recorded as the robot's
        own where the two share their calibration (v6: one for every robot), so that only another calibration asks
        for a re-plan."""
        same = self.search.calibration_for(extra_delay) is self.search.calibration_for(self.extra_delay)
        self._plan_extra_delay = self.extra_delay if same else extra_delay

    @property
    def planner_errors(self) -> int:
        """Plan searches of this episode that failed (``PlannerError``: the kick went on with its plan)."""
        return self._planner_errors

    def reset(self, obs: np.ndarray) -> None:
        """A new episode from its first observation (the kick command and the ball estimate are in it)."""
        o = self._parse(obs)
        self._held_action = targets_to_action(o["joint_position"])[self._position_joints].astype(np.float32)
        self.estimator.reset(o["joint_position"], o["torso_angles"], o["fsr"])
        self.interface.reset()
        self.dyn.update(self.estimator.q, self.estimator.v)
        self._feet_start = {s: self.dyn.frame_pose(f).translation.copy() for s, f in self.soles.items()}
        # the hips on one leg, as plans expect them: the CoM moved support_com_x ahead of the ankle, crouched
        # (from the standing pose, so a plan remade while the robot moves sees the same reach)
        on_one_leg = np.array((self.config.support_com_x - self.dyn.com[0], 0.0, -CROUCH))
        self.pose = StandingPose({s: p.copy() for s, p in self._feet_start.items()},
                                 {s: self.dyn.frame_pose(f).translation + on_one_leg for s, f in self.hips.items()})
        self.planner.reset(self.pose)
        self.com_height = float(self.dyn.com[2])
        if self.cycle is not None:
            self.cycle.reset(self._feet_start["left"][:2], self._feet_start["right"][:2], self.com_height)
        self.step: SupportStep | None = None  # planning reads the feet, which a step would move
        # the plan's clock runs behind the episode's by _delay [s] while a late foot is awaited (ahead of it
        # after an early touchdown); a kick starts at the ball's first sight
        self._delay = 0.0
        self._waiting_since: float | None = None  # [s] since when a late foot is awaited
        self._waited = [False, False]  # the kick's put-down, the support step's: its wait is over
        self._ball_seen = bool(o["ball_visible"][0] > 0)
        self._plan_extra_delay = 0  # the extra delay the plan in effect was made for
        self._use_latency(0)  # until the probe has measured it
        self._probe = (LatencyProbe(self.spec.command_delay_cycles + self.spec.sensor_delay_cycles + 1)
                       if self.config.latency_probe else None)
        if self._probe is not None:
            self._probe.start(float(o["joint_position"][LatencyProbe.joint]))
        self._cycle = 0  # control cycles since the reset (the planner's clock)
        self._planner_errors = 0
        latency = self.planner.latency_cycles
        if latency == 0:  # the first plan now (waiting for the ball's first sight if it is not seen)
            self._submit(o, t_start=0.0 if self._ball_seen else WAITING_START)
            self._set_plan(*self.planner.take(0)[1])
        else:  # the planner's: until its plan is due, one kick planned at the look spot waits
            self._set_plan(*self.search.waiting_plan(o["command"], self.pose))
            if self._ball_seen:
                self._submit(o, t_start=latency * self.spec.control_dt)
        # the python backend's state (the compiled cycle keeps its own)
        self.last_qdd: np.ndarray | None = None  # the previous cycle's constrained accelerations
        # the last solve's (q, v, support frame ids, tasks in priority order), for inspection and benchmarks
        self.last_problem: tuple | None = None  # (q, v, contacts, tasks, contact accelerations, CoP box) of the
        # last Python solve (bench.wbosc replays it)
        self._failures = 0

    @property
    def plan_delay(self) -> float:
        """How far [s] the plan's clock runs behind the episode's (waiting for a late foot; < 0 after an early
        touchdown), as of the last control cycle."""
        return self.cycle.delay if self.cycle is not None else self._delay

    @property
    def prediction_horizon(self) -> float:
        """How far [s] ahead of the reading the WBOSC predicts the state it solves at
        (``WboscConfig.prediction_horizon_s``, by default the command delay)."""
        horizon = self.config.prediction_horizon_s
        return self.spec.command_delay_cycles * self.spec.control_dt if horizon is None else horizon

    @property
    def failures(self) -> int:
        """Control cycles of this episode whose solve broke down (the posture held instead)."""
        return self.cycle.failures if self.cycle is not None else self._failures

    def act(self, obs: np.ndarray) -> np.ndarray:
        t = float(obs[self._time_index])
        probing = self.probing
        if probing and self._cycle > 0:  # this reading came after the command of the cycle before
            extra = self._probe.observe(self._cycle - 1, obs.item(self._probe_index))
            if extra:
                self._use_latency(extra)
        self._replan(obs, t)
        self._take_plan(t)
        self._cycle += 1
        action = self.cycle.act(obs) if self.cycle is not None else self._python_cycle(obs, t)
        action[self._position_joints] = self._held_action
        if probing:
            self._probe_command(action)
        return action

    def _probe_command(self, action: np.ndarray) -> None:
        """Step the latency probe's joint in this cycle's ``action`` (in place) as the probe asks."""
        j = LatencyProbe.joint
        targets = action_to_targets(action[:NUM_LOLA_JOINTS].astype(np.float64))
        targets[j] = self._probe.target(self._cycle - 1, targets[j])
        action[j] = targets_to_action(targets)[j]

    def _python_cycle(self, obs: np.ndarray, t: float) -> np.ndarray:
        """The control cycle in Python (the compiled cycle's reference): the action for ``obs`` at time t [s]."""
        o = self._parse(obs)
        q, v = self.estimator.update(o["joint_position"], o["gyroscope"], o["torso_angles"], o["fsr"])
        t = self._plan_time(t, self.estimator.down)
        delay = self.prediction_horizon
        joints = o["joint_position"]
        if self.config.predict_state and self.last_qdd is not None and delay > 0:
            # the command acts after the delay: predict the state there with the previous command's q̈
            qdd = self.last_qdd
            q = pin.integrate(self.dyn.model, q, v * delay + 0.5 * qdd * delay * delay)
            v = v + qdd * delay
            joints = q[self.dyn.lola_q]
        ball = o["ball_position"] if o["ball_visible"][0] > 0 else self.plan.ball_xy
        sol = self._solve_at(q, v, t, ball)
        if sol is None:  # the estimate or the solve broke down (a fall under way): hold the posture, stiff
            self.last_qdd = None
            self._failures += 1
            return self._action(o["joint_position"])
        torque, qdd = sol
        self.last_qdd = qdd
        act = self.dyn.lola_v
        return self._action(self.interface.targets(joints, v[act], torque, qdd[act], self.spec.control_dt))

    def plan_features(self, t: float) -> np.ndarray:
        """The kick's plan as the last control cycle at episode time t [s] saw it (``PLAN_FEATURES``): the phase
        one-hot, whether a support step is under way, the kick foot (+1 left, −1 right), the strike speed [m/s],
        the aim [rad] (robot frame) and the plan's clock since the kick's start [s] (−1 before the ball is seen)."""
        plan, step = self.plan, self.step
        tau = t - self.plan_delay
        out = np.zeros(len(PLAN_FEATURES))
        out[KICK_PHASES.index(plan.phase(tau))] = 1.0
        out[len(KICK_PHASES):] = (float(step is not None and tau < step.t_done), 1.0 if plan.foot == "left" else -1.0,
                                  plan.foot_speed, plan.direction,
                                  -1.0 if plan.t_start >= WAITING_START else max(tau - plan.t_start, -1.0))
        return out

    def _replan(self, obs: np.ndarray, t: float) -> None:
        """Ask for a plan at the ball's first sight, or when its estimate moved before the kick foot lifts (not
        while a search is in flight)."""
        if not obs.item(self._visible_index) > 0 or self.planner.pending:  # (item: a Python float, cheaply)
            return
        if not self._ball_seen:  # first sight: the kick starts when its plan takes effect
            self._ball_seen = True
            self._submit(self._parse(obs), t_start=t - self.plan_delay + self.planner.latency_cycles
                         * self.spec.control_dt)
            return
        x, y = self._plan_ball
        moved = math.hypot(obs.item(self._ball_index) - x, obs.item(self._ball_index + 1) - y) > REPLAN_DISTANCE
        if not moved and self._plan_extra_delay == self.extra_delay:  # (a new latency asks for its calibration)
            return
        t -= self.plan_delay
        first = self.step if self.step is not None else self.plan
        if t < first.t_lift:
            self._submit(self._parse(obs), foot=self.plan.foot, t_start=first.t_start)
        elif t < self.plan.t_lift:  # the support step is under way: remake the kick from where it ends
            self._submit(self._parse(obs), foot=self.plan.foot, step=self.step)

    def _submit(self, o: dict[str, np.ndarray], foot: str | None = None, step: SupportStep | None = None,
                t_start: float = 0.0) -> None:
        ball = o["ball_position"].copy() if o["ball_visible"][0] > 0 else None
        try:
            self.planner.submit(PlanRequest(ball, o["command"].copy(), foot, step, t_start, self.extra_delay),
                                self._cycle)
        except PlannerError:  # (a planner process that has died) the kick goes on with its plan
            self._planner_failed()

    def _planner_failed(self) -> None:
        self._planner_errors += 1
        if self.plan.t_start >= WAITING_START:  # the first sight's plan never came: asked for again as such
            self._ball_seen = False

    def _take_plan(self, t: float) -> None:
        """The planner's result, if it is due this cycle; a re-plan is dropped if the foot it would have changed
        has lifted meanwhile (only a planner with latency keeps it waiting that long)."""
        try:
            taken = self.planner.take(self._cycle)
        except PlannerError:  # the search failed or was given up: the kick goes on with its plan (and may ask again)
            self._planner_failed()
            return
        if taken is None:
            return
        request, (step, plan) = taken
        tau = t - self.plan_delay
        if request.step is not None:
            if tau >= self.plan.t_lift:
                return
        elif request.foot is not None and tau >= (self.step if self.step is not None else self.plan).t_lift:
            return
        self._set_plan(step, plan)
        self._plan_made_for(request.extra_delay)

    def _plan_time(self, t: float, down: list[bool]) -> float:
        """The plan's time at episode time t [s], given which feet are down (``down``: left, right): a foot that
        touches down early in its put-down skips to its settling, and the plan waits at the end of single support
        for a foot that has not touched down — until the FSRs first feel it there, ``MAX_TOUCHDOWN_WAIT`` at most.
        One wait per put-down (the support step's, the kick's): a foot felt after the put-down's end and then not
        (it bounces, or carries too little weight to be felt) does not stop the clock again, nor turn it back."""
        tau = t - self._delay
        step = self.step
        # the step's foot is the one in question until the step ends, and while its touchdown is awaited after that
        stepping = step is not None and (tau < step.t_done or (tau < step.t_done + MAX_TOUCHDOWN_WAIT
                                                                and not self._waited[True]))
        motion = step if stepping else self.plan
        t_place, t_end = (step.t_apex, step.t_done) if stepping else (self.plan.t_recovered, self.plan.t_placed)
        foot_down = down[0 if motion.foot == "left" else 1]
        if t_place <= tau < motion.t_landed and foot_down:  # early: it settles from now
            tau = motion.t_landed
        elif t_end <= tau < t_end + MAX_TOUCHDOWN_WAIT and not self._waited[stepping]:  # late: keep pressing it down
            if self._waiting_since is None:
                self._waiting_since = t
            if not foot_down and t - self._waiting_since < MAX_TOUCHDOWN_WAIT:
                tau = t_end - 1e-9
            else:  # felt, or waited long enough: the plan goes on, and this put-down is not waited for again
                self._waited[stepping] = True
                self._waiting_since = None
        self._delay = t - tau
        return tau

    def _set_plan(self, step: SupportStep | None, plan: KickPlan) -> None:
        self.step, self.plan = step, plan
        self._plan_ball = tuple(plan.ball_xy.tolist())  # [m] the ball the plan was made for (each cycle compares)
        if self.cycle is not None:
            self.cycle.set_plan(compiled.kick_spec(plan), compiled.step_spec(step))

    def references(self, t: float) -> CycleReferences:
        """What the plans ask of the control cycle at time t [s]."""
        plan, step = self.plan, self.step
        stepping = step is not None and t < step.t_done
        motion = step if stepping else plan  # what moves the foot in the air now
        feet = self._feet_at(t)
        com_xy, crouch = self._com_reference(t, feet)
        single = motion.single_support(t)
        p, v, a, yaw, yaw_rate = motion.foot_reference(t)
        striking = not stepping and 0.5 * (plan.t_retracted + plan.t_strike) <= t < plan.t_through
        return CycleReferences(self._stance_foot(t), single, plan.phase(t) in SWING_PHASES, striking, feet, com_xy,
                               crouch, motion.foot, p, v, a, yaw, yaw_rate,
                               0.0 if stepping else self._torso_pitch(t),
                               *((0.0, 0.0, 0.0) if stepping else plan.sole_pitch(t)))

    def _torso_pitch(self, t: float) -> float:
        """The torso's pitch reference [rad] at plan time t: leaning forward (``torso_lean``) from the kick's
        start to the end of the retraction, held to the strike, upright again by the end of the recovery."""
        plan, lean = self.plan, self.config.torso_lean
        if t < plan.t_strike:
            return lean * smoothstep((t - plan.t_start) / (plan.t_retracted - plan.t_start))
        return lean * (1.0 - smoothstep((t - plan.t_strike) / (plan.t_recovered - plan.t_strike)))

    def _solve_at(self, q: np.ndarray, v: np.ndarray, t: float, ball_xy: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray] | None:
        """The prioritized torques (LoLA order) [N·m] and the accelerations q̈ they produce at state (q, v) and
        plan time t, the head turned towards the ball estimate ``ball_xy``; ``None`` if the solve breaks down."""
        r = self.references(t)
        dyn = self.dyn
        dyn.update(q, v)
        self._look_at(q, ball_xy)
        com_height = self.com_height - CROUCH * r.crouch
        if r.single:
            polygon = _sole_box(r.feet[r.stance], side_sign(r.stance))
            contacts = [self.soles[r.stance]]
        else:
            lo_l, hi_l = _sole_box(r.feet["left"], 1.0)
            lo_r, hi_r = _sole_box(r.feet["right"], -1.0)
            polygon = (np.minimum(lo_l, lo_r), np.maximum(hi_l, hi_r))
            contacts = [self.soles["left"], self.soles["right"]]
        balance = self.balance.update(dyn, r.com_xy, com_height, polygon, r.swinging)
        if self.torso is not None:  # upright (leaning as the plan asks): roll 0, the yaw left as it is
            rot = dyn.frame_pose(self.torso.frame_id).rotation
            self.torso.target = pin.rpy.rpyToMatrix(0.0, r.torso_pitch, math.atan2(rot[1, 0], rot[0, 0]))
            swing_gains = self.config.torso_swing_gains
            self.torso.kp, self.torso.kd = swing_gains if r.swinging and swing_gains else self.config.torso_gains
        if not self.config.balance_enabled:
            upper = [] if self.torso is None else [self.torso]
        else:
            upper = [balance] if self.torso is None else [balance, self.torso]
        tasks = list(upper)
        if r.single:
            task = self.kick_tasks[r.foot]
            task.kp, task.kd = self.config.strike_gains if r.striking and self.config.strike_gains \
                else self.config.kick_gains
            # the sole turned by the yaw, then pitched about its own y axis y' = (−sin yaw, cos yaw, 0)
            c, s = math.cos(r.yaw), math.sin(r.yaw)
            omega = (-s * r.pitch_rate, c * r.pitch_rate, r.yaw_rate)
            omega_dot = (-s * r.pitch_acceleration - c * r.pitch_rate * r.yaw_rate,
                         c * r.pitch_acceleration - s * r.pitch_rate * r.yaw_rate, 0.0)
            task.set_target(r.p, pin.rpy.rpyToMatrix(0.0, r.pitch, r.yaw), np.concatenate((r.v, omega)),
                            np.concatenate((r.a, omega_dot)))
            if self.torso is not None and self.config.torso_below_kick:
                lead = upper[:-1]  # balance, if on
                tasks = [*lead, task, self.torso] if self.config.balance_first else [task, *lead, self.torso]
            else:
                tasks = [*upper, task] if self.config.balance_first else [task, *upper]
        tasks.append(self.posture)
        margin = self.config.support_cop_margin
        cop_box = sole_cop_box(side_sign(r.stance), margin) if r.single and margin is not None else None
        contact_acceleration = self._contact_accelerations(contacts, v)
        self.last_problem = (q, v, contacts, tasks, contact_acceleration, cop_box)
        try:
            with np.errstate(over="ignore", invalid="ignore"):  # a diverged estimate: non-finite, caught below
                sol = solve(dyn, contacts, tasks, contact_acceleration, cop_box)
        except np.linalg.LinAlgError:
            return None
        torque, qdd = sol.torque, sol.qdd
        return (torque, qdd) if math.isfinite(float(torque.sum()) + float(qdd.sum())) else None  # no inf, no NaN

    def _contact_accelerations(self, contacts: list[int], v: np.ndarray) -> np.ndarray:
        """The support feet's desired accelerations (6 per foot, ``dyn.update`` first): a PD (``contact_gains``)
        towards where each stands (``StateEstimator.ground_pose``: flat, where it touched down). The support
        constraint alone (no acceleration) lets a foot that the model thinks fixed but that tilts onto an edge or
        whose kinematics drift (encoder offsets) drift on; this brings it back flat."""
        kp, kd = self.config.contact_gains
        out = []
        for frame in contacts:
            ground = self.estimator.ground_pose(0 if frame == self.soles["left"] else 1)
            now = self.dyn.frame_pose(frame)
            error = np.concatenate((ground.translation - now.translation, pin.log3(ground.rotation @ now.rotation.T)))
            out.append(kp * error - kd * (self.dyn.frame_jacobian(frame) @ v))
        return np.concatenate(out)

    def _look_at(self, q: np.ndarray, ball_xy: np.ndarray) -> None:
        """Posture targets of HeadYaw/HeadPitch that centre the ball in the bottom camera (the ball near the
        feet is at the edge of its 61° × 48° view with the head straight)."""
        camera = self.dyn.frame_pose(self._gaze_camera)
        x, y, z = (np.array((ball_xy[0], ball_xy[1], nao.BALL_RADIUS)) - camera.translation) @ camera.rotation  # camera
        errors = (math.atan2(y, x), math.atan2(-z, math.hypot(x, y)))  # yaw, pitch (+ = the ball is below)
        target, (lower, upper) = self.posture.target, self._head_limits
        for k, (joint, q_index) in enumerate(zip(self._head, self._head_q, strict=True)):
            target[joint] = min(max(q[q_index] + errors[k], lower[k]), upper[k])

    def _action(self, targets: np.ndarray) -> np.ndarray:
        action = targets_to_action(targets).astype(np.float32)  # clipped to the joint limits there
        if self._stiffness_action is not None:
            action = np.concatenate((action, self._stiffness_action.astype(np.float32)))
        return action

    # ------------------------------------------------------------- helpers
    def _parse(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        values = np.asarray(obs, dtype=np.float64)
        return {k: values[s] for k, s in self._slices.items()}

    def _stance_foot(self, t: float) -> str:
        """The foot that carries the robot at time t: the kick foot during a support step, else the other."""
        stepping = self.step is not None and t < self.step.t_done
        return self.plan.foot if stepping else other_foot(self.plan.foot)

    def com_reference(self, t: float) -> tuple[np.ndarray, float]:
        """The CoM ground reference (robot frame, xy [m]) at time t and how far [0…1] the robot is crouched
        onto one leg: from between the feet onto the kick foot while the support foot steps (if it does), then
        onto the support foot for the kick, and back between the feet."""
        return self._com_reference(t, self._feet_at(t))

    def _com_reference(self, t: float, feet: dict[str, np.ndarray]) -> tuple[np.ndarray, float]:
        plan, step = self.plan, self.step
        middle = 0.5 * (feet["left"] + feet["right"])
        if step is not None and t < step.t_done:
            weight = step.support_weight(t)
            return middle + weight * (self._step_com_xy(feet, plan.foot) - middle), weight
        center = feet[self._stance_foot(t)] + np.array((plan.com_ahead(t), 0.0))
        start = middle if step is None else self._step_com_xy(feet, plan.foot)
        crouch = 1.0 if step is not None and t < plan.t_lift else plan.support_weight(t)
        return plan.com_reference(t, center, start, middle), crouch

    @staticmethod
    def _step_com_xy(feet: dict[str, np.ndarray], stance: str) -> np.ndarray:
        """CoM ground reference [m] while the support foot steps: over the stance sole's centre, moved inward
        by ``STEP_COM_INWARD`` (less spread for the stepping leg, whose ankle roll would reach its limit)."""
        return feet[stance] + np.array((nao.SOLE_CENTER_X, -side_sign(stance) * STEP_COM_INWARD))

    def _feet_at(self, t: float) -> dict[str, np.ndarray]:
        """The soles' ground positions (robot frame, xy [m]) while standing at time t (before/after the step)."""
        feet = {side: p[:2].copy() for side, p in self._feet_start.items()}
        if self.step is not None and t >= self.step.t_done:
            feet[self.step.foot] = self.step.end[:2].copy()
        return feet


@register_controller("wbosc-cmm", "WBOSC kick, centroidal-momentum balance, black-box interface")
def make_wbosc_cmm(spec: RobotSpec) -> WboscKickController:
    return WboscKickController(spec, WboscConfig(balance="cmm"))


@register_controller("wbosc-cp", "WBOSC kick, capture-point balance, black-box interface")
def make_wbosc_cp(spec: RobotSpec) -> WboscKickController:
    return WboscKickController(spec, WboscConfig(balance="cp"))
