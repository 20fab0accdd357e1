"""``nao-kick identify-servos``: the servo gains K, D of the black-box interface, from what a NAO measures.

The servo is taken as τ = K·(q_target − q) − D·q̇ (``nao_kick.controllers.interfaces``). The identification
uses only the robot's own signals — the targets it sends, its encoders, gyroscope and FSRs — and the
controllers' rigid-body model; never a simulator's forces:

1. **Static holds.** The robot holds a sequence of poses (arms and head in double support; then standing on
   one foot, the other lifted, with the arms, the lifted leg and the lean varied), each averaged over
   ``AVERAGE_S`` once the gyroscope says the robot has stopped swaying. In each hold the mean
   servo lag e = q_target − q̄ (encoder noise dithers the 12-bit counts) is set against the static torque the
   model predicts at the measured pose: τ = g(q) − J_cᵀ·f, with the one support foot's wrench f solved from
   the floating base's rows (the FSRs confirm that the robot stands on that foot) and the torso's tilt from
   the kinematics of a sole standing flat on the level floor — not from the IMU's angle estimate, whose bias
   (0.01 rad at nominal noise) biased the ankles' K by ±15 %. In double support only the arms' and head's
   torques are known (the two feet share the load in a way the FSRs do not fully measure). Per joint,
   e = τ/K + b (b: the encoder's offset).
2. **Sinusoids** on the arms and head (double support) and on the lifted leg give the damping: at the
   sampled instants e − τ_id/K − b = (D/K)·q̇, τ_id the model's inverse dynamics along the fitted sinusoid
   (the torso taken as still), all at the middle of each control cycle (the target is held over the cycle;
   at its end, D came out 25 % low). D/K is pooled per motor class and the command and sensor delays are the
   timing preset's.

A joint whose own holds load it too little (its K's standard error above ``MAX_RELATIVE_SE`` or its lag's
span below ``MIN_LAG_SPAN_COUNTS``) takes its motor class's K, fitted over all the class's joints with one
slope and an offset each (joints of one motor and gear ratio, FACTS §6); a class too lightly loaded (the
wrist's and hand's motors) keeps the parameter table's design value (stall torque at a 0.1 rad error) — the
report says which joint got which. D/K is pooled per class, from the sinusoids; the design value where a
class has none.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from nao_kick.controllers.interfaces import ServoGains
from nao_kick.robot import nao_v5 as nao
from nao_kick.robot.action import HOME
from nao_kick.robot.dynamics import NaoDynamics
from nao_kick.robot.lola import LOLA_JOINTS, NUM_LOLA_JOINTS

MAX_RELATIVE_SE = 0.05  # a joint's own K is kept when its standard error is below 5 % of it …
MIN_LAG_SPAN_COUNTS = 3.0  # … and its mean lag varied over at least this many encoder counts (below, a few mm of
# CoM error on a light link outweigh the load: a randomized robot's wrist came out 50 % low at a 4 % SE)
SUPPORT_LOAD_KG = 1.0  # [kg] a foot whose FSRs carry more is down; single support: the other carries less than …
LIFTED_LOAD_SHARE = 0.05  # … this share of the two feet's load (FSR noise, clipped at 0, reads ≈ 0.2 kg at harsh)
RAMP_S, AVERAGE_S, MAX_SETTLE_S = 0.8, 1.0, 3.0  # [s] move to a pose; average this long once it is still …
SETTLED_GYRO = 0.02  # [rad/s] … the gyroscope's mean over SETTLE_WINDOW_S below this (waiting MAX_SETTLE_S at
# most: at harsh noise the gyroscope's bias keeps it waiting that long)
SETTLE_WINDOW_S = 0.3
SINE_HZ, SINE_AMPLITUDE, SINE_S = 1.5, 0.08, 3.0  # the damping excitation: [Hz], [rad], [s]
LEAN = 0.25  # [rad] hip and ankle roll that bring the torso over the support foot
LIFT = 0.3  # [rad] hip pitch of the lifted leg (knee twice, ankle once, against)
_J = {name: i for i, name in enumerate(LOLA_JOINTS)}


@dataclass(frozen=True)
class Segment:
    """One part of the experiment: move to ``pose`` (targets, LoLA order [rad]) and hold it; with ``sine`` the
    named joints oscillate about it. ``support``: the foot meant to carry the robot (0 left, 1 right, None both)."""

    name: str
    pose: np.ndarray
    support: int | None
    sine: tuple[str, ...] = ()


def _pose(offsets: dict[str, float] | None = None, support: int | None = None, lean: float = LEAN,
          lift: float = LIFT) -> np.ndarray:
    q = HOME.copy()
    if support is not None:
        side = 1.0 if support == 0 else -1.0  # over the left foot: both legs roll the torso left
        for leg in "LR":
            q[_J[leg + "HipRoll"]] -= side * lean
            q[_J[leg + "AnkleRoll"]] += side * lean
        swing = "R" if support == 0 else "L"
        q[_J[swing + "HipPitch"]] -= lift
        q[_J[swing + "KneePitch"]] += 2.0 * lift
        q[_J[swing + "AnklePitch"]] -= lift
    for name, offset in (offsets or {}).items():
        q[_J[name]] += offset
    return q


def _arms(shoulder_pitch: float, shoulder_roll: float, elbow_yaw: float, elbow_roll: float) -> dict[str, float]:
    """Both arms to one pose, mirrored (left values; absolute angles [rad]) as offsets from home."""
    left = {"LShoulderPitch": shoulder_pitch, "LShoulderRoll": shoulder_roll, "LElbowYaw": elbow_yaw,
            "LElbowRoll": elbow_roll}
    right = {"RShoulderPitch": shoulder_pitch, "RShoulderRoll": -shoulder_roll, "RElbowYaw": -elbow_yaw,
             "RElbowRoll": -elbow_roll}
    return {k: v - HOME[_J[k]] for k, v in {**left, **right}.items()}


_ARM_POSES = (  # (shoulder pitch, shoulder roll, elbow yaw, elbow roll) [rad], left arm
    (0.0, 0.15, -1.2, -0.05), (0.0, 0.15, 0.0, -1.3), (0.0, 0.15, -1.5, -1.3), (0.0, 0.15, 1.0, -1.3),
    (0.7, 0.15, -1.2, -0.5), (-0.6, 0.15, -1.2, -0.05), (1.45, 0.6, -1.2, -0.05), (1.45, 1.2, -1.2, -0.05),
    (1.45, 1.2, 0.0, -1.3), (1.45, 0.15, -1.2, -0.5),
)


def experiment() -> list[Segment]:
    """The identification's segments, in order."""
    segments = [Segment(f"arms {k}", _pose(_arms(*p)), None) for k, p in enumerate(_ARM_POSES)]
    segments += [Segment(f"head pitch {p:+.1f}", _pose({"HeadPitch": p - HOME[_J["HeadPitch"]], "HeadYaw": y}), None)
                 for p, y in ((-0.6, 0.0), (0.0, 1.0), (0.45, -1.0), (0.0, 0.0))]
    arm_joints = tuple(n for n in LOLA_JOINTS if n[1:].startswith(("Shoulder", "Elbow", "Wrist", "Hand")))
    segments.append(Segment("arms and head sine", _pose(_arms(0.7, 0.3, -1.2, -0.7)), None,
                            ("HeadYaw", "HeadPitch", *arm_joints)))
    for support, (s, w) in enumerate((("L", "R"), ("R", "L"))):
        mirror = 1.0 if support == 0 else -1.0
        variants = {
            "stand": {},
            "arms forward": _arms(0.0, 0.15, -1.2, -0.05),
            "arms up": _arms(-1.0, 0.15, -1.2, -0.05),
            "leg forward": {w + "HipPitch": -0.3},
            "leg back": {w + "HipPitch": 0.3, w + "KneePitch": -0.3},
            "leg out": {w + "HipRoll": -0.25 * mirror},
            "lean in": {s + "HipRoll": 0.045 * mirror, s + "AnkleRoll": -0.045 * mirror},
            "lean out": {s + "HipRoll": -0.045 * mirror, s + "AnkleRoll": 0.045 * mirror},
            "lean forward": {s + "AnklePitch": 0.06, s + "HipPitch": -0.06},
            "lean back": {s + "AnklePitch": -0.05, s + "HipPitch": 0.05},
            "knee bent": {s + "HipPitch": -0.15, s + "KneePitch": 0.3, s + "AnklePitch": -0.15},
        }
        segments.append(Segment(f"weight onto the {s} foot", _pose({}, support, lift=0.0), None))
        for name, offsets in variants.items():
            segments.append(Segment(f"on {s} foot: {name}", _pose(offsets, support), support))
        leg = tuple(w + j for j in ("HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll"))
        segments.append(Segment(f"on {s} foot: leg sine", _pose({}, support), support, leg))
        segments.append(Segment(f"back on both feet from {s}", _pose(), None))
    return segments


@dataclass
class Recording:
    """What the robot sent and measured, one row per control cycle.

    ``time`` [s] is when each measurement was taken (the reading's own delay removed); ``target`` [rad] is the
    target in effect then (the command delay removed); ``segment`` indexes ``segments``.
    """

    segments: list[Segment]
    control_dt: float
    time: np.ndarray  # (n,)
    segment: np.ndarray  # (n,) int
    target: np.ndarray  # (n, 25)
    encoders: np.ndarray  # (n, 25) [rad]
    fsr: np.ndarray  # (n, 8) [kg]


@dataclass
class JointFit:
    K: float  # [N·m/rad]
    D: float  # [N·m·s/rad]
    source: str  # "joint" | "class" | "design": where K came from
    relative_se: float  # of the joint's own K (inf when it was not loaded)
    lag_span_counts: float  # how far its mean lag varied over its holds [encoder counts]


@dataclass
class Identification:
    gains: ServoGains
    joints: dict[str, JointFit] = field(default_factory=dict)
    damping_ratio: dict[str, float] = field(default_factory=dict)  # D/K [s] per motor class

    def report(self) -> str:
        lines = [f"{'joint':16s} {'K':>8s} {'D':>7s}  source  {'SE(K)':>6s}  lag span"]
        for name, f in self.joints.items():
            se = f"{f.relative_se:6.1%}" if np.isfinite(f.relative_se) else "     —"
            lines.append(f"{name:16s} {f.K:8.2f} {f.D:7.3f}  {f.source:6s}  {se}  {f.lag_span_counts:5.1f} counts")
        return "\n".join(lines)


def _segment_windows(rec: Recording) -> list[tuple[int, np.ndarray]]:
    """(segment index, row indices of the part of its hold that is analysed)."""
    out = []
    for k, seg in enumerate(rec.segments):
        rows = np.flatnonzero(rec.segment == k)
        if rows.size == 0:
            continue
        if seg.sine:  # all but its first period
            rows = rows[rec.time[rows] >= rec.time[rows[0]] + 1.0 / SINE_HZ]
        out.append((k, rows))
    return out


class _Model:
    """The static and inverse-dynamic joint torques the identification compares with the lag (LoLA order)."""

    def __init__(self) -> None:
        self.dyn = NaoDynamics()
        self.soles = (self.dyn.frame_id("l_sole"), self.dyn.frame_id("r_sole"))
        self.data = self.dyn.model.createData()

    def _q(self, encoders: np.ndarray, foot: int) -> np.ndarray:
        """The configuration with the torso oriented so that ``foot``'s sole lies flat (on the level floor)."""
        m, d = self.dyn.model, self.data
        q = self.dyn.configuration(np.zeros(3), np.eye(3), encoders)
        pin.framesForwardKinematics(m, d, q)
        return self.dyn.configuration(np.zeros(3), d.oMf[self.soles[foot]].rotation.T, encoders)

    def _to_motors(self, tau_v: np.ndarray) -> np.ndarray:
        """Joint torques (nv) → motor torques, LoLA order: the coupled hip-yaw-pitch motor carries both."""
        return self.dyn.U @ tau_v + sum(tau_v[vc] * self.dyn.U[:, vp] for _, vc, _, vp in self.dyn.coupled)

    def static_torque(self, encoders: np.ndarray, support: int | None) -> np.ndarray:
        """τ (25) at rest; NaN for the joints whose torque is not determined (legs in double support)."""
        m, d = self.dyn.model, self.data
        q = self._q(encoders, 0 if support is None else support)
        g = pin.computeGeneralizedGravity(m, d, q).copy()
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        jacobians = [pin.getFrameJacobian(m, d, f, pin.LOCAL_WORLD_ALIGNED) for f in self.soles]
        if support is None:
            tau = self._to_motors(g)
            in_chain = np.any(jacobians[0] != 0, axis=0) | np.any(jacobians[1] != 0, axis=0)
            tau[np.any(self.dyn.U[:, in_chain] != 0, axis=1)] = np.nan
            return tau
        jc = jacobians[support]
        wrench = np.linalg.solve(jc[:, :6].T, g[:6])
        return self._to_motors(g - jc.T @ wrench)

    def inverse_dynamics(self, encoders: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray,
                         foot: int) -> np.ndarray:
        """τ (25) along a motion, the torso still (its velocity and acceleration zero), ``foot`` flat."""
        m, d = self.dyn.model, self.data
        q = self._q(encoders, foot)
        v, a = np.zeros(self.dyn.nv), np.zeros(self.dyn.nv)
        v[self.dyn.lola_v], a[self.dyn.lola_v] = velocity, acceleration
        for _, vc, _, vp in self.dyn.coupled:
            v[vc], a[vc] = v[vp], a[vp]
        return self._to_motors(pin.rnea(m, d, q, v, a))


def _design_gains() -> tuple[np.ndarray, np.ndarray]:
    """The parameter table's design: K (``MotorClass.design_stiffness``); D the back-EMF slope plus the gearbox's."""
    motors = [nao.MOTOR_CLASSES[nao.joint(n).motor] for n in LOLA_JOINTS]
    return (np.array([m.design_stiffness for m in motors]), np.array([m.back_emf_damping + m.damping for m in motors]))


def fit_servo_gains(rec: Recording) -> Identification:
    """The identification (module docstring) from a recording; the robot side only (model + signals)."""
    model = _Model()
    windows = _segment_windows(rec)
    static = [(k, rows) for k, rows in windows if not rec.segments[k].sine]
    lag, tau = [], []
    for k, rows in static:
        seg = rec.segments[k]
        loads = rec.fsr[rows].mean(axis=0)
        feet = (loads[:4].sum(), loads[4:].sum())
        support = seg.support
        lifted = feet[1 - support] < LIFTED_LOAD_SHARE * sum(feet) if support is not None else True
        if support is not None and not (feet[support] > SUPPORT_LOAD_KG and lifted):
            raise RuntimeError(f"identification: in {seg.name!r} the FSRs read {feet[0]:.2f} / {feet[1]:.2f} kg "
                               "(left / right): the robot is not on the one foot it should stand on")
        encoders = rec.encoders[rows].mean(axis=0)
        lag.append(rec.target[rows].mean(axis=0) - encoders)
        tau.append(model.static_torque(encoders, support))
    lag, tau = np.array(lag), np.array(tau)
    K_design, D_design = _design_gains()
    classes = [nao.joint(n).motor for n in LOLA_JOINTS]

    K, source, rse, span, offset = K_design.copy(), ["design"] * NUM_LOLA_JOINTS, np.full(NUM_LOLA_JOINTS, np.inf), \
        np.zeros(NUM_LOLA_JOINTS), np.zeros(NUM_LOLA_JOINTS)
    for j in range(NUM_LOLA_JOINTS):
        ok = np.isfinite(tau[:, j])
        if ok.sum() >= 3:
            span[j] = np.ptp(lag[ok, j]) / nao.ENCODER_RESOLUTION
            compliance, offset[j], se = _line_fit(tau[ok, j], lag[ok, j])
            if compliance > 0 and se < MAX_RELATIVE_SE * compliance and span[j] >= MIN_LAG_SPAN_COUNTS:
                K[j], source[j], rse[j] = 1.0 / compliance, "joint", se / compliance
            elif compliance > 0:
                rse[j] = se / compliance
    for motor in dict.fromkeys(classes):
        members = [j for j in range(NUM_LOLA_JOINTS) if classes[j] == motor and source[j] != "joint"]
        if not members:
            continue
        joints = [j for j in range(NUM_LOLA_JOINTS) if classes[j] == motor]
        pooled = _pooled_fit(tau, lag, joints)
        if pooled is not None and max(span[j] for j in joints) >= MIN_LAG_SPAN_COUNTS:
            compliance, offsets = pooled
            for j in members:
                K[j], source[j] = 1.0 / compliance, "class"
                if j in offsets:
                    offset[j] = offsets[j]

    ratio = _damping_ratios(rec, windows, model, K, offset, classes)
    D = np.array([K[j] * ratio[classes[j]] if classes[j] in ratio else D_design[j] for j in range(NUM_LOLA_JOINTS)])
    fits = {n: JointFit(float(K[j]), float(D[j]), source[j], float(rse[j]), float(span[j]))
            for j, n in enumerate(LOLA_JOINTS)}
    return Identification(ServoGains(K.tolist(), D.tolist()), fits, ratio)


def _line_fit(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """y = a·x + b by least squares: a, b and the standard error of a."""
    A = np.column_stack((x, np.ones_like(x)))
    (a, b), *_ = np.linalg.lstsq(A, y, rcond=None)
    dof = max(len(x) - 2, 1)
    sigma2 = float(np.sum((y - A @ (a, b)) ** 2)) / dof
    cov = sigma2 * np.linalg.pinv(A.T @ A)
    return float(a), float(b), float(np.sqrt(cov[0, 0]))


def _pooled_fit(tau: np.ndarray, lag: np.ndarray, joints: list[int]) -> tuple[float, dict[int, float]] | None:
    """One compliance for several joints (an offset each), if their loads determine it to ``MAX_RELATIVE_SE``."""
    rows, cols = [], []
    used = [j for j in joints if np.isfinite(tau[:, j]).sum() >= 3]
    if not used:
        return None
    for j in used:
        ok = np.isfinite(tau[:, j])
        block = np.zeros((ok.sum(), 1 + len(used)))
        block[:, 0] = tau[ok, j]
        block[:, 1 + used.index(j)] = 1.0
        rows.append(block)
        cols.append(lag[ok, j])
    A, y = np.vstack(rows), np.concatenate(cols)
    x, *_ = np.linalg.lstsq(A, y, rcond=None)
    sigma2 = float(np.sum((y - A @ x) ** 2)) / max(len(y) - A.shape[1], 1)
    se = float(np.sqrt(sigma2 * np.linalg.pinv(A.T @ A)[0, 0]))
    if not (x[0] > 0 and se < MAX_RELATIVE_SE * x[0]):
        return None
    return float(x[0]), {j: float(x[1 + i]) for i, j in enumerate(used)}


def _damping_ratios(rec: Recording, windows: list[tuple[int, np.ndarray]], model: _Model, K: np.ndarray,
                    offset: np.ndarray, classes: list[str]) -> dict[str, float]:
    """D/K [s] per motor class from the sinusoid segments (module docstring, step 2)."""
    omega = 2.0 * np.pi * SINE_HZ
    residual: dict[str, list[np.ndarray]] = {}
    speed: dict[str, list[np.ndarray]] = {}
    for k, rows in windows:
        seg = rec.segments[k]
        if not seg.sine:
            continue
        t = rec.time[rows]
        coef, *_ = np.linalg.lstsq(_harmonics(t, omega)[0], rec.encoders[rows], rcond=None)  # (5, 25): a smooth q(t)
        # The target is held over each cycle: the servo equation averaged over the cycle ≈ at its midpoint.
        q, qd, qdd = (basis @ coef for basis in _harmonics(t - 0.5 * rec.control_dt, omega))
        foot = 0 if seg.support is None else seg.support
        tau = np.array([model.inverse_dynamics(q[i], qd[i], qdd[i], foot) for i in range(len(t))])
        for j in (_J[n] for n in seg.sine):
            r = rec.target[rows, j] - q[:, j] - tau[:, j] / K[j] - offset[j]
            residual.setdefault(classes[j], []).append(r)
            speed.setdefault(classes[j], []).append(qd[:, j])
    ratio = {}
    for motor, rs in residual.items():
        x, y = np.concatenate(speed[motor]), np.concatenate(rs)
        a, _, _ = _line_fit(x, y)
        if a > 0:
            ratio[motor] = a
    return ratio


def _harmonics(t: np.ndarray, omega: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A constant and the first two harmonics of ``omega`` [rad/s] at times ``t`` [s]: values, first and second
    time derivatives (n × 5 each)."""
    w = np.array((0.0, omega, omega, 2 * omega, 2 * omega))
    phase = np.column_stack((np.zeros_like(t), omega * t, omega * t, 2 * omega * t, 2 * omega * t))
    value = np.where([True, True, False, True, False], np.sin(phase), np.cos(phase))
    value[:, 0] = 1.0
    rate = np.where([False, True, False, True, False], np.cos(phase), -np.sin(phase)) * w
    return value, rate, -value * w**2


def record_experiment(timing: str = "v5", noise: str = "nominal", randomization_seed: int | None = None
                      ) -> tuple[Recording, object]:
    """Run the experiment on the simulated robot (nominal, or randomized from ``randomization_seed``); returns the
    recording and the simulator (so a test can compare with the robot's true servo gains)."""
    from nao_kick.env.randomization import DomainRandomization, Randomizer
    from nao_kick.env.sensors.noise import noise_level
    from nao_kick.env.sensors.sensors import SensorModel
    from nao_kick.env.sim.simulator import NaoSim
    from nao_kick.robot.timing import timing_preset

    preset = timing_preset(timing)
    sim = NaoSim(preset, scene="scene")
    extra_delay = 0
    if randomization_seed is not None:
        extra_delay = Randomizer(sim, DomainRandomization()).apply(np.random.default_rng(randomization_seed))
    sim.reset(extra_command_delay=extra_delay)
    sensors = SensorModel(noise_level(noise), preset.sensor_delay)
    sensors.reset(np.random.default_rng(0 if randomization_seed is None else randomization_seed + 1), sim)
    dt, lag = preset.control_dt, preset.command_delay + preset.sensor_delay  # what the robot knows of its timing
    ones = np.ones(NUM_LOLA_JOINTS)
    sent: list[np.ndarray] = []
    rows: dict[str, list] = {key: [] for key in ("time", "segment", "target", "encoders", "fsr")}
    segments = experiment()
    current = HOME.copy()
    for k, seg in enumerate(segments):
        excited = np.isin(np.arange(NUM_LOLA_JOINTS), [_J[n] for n in seg.sine])
        n_ramp, n_settle_window = round(RAMP_S / dt), round(SETTLE_WINDOW_S / dt)
        start, i, still_since, recorded = current, 0, 0, 0
        gyro_window: deque[np.ndarray] = deque(maxlen=n_settle_window)
        n_record = round((SINE_S if seg.sine else AVERAGE_S) / dt)
        while recorded < n_record:
            if i < n_ramp:
                s = 0.5 - 0.5 * np.cos(np.pi * (i + 1) / n_ramp)
                current = start + s * (seg.pose - start)
            elif seg.sine:
                current = seg.pose + excited * SINE_AMPLITUDE * np.sin(2 * np.pi * SINE_HZ * (i - n_ramp + 1) * dt)
            sent.append(current)
            sim.step(current, ones, watch_ball=False)
            reading = sensors.read(sim)
            i += 1
            gyro_window.append(reading.gyroscope)
            if i <= n_ramp or np.linalg.norm(np.mean(gyro_window, axis=0)) > SETTLED_GYRO:
                still_since = i
            settled = seg.sine or i - still_since >= n_settle_window or i >= n_ramp + round(MAX_SETTLE_S / dt)
            if i > n_ramp and settled and len(sent) > lag:
                rows["time"].append(sim.time - preset.sensor_delay * dt)
                rows["segment"].append(k)
                rows["target"].append(sent[-1 - lag])
                rows["encoders"].append(reading.position.copy())
                rows["fsr"].append(reading.fsr.copy())
                recorded += 1
    rec = Recording(segments, dt, **{key: np.array(value) for key, value in rows.items()})
    return rec, sim


def identify_servo_gains(timing: str = "v5", noise: str = "nominal") -> Identification:
    """Record the experiment on the nominal simulated robot and fit it."""
    rec, _ = record_experiment(timing, noise)
    return fit_servo_gains(rec)
