"""The WBOSC machinery: Jacobians, drifts, priority invariants, the support constraint, balance quantities,
servo identification and the interfaces."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from nao_kick.controllers.balance import BALANCE_CONTROLLERS, capture_point
from nao_kick.controllers.tasks import ComTask, FrameTask, MomentumTask, OrientationTask, PostureTask, TaskError
from nao_kick.controllers.wbosc import solve, support_jacobian
from nao_kick.robot import nao_v5 as nao
from nao_kick.robot.dynamics import NaoDynamics
from nao_kick.robot.lola import LOLA_JOINTS


@pytest.fixture(scope="module")
def dyn():
    return NaoDynamics()


def _random_state(dyn, rng):
    home = np.array([nao.HOME_POSE[n] for n in LOLA_JOINTS])
    lola = home + rng.uniform(-0.3, 0.3, len(home))
    rot = pin.rpy.rpyToMatrix(*rng.uniform(-0.2, 0.2, 3))
    q = dyn.configuration(rng.uniform(-0.1, 0.1, 3) + np.array((0, 0, 0.3)), rot, lola)
    v = rng.normal(0, 0.5, dyn.nv)
    for _, v_child, _, v_parent in dyn.coupled:
        v[v_child] = v[v_parent]
    return q, v


def _random_states(dyn, seed, count):
    """``count`` seeded random states (q, v); ``dyn`` is updated to each before it is yielded."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q, v = _random_state(dyn, rng)
        dyn.update(q, v)
        yield q, v


def _tasks(dyn):
    com = ComTask(kp=50.0, kd=10.0)
    com.target = dyn.com + np.array((0.01, -0.02, 0.0))
    kick = FrameTask("kick", "r_sole", dyn)
    pose = dyn.frame_pose(kick.frame_id)
    kick.set_target(pose.translation + np.array((0.05, 0.0, 0.03)), pose.rotation)
    return [com, kick, PostureTask(dyn)]


def test_task_jacobians_match_finite_differences(dyn):
    eps = 1e-6
    for q, v in _random_states(dyn, 3, 5):
        tasks = [FrameTask("f", "r_sole", dyn), FrameTask("c", "CameraTop_frame", dyn), ComTask(),
                 OrientationTask("o", "torso", dyn)]
        for task in tasks:
            J = task.compute_jacobian(dyn).copy()
            numeric = np.zeros_like(J)
            if isinstance(task, (FrameTask, OrientationTask)):
                p0 = dyn.frame_pose(task.frame_id).copy()
            else:
                c0 = dyn.com.copy()
            for i in range(dyn.nv):
                dq = np.zeros(dyn.nv)
                dq[i] = eps
                dyn.update(pin.integrate(dyn.model, q, dq), v)
                if isinstance(task, FrameTask):
                    p1 = dyn.frame_pose(task.frame_id)
                    numeric[:3, i] = (p1.translation - p0.translation) / eps
                    numeric[3:, i] = pin.log3(p1.rotation @ p0.rotation.T) / eps
                elif isinstance(task, OrientationTask):
                    numeric[:, i] = pin.log3(dyn.frame_pose(task.frame_id).rotation @ p0.rotation.T) / eps
                else:
                    numeric[:, i] = (dyn.com - c0) / eps
            dyn.update(q, v)
            np.testing.assert_allclose(J, numeric, atol=2e-5, err_msg=task.name)


def test_drift_terms_match_finite_differences(dyn):
    h = 1e-6
    for q, v in _random_states(dyn, 4, 5):
        fid = dyn.frame_id("r_sole")
        J0, drift = dyn.frame_jacobian(fid).copy(), dyn.frame_drift(fid).copy()
        com_drift, Jc0 = dyn.com_drift.copy(), dyn.Jcom.copy()
        dyn.update(pin.integrate(dyn.model, q, v * h), v)  # along the motion with q̈ = 0 (constant v)
        np.testing.assert_allclose(drift[:3], (dyn.frame_jacobian(fid)[:3] - J0[:3]) @ v / h, atol=1e-4)
        np.testing.assert_allclose(com_drift, (dyn.Jcom - Jc0) @ v / h, atol=1e-4)


def test_momentum_matrix_gives_pinocchio_centroidal_momentum(dyn):
    data = dyn.model.createData()
    for q, v in _random_states(dyn, 5, 10):
        h = pin.computeCentroidalMomentum(dyn.model, data, q, v).vector
        np.testing.assert_allclose(MomentumTask().compute_jacobian(dyn) @ v, h, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("contacts", [("l_sole",), ("l_sole", "r_sole")])
def test_priorities_are_strict_and_the_support_does_not_move(dyn, contacts):
    frames = [dyn.frame_id(c) for c in contacts]
    for _ in _random_states(dyn, 6, 10):
        tasks = _tasks(dyn)
        if len(frames) == 2:
            tasks = [tasks[0], tasks[2]]  # the kick foot is a support here
        for order in (tasks, [tasks[1], tasks[0], *tasks[2:]] if len(tasks) == 3 else tasks):
            sol = solve(dyn, frames, order)
            Js, Js_drift = support_jacobian(dyn, frames)
            assert np.linalg.norm(Js @ sol.qdd + Js_drift) <= 1e-8 * max(1.0, np.linalg.norm(sol.qdd))
            for hi in range(len(order)):
                J = order[hi].compute_jacobian(dyn)
                scale = max(np.linalg.norm(J @ sol.qdd), 1e-9)
                for lo in range(hi + 1, len(order)):
                    leak = np.linalg.norm(J @ sol.P @ sol.task_torques[lo])
                    assert leak <= 1e-8 * scale, f"{order[lo].name} accelerates {order[hi].name}"
            top = order[0]
            J = top.compute_jacobian(dyn)
            np.testing.assert_allclose(J @ sol.qdd + top.compute_drift(dyn), top.desired_acceleration(dyn, J),
                                       rtol=1e-5, atol=1e-6)  # exact up to the 1e-10 relative regularization


def _sole_cop(dyn, frame, force):
    """The CoP (x, y) [m] of a sole's contact wrench (world axes at its origin) in its yaw-turned frame."""
    rotation = dyn.frame_pose(frame).rotation
    yaw = np.arctan2(rotation[1, 0], rotation[0, 0])
    ex, ey = np.array((np.cos(yaw), np.sin(yaw), 0.0)), np.array((-np.sin(yaw), np.cos(yaw), 0.0))
    return np.array((-ey @ force[3:6], ex @ force[3:6])) / force[2]


def test_the_support_cop_is_kept_in_its_box_and_the_dynamics_still_hold(dyn):
    """On one foot the solved CoP may lie anywhere; with a box it lies in the box (at the bound of each axis it
    left), the accelerations still obey A q̈ + b + g = UᵀΓ + J_sᵀ F_s and keep the support still, and a box the
    free CoP lies in changes nothing."""
    frame = dyn.frame_id("l_sole")
    outside = 0
    for _ in _random_states(dyn, 11, 12):
        tasks = _tasks(dyn)
        free = solve(dyn, [frame], tasks)
        cop = _sole_cop(dyn, frame, free.contact_force)
        if free.contact_force[2] <= 0:
            continue
        roomy = solve(dyn, [frame], tasks, cop_box=(cop - 0.01, cop + 0.01))
        np.testing.assert_array_equal(roomy.torque, free.torque)
        box = (np.array((0.0, -0.01)), np.array((0.06, 0.02)))
        left = (cop < box[0]) | (cop > box[1])
        outside += bool(left.any())
        sol = solve(dyn, [frame], tasks, cop_box=box)
        bounded = _sole_cop(dyn, frame, sol.contact_force)
        assert np.all(bounded >= box[0] - 1e-9) and np.all(bounded <= box[1] + 1e-9)
        np.testing.assert_allclose(bounded[left], np.clip(cop, *box)[left], atol=1e-9)
        Js, Js_drift = support_jacobian(dyn, [frame])
        residual = dyn.M @ sol.qdd + dyn.nle - dyn.U.T @ sol.torque - Js.T @ sol.contact_force
        assert np.linalg.norm(residual) <= 1e-7 * max(1.0, np.linalg.norm(dyn.nle))
        assert np.linalg.norm(Js @ sol.qdd + Js_drift) <= 1e-8 * max(1.0, np.linalg.norm(sol.qdd))
        # the tasks are solved again under the bound: the top one (the CoM: the contact force, not its moment) is
        # still met exactly, and a lower task's torque still never accelerates a higher one
        top = tasks[0]
        J = top.compute_jacobian(dyn)
        np.testing.assert_allclose(J @ sol.qdd + top.compute_drift(dyn), top.desired_acceleration(dyn, J),
                                   rtol=1e-5, atol=1e-6)
        for hi in range(len(tasks)):
            J = tasks[hi].compute_jacobian(dyn)
            scale = max(np.linalg.norm(J @ sol.qdd), 1e-9)
            for lo in range(hi + 1, len(tasks)):
                assert np.linalg.norm(J @ sol.P @ sol.task_torques[lo]) <= 1e-8 * scale
    assert outside >= 6  # the box was a constraint, not a formality


def test_static_wbosc_torque_is_gravity_compensation(dyn):
    """Hanging from the torso with no task motion, the torques are the joint gravity torques."""
    q, _ = _random_state(dyn, np.random.default_rng(7))
    v = np.zeros(dyn.nv)
    dyn.update(q, v)
    posture = PostureTask(dyn, kp=0.0, kd=0.0)
    sol = solve(dyn, [dyn.frame_id("torso")], [posture])
    gravity = pin.computeGeneralizedGravity(dyn.model, dyn.model.createData(), q)
    expected = gravity[dyn.lola_v].copy()
    for _, v_child, _, v_parent in dyn.coupled:  # one motor drives both hip yaw-pitch joints
        expected[list(dyn.lola_v).index(v_parent)] += gravity[v_child]
    np.testing.assert_allclose(sol.torque, expected, atol=1e-6)


def test_capture_point_of_a_robot_standing_still_is_the_com_projection(dyn):
    q = dyn.configuration(np.array((0.0, 0.0, 0.31)), np.eye(3), np.array([nao.HOME_POSE[n] for n in LOLA_JOINTS]))
    dyn.update(q, np.zeros(dyn.nv))
    np.testing.assert_allclose(capture_point(dyn.com, dyn.com_velocity), dyn.com[:2], atol=1e-12)
    moving = capture_point(dyn.com, np.array((0.1, 0.0, 0.0)))
    assert moving[0] > dyn.com[0]


@pytest.mark.parametrize("kind", ["cp", "cmm"])
@pytest.mark.parametrize(("axes", "swinging", "damped"), [
    ((0, 1, 2), False, (0, 1, 2)), ((0, 1, 2), True, (0, 2)), ((0, 2), False, (0, 2)), ((), True, ()),
])
def test_balance_damps_exactly_the_chosen_angular_momentum_axes(dyn, kind, axes, swinging, damped):
    """Both balance controllers: linear momentum rows always, −k·h_G on the chosen angular axes, pitch
    released while the leg swings."""
    q, v = _random_state(dyn, np.random.default_rng(3))
    dyn.update(q, v)
    balance = BALANCE_CONTROLLERS[kind](k_angular=2.0, angular_axes=axes, swing_free_axes=(1,))
    polygon = (dyn.com[:2] - 0.05, dyn.com[:2] + 0.05)
    task = balance.update(dyn, dyn.com[:2], float(dyn.com[2]), polygon, swinging)
    rows = [0, 1, 2, *(3 + a for a in damped)]
    np.testing.assert_array_equal(task.compute_jacobian(dyn), dyn.Ag[rows])
    np.testing.assert_allclose(task.acceleration_ref[3:], -2.0 * dyn.hg[[3 + a for a in damped]])
    with pytest.raises(ValueError, match="angular_axes"):
        BALANCE_CONTROLLERS[kind](angular_axes=(3,))


def test_task_gains_are_validated(dyn):
    with pytest.raises(TaskError, match="gains must be ≥ 0"):
        ComTask(kp=-1.0)


def test_integration_interface_tracks_a_sinusoid_without_growing():
    """The seed report's Fig. 3 experiment (shortened): the integration interface holds the amplitude and
    tracks better than the black box, whose error the seed report also saw accumulate."""
    from nao_kick.bench.interface_tracking import track

    integration, blackbox = track("integration", duration_s=12.0), track("blackbox", duration_s=12.0)
    for joint, row in integration.items():
        assert 0.9 <= row["amplitude_growth"] <= 1.1, (joint, row)
        assert row["rms_error_rad"] < 0.1, (joint, row)
        assert row["rms_error_rad"] < blackbox[joint]["rms_error_rad"]


@pytest.mark.slow
def test_interface_experiment_full_length():
    """The seed report's Fig. 3 experiment at full length (20 s): the integration interface's amplitude does not
    grow. Slow (≈ 10 s); run with ``make test-slow``."""
    from nao_kick.bench.interface_tracking import run

    results = run(duration_s=20.0)["results"]
    for row in results["integration"].values():
        assert 0.9 <= row["amplitude_growth"] <= 1.1
        assert row["rms_error_rad"] < 0.1


@pytest.mark.slow
def test_push_on_one_foot_balance_on_survives_where_balance_off_falls():
    """The seed report's balance experiment at 8 m/s (44 g ball, impulse ≤ 0.7 N·s), 10 seeds each."""
    from nao_kick.bench.push import trial

    on = [trial(8.0, True, seed) for seed in range(10)]
    off = [trial(8.0, False, seed) for seed in range(10)]
    assert sum(on) >= 9 and sum(off) <= 1, (on, off)


def test_the_black_box_feeds_forward_the_measured_speed_blended_with_the_integrated_one():
    from nao_kick.controllers.interfaces import BlackBoxInterface, ServoGains

    rng = np.random.default_rng(3)
    n = 25
    gains = ServoGains(list(rng.uniform(20, 120, n)), list(rng.uniform(0.1, 3.0, n)))
    K, D = np.array(gains.K), np.array(gains.D)
    q, tau = rng.normal(0, 0.3, n), rng.normal(0, 2.0, n)
    qd1, qd2, qdd1, qdd2 = (rng.normal(0, 1.0, n) for _ in range(4))
    dt = 0.012
    measured = BlackBoxInterface(gains)  # by default the speed as measured: q + (τ + D·q̇)/K, exactly
    for qd, qdd in ((qd1, np.full(n, np.nan)), (qd2, qdd2)):  # (nothing integrated leaks in, not even a NaN)
        np.testing.assert_array_equal(measured.targets(q, qd, tau, qdd, dt), q + (tau + D * qd) / K)
    a = 0.35
    blended = BlackBoxInterface(gains, drift_correction=a)
    np.testing.assert_allclose(blended.targets(q, qd1, tau, qdd1, dt), q + (tau + D * qd1) / K, rtol=1e-12)
    expected = a * qd2 + (1 - a) * (qd1 + qdd1 * dt)  # the first cycle's speed integrated over dt
    np.testing.assert_allclose(blended.targets(q, qd2, tau, qdd2, dt), q + (tau + D * expected) / K, rtol=1e-12)
    qd3 = rng.normal(0, 1.0, n)
    expected = a * qd3 + (1 - a) * (expected + qdd2 * dt)  # the blended speed integrated, not the measured one
    np.testing.assert_allclose(blended.targets(q, qd3, tau, qdd1, dt), q + (tau + D * expected) / K, rtol=1e-12)
    blended.reset()  # a new episode forgets the integrated speed
    np.testing.assert_allclose(blended.targets(q, qd2, tau, qdd2, dt), q + (tau + D * qd2) / K, rtol=1e-12)
    for bad in (0.0, 1.5):
        with pytest.raises(ValueError, match="drift_correction"):
            BlackBoxInterface(gains, drift_correction=bad)


def test_the_kick_controller_takes_the_measured_speed_share_of_its_timing_unless_told():
    from nao_kick.controllers.wbosc_kick import (
        BLACKBOX_MEASURED_SPEED_SHARE,
        WboscConfig,
        WboscKickController,
        base_fingerprint,
    )
    from nao_kick.env.kick_env import NaoKickEnv
    from nao_kick.robot.timing import TIMING_PRESETS, Timing

    assert BLACKBOX_MEASURED_SPEED_SHARE["v5"][0] == 1.0 and 0.0 < BLACKBOX_MEASURED_SPEED_SHARE["v6"][0] < 1.0
    v6 = TIMING_PRESETS["v6"]
    for timing, share in (("v5", 1.0), ("v6", BLACKBOX_MEASURED_SPEED_SHARE["v6"][0]),
                          (Timing("v7", v6.physics_dt, v6.control_dt, 1, 1), 1.0)):
        spec = NaoKickEnv(timing=timing, ball_obs="oracle", randomize=False, noise="none").robot_spec
        for options, expected in (({}, share), ({"drift_correction": 0.6}, 0.6)):  # an option given wins
            controller = WboscKickController(spec, WboscConfig(interface_options=options, backend="python"))
            assert controller.interface.alpha == expected
            assert controller._cycle_settings()["drift_correction"] == expected  # what the compiled cycle gets
            fingerprint = base_fingerprint(controller.config, spec.timing)  # what cards and bundles record
            assert fingerprint["interface"]["drift_correction"] == controller.interface.alpha


def test_the_base_fingerprint_records_what_the_controller_computes_from(tmp_path):
    import hashlib
    import json

    from nao_kick.controllers.kick_calibration import default_calibration_path
    from nao_kick.controllers.wbosc_kick import (
        BLACKBOX_MEASURED_SPEED_SHARE,
        WboscConfig,
        base_fingerprint,
        fingerprint_differences,
        interface_arguments,
    )

    v5, v6 = base_fingerprint(WboscConfig(), "v5"), base_fingerprint(WboscConfig(), "v6")
    assert json.loads(json.dumps(v6)) == v6  # JSON-valued: a card or contract holds it as it is
    assert fingerprint_differences(v5, base_fingerprint(WboscConfig(), "v5")) == []
    sha = [hashlib.sha256(default_calibration_path("cmm", "v6").read_bytes()).hexdigest()] * 2  # one for both delays
    assert v6["kick_calibration_sha256"] == sha != v5["kick_calibration_sha256"]  # each timing's own calibration
    (v5_share, v5_late), (v6_share, v6_late) = BLACKBOX_MEASURED_SPEED_SHARE["v5"], BLACKBOX_MEASURED_SPEED_SHARE["v6"]
    assert fingerprint_differences(v5, v6) == [
        f"interface.drift_correction: {v5_share!r} → {v6_share!r}",
        f"interface_with_extra_delay: {[{'drift_correction': v5_late}]!r} → {[{'drift_correction': v6_late}]!r}",
        f"kick_calibration_sha256: {v5['kick_calibration_sha256']!r} → {sha!r}", "timing: 'v5' → 'v6'"]
    changed = tmp_path / "calibration.json"  # one byte of the calibration changed
    changed.write_bytes(default_calibration_path("cmm").read_bytes() + b"\n")
    lines = fingerprint_differences(v5, base_fingerprint(WboscConfig(calibration_path=str(changed)), "v5"))
    assert [line.split(":")[0] for line in lines] == ["kick_calibration_sha256"]  # its content, not where it lies
    same, elsewhere = tmp_path / "same.json", tmp_path / "elsewhere.json"
    for path in (same, elsewhere):
        path.write_bytes(default_calibration_path("cmm").read_bytes())
    custom = base_fingerprint(WboscConfig(calibration_path=str(same)), "v5")
    assert custom == base_fingerprint(WboscConfig(calibration_path=str(elsewhere)), "v5")
    assert custom["kick_calibration_sha256"] == [v5["kick_calibration_sha256"][0]] * 2  # one file for every delay
    numpy = base_fingerprint(WboscConfig(interface_options={"drift_correction": np.float32(0.5)}), "v5")
    assert numpy["interface"]["drift_correction"] == 0.5 and isinstance(numpy["interface"]["drift_correction"], float)
    with pytest.raises(TypeError, match="cannot hold"):  # not its str: a value JSON cannot hold is an error
        base_fingerprint(WboscConfig(interface_options={"drift_correction": tmp_path}), "v5")
    assert base_fingerprint(WboscConfig(strike_speed=1.0, aim_correction=False), "v5")[
        "kick_calibration_sha256"] is None  # a config that loads no calibration
    integration = interface_arguments(WboscConfig(interface="integration", interface_options={"pure": True}), "v6")
    assert integration == {"drift_correction": 0.5, "lookahead_cycles": 1.0, "pure": True}  # its defaults, resolved
    with pytest.raises(ValueError, match=r"\['gain'\] are not arguments of the blackbox interface"):
        interface_arguments(WboscConfig(interface_options={"gain": 2.0}), "v5")
