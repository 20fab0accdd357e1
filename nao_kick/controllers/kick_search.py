"""The kick's plan search: which foot, which direction within the slack, whether the support foot steps first.

``KickSearch.plan(request, pose)`` is a pure function of a ``PlanRequest`` (the ball estimate, the command, what is
kept of the current plan) and the episode's ``StandingPose``: it builds tens of ``KickPlan`` candidates (7–45 ms
on the development machine), so it is the one part of the WBOSC kick that does not fit a control cycle. Where it
runs and when its result takes effect is the planner's business (``planning.py``); the search itself holds only
the controller's configuration and kick calibration, and pickles (a planner process gets a copy).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from nao_kick.controllers.kick_calibration import KickCalibration
from nao_kick.controllers.kick_planner import KickPlan, choose_foot
from nao_kick.controllers.support_step import SupportStep
from nao_kick.robot import nao_v5 as nao

if TYPE_CHECKING:
    from nao_kick.controllers.wbosc_kick import WboscConfig

NOMINAL_SPOT_X = nao.KICK_SPOT[0]  # [m] the calibration's ball offsets are measured from here
DIRECTION_SLACK_DEG = 8.0  # [deg] how far the kick may turn from the commanded direction to fit the feet
DIRECTION_STEP_DEG = 2.0  # [deg] steps of that search
SMALL_TURN_DEG = 4.0  # [deg] the most a kick after a support step turns from the commanded direction
FIT_TOLERANCE = 0.004  # [m] a kick fits if its feet come this much closer than FEET_GAP at most
STRENGTH_MARGIN = 1.1  # a kick is planned from where the calibration's strongest kick goes this much farther
# A kick whose foot cannot meet the ball (KickPlan.meets_ball: a far ball sent steeply outwards, the foot kept clear of
# the support foot passes beside it) swings at this strike speed at most [m/s]: swung hard past the ball, the leg thrown
# straight at the end of its reach, 4 of 4 such kicks fell (v1's default episodes, seeds 5200–5399, toe-down strike)
MISS_STRIKE_SPEED = 1.0
# Kicks sent inwards (towards the support foot's side) by more than MAX_INWARD_DEG [deg], or by more than
# CRAMPED_TURN_DEG for a ball nearer than CRAMPED_BALL_X [m] (x from the nominal spot, after any support step) or
# wider than WIDE_BALL_Y [m] outboard of the kick foot's nominal spot, are cramped: the swing folds the kick leg
# towards its joint limits (hip roll, knee, ankle roll). A support step is sought (when configured), else the kick is
# sent that far inwards, no farther (a command of 30° inwards then misses by about 5°, 12° when close or wide). The
# limits were 20° / 12° before the support sole's CoP was bounded (a fifth of the cramped kicks fell then); with the
# bound, on v1's tuning seeds 5000–5399 (400 episodes each, wbosc-cmm), 25° / 18° gave success 71 % against 68 % at
# noise none (20 episodes won, 8 lost, exact McNemar p ≈ 0.04; falls 0 both) and 52.75 % against 50.25 % at v1's
# defaults with the vision_model ball (17 won, 7 lost, p ≈ 0.06: not significant; falls 0.5 % against 0.25 %);
# 30° / 30° fell in 1.25 % of the latter. Nothing else was measured at the new limits
MAX_INWARD_DEG = 25.0
CRAMPED_BALL_X = -0.07
CRAMPED_TURN_DEG = 18.0
WIDE_BALL_Y = 0.02
# A kick sent inwards by more than REACH_TURN_DEG [deg] whose contact point lies within INWARD_REACH_MARGIN [m] of the
# leg's reach (KickPlan.reach_margin: a ball far and outboard, met on its outer back) is cramped too: the leg, stretched
# across, holds the kick sole rolled 25–30° through the strike, and at v6 the returning foot's edge caught the ground
# (noise none, the nominal robot, the oracle ball, wbosc-cmm, tuning seeds 5000–5399: 12 of 400 kicks fell, 11 of
# them planned 15–18° inwards with the contact 1–4.4 cm inside the reach, one outwards; at v5 the same kicks stood,
# and missed). With the rule (10°, 4 cm) 2 fell (margins 3 / 5 cm: 4 / 1; 12° let one of 1.1 cm fall at 12°),
# success 178 → 182 of 400 at v6 (5 won, 1 lost), 287 → 287 at v5; at v1's defaults (vision_model ball, the same
# seeds) 181 → 179 at v6 (1 won, 3 lost; falls 9 → 7; 5 cm: 5 lost, falls 6), 210 → 211 at v5 (falls 2 → 2). Such a
# kick turns outwards, in DIRECTION_STEP_DEG steps, until it is not cramped.
REACH_TURN_DEG = 10.0
INWARD_REACH_MARGIN = 0.04
# For a ball beyond the nominal spot the CoM goes farther forward on one leg for the strike (WboscConfig.
# strike_com_shift, reached at STRIKE_COM_FULL [m] from the nominal spot, none up to STRIKE_COM_FROM, linear between):
# the hip goes with it and the kick leg meets the ball nearer under the hip, where the thigh still swings — farther
# out the knee's extension alone drives the foot and the ball left at the foot's speed instead of 1.4 × it (noise
# none, seed 5024: ball 1.43 m/s from a sole at 1.44 m/s; 3 cm nearer, 1.93 from 1.42). The CoM is back at
# support_com_x by the end of the recovery (held forward through the put-down and the shift back, the randomized
# robot fell in 3.5 % of v1's default kicks against 0.5 %). Tuning seeds 5000–5399 (wbosc-cmm, recalibrated each
# time): 0.02 m from −0.01 to 0.03 gives success 71.75 → 78.5 % at noise none, v5 (falls 0 → 0), 52.75 → 59.75 % at
# v1's defaults (falls 0.5 → 0.75 %); at v6 45.5 → 48 % (falls 0.5 → 0.25 %) and 44.75 → 50.5 % (1.75 → 2 %).
# 0.025 m, or the ramp from −0.02 to 0.02, gave 56.25 / 55.25 % at v1's defaults (v5), falls 1.5 %; held through
# the put-down (not back by the end of the recovery) 0.025 m fell in 6 % at noise none. An inward kick's reach
# (REACH_TURN_DEG) counts from the hip without the shift: with it, 4 of the 400 noise-none kicks at v6 fell (far,
# outboard, 21–30° off straight), 1 without (v1's defaults at v6: 12 → 8 falls, success 49.5 → 50.5 %; at v5 78.75
# → 78.5 % and 59.75 → 59.75 %). A re-plan during the weight shift (a ball that moves) may change the shift: in
# moving-ball episodes (vision_model ball) the CoM reference jumped 2–13 mm in 19 re-plans over seeds 5000–5099, no
# fall among them; keeping the shift once the weight shift has begun changed nothing measurable (seeds 5000–5199:
# success 67 → 67 of 200, falls 3 → 4), so a re-plan takes the ball's.
STRIKE_COM_FROM = -0.01
STRIKE_COM_FULL = 0.03
WAITING_START = 1.0e4  # [s] the start of a kick planned before the ball was seen (it waits: re-planned at sight)
LOOK_SPOT = (nao.KICK_SPOT[0] - 0.03, 0.0)  # [m] where the robot looks for the ball before it has seen it


@dataclass(frozen=True, eq=False)
class StandingPose:
    """Where the robot stood at the episode's start (robot frame [m]), as every plan of the episode sees it."""

    feet: dict[str, np.ndarray]  # sole frames' positions (xyz) per side
    hips_on_one_leg: dict[str, np.ndarray]  # the hips (thigh frames, xyz) once the CoM is over one leg, crouched


@dataclass(frozen=True, eq=False)
class PlanRequest:
    """What a plan search is asked: ``ball_xy`` [m] (robot frame; None: not seen yet, assumed at ``LOOK_SPOT``),
    the command (cos, sin of the direction, distance [m]), the kick foot to keep (None: free), the support step
    under way whose kick alone is remade (None: the step is free too), the kick's start [s] (plan time), and the
    robot's extra command delay [cycles] (``nao_kick.robot.latency``: the calibration measured with it plans)."""

    ball_xy: np.ndarray | None
    command: np.ndarray
    foot: str | None = None
    step: SupportStep | None = None
    t_start: float = 0.0
    extra_delay: int = 0

    @property
    def ball(self) -> np.ndarray:
        return np.array(LOOK_SPOT) if self.ball_xy is None else np.asarray(self.ball_xy, dtype=float).copy()


class KickSearch:
    """The plan search of a WBOSC kick configuration (``WboscConfig``) with its kick calibrations, one per extra
    command delay [cycles] from 0 (None: the config needs none)."""

    def __init__(self, config: WboscConfig, calibrations: tuple[KickCalibration, ...] | None) -> None:
        self.config, self.calibrations = config, calibrations

    def calibration_for(self, extra_delay: int) -> KickCalibration | None:
        """The calibration a plan for a robot of ``extra_delay`` extra cycles uses (the last one for a longer
        delay)."""
        if not self.calibrations:
            return None
        return self.calibrations[min(max(extra_delay, 0), len(self.calibrations) - 1)]

    def plan(self, request: PlanRequest, pose: StandingPose) -> tuple[SupportStep | None, KickPlan]:
        """The support step (or None) and the kick plan for the request.

        Standing where it is, the robot turns the kick towards straight ahead (up to ``DIRECTION_SLACK_DEG``)
        until the feet keep clear; that kick is taken if it fits (the leg reaches, the feet come no closer
        than ``FEET_GAP − FIT_TOLERANCE``) and the calibration's strongest kick from there reaches
        ``STRENGTH_MARGIN`` × the distance. Otherwise the support foot steps first (the first of
        ``config.support_steps`` after which such a kick exists, turned by ``SMALL_TURN_DEG`` at most: a step
        forward brings a far ball into the range of the strong kicks); if none helps, the kick without a
        step. A request that keeps a step under way remakes only the kick after it.

        Outward steps (room for outward kicks) were tried and left out: with the CoM over the stance foot the
        stepping leg's ankle roll reaches its limit (−22.8°) at 2 cm, the foot lands tilted and rolls under
        load; moving the CoM inward far enough takes the capture point out of the sole."""
        calibration = self.calibration_for(request.extra_delay)

        def kick(*args: object, **kwargs: object) -> tuple[SupportStep | None, KickPlan, float]:
            return self._plan_for(*args, calibration=calibration, **kwargs)

        ball, t_start, kept = request.ball, request.t_start, request.foot
        cos_d, sin_d, distance = request.command
        commanded, distance = math.atan2(sin_d, cos_d), float(distance)
        sign = 1.0 if commanded < 0 else -1.0
        turns = [math.radians(k * DIRECTION_STEP_DEG) * sign
                 for k in range(int(DIRECTION_SLACK_DEG / DIRECTION_STEP_DEG) + 1)
                 if k * DIRECTION_STEP_DEG <= abs(math.degrees(commanded)) + 1e-9]

        def fits(step: SupportStep | None, plan: KickPlan) -> bool:
            return (plan.in_reach and plan.clearance >= -FIT_TOLERANCE
                    and (step is None or step.ball_clearance(ball) >= 0.0) and not cramped(step, plan))

        def inward_limit(step: SupportStep | None, foot: str) -> float:
            """The most [deg] a kick may send the ball inwards: less for a ball close to the feet or wide of them."""
            shift = 0.0 if step is None else float(step.displacement[0])
            close = ball[0] - shift - NOMINAL_SPOT_X < CRAMPED_BALL_X
            wide = side_sign(foot) * ball[1] - nao.KICK_SPOT[1] > WIDE_BALL_Y
            return CRAMPED_TURN_DEG if close or wide else MAX_INWARD_DEG

        def cramped(step: SupportStep | None, plan: KickPlan) -> bool:
            """A ball kicked steeply inwards (the swing folds the kick leg onto its joint limits), or inwards at the
            end of the leg's reach (the leg stretched across rolls the sole)."""
            inward = inward_deg(plan)
            return inward > inward_limit(step, plan.foot) + 1e-9 or (
                inward > REACH_TURN_DEG + 1e-9 and unshifted_reach_margin(plan) < INWARD_REACH_MARGIN)

        def inward_deg(plan: KickPlan) -> float:
            """How far [deg] the ball is sent inwards of straight (towards the support foot's side)."""
            return -side_sign(plan.foot) * (math.degrees(plan.direction) + self.aim_deg(plan.foot, calibration))

        def search(displacement: tuple[float, float] | SupportStep | None, turns: list[float],
                   foot: str | None = None) -> tuple[SupportStep | None, KickPlan, float]:
            """The first reachable kick over the turns after the step, else the first that fits, else the
            commanded one; and its strength [m]."""
            candidates = [kick(pose, ball, commanded + turn, distance, displacement, foot, t_start)
                          for turn in turns]
            return next((c for c in candidates if c[1].reachable and fits(*c[:2])),
                        next((c for c in candidates if fits(*c[:2])), candidates[0]))

        def gentle(step: SupportStep | None, plan: KickPlan) -> tuple[SupportStep | None, KickPlan]:
            """The kick, swung at ``MISS_STRIKE_SPEED`` at most if its foot cannot meet the ball."""
            if plan.meets_ball or plan.foot_speed <= MISS_STRIKE_SPEED:
                return step, plan
            aimed = plan.direction + math.radians(self.aim_deg(plan.foot, calibration))  # before the aim
            return kick(pose, ball, aimed, distance, step, plan.foot, t_start,
                                  max_speed=MISS_STRIKE_SPEED)[:2]

        if request.step is not None:
            return gentle(*search(request.step, turns, kept)[:2])
        standing = search(None, turns, kept)
        if fits(*standing[:2]) and standing[2] >= STRENGTH_MARGIN * distance:
            return gentle(*standing[:2])
        small = [turn for turn in turns if abs(turn) <= math.radians(SMALL_TURN_DEG) + 1e-9]
        for displacement in self.config.support_steps:
            for foot in [kept] if kept else ["left", "right"]:
                step, plan, strongest = search(displacement, small, foot)
                if fits(step, plan) and strongest >= STRENGTH_MARGIN * distance:
                    return step, plan
        if cramped(None, standing[1]):  # no step helps: kick as far inwards as the leg can, no farther
            # (the search turns only towards straight, so the command is at least as far inwards as the cramped
            # kick, over REACH_TURN_DEG: the walk down from it ends, at the latest, at a kick of REACH_TURN_DEG or
            # less, which is never cramped)
            foot = standing[1].foot
            most = min(inward_limit(None, foot), -side_sign(foot) * math.degrees(commanded))  # [deg] inwards
            walk = (kick(pose, ball, -side_sign(foot) * math.radians(most - k * DIRECTION_STEP_DEG),
                                   distance, None, foot, t_start) for k in range(int(most / DIRECTION_STEP_DEG) + 1))
            return gentle(*next(c for c in walk if not cramped(*c[:2]))[:2])
        return gentle(*standing[:2])

    def waiting_plan(self, command: np.ndarray, pose: StandingPose) -> tuple[None, KickPlan]:
        """One kick (no search) planned at ``LOOK_SPOT`` that waits (``WAITING_START``): what a controller whose
        planner has a latency holds until its first plan is due (it stands and looks for the ball). It is made in
        the control cycle, so cheaply: its path is not pushed clear of the support foot (it never starts)."""
        cos_d, sin_d, distance = command
        return None, self._plan_for(pose, np.array(LOOK_SPOT), math.atan2(sin_d, cos_d), float(distance), None, None,
                                    WAITING_START, waiting=True)[1]

    def strike_com_shift(self, ball_offset: float) -> float:
        """How much farther forward [m] than ``support_com_x`` the CoM goes on one leg for the strike of a ball
        ``ball_offset`` [m] ahead of the nominal spot (after any support step)."""
        ramp = (ball_offset - STRIKE_COM_FROM) / (STRIKE_COM_FULL - STRIKE_COM_FROM)
        return self.config.strike_com_shift * min(max(ramp, 0.0), 1.0)

    def aim_deg(self, foot: str, calibration: KickCalibration | None = None) -> float:
        """The aim correction [deg] the plans of ``foot`` carry with ``calibration`` (None: that of no extra delay):
        the kick aims this much off the command."""
        if not self.config.aim_correction:
            return 0.0
        return (calibration or self.calibration_for(0)).aim_offset_deg(foot)

    def _plan_for(self, pose: StandingPose, ball: np.ndarray, direction: float, distance: float,
                  step_xy: tuple[float, float] | SupportStep | None, foot: str | None,
                  t_start: float, waiting: bool = False, max_speed: float = math.inf,
                  calibration: KickCalibration | None = None) -> tuple[SupportStep | None, KickPlan, float]:
        """The kick with ``foot`` (None: the one ``choose_foot`` picks) after the support foot has stepped
        ``step_xy`` (forward, outward [m]; a ``SupportStep``: that step; None: no step), starting at plan time
        ``t_start`` [s] (a new step's start, or the kick's), and the calibration's strongest kick [m] from there.
        ``waiting``: a plan that waits and is replaced before it starts — in the control cycle, so made cheaply:
        its path is not pushed clear of the support foot, its strength not looked up (NaN). ``max_speed`` [m/s] caps
        the strike speed; ``calibration``: the one to plan with (None: that of no extra delay)."""
        calibration = calibration or self.calibration_for(0)
        feet = {side: p[:2].copy() for side, p in pose.feet.items()}
        foot = foot or choose_foot(ball, direction, feet)
        support = other_foot(foot)
        if isinstance(step_xy, SupportStep) or step_xy is None:
            step = step_xy
        else:
            shift = np.array((step_xy[0], side_sign(support) * step_xy[1]))
            step = SupportStep(support, pose.feet[support], shift, self.config.step_timing, t_start)
        shift = np.zeros(2) if step is None else step.displacement
        ball_offset = float(ball[0] - shift[0] - NOMINAL_SPOT_X)  # the ball as the calibration sees it
        speed = min(self.config.strike_speed if self.config.strike_speed is not None
                    else calibration.strike_speed(distance, ball_offset), max_speed)
        direction -= math.radians(self.aim_deg(foot, calibration))
        com_shift = self.strike_com_shift(ball_offset)
        # the hip follows the support foot and the CoM
        hip = pose.hips_on_one_leg[foot] + np.array((shift[0] + com_shift, shift[1], 0.0))
        plan = KickPlan(foot, pose.feet[foot], ball, direction, distance, hip, self.config.timing, speed,
                        feet[support] + shift, t_start=t_start if step is None else step.t_done, keep_clear=not waiting,
                        support_com_x=self.config.support_com_x, strike_com_shift=com_shift)
        if waiting:
            return step, plan, math.nan
        strongest = math.inf if calibration is None else calibration.max_distance(ball_offset)
        return step, plan, strongest


def unshifted_reach_margin(plan: KickPlan) -> float:
    """How far [m] the plan's contact lies inside the leg's reach from the hip without the strike's CoM shift, at
    least (``KickPlan.reach_margin`` less the shift, which moves the hip forward: exact for a contact straight ahead
    of the hip, a lower bound otherwise — a kick turned inwards may count as cramped a little early)."""
    return plan.reach_margin - plan.strike_com_shift


def other_foot(foot: str) -> str:
    return "right" if foot == "left" else "left"


def side_sign(foot: str) -> float:
    """+1 for the left foot, −1 for the right."""
    return 1.0 if foot == "left" else -1.0
