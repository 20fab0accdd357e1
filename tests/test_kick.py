"""The kick planner's trajectory and the WBOSC kick in closed loop."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from nao_kick.controllers import CONTROLLERS, make_controller
from nao_kick.controllers import kick_planner as kp
from nao_kick.controllers.kick_planner import TOE_X, KickPlan, KickTiming, choose_foot, sole_footprint
from nao_kick.controllers.support_step import StepTiming
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.randomization import DomainRandomization
from nao_kick.env.scenario import KickTask
from nao_kick.robot import nao_v5 as nao

COM_X = 0.065  # [m] the plans' CoM reference on one leg (the geometry tested here does not depend on it)


def _plan(direction=0.2, distance=2.0, ball=(0.27, -0.05)):
    return KickPlan("right", np.array((0.0, -0.05, 0.0)), np.array(ball), direction, distance,
                    np.array((0.0, -0.05, 0.20)), KickTiming(), foot_speed=0.7,
                    support_xy=np.array((0.0, 0.05)), support_com_x=COM_X)


def test_foot_trajectory_is_continuous_in_position_and_velocity():
    """… over the whole single support (at its end the foot, pressed 5 mm into the ground, is a constraint)."""
    plan = _plan()
    for seg in plan.segments:
        for t in (seg.t0, seg.t1) if seg.t1 < plan.t_placed else (seg.t0,):
            before, after = plan.foot_reference(t - 1e-7), plan.foot_reference(t + 1e-7)
            np.testing.assert_allclose(before[0], after[0], atol=1e-5)
            np.testing.assert_allclose(before[1], after[1], atol=1e-3)


def test_contact_meets_the_ball_along_the_target_direction_at_the_planned_speed():
    plan = _plan(direction=0.2, distance=2.0)
    pos, vel, _, yaw, _ = plan.foot_reference(plan.t_contact - 1e-9)
    d = np.array((math.cos(0.2), math.sin(0.2)))
    np.testing.assert_allclose(vel[:2] / np.linalg.norm(vel[:2]), d, atol=1e-6)
    assert np.linalg.norm(vel[:2]) == pytest.approx(0.7, rel=1e-6)
    assert yaw == pytest.approx(0.2)
    face = pos[:2] + TOE_X * d  # the front face centre (up to the outboard offset) touches the ball
    assert abs(np.dot(plan.ball_xy - face, d) - nao.BALL_RADIUS) < 0.01
    assert plan.reachable


@pytest.mark.parametrize(("foot", "speed", "match"), [("middle", 1.0, "foot"), ("right", 0.0, "foot_speed")])
def test_bad_plans_are_rejected(foot, speed, match):
    with pytest.raises(ValueError, match=match):
        KickPlan(foot, np.array((0.0, -0.05, 0.0)), np.array((0.27, -0.05)), 0.0, 2.0, np.array((0.0, -0.05, 0.2)),
                 KickTiming(), speed, support_xy=np.array((0.0, 0.05)), support_com_x=COM_X)


def test_unreachable_balls_are_flagged_and_pulled_into_reach():
    near, far = _plan(ball=(0.25, -0.05)), _plan(ball=(0.6, -0.05))
    assert near.reachable and not far.reachable
    assert np.linalg.norm(far.contact - np.array((0.0, -0.05))) < 0.2


def test_the_sole_pitch_winds_up_toe_down_and_is_smooth_with_consistent_derivatives():
    """Flat before the lift and after the recovery, WINDUP_PITCH toe down at the end of the retraction, CONTACT_PITCH
    at contact turning toe up; the angle and its rate are continuous and the rate and acceleration are the angle's
    derivatives (central differences)."""
    plan = _plan()
    assert plan.sole_pitch(plan.t_lift - 1e-6) == (0.0, 0.0, 0.0)
    assert plan.sole_pitch(plan.t_recovered + 1e-6) == (0.0, 0.0, 0.0)
    assert plan.sole_pitch(plan.t_retracted)[0] == pytest.approx(kp.WINDUP_PITCH, abs=1e-9)
    angle, rate, _ = plan.sole_pitch(plan.t_contact)
    assert angle == pytest.approx(kp.CONTACT_PITCH, abs=1e-9) and rate < 0  # still turning back at contact
    h = 1e-6
    for t in np.linspace(plan.t_lift + 1e-4, plan.t_recovered - 1e-4, 400):
        (a0, r0, _), (a1, r1, _), (_, rate, acceleration) = (plan.sole_pitch(t - h), plan.sole_pitch(t + h),
                                                             plan.sole_pitch(t))
        assert (a1 - a0) / (2 * h) == pytest.approx(rate, abs=1e-4)
        if not any(abs(t - seg.t1) < 2 * h for seg in plan.pitch_segments):  # (the acceleration jumps at knots)
            assert (r1 - r0) / (2 * h) == pytest.approx(acceleration, abs=1e-2)
    for seg in plan.pitch_segments[:-1]:  # continuous across the knots
        before, after = plan.sole_pitch(seg.t1 - 1e-9), plan.sole_pitch(seg.t1 + 1e-9)
        assert before[:2] == pytest.approx(after[:2], abs=1e-6)


def test_a_foot_that_cannot_meet_the_ball_is_flagged():
    """A far ball sent steeply outwards with the left foot: kept clear of the support foot, the foot passes 6 cm
    inboard of the ball's centre — beside it at the end of the leg's reach, its corner on the ball 5 cm nearer."""
    def plan(ball_x: float) -> KickPlan:
        return KickPlan("left", np.array((0.0, 0.05, 0.0)), np.array((ball_x, 0.061)), 0.53, 2.0,
                        np.array((0.05, 0.05, 0.203)), KickTiming(), 1.5, support_xy=np.array((0.0, -0.05)),
                        support_com_x=COM_X)

    assert _plan(ball=(0.27, -0.05)).meets_ball
    assert not plan(0.309).meets_ball and plan(0.26).meets_ball


FEET = {"left": np.array((0.0, 0.05)), "right": np.array((0.0, -0.05))}


def test_foot_choice_follows_the_ball_side_and_avoids_crossing_the_support_foot():
    assert choose_foot(np.array((0.27, 0.05)), 0.0, FEET) == "left"
    assert choose_foot(np.array((0.27, -0.05)), 0.0, FEET) == "right"
    # a ball just right of centre sent 25° to the right: the right foot would cross in front of the left
    assert choose_foot(np.array((0.21, -0.03)), math.radians(-25), FEET) == "left"
    assert choose_foot(np.array((0.21, 0.03)), math.radians(25), FEET) == "right"


def _inside(points: np.ndarray, corners: np.ndarray, margin: float) -> np.ndarray:
    """Which points lie inside the rectangle ``corners`` grown by ``margin`` (local-coordinate test)."""
    origin, ex, ey = corners[0], corners[1] - corners[0], corners[3] - corners[0]
    lx, ly = np.linalg.norm(ex), np.linalg.norm(ey)
    a, b = (points - origin) @ (ex / lx), (points - origin) @ (ey / ly)
    return (a > -margin) & (a < lx + margin) & (b > -margin) & (b < ly + margin)


def _boundary(corners: np.ndarray, n: int = 40) -> np.ndarray:
    ends = zip(corners, np.roll(corners, -1, 0), strict=True)
    return np.vstack([c0 + np.linspace(0, 1, n)[:, None] * (c1 - c0) for c0, c1 in ends])


@pytest.mark.parametrize("direction_deg", [-30.0, -10.0, 0.0, 15.0, 30.0])
@pytest.mark.parametrize("ball_y", [-0.095, -0.055, -0.02, 0.015])
def test_planned_kick_foot_stays_clear_of_the_support_foot(direction_deg, ball_y):
    """Along the whole single-support trajectory the turned kick footprint keeps 5 mm from the support sole
    (sampled boundary points, a test independent of the planner's separating-axis test)."""
    direction = math.radians(direction_deg)
    ball = np.array((0.25, ball_y))
    foot = choose_foot(ball, direction, FEET)
    support = "left" if foot == "right" else "right"
    def plan_for(foot, support):
        return KickPlan(foot, np.array((*FEET[foot], 0.0)), ball, direction, 2.0, np.array((0.0, FEET[foot][1], 0.2)),
                        KickTiming(), 0.9, support_xy=FEET[support], support_com_x=COM_X)

    plan = plan_for(foot, support)
    if not plan.reachable:  # then the other foot cannot take it either (the robot would have to step)
        assert not plan_for(support, foot).reachable
        return
    support_box = sole_footprint(support, FEET[support], 0.0)
    for t in np.linspace(plan.t_lift + 0.05, plan.t_placed - 0.05, 200):
        pos, _, _, yaw, _ = plan.foot_reference(t)
        kick_box = sole_footprint(foot, pos[:2], yaw)
        assert not _inside(_boundary(kick_box), support_box, 0.005).any(), (t, plan.phase(t))
        assert not _inside(_boundary(support_box), kick_box, 0.005).any(), (t, plan.phase(t))


@pytest.mark.parametrize("outward_deg", [-30.0, -15.0, 0.0])
@pytest.mark.parametrize("foot", ["left", "right"])
def test_balls_at_the_nominal_spots_are_kickable_straight_and_inwards(outward_deg, foot):
    """(Outwards, the kick foot would have to stand inboard of the ball line, and its turned heel would reach
    into the support foot: the planner flags those, see the clearance test.)"""
    side = 1.0 if foot == "left" else -1.0
    ball = np.array((0.25, side * 0.055))
    direction_deg = side * outward_deg
    chosen = choose_foot(ball, math.radians(direction_deg), FEET)
    support = "left" if chosen == "right" else "right"
    plan = KickPlan(chosen, np.array((*FEET[chosen], 0.0)), ball, math.radians(direction_deg), 2.0,
                    np.array((0.0, FEET[chosen][1], 0.2)), KickTiming(), 0.9, support_xy=FEET[support],
                    support_com_x=COM_X)
    assert plan.reachable, (chosen, plan.clearance)


def test_wbosc_controllers_are_registered():
    make_controller("stand", NaoKickEnv(ball_obs="oracle", randomize=False).robot_spec)  # loads the built-ins
    assert {"stand", "wbosc-cmm", "wbosc-cp"} <= set(CONTROLLERS)


def test_wbosc_kicks_a_ball_at_the_nominal_spot_straight_without_falling():
    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none")
    ctrl = make_controller("wbosc-cmm", env.robot_spec)
    obs, info = env.reset(seed=0, options={"task": KickTask("right", np.array((0.27, -0.055)), 0.0, 1.0)})
    ctrl.reset(obs)
    lifted = 0.0
    while True:
        obs, _, terminated, truncated, info = env.step(ctrl.act(obs))
        lifted = max(lifted, env.sim.sole_positions()[1, 2])
        if terminated or truncated:
            break
    assert lifted > 0.02, "the kick foot never left the ground"
    assert not info["fell"]
    assert info["ball_contacts"] == 1
    assert info["direction_error_deg"] < 10.0


def test_the_kick_waits_for_the_balls_first_sight_and_then_plans_it_with_a_free_foot_choice():
    """With camera vision the ball estimate is empty at reset: the robot stands (the kick's weight shift has not
    started) and looks where balls lie; the kick starts, with the foot of the ball's side, when it is seen."""
    from nao_kick.controllers.wbosc_kick import WAITING_START

    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none")
    ctrl = make_controller("wbosc-cmm", env.robot_spec)
    obs, _info = env.reset(seed=0, options={"task": KickTask("right", np.array((0.25, -0.07)), 0.0, 1.5)})
    blind = obs.copy()
    sl = {k: slice(*v) for k, v in env.observation_structure.items()}
    blind[sl["ball_visible"]] = 0.0
    blind[sl["ball_position"]] = (0.0, 0.0)  # no estimate yet
    ctrl.reset(blind)
    assert ctrl.plan.t_start == WAITING_START
    for _ in range(5):  # no sight: still standing, the plan not started
        blind[sl["time"]] += env.dt
        ctrl.act(blind)
    assert ctrl.plan.t_start == WAITING_START and ctrl.references(float(blind[sl["time"]][0])).com_xy[1] == \
        pytest.approx(0.5 * sum(ctrl._feet_start[f][1] for f in ("left", "right")), abs=1e-9)
    seen = obs.copy()
    seen[sl["time"]] = blind[sl["time"]]
    ctrl.act(seen)  # first sight of the ball on the right
    assert ctrl.plan.foot == "right" and ctrl.plan.t_start == pytest.approx(float(seen[sl["time"]][0]))
    np.testing.assert_allclose(ctrl.plan.ball_xy, (0.25, -0.07), atol=1e-6)


@pytest.mark.parametrize(("field", "value", "match"), [
    ("strike_speed", 0.0, "strike_speed"), ("support_com_x", 0.2, "support_com_x"), ("balance", "zmp", "balance"),
    ("support_steps", ((0.1, 0.0),), "support_steps"), ("support_steps", ((0.0, -0.02),), "support_steps"),
    ("torso_lean", 0.8, "torso_lean"), ("position_joints", ("LWrist",), "position_joints"),
    ("prediction_horizon_s", -0.01, "prediction_horizon_s"), ("support_cop_margin", 0.04, "support_cop_margin"),
    ("support_cop_margin", -0.06, "support_cop_margin"),
    ("support_cop_margin", float("nan"), "support_cop_margin"),
    ("strike_com_shift", -0.01, "strike_com_shift"), ("strike_com_shift", 0.035, r"in \[0, 0\.030\] m"),
    ("timing", KickTiming(recover=0.0), "timing.recover"), ("timing", KickTiming(shift=math.nan), "timing.shift"),
    ("step_timing", StepTiming(place=-0.1), "step_timing.place"),
])
def test_bad_wbosc_configurations_name_the_field(field, value, match):
    from nao_kick.controllers.wbosc_kick import WboscConfig

    with pytest.raises(ValueError, match=match):
        WboscConfig(**{field: value})


@pytest.mark.parametrize("position_joints", [None, ()])
def test_the_kick_commands_do_not_chatter_at_v6(position_joints):
    """At the V6 timing (36 ms round trip), nominal noise, a randomized robot: no joint's target jumps back and
    forth from cycle to cycle (RMS second difference over the episode ≤ 0.08 rad; the legs' ≈ 0.02). The hands,
    wrists and forearms are held where they were at the reset (``WboscConfig.position_joints``); driven through
    the τ → position interface (``()``) their servos chase their own delayed readings (RMS ≈ 0.3 rad). (From the
    end of the latency probe's wrist step on.)"""
    from nao_kick.controllers.wbosc_kick import POSITION_JOINTS, WboscConfig, WboscKickController
    from nao_kick.robot.action import LOWER, UPPER, action_to_targets
    from nao_kick.robot.latency import PROBE_CYCLES
    from nao_kick.robot.lola import LOLA_JOINTS

    env = NaoKickEnv(timing="v6", ball_obs="oracle", randomize=True, noise="nominal")
    config = WboscConfig() if position_joints is None else WboscConfig(position_joints=position_joints)
    ctrl = WboscKickController(env.robot_spec, config)
    obs, _ = env.reset(seed=3, options={"task": KickTask("left", np.array((0.27, 0.055)), 0.0, 2.0)})
    ctrl.reset(obs)
    reset_obs, actions = obs.copy(), []
    while True:
        actions.append(ctrl.act(obs)[:len(LOLA_JOINTS)].copy())
        obs, _, terminated, truncated, info = env.step(actions[-1])
        if terminated or truncated:
            break
    targets = np.array([action_to_targets(a) for a in actions])[PROBE_CYCLES:]  # after the latency probe's wrist step
    chatter = dict(zip(LOLA_JOINTS, np.sqrt(np.mean(np.diff(targets, n=2, axis=0) ** 2, axis=0)), strict=True))
    if position_joints is None:
        assert not info["fell"]
        assert max(chatter.values()) <= 0.08, chatter
        first = targets[0]
        start = np.clip(reset_obs[slice(*env.robot_spec.observation_layout["joint_position"])], LOWER, UPPER)
        for name in config.position_joints:  # held where they were at the reset
            k = LOLA_JOINTS.index(name)
            assert chatter[name] == 0.0 and first[k] == pytest.approx(start[k], abs=1e-5), name
    else:
        assert max(chatter[name] for name in POSITION_JOINTS) > 0.25, chatter


@pytest.mark.parametrize("backend", ["python", "compiled"])
def test_the_state_prediction_horizon_defaults_to_the_command_delay_and_changes_the_commands(backend):
    from nao_kick.controllers import compiled
    from nao_kick.controllers.wbosc_kick import WboscConfig, WboscKickController

    if backend == "compiled" and not compiled.available():
        pytest.skip("the compiled core is not built")
    env = NaoKickEnv(timing="v6", ball_obs="oracle", randomize=False, noise="nominal")
    runs = {}
    for horizon in (None, env.robot_spec.control_dt, 0.0):
        ctrl = WboscKickController(env.robot_spec, WboscConfig(prediction_horizon_s=horizon, backend=backend))
        obs, _ = env.reset(seed=2)
        ctrl.reset(obs)
        actions = []
        for _ in range(60):
            actions.append(ctrl.act(obs))
            obs, *_ = env.step(actions[-1])
        runs[horizon] = np.array(actions)
    assert ctrl.prediction_horizon == 0.0
    np.testing.assert_array_equal(runs[None], runs[env.robot_spec.control_dt])  # v6: one cycle of command delay
    assert np.abs(runs[None] - runs[0.0]).max() > 1e-3


def test_the_latency_bench_separates_the_v6_delays_and_rejects_unknown_variants():
    from nao_kick.bench.latency import VARIANTS, run

    v5, v6 = VARIANTS["v5"][0], VARIANTS["v6"][0]
    no_sensor, with_sensor = VARIANTS["12 ms, no sensor delay"][0], VARIANTS["10 ms, 1-cycle sensor delay"][0]
    assert (no_sensor.control_dt, no_sensor.sensor_delay) == (v6.control_dt, 0) and v6.sensor_delay == 1
    assert (with_sensor.control_dt, with_sensor.sensor_delay) == (v5.control_dt, 1) and v5.sensor_delay == 0
    assert VARIANTS["v6, prediction 24 ms"][1]["prediction_horizon_s"] == pytest.approx(v6.round_trip_s - v6.control_dt)
    for timing in ("v5", "v6"):
        for extra in (0, 1):
            held = VARIANTS[f"{timing}, extra delay {'+1 cycle' if extra else 0}"]
            assert held[:2] == VARIANTS[timing][:2]  # the same timing, no overrides: only the delay held
            assert held[2] == dataclasses.replace(DomainRandomization(), extra_command_delay=(extra, extra))
    assert VARIANTS["v6"][2] is None  # v1's randomization: the extra delay drawn per robot
    with pytest.raises(ValueError, match="variants"):
        run(variants=("v7",))


def test_the_standing_monitor_counts_unloaded_soles_and_the_gyro_from_the_plans_end_only():
    from types import SimpleNamespace

    from nao_kick.bench.latency import StandingMonitor
    from nao_kick.robot.estimation import TOUCHDOWN_KG

    spec = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none").robot_spec
    layout = spec.observation_layout
    controller = SimpleNamespace(spec=spec, plan_delay=0.1, plan=SimpleNamespace(t_done=2.0))

    def reading(t: float, left_kg: float, right_kg: float, gyro: tuple[float, float, float]) -> np.ndarray:
        obs = np.zeros(max(end for _, end in layout.values()))
        obs[layout["time"][0]] = t
        fsr = slice(*layout["fsr"])
        obs[fsr] = np.repeat((left_kg / 4, right_kg / 4), 4)
        obs[slice(*layout["gyroscope"])] = gyro
        return obs

    monitor = StandingMonitor()
    assert np.isnan(monitor.unloaded_share) and np.isnan(monitor.gyro_rms)
    monitor(reading(2.05, 0.0, 0.0, (9.0, 9.0, 9.0)), controller)  # the plan's clock at 1.95 s: not yet over
    assert monitor.cycles == 0
    monitor(reading(2.1, 2.6, 2.7, (0.3, 0.0, 0.4)), controller)  # both soles loaded
    monitor(reading(2.2, 2.6, 0.9 * TOUCHDOWN_KG, (0.0, 0.0, 0.0)), controller)  # the right sole unloaded
    assert monitor.cycles == 2 and monitor.unloaded_share == pytest.approx(0.5)
    assert monitor.gyro_rms == pytest.approx(np.sqrt(0.25 / 2))


def test_straight_kick_randomizes_within_the_given_ranges_and_shows_the_observer_every_step():
    from nao_kick.calibration.kick import straight_kick
    from nao_kick.controllers.wbosc_kick import WboscConfig, WboscKickController

    seen: list[tuple[float, bool]] = []
    queue: list[int] = []
    original = NaoKickEnv.reset

    def reset(env, **kwargs):  # the command queue the robot was randomized to
        out = original(env, **kwargs)
        queue.append(len(env.sim._pending) - env.timing.command_delay)
        return out

    def observer(obs: np.ndarray, controller: WboscKickController) -> None:
        seen.append((float(obs[controller.spec.observation_layout["time"][0]]), isinstance(controller,
                                                                                            WboscKickController)))

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(NaoKickEnv, "reset", reset)
        # seed 5202's robot draws no extra delay from v1's ranges (straight_kick's default)
        straight_kick("left", 0.0, 5202, "v5", WboscConfig(strike_speed=1.0, aim_correction=False))
        info = straight_kick("left", 0.0, 5202, "v5", WboscConfig(strike_speed=1.0, aim_correction=False),
                             DomainRandomization(extra_command_delay=(1, 1)), observer)
    assert queue == [0, 1]
    times = np.array([t for t, _ in seen])
    assert all(ok for _, ok in seen) and len(seen) == round(times[-1] / 0.01)  # every step, none twice
    np.testing.assert_allclose(np.diff(times), 0.01, rtol=1e-4)  # (float32 observations)
    assert info["ball_touched"]


def test_the_latency_medians_skip_nan_and_the_cli_prints_a_dash_for_it():
    from nao_kick.bench.latency import _nanmedian
    from nao_kick.cli import _number

    assert np.isnan(_nanmedian(np.array([np.nan, np.nan]))) and np.isnan(_nanmedian(np.array([])))
    assert _nanmedian(np.array([np.nan, 3.0, 1.0, 2.0])) == 2.0
    assert _number(float("nan"), "5.2f") == "    —" and _number(0.288, "5.0%") == "  29%"
    assert _number(1.234, "5.1f") == "  1.2"
    assert _number(float("nan"), ".2f") == "—" and _number(0.756, ".2f") == "0.76"  # no width


def test_the_kick_range_summary_asks_for_the_rolling_speed_over_the_measured_share(monkeypatch):
    """``bench kick-range``'s summary: the median rolling / peak share over the kicks that moved the ball, and each
    SPL target's peak ball speed √(2·a·d) / share; NaN where no kick moved the ball."""
    from nao_kick.bench import kick_range
    from nao_kick.env.ball import ROLLING_DECELERATION
    from nao_kick.eval.protocols import PROTOCOLS

    shares = iter([0.7, 0.8, 0.0, 0.9])  # a kick that missed (no ball speed) counts not

    def kick(speed, offset, seed, timing):
        share = next(shares)
        return {"ball_speed_mps": 2.0 if share else 0.0, "roll_to_peak": share if share else math.nan}

    monkeypatch.setattr(kick_range, "_kick", kick)
    out = kick_range.run(speeds=(1.0, 2.0), offsets=(0.0, -0.05))
    assert out["roll_to_peak_median"] == pytest.approx(0.8)
    for target in PROTOCOLS["spl-best-kick"].targets:
        expected = math.sqrt(2 * ROLLING_DECELERATION * target.distance_m) / 0.8
        assert out["needed_peak_speed_mps"][target.label]["peak_speed_mps"] == pytest.approx(expected)
    for row in ({"ball_speed_mps": 0.0, "roll_to_peak": math.nan},  # no kick moved the ball
                {"ball_speed_mps": 2.0, "roll_to_peak": 0.0}):  # it moved, and rolled nowhere
        monkeypatch.setattr(kick_range, "_kick", lambda *a, row=row: row)
        out = kick_range.run(speeds=(1.0,), offsets=(0.0,))
        assert all(math.isnan(n["peak_speed_mps"]) for n in out["needed_peak_speed_mps"].values())
    assert out["roll_to_peak_median"] == 0.0


def test_keyframe_mirror_is_an_involution_and_keeps_the_symmetric_home():
    from nao_kick.controllers.keyframe import mirror
    from nao_kick.robot.action import HOME

    rng = np.random.default_rng(0)
    posture = HOME + rng.normal(0, 0.2, len(HOME))
    np.testing.assert_allclose(mirror(mirror(posture)), posture)
    np.testing.assert_allclose(mirror(HOME), HOME, atol=1e-12)


def test_keyframe_kick_replays_open_loop_and_touches_the_nominal_ball():
    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none")
    ctrl = make_controller("keyframe", env.robot_spec)
    spot = np.array((0.27, -0.055))  # the nominal right-foot spot the keyframes were recorded at
    obs, info = env.reset(seed=0, options={"task": KickTask("right", spot, 0.0, 2.5)})
    ctrl.reset(obs)
    while True:
        obs, _, terminated, truncated, info = env.step(ctrl.act(obs))
        if terminated or truncated:
            break
    assert not info["fell"] and info["ball_contacts"] == 1


def test_batched_trajectory_samples_equal_the_reference_at_each_time():
    plan = _plan(direction=0.3)
    times = np.linspace(plan.t_lift, plan.t_placed - 1e-6, 97)
    positions, yaws = plan.sample(times)
    for t, p, yaw in zip(times, positions, yaws, strict=True):
        ref = plan.foot_reference(float(t))
        np.testing.assert_allclose(p, ref[0], atol=1e-12)
        assert yaw == pytest.approx(ref[3], abs=1e-12)


def test_a_kick_whose_foot_cannot_meet_the_ball_swings_gently():
    """The plan search keeps the kick but caps its strike speed at MISS_STRIKE_SPEED where the foot cannot meet the
    ball; a ball it meets gets the calibration's strike speed for the distance."""
    from nao_kick.controllers.kick_search import MISS_STRIKE_SPEED, PlanRequest
    from nao_kick.controllers.wbosc_kick import WboscConfig, WboscKickController

    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none")
    controller = WboscKickController(env.robot_spec, WboscConfig())
    obs, _ = env.reset(seed=0)
    controller.reset(obs)
    command = np.array((math.cos(0.53), math.sin(0.53), 3.0))
    far = controller.search.plan(PlanRequest(np.array((0.309, 0.061)), command, foot="left"), controller.pose)[1]
    near = controller.search.plan(PlanRequest(np.array((0.26, 0.061)), command, foot="left"), controller.pose)[1]
    assert not far.meets_ball and far.foot_speed == pytest.approx(MISS_STRIKE_SPEED)
    assert near.meets_ball and near.foot_speed > MISS_STRIKE_SPEED + 0.2
    env.close()


@pytest.mark.parametrize(("ball_xy", "limit_name"), [((0.27, -0.055), "MAX_INWARD_DEG"),  # at the right spot
                                                     ((0.18, -0.055), "CRAMPED_TURN_DEG"),  # 9 cm nearer
                                                     ((0.27, -0.085), "CRAMPED_TURN_DEG")])  # 3 cm wider
def test_a_kick_sent_steeply_inwards_is_sent_as_far_inwards_as_the_limit(ball_xy, limit_name):
    """A right-foot kick commanded 30° to the left (inwards: towards the support foot's side) is planned within a
    search step (``DIRECTION_STEP_DEG``) of the inward limit and not past it — a lower limit for a ball nearer than the
    spot or wider of it; the aim correction rides on top."""
    from nao_kick.controllers import kick_search
    from nao_kick.controllers.kick_search import PlanRequest
    from nao_kick.controllers.wbosc_kick import WboscConfig, WboscKickController

    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none")
    controller = WboscKickController(env.robot_spec, WboscConfig())
    obs, _ = env.reset(seed=0)
    controller.reset(obs)
    command = np.array((math.cos(math.radians(30.0)), math.sin(math.radians(30.0)), 2.0))
    plan = controller.search.plan(PlanRequest(np.array(ball_xy), command, foot="right"), controller.pose)[1]
    inward_deg = math.degrees(plan.direction) + controller.search.aim_deg("right")  # + = left: inwards for the right
    limit = getattr(kick_search, limit_name)
    assert limit - kick_search.DIRECTION_STEP_DEG < inward_deg <= limit + 1e-6 and limit < 30.0
    env.close()


def test_the_strike_moves_the_com_forward_for_a_far_ball_and_back_by_the_end_of_the_recovery():
    """The CoM on one leg goes ``strike_com_shift`` farther forward for a ball beyond ``STRIKE_COM_FULL`` (none up to
    ``STRIKE_COM_FROM``, half midway); the plan's hip goes with it (the contact lies that much farther inside the
    leg's reach), and the CoM reference is back at ``support_com_x`` by the end of the recovery."""
    from nao_kick.controllers.kick_search import STRIKE_COM_FROM, STRIKE_COM_FULL, PlanRequest
    from nao_kick.controllers.wbosc_kick import WboscConfig, WboscKickController

    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none")
    obs, _ = env.reset(seed=0)
    controllers = [WboscKickController(env.robot_spec, WboscConfig(strike_com_shift=s)) for s in (0.02, 0.0)]
    for controller in controllers:
        controller.reset(obs)
    shifted, unshifted = controllers
    command = np.array((1.0, 0.0, 1.5))

    def plan(controller, offset_x):
        ball = np.array((nao.KICK_SPOT[0] + offset_x, -nao.KICK_SPOT[1]))
        return controller.search.plan(PlanRequest(ball, command, foot="right"), controller.pose)[1]

    assert plan(shifted, STRIKE_COM_FROM - 0.01).strike_com_shift == 0.0
    assert plan(shifted, 0.5 * (STRIKE_COM_FROM + STRIKE_COM_FULL)).strike_com_shift == pytest.approx(0.01)
    far, far_unshifted = plan(shifted, STRIKE_COM_FULL + 0.005), plan(unshifted, STRIKE_COM_FULL + 0.005)
    assert far.strike_com_shift == pytest.approx(0.02) and far_unshifted.strike_com_shift == 0.0
    assert far.reach_margin - far_unshifted.reach_margin == pytest.approx(0.02, abs=0.002)  # a straight kick
    shifted._set_plan(None, far)
    support = shifted._feet_start["left"][:2]
    com_x = shifted.config.support_com_x
    for t, ahead in ((far.t_lift, com_x + 0.02), (far.t_contact, com_x + 0.02), (far.t_wrapped, com_x + 0.02),
                     (far.t_recovered, com_x), (far.t_landed, com_x)):
        assert far.com_ahead(t) == pytest.approx(ahead, abs=1e-12)
        np.testing.assert_allclose(shifted.com_reference(t)[0], support + np.array((ahead, 0.0)), atol=1e-12)
    back = [far.com_ahead(t) for t in np.linspace(far.t_wrapped, far.t_recovered, 20)]
    assert all(np.diff(back) <= 1e-15) and back[10] < com_x + 0.02 - 1e-3
    env.close()


def _inward_reach_setup():
    from nao_kick.controllers.wbosc_kick import WboscConfig, WboscKickController

    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none")
    controller = WboscKickController(env.robot_spec, WboscConfig())
    obs, _ = env.reset(seed=0)
    controller.reset(obs)
    env.close()
    return controller


def _inward_deg(controller, plan) -> float:
    side = 1.0 if plan.foot == "left" else -1.0
    return -side * (math.degrees(plan.direction) + controller.search.aim_deg(plan.foot))


@pytest.mark.parametrize("foot", ["left", "right"])
def test_a_kick_sent_inwards_at_the_end_of_the_legs_reach_turns_outwards_until_it_fits(foot, monkeypatch):
    """A ball 3 cm beyond the spot and 2.4 cm outboard of it, kicked 16° inwards (within the wide ball's limit): met
    at the end of the leg's reach (``INWARD_REACH_MARGIN``) the kick is cramped and the search turns it towards
    straight until it is not; without the rule the command is kept."""
    from nao_kick.controllers import kick_search
    from nao_kick.controllers.kick_search import PlanRequest

    controller = _inward_reach_setup()
    side = 1.0 if foot == "left" else -1.0
    command = np.array((math.cos(math.radians(16.0)), -side * math.sin(math.radians(16.0)), 2.0))
    request = PlanRequest(np.array((0.30, side * 0.079)), command, foot=foot)
    plan = controller.search.plan(request, controller.pose)[1]
    assert kick_search.unshifted_reach_margin(plan) >= kick_search.INWARD_REACH_MARGIN or (
        _inward_deg(controller, plan) <= kick_search.REACH_TURN_DEG + 1e-6)
    assert _inward_deg(controller, plan) < 16.0 - kick_search.DIRECTION_STEP_DEG + 1e-6
    monkeypatch.setattr(kick_search, "INWARD_REACH_MARGIN", -1.0)
    kept = controller.search.plan(request, controller.pose)[1]
    assert _inward_deg(controller, kept) == pytest.approx(16.0, abs=1e-6)
    assert kick_search.unshifted_reach_margin(kept) < 0.04  # (the default margin) met at the end of the reach


@pytest.mark.parametrize("reach_turn_deg", [10.0, 12.0])
def test_a_kick_past_the_inward_limit_at_the_end_of_the_reach_walks_down_from_the_limit(reach_turn_deg, monkeypatch):
    """The same ball commanded 23° inwards (past the wide ball's 18° limit, beyond the search's slack, off the
    limit's 2° grid): the kick goes in ``DIRECTION_STEP_DEG`` steps from the limit towards straight and takes the
    first that is not cramped — the step before it is — the same for either foot (a kick at exactly
    ``REACH_TURN_DEG`` is not cramped: at 12° the left foot's angle computes a rounding error above it)."""
    from nao_kick.controllers import kick_search
    from nao_kick.controllers.kick_search import PlanRequest

    monkeypatch.setattr(kick_search, "REACH_TURN_DEG", reach_turn_deg)
    controller = _inward_reach_setup()
    inwards = []
    for side, foot in ((1.0, "left"), (-1.0, "right")):
        command = np.array((math.cos(math.radians(23.0)), -side * math.sin(math.radians(23.0)), 2.0))
        ball = np.array((0.30, side * 0.079))
        plan = controller.search.plan(PlanRequest(ball, command, foot=foot), controller.pose)[1]
        inward = _inward_deg(controller, plan)
        steps = (kick_search.CRAMPED_TURN_DEG - inward) / kick_search.DIRECTION_STEP_DEG
        assert steps == pytest.approx(round(steps), abs=1e-6) and round(steps) >= 1  # on the walk, below the limit
        assert kick_search.unshifted_reach_margin(plan) >= kick_search.INWARD_REACH_MARGIN or (
            inward <= kick_search.REACH_TURN_DEG + 1e-6)
        before = controller.search._plan_for(controller.pose, ball, -side * math.radians(
            inward + kick_search.DIRECTION_STEP_DEG), 2.0, None, foot, 0.0)[1]  # one step further inwards
        assert kick_search.unshifted_reach_margin(before) < kick_search.INWARD_REACH_MARGIN
        inwards.append(inward)
    assert inwards[0] == pytest.approx(inwards[1], abs=1e-6)
    if reach_turn_deg == 12.0:  # its margin is under 4 cm there: kept only because it is not over the turn
        assert inwards[0] == pytest.approx(12.0, abs=1e-6)
