"""Kick planning: which foot, the phases, and a smooth kick-foot trajectory that sends the ball where asked.

Phases (durations [s] in ``KickTiming``): shift the weight onto the support foot (double support), lift and
retract the kick foot, swing (accelerate to the strike speed), strike (a straight line at constant speed
along the target direction, from ``PRE_CONTACT`` before the ball to ``FOLLOW_THROUGH`` past it), wrap up
(decelerate), return the foot and put it down, shift back to double support.

The trajectory is piecewise cubic Hermite through key poses (continuous position and velocity). The front
face of the kick foot meets the ball on the side opposite the target during the strike, so the contact
speed does not depend on exactly when the (lagging) foot arrives. The sole's pitch has a reference of its
own (``sole_pitch``): toe down while the foot is drawn back, turning back through the swing (``WINDUP_PITCH``).
The strike speed comes from the kick calibration (``KickCalibration``: measured rest distance vs strike speed)
for the commanded distance; a kick whose foot cannot meet the ball (``meets_ball``) swings gently.
The plan is remade when the ball estimate moves before the foot lifts. Contact points the leg cannot reach
are pulled back into reach, and ``reachable`` is False when the kick foot cannot keep clear of the support
foot either.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from nao_kick.robot import nao_v5 as nao

LEG_REACH = 0.195  # [m] hip-to-ankle distance the leg can reach (thigh + tibia = 0.2029, minus margin)
TOE_X = nao.SOLE_CENTER_X + nao.SOLE_SIZE[0] / 2  # [m] the foot's flat front face, sole frame
FACE_Y = nao.SOLE_CENTER_Y_OUTBOARD  # [m] the upper foot box is centred this far outboard
CONTACT_HEIGHT = 0.022  # [m] sole height at contact: the front face (sole + 0…0.06 m) spans the ball centre
RETRACT_BACK = 0.06  # [m] the kick sole is drawn back this far behind its start along the kick direction
RETRACT_HEIGHT = 0.045  # [m] sole height when drawn back
PRE_CONTACT = 0.04  # [m] the strike starts this far before the contact point
FOLLOW_THROUGH = 0.05  # [m] the strike goes on this far past the contact point
REPLAN_DISTANCE = 0.02  # [m] ball estimate change that triggers a new plan before the foot lifts
CORNER_REACH_MARGIN = 0.06  # [m] see KickPlan.meets_ball (misses: 1–5 cm short of the reach, hits: 7+ cm)
FACE_HALF_WIDTH = 0.026  # [m] half-width of the face the ball may touch (the upper box's 0.036, 10 mm edges)
FEET_GAP = 0.008  # [m] the least gap between the soles' footprints while the kick foot is in the air
CLEARANCE_SAMPLES = 60  # trajectory samples checked for the feet's clearance
OUTBOARD_STEP, MAX_OUTBOARD_STEPS = 0.005, 8  # [m] key poses move outboard in these steps, at most 4 cm
PRESS_DEPTH = 0.005  # [m] the put-down reference ends this far below the ground (as a support step's)
# The kick sole's pitch reference (toe down +). With the sole held flat the hip's swing tipped the foot toe up
# faster than the ankle turned it back: it met the ball 17° (v5) / 21° (v6) toe up, with the sole's lower front
# edge (noise none, nominal spot, 1.2 m/s plan). So the sole turns toe down while the foot is drawn back and the
# reference turns it back during the swing, still toe down at contact: the foot then meets the ball 4–12° toe up
# and the ball leaves faster, at v6 above all (README, "The toe-down strike", with the measurements).
WINDUP_PITCH = 0.3  # [rad] at the end of the retraction
CONTACT_PITCH = 0.15  # [rad] at contact
PITCH_RATE_SHARE = 1.5  # the pitch rate at contact, in units of −WINDUP_PITCH / (t_contact − t_retracted)
WRAP_PITCH_SHARE = 0.5  # the wrap-up ends at CONTACT_PITCH + this share of (the contact rate × its duration / 2)


@dataclass(frozen=True)
class KickTiming:
    shift: float = 0.8
    lift: float = 0.25
    swing: float = 0.3
    wrap: float = 0.2
    recover: float = 0.4
    place: float = 0.3
    settle: float = 0.15  # the put-down foot pressed flat under its task before it takes weight
    unshift: float = 0.6


def _position_weights(s):
    """Cubic Hermite weights of (p0, h·v0, p1, h·v1) for the position at normalized time ``s`` (scalar or array)."""
    s2 = s * s
    s3 = s2 * s
    return 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2


@dataclass(frozen=True)
class HermiteSegment:
    """Cubic Hermite segment of a 3-D path from (p0 [m], v0 [m/s]) at t0 [s] to (p1, v1) at t1 [s]."""

    t0: float
    t1: float
    p0: np.ndarray
    p1: np.ndarray
    v0: np.ndarray
    v1: np.ndarray
    # (p0, h·v0, p1, h·v1) as rows (4, 3), h = t1 − t0: a position, velocity and acceleration cost one product
    coefficients: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        h = self.t1 - self.t0
        object.__setattr__(self, "coefficients", np.array((self.p0, h * self.v0, self.p1, h * self.v1)))

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        h = self.t1 - self.t0
        s = min(max((t - self.t0) / h, 0.0), 1.0)
        s2 = s * s
        basis = np.array((_position_weights(s),  # and its first and second time derivatives:
                          ((6 * s2 - 6 * s) / h, (3 * s2 - 4 * s + 1) / h, (-6 * s2 + 6 * s) / h, (3 * s2 - 2 * s) / h),
                          ((12 * s - 6) / h**2, (6 * s - 4) / h**2, (-12 * s + 6) / h**2, (6 * s - 2) / h**2)))
        p, v, a = basis @ self.coefficients
        return p, v, a


def smoothstep(s: float | np.ndarray) -> float | np.ndarray:
    """3s² − 2s³ on [0, 1], clamped outside (a float, or an array elementwise)."""
    s = min(max(s, 0.0), 1.0) if isinstance(s, float) else np.clip(s, 0.0, 1.0)
    return s * s * (3 - 2 * s)


class KickPlan:
    """A kick in the robot frame: ``foot_reference(t)`` gives the kick sole's position/velocity/acceleration
    and yaw; ``phase(t)`` names the phase; ``single_support(t)`` says whether the kick foot is off the ground.
    Times [s] count from the kick command; the kick starts at ``t_start`` (later after a support step).
    ``keep_clear=False``: the path is not pushed outboard to keep the feet apart (``clearance`` is not measured: NaN,
    and ``reachable`` is False) — for a plan that only waits and is replaced before it starts.
    ``support_com_x`` [m]: the CoM reference on one leg, ahead of the support sole frame; ``strike_com_shift`` [m] more
    until the wrap-up ends (``com_ahead``; ``hip`` is where the hip stands then)."""

    def __init__(self, foot: str, sole_start: np.ndarray, ball_xy: np.ndarray, direction: float, distance: float,
                 hip: np.ndarray, timing: KickTiming, foot_speed: float, support_xy: np.ndarray,
                 t_start: float = 0.0, keep_clear: bool = True, *, support_com_x: float,
                 strike_com_shift: float = 0.0) -> None:
        if foot not in ("left", "right"):
            raise ValueError(f"foot must be 'left' or 'right', got {foot!r}")
        if not foot_speed > 0:
            raise ValueError(f"foot_speed must be > 0 m/s, got {foot_speed}")
        self.foot, self.timing, self.t_start = foot, timing, t_start
        self.support_com_x, self.strike_com_shift = support_com_x, strike_com_shift
        self.sole_start = sole_start.copy()
        self.direction, self.distance = direction, distance
        self.ball_xy = ball_xy.copy()
        self.foot_speed = foot_speed
        contact = contact_point(foot, ball_xy, direction, support_xy)
        self.ball_on_face = abs(touch_offset(foot, ball_xy, direction, contact) - FACE_Y) <= FACE_HALF_WIDTH + 1e-9
        d = np.array((math.cos(direction), math.sin(direction)))
        # reachability: the ankle above the contact point must be within leg reach of the hip
        ankle_height = CONTACT_HEIGHT + nao.FOOT_HEIGHT
        max_horizontal = math.sqrt(max(LEG_REACH**2 - (hip[2] - ankle_height) ** 2, 0.0))

        def into_reach(xy: np.ndarray) -> np.ndarray:
            horizontal = xy - hip[:2]
            return xy if np.hypot(*horizontal) <= max_horizontal else (
                hip[:2] + horizontal * (max_horizontal / np.hypot(*horizontal)))

        def reach_along(xy: np.ndarray, length: float) -> float:
            """How far [m] (≤ length) one can go from ``xy`` along d and stay within reach."""
            w = xy - hip[:2]
            wd = float(w @ d)
            disc = wd * wd - float(w @ w) + max_horizontal**2
            return min(length, max(0.0, -wd + math.sqrt(disc))) if disc > 0 else 0.0

        self.reach_margin = max_horizontal - float(np.hypot(*(contact - hip[:2])))  # [m] < 0: beyond the reach
        self.in_reach = self.reach_margin >= 0.0
        contact = into_reach(contact)
        self.contact = contact
        # whether the foot meets the ball at all: the ball centre ahead of the sole's width, or, ahead of its corner,
        # with the contact short of the leg's reach (at the end of its reach the lagging foot falls short and its
        # corner passes beside the ball: such kicks did not touch it)
        lateral = touch_offset(foot, ball_xy, direction, contact) - nao.SOLE_CENTER_Y_OUTBOARD
        self.meets_ball = bool(abs(lateral) <= nao.SOLE_SIZE[1] / 2 or self.reach_margin >= CORNER_REACH_MARGIN)
        through = contact + reach_along(contact, FOLLOW_THROUGH) * d  # cut short where the leg ends
        T, v = timing, foot_speed
        self.t_lift = t_start + T.shift
        self.t_retracted = self.t_lift + T.lift
        self.t_strike = self.t_retracted + T.swing
        self.t_contact = self.t_strike + PRE_CONTACT / v
        self.t_through = self.t_contact + float(np.hypot(*(through - contact))) / v
        self.t_wrapped = self.t_through + T.wrap
        self.t_recovered = self.t_wrapped + T.recover
        self.t_landed = self.t_recovered + T.place
        self.t_placed = self.t_landed + T.settle
        self.t_done = self.t_placed + T.unshift
        start = sole_start
        self._key_poses = {
            "start": start.copy(),
            "retract": np.array((*(start[:2] - RETRACT_BACK * d), RETRACT_HEIGHT)),
            "pre": np.array((*(contact - PRE_CONTACT * d), CONTACT_HEIGHT)),
            "through": np.array((*through, CONTACT_HEIGHT)),
            # a constant deceleration from the strike speed stops v·wrap/2 further on (if within reach)
            "stop": np.array((*(through + reach_along(through, 0.5 * v * T.wrap) * d), CONTACT_HEIGHT + 0.02)),
            "above": np.array((start[0], start[1], 0.03)),
            # the reference ends below the ground: the lagging foot lands and is pressed flat
            "landing": start - np.array((0.0, 0.0, PRESS_DEPTH)),
        }
        self._build_segments()
        self.pitch_segments = self._pitch_segments()
        # the foot turns while it moves: push the retract and stop poses outboard until the whole path keeps
        # the kick footprint clear of the support sole (the strike line itself was chosen clear)
        side = 1.0 if foot == "left" else -1.0
        self.clearance = math.nan  # keep_clear=False: not measured (a plan that only waits, made in the cycle)
        for _ in range(MAX_OUTBOARD_STEPS if keep_clear else 0):
            t_worst, self.clearance = self._worst_clearance(support_xy)
            if self.clearance >= 0.0 or self.t_strike <= t_worst <= self.t_through:
                break
            self._key_poses["retract" if t_worst < self.t_strike else "stop"][1] += side * OUTBOARD_STEP
            self._build_segments()
        self.reachable = self.in_reach and self.clearance >= 0.0 and self.ball_on_face

    def _build_segments(self) -> None:
        k, zero = self._key_poses, np.zeros(3)
        v_hit = np.array((*(self.foot_speed * np.array((math.cos(self.direction), math.sin(self.direction)))), 0.0))
        self.segments = [
            HermiteSegment(self.t_lift, self.t_retracted, k["start"], k["retract"], zero, zero),
            HermiteSegment(self.t_retracted, self.t_strike, k["retract"], k["pre"], zero, v_hit),
            HermiteSegment(self.t_strike, self.t_through, k["pre"], k["through"], v_hit, v_hit),  # a straight line
            HermiteSegment(self.t_through, self.t_wrapped, k["through"], k["stop"], v_hit, zero),
            HermiteSegment(self.t_wrapped, self.t_recovered, k["stop"], k["above"], zero, zero),
            HermiteSegment(self.t_recovered, self.t_landed, k["above"], k["landing"], zero, zero),
            HermiteSegment(self.t_landed, self.t_placed, k["landing"], k["landing"], zero, zero),
        ]

    def _pitch_segments(self) -> list[HermiteSegment]:
        """The sole's pitch reference (1-D segments [rad]; module constants): toe down while the foot is drawn back,
        turning back during the swing and on through the contact, flat again at the end of the recovery."""
        t_lift, t_back, t_contact, t_wrapped = self.t_lift, self.t_retracted, self.t_contact, self.t_wrapped
        rate = -PITCH_RATE_SHARE * WINDUP_PITCH / (t_contact - t_back)  # [rad/s] at contact
        wrapped = CONTACT_PITCH + WRAP_PITCH_SHARE * rate * (t_wrapped - t_contact) / 2
        knots = ((t_lift, 0.0, 0.0), (t_back, WINDUP_PITCH, 0.0), (t_contact, CONTACT_PITCH, rate),
                 (t_wrapped, wrapped, 0.0), (self.t_recovered, 0.0, 0.0))
        return [HermiteSegment(t0, t1, np.array((p0,)), np.array((p1,)), np.array((v0,)), np.array((v1,)))
                for (t0, p0, v0), (t1, p1, v1) in itertools.pairwise(knots)]

    def sole_pitch(self, t: float) -> tuple[float, float, float]:
        """The kick sole's pitch reference at t [s]: pitch [rad] (toe down +, about the sole's own y axis), its
        rate [rad/s] and acceleration [rad/s²]; 0 outside [t_lift, t_recovered)."""
        if t < self.t_lift or t >= self.t_recovered:
            return 0.0, 0.0, 0.0
        seg = next(seg for seg in self.pitch_segments if t < seg.t1)
        p, v, a = seg.evaluate(t)
        return float(p[0]), float(v[0]), float(a[0])

    def _worst_clearance(self, support_xy: np.ndarray) -> tuple[float, float]:
        """(time, clearance [m]) of the closest approach of the kick footprint to the support sole."""
        times = np.linspace(self.t_lift, self.t_recovered, CLEARANCE_SAMPLES)
        positions, yaws = self.sample(times)
        clearance = feet_clearance(self.foot, positions[:, :2], yaws, support_xy)
        k = int(np.argmin(clearance))
        return float(times[k]), float(clearance[k])

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Kick sole positions (N, 3) [m] and yaws (N,) [rad] at ``times`` [s] within the foot's flight
        (``foot_reference`` for many times at once)."""
        times = np.asarray(times, dtype=float)
        segments = self.segments
        k = np.minimum(np.searchsorted([seg.t1 for seg in segments], times, side="right"), len(segments) - 1)
        t0, t1 = np.array([seg.t0 for seg in segments])[k], np.array([seg.t1 for seg in segments])[k]
        s = np.clip((times - t0) / (t1 - t0), 0.0, 1.0)
        coefficients = np.array([seg.coefficients for seg in segments])[k]  # (N, 4, 3)
        positions = np.einsum("nk,nkj->nj", np.stack(_position_weights(s), axis=-1), coefficients)
        turn_in = smoothstep((times - self.t_lift) / (self.t_retracted - self.t_lift))
        turn_out = 1.0 - smoothstep((times - self.t_wrapped) / (self.t_recovered - self.t_wrapped))
        yaws = self.direction * np.where(times < self.t_retracted, turn_in,
                                         np.where(times < self.t_wrapped, 1.0, turn_out))
        return positions, yaws

    def phase(self, t: float) -> str:
        for name, end in (("shift", self.t_lift), ("lift", self.t_retracted), ("swing", self.t_strike),
                          ("strike", self.t_through), ("wrap", self.t_wrapped), ("recover", self.t_recovered),
                          ("place", self.t_landed), ("settle", self.t_placed), ("unshift", self.t_done)):
            if t < end:
                return name
        return "done"

    def single_support(self, t: float) -> bool:
        return self.t_lift <= t < self.t_placed

    def foot_reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
        """Kick sole position, velocity, acceleration (robot frame) and yaw [rad], yaw rate [rad/s]."""
        if t < self.t_lift or t >= self.t_placed:
            z = np.zeros(3)
            return self.sole_start.copy(), z, z, 0.0, 0.0
        for seg in self.segments:
            if t < seg.t1:
                p, v, a = seg.evaluate(t)
                break
        # yaw: turn to the kick direction while lifting, hold to the wrap-up, turn back while recovering
        if t < self.t_retracted:
            s, rate_scale = (t - self.t_lift) / (self.t_retracted - self.t_lift), self.t_retracted - self.t_lift
            yaw, sgn = self.direction * smoothstep(s), 1.0
        elif t < self.t_wrapped:
            return p, v, a, self.direction, 0.0
        else:
            rate_scale = self.t_recovered - self.t_wrapped
            s = (t - self.t_wrapped) / rate_scale
            yaw, sgn = self.direction * (1 - smoothstep(s)), -1.0
        s = min(max(s, 0.0), 1.0)
        yaw_rate = sgn * self.direction * 6 * s * (1 - s) / rate_scale
        return p, v, a, yaw, yaw_rate

    def support_weight(self, t: float) -> float:
        """0 where the weight starts (or ends) … 1 on the support foot."""
        if t < self.t_lift:
            return smoothstep((t - self.t_start) / self.timing.shift)
        if t < self.t_placed:
            return 1.0
        return 1.0 - smoothstep((t - self.t_placed) / self.timing.unshift)

    def com_ahead(self, t: float) -> float:
        """How far [m] ahead of the support sole frame the CoM reference on one leg lies at t [s]: ``support_com_x`` +
        ``strike_com_shift`` until the wrap-up ends, back to ``support_com_x`` by the end of the recovery."""
        back = smoothstep((t - self.t_wrapped) / (self.t_recovered - self.t_wrapped))
        return self.support_com_x + self.strike_com_shift * (1.0 - back)

    def com_reference(self, t: float, support_xy: np.ndarray, start_xy: np.ndarray,
                      end_xy: np.ndarray) -> np.ndarray:
        """CoM ground reference [m]: from ``start_xy`` (between the feet, or over the kick foot after a
        support step) onto the support foot, and back to ``end_xy`` (between the feet)."""
        if t < self.t_lift:
            return start_xy + self.support_weight(t) * (support_xy - start_xy)
        return end_xy + self.support_weight(t) * (support_xy - end_xy)


def sole_footprint(foot: str, sole_xy: np.ndarray, yaw: float | np.ndarray) -> np.ndarray:
    """The sole's ground footprint: its 4 corners (robot frame, xy [m], shape (..., 4, 2)) for sole frames at
    ``sole_xy`` (shape (..., 2)) turned by ``yaw`` [rad] (shape (...))."""
    side = 1.0 if foot == "left" else -1.0
    hx, hy = nao.SOLE_SIZE[0] / 2, nao.SOLE_SIZE[1] / 2
    cx, cy = nao.SOLE_CENTER_X, side * nao.SOLE_CENTER_Y_OUTBOARD
    lx, ly = cx + hx * np.array((1, 1, -1, -1)), cy + hy * np.array((1, -1, -1, 1))
    sole_xy, yaw = np.asarray(sole_xy, dtype=float), np.asarray(yaw, dtype=float)[..., None]
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack((sole_xy[..., None, 0] + c * lx - s * ly, sole_xy[..., None, 1] + s * lx + c * ly), axis=-1)


def footprint_separation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Separating distance [m] of convex footprints (corners in order, shapes (..., n, 2) and (..., m, 2),
    broadcast): > 0 apart, ≤ 0 overlapping (separating-axis test over the edge normals)."""
    lead = np.broadcast_shapes(a.shape[:-2], b.shape[:-2])
    axes = []
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=-2) - poly
        normals = np.stack((-edges[..., 1], edges[..., 0]), axis=-1)
        normals = normals / np.linalg.norm(normals, axis=-1, keepdims=True)
        axes.append(np.broadcast_to(normals, (*lead, *normals.shape[-2:])))
    axes = np.concatenate(axes, axis=-2)  # (..., n + m, 2)
    pa = np.einsum("...kd,...jd->...jk", a, axes)  # projections (..., axes, corners)
    pb = np.einsum("...kd,...jd->...jk", b, axes)
    gaps = np.maximum(pb.min(axis=-1) - pa.max(axis=-1), pa.min(axis=-1) - pb.max(axis=-1))
    return gaps.max(axis=-1)


def feet_clearance(foot: str, sole_xy: np.ndarray, yaw: float | np.ndarray, support_xy: np.ndarray) -> np.ndarray:
    """Clearance [m] of the kick sole (at ``sole_xy``, turned by ``yaw``; batched as ``sole_footprint``) from
    the flat support sole, less the required ``FEET_GAP``: ≥ 0 means clear.

    ``footprint_separation`` of the two ``sole_footprint`` rectangles in closed form (the planner's hot path): the
    separating-axis gap along each box's two axes is |Δcentre · n| less both boxes' half extents along n."""
    side = 1.0 if foot == "left" else -1.0
    yaw = np.asarray(yaw, dtype=float)
    c, s = np.cos(yaw), np.sin(yaw)
    cx, cy, hx, hy = nao.SOLE_CENTER_X, nao.SOLE_CENTER_Y_OUTBOARD, nao.SOLE_SIZE[0] / 2, nao.SOLE_SIZE[1] / 2
    sole_xy = np.asarray(sole_xy, dtype=float)[..., :2]
    dx = support_xy[0] + cx - (sole_xy[..., 0] + c * cx - s * side * cy)  # box centre to box centre
    dy = support_xy[1] - side * cy - (sole_xy[..., 1] + s * cx + c * side * cy)
    ac, as_ = np.abs(c), np.abs(s)
    gaps = (np.abs(dx) - (hx + hx * ac + hy * as_),  # along the support sole's axes (x, y)
            np.abs(dy) - (hy + hx * as_ + hy * ac),
            np.abs(c * dx + s * dy) - (hx + hx * ac + hy * as_),  # along the kick sole's axes
            np.abs(c * dy - s * dx) - (hy + hx * as_ + hy * ac))
    return np.maximum(np.maximum(gaps[0], gaps[1]), np.maximum(gaps[2], gaps[3])) - FEET_GAP


def touch_offset(foot: str, ball_xy: np.ndarray, direction: float, sole_xy: np.ndarray) -> float:
    """Where [m] along the front face (outboard of the sole frame) the ball touches a sole at ``sole_xy``."""
    d = np.array((math.cos(direction), math.sin(direction)))
    side = 1.0 if foot == "left" else -1.0
    return side * float((ball_xy - (nao.BALL_RADIUS + TOE_X) * d - sole_xy) @ np.array((-d[1], d[0])))


def contact_point(foot: str, ball_xy: np.ndarray, direction: float, support_xy: np.ndarray) -> np.ndarray:
    """Kick-sole position (robot frame, xy [m]) at contact: the front face touches the ball on the side
    opposite the target direction [rad]. The face pushes the ball along its normal wherever it touches, so
    the touch point slides along the face (from its centre towards its inner edge) as far as needed to keep
    the kick foot clear of the support sole at ``support_xy``; if no touch point is, the foot is moved
    outboard off the ball line until it is clear."""
    d = np.array((math.cos(direction), math.sin(direction)))
    u = np.array((-d[1], d[0]))  # left of the direction
    side = 1.0 if foot == "left" else -1.0
    base = ball_xy - (nao.BALL_RADIUS + TOE_X) * d  # the sole frame if the ball touched the face at s = 0
    strike = _STRIKE_STEPS * d  # the whole straight strike must be clear

    def first_clear(soles: np.ndarray) -> int | None:
        """Index of the first sole position (shape (k, 2)) whose whole strike keeps clear, else None."""
        clear = feet_clearance(foot, soles[:, None, :] + strike, direction, support_xy).min(axis=1) >= 0.0
        return int(np.argmax(clear)) if clear.any() else None

    soles = base - (_TOUCH_POINTS * side)[:, None] * u
    k = first_clear(soles)
    if k is not None:
        return soles[k]
    # no touch point keeps the feet apart: move the foot outboard until it does (it will hit the ball
    # off the face's centre line, or miss it, rather than the support foot)
    soles = soles[-1] + OUTBOARD_STEP * np.arange(1, MAX_OUTBOARD_STEPS + 1)[:, None] * np.array((0.0, side))
    k = first_clear(soles)
    return soles[-1 if k is None else k]


_STRIKE_STEPS = np.linspace(-PRE_CONTACT, FOLLOW_THROUGH, 10)[:, None]  # [m] along the strike, from the contact
_TOUCH_POINTS = np.linspace(FACE_Y, FACE_Y - FACE_HALF_WIDTH, 14)  # [m] touch points outboard of the sole frame


def choose_foot(ball_xy: np.ndarray, direction: float, feet_xy: dict[str, np.ndarray]) -> str:
    """The foot that can kick clear of the other (``feet_xy``: sole frames' ground positions [m]); where both
    can, the one on the ball's side. An angled kick is taken by the foot that does not cross in front of the
    other: a ball just right of centre sent to the right is kicked with the left foot."""
    clear = {}
    for foot, other in (("left", "right"), ("right", "left")):
        contact = contact_point(foot, ball_xy, direction, feet_xy[other])
        clear[foot] = float(feet_clearance(foot, contact, direction, feet_xy[other]))
    if min(clear.values()) >= 0.0:
        return "left" if ball_xy[1] >= 0.5 * (feet_xy["left"][1] + feet_xy["right"][1]) else "right"
    return "left" if clear["left"] >= clear["right"] else "right"
