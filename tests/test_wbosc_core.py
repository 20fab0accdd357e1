"""The compiled WBOSC core against the Python reference it mirrors: dynamics terms, the prioritized solve, the
state estimator, and whole controller steps."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from conftest import required

from nao_kick.controllers import compiled, wbosc
from nao_kick.controllers.tasks import ComTask, FrameTask, MomentumTask, OrientationTask, PostureTask, Task
from nao_kick.controllers.wbosc import solve
from nao_kick.controllers.wbosc_kick import WboscConfig, WboscKickController, sole_cop_box
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.randomization import DomainRandomization
from nao_kick.env.scenario import KickTask
from nao_kick.robot import nao_v5 as nao
from nao_kick.robot.dynamics import NaoDynamics
from nao_kick.robot.estimation import StateEstimator
from nao_kick.robot.lola import LOLA_JOINTS

needs_core = pytest.mark.skipif(not compiled.available() and not required("COMPILED"),
                                reason=f"compiled core not built: {compiled.IMPORT_ERROR}")


def test_the_compiled_core_is_built_where_it_is_required():
    """CI (``NAO_KICK_REQUIRE_COMPILED=1`` where a compiler exists) fails here, not in silence, if it did not build."""
    if not required("COMPILED"):
        pytest.skip("NAO_KICK_REQUIRE_COMPILED is not set")
    assert compiled.available(), f"the compiled WBOSC core did not build: {compiled.IMPORT_ERROR}"


@pytest.fixture(scope="module")
def dyn():
    return NaoDynamics()


@pytest.fixture(scope="module")
def core(dyn):
    return compiled.make_core(dyn, 0.01) if compiled.available() else None


def _states(dyn, seed, count, spread):
    """Seeded states around the standing pose (joints ± ``spread`` rad); ``dyn`` updated to each."""
    rng = np.random.default_rng(seed)
    home = np.array([nao.HOME_POSE[n] for n in LOLA_JOINTS])
    for _ in range(count):
        rot = pin.rpy.rpyToMatrix(*rng.uniform(-0.1, 0.1, 3))
        q = dyn.configuration(np.array((0.0, 0.0, 0.3)), rot, home + rng.uniform(-spread, spread, len(home)))
        v = rng.normal(0, 0.3, dyn.nv)
        for _, v_child, _, v_parent in dyn.coupled:
            v[v_child] = v[v_parent]
        dyn.update(q, v)
        yield q, v


def _tasks(dyn, rng, single):
    balance = MomentumTask("balance", kd=1.0, rows=(0, 1, 2, 3, 5))
    balance.acceleration_ref = rng.normal(0, 5, 5)
    com = ComTask(axes=(0, 1), kp=50.0, kd=10.0)
    com.target = dyn.com[:2] + rng.uniform(-0.01, 0.01, 2)
    torso = OrientationTask("torso", "torso", dyn, 20.0, 6.0)
    torso.target = pin.rpy.rpyToMatrix(0.0, 0.0, rng.uniform(-0.1, 0.1))
    posture = PostureTask(dyn)
    posture.target = posture.target + rng.uniform(-0.1, 0.1, posture.dim)
    if not single:  # the CoM instead of the momentum (the two would repeat each other's linear rows)
        return [com, torso, posture]
    kick = FrameTask("kick", "r_sole", dyn)
    pose = dyn.frame_pose(kick.frame_id)
    kick.set_target(pose.translation + rng.uniform(-0.03, 0.03, 3), pose.rotation @ pin.rpy.rpyToMatrix(0, 0, 0.1),
                    rng.normal(0, 0.2, 6), rng.normal(0, 1.0, 6))
    return [balance, kick, torso, posture]


@needs_core
def test_core_dynamics_terms_equal_pinocchio_in_python(dyn, core):
    frames = [dyn.frame_id(n) for n in ("l_sole", "r_sole", "torso", "CameraBottom_frame")]
    for q, v in _states(dyn, 0, 5, 0.3):
        core.update(q, v)
        np.testing.assert_allclose(core.M_inv, dyn.M_inv, rtol=1e-9, atol=1e-9 * np.abs(dyn.M_inv).max())
        np.testing.assert_allclose(core.nle, dyn.nle, atol=1e-10)
        np.testing.assert_allclose(core.com, dyn.com, atol=1e-12)
        np.testing.assert_allclose(core.com_velocity, dyn.com_velocity, atol=1e-12)
        np.testing.assert_allclose(core.hg, dyn.hg, atol=1e-12)
        np.testing.assert_allclose(core.hg_drift, dyn.hg_drift, atol=1e-10)
        for f in frames:
            np.testing.assert_allclose(core.frame_jacobian(f), dyn.frame_jacobian(f), atol=1e-12)
            np.testing.assert_allclose(core.frame_drift(f), dyn.frame_drift(f), atol=1e-10)
            np.testing.assert_allclose(core.frame_pose(f).translation, dyn.frame_pose(f).translation, atol=1e-12)
            np.testing.assert_allclose(core.frame_pose(f).rotation, dyn.frame_pose(f).rotation, atol=1e-12)


@needs_core
@pytest.mark.parametrize("single", [True, False], ids=["single-support", "double-support"])
def test_core_solve_equals_the_python_solve(dyn, core, single):
    """Free, and with the single support's CoP bounded (a box it leaves: an equality above the tasks, whose
    solve amplifies rounding more, hence the looser tolerance)."""
    rng = np.random.default_rng(1)
    contacts = [dyn.frame_id("l_sole")] + ([] if single else [dyn.frame_id("r_sole")])
    for q, v in _states(dyn, 2, 6, 0.05):
        tasks = _tasks(dyn, rng, single)
        for box, rtol in ((None, 1e-7), ((np.array((0.0, -0.01)), np.array((0.06, 0.02))), 2e-6)):
            reference = solve(dyn, contacts, tasks, cop_box=box)
            core.update(q, v)
            torque, qdd = compiled.solve(core, contacts, tasks, cop_box=box)
            scale = np.abs(reference.torque).max()
            np.testing.assert_allclose(torque, reference.torque, atol=rtol * scale)
            np.testing.assert_allclose(qdd, reference.qdd, atol=rtol * np.abs(reference.qdd).max())
            np.testing.assert_allclose(core.contact_force, reference.contact_force,
                                       atol=rtol * np.abs(reference.contact_force).max())
            np.testing.assert_allclose(core.P, reference.P, atol=1e-9 * np.abs(reference.P).max())
            assert len(core.task_torques) == len(tasks)


def _spd(rng, eigenvalues):
    """A symmetric matrix of these eigenvalues in a random orthonormal basis."""
    q, _ = np.linalg.qr(rng.normal(size=(len(eigenvalues), len(eigenvalues))))
    return (q * eigenvalues) @ q.T


@needs_core
def test_core_psd_lstsq_is_the_python_pseudo_inverse_solution():
    """The posture's solve (the last task's projected inertia: PSD, rank-deficient, seven orders of magnitude between
    its largest and smallest kept eigenvalue, the dropped ones rounding) against ``wbosc._psd_pinv``; the rank must
    come from the Schur complement, not from the original diagonal: two equal, largest rows make the second pivot of
    an unrevealing order (Eigen's LDLT's) zero and cut the rank at 1. The cut-off is pinned by dropped eigenvalues
    1e-13…1e-12 of the largest: kept, they would dominate the solution (the truncated factorization is then off by
    their ratio to the smallest kept, 1e-5, where the eigen-decomposition drops them exactly). A non-finite matrix
    gives NaN; sizes are checked."""
    rng = np.random.default_rng(3)
    kept = np.concatenate(([1e9, 1e2], 10.0 ** rng.uniform(2, 9, 12)))
    b = rng.normal(size=(25, 14)) * 10.0 ** rng.uniform(2.5, 3.5, 14)  # its kept eigenvalues ≥ 1e5: a clear gap
    b[1] = b[0] = 1e4 * rng.normal(size=14)
    cases = [(_spd(rng, np.concatenate((kept, 10.0 ** rng.uniform(-10, -7, 11)))), 1e-8),
             (_spd(rng, np.concatenate((kept, 10.0 ** rng.uniform(-4, -3, 11)))), 1e-4),
             (b @ b.T, 1e-8), (np.zeros((25, 25)), 0.0)]
    for m, tolerance in cases:
        for rhs in rng.normal(size=(3, 25)):
            reference = wbosc._psd_pinv(m) @ rhs
            x = compiled._wbosc_core.psd_lstsq(m, rhs)
            np.testing.assert_allclose(x, reference, rtol=0.0, atol=tolerance * np.abs(reference).max())
    broken = np.eye(3)
    broken[1, 1] = np.nan
    assert np.isnan(compiled._wbosc_core.psd_lstsq(broken, np.ones(3))).all()
    with pytest.raises(ValueError, match="square"):
        compiled._wbosc_core.psd_lstsq(np.eye(3), np.ones(2))


@needs_core
def test_core_metric_applies_the_inverse_of_definite_and_indefinite_matrices():
    """W = m⁻¹ as the solve applies it (x W xᵀ, W xᵀ u): through the Cholesky factor where m is positive definite, a
    pivoted LDLᵀ with signs where rounding leaves it indefinite; an exactly singular m gives non-finite products (a
    breakdown the caller reports); sizes are checked."""
    rng = np.random.default_rng(4)
    definite = _spd(rng, 10.0 ** rng.uniform(-1, 4, 25))
    indefinite = _spd(rng, rng.choice((-1.0, 1.0), 25) * 10.0 ** rng.uniform(-1, 3, 25))
    for m in (definite, indefinite):
        inverse = np.linalg.inv(m)
        for d in (6, 25):
            x, u = rng.normal(size=(d, 25)), rng.normal(size=d)
            inner, lift = compiled._wbosc_core.metric_products(m, x, u)
            expected_inner, expected_lift = x @ inverse @ x.T, inverse @ x.T @ u
            np.testing.assert_allclose(inner, expected_inner, rtol=0.0, atol=1e-9 * np.abs(expected_inner).max())
            np.testing.assert_allclose(lift, expected_lift, rtol=0.0, atol=1e-9 * np.abs(expected_lift).max())
    singular = np.diag(np.r_[np.ones(24), 0.0])
    inner, lift = compiled._wbosc_core.metric_products(singular, np.eye(25)[-2:], np.ones(2))
    assert not (np.isfinite(inner).all() and np.isfinite(lift).all())
    with pytest.raises(ValueError, match="d × n"):
        compiled._wbosc_core.metric_products(np.eye(3), np.ones((2, 4)), np.ones(2))


@needs_core
def test_core_solve_rejects_malformed_tasks(dyn, core):
    core.update(*next(_states(dyn, 3, 1, 0.05)))
    posture = PostureTask(dyn)
    posture.target = posture.target[:10]
    with pytest.raises(ValueError, match="posture target"):
        compiled.solve(core, [dyn.frame_id("l_sole")], [posture])
    com = ComTask(axes=(0, 1))
    com.velocity_ref = np.zeros(3)
    with pytest.raises(ValueError, match="references have the wrong size"):
        compiled.solve(core, [dyn.frame_id("l_sole")], [com, PostureTask(dyn)])

    class Custom(Task):  # a task the core does not implement
        def compute_error(self, dyn):
            return np.zeros(1)

        compute_jacobian = compute_drift = compute_error

    with pytest.raises(TypeError, match="no task of type Custom"):
        compiled.task_spec(Custom("custom", 1, 1.0, 1.0))


@needs_core
def test_core_estimator_follows_the_python_estimator_through_a_support_change(dyn, core):
    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="nominal", max_episode_s=1.0)
    slices = {k: slice(*v) for k, v in env.observation_structure.items()}
    obs, _ = env.reset(seed=4)
    reference, mirror = StateEstimator(NaoDynamics(), env.dt), compiled.CompiledEstimator(core)
    for estimator in (reference, mirror):
        estimator.reset(*(obs[slices[n]].astype(float) for n in ("joint_position", "torso_angles", "fsr")))
    rng = np.random.default_rng(5)
    supports = set()
    for k in range(60):
        obs, *_ = env.step(rng.uniform(-0.05, 0.05, env.action_space.shape).astype(np.float32))
        readings = [obs[slices[n]].astype(float) for n in ("joint_position", "gyroscope", "torso_angles", "fsr")]
        if 20 <= k < 40:  # the FSRs say: the right foot carries, the left one is up (a touch-down follows)
            readings[3] = np.concatenate((np.zeros(4), np.full(4, 1.3)))
        q_ref, v_ref = reference.update(*readings)
        q, v = mirror.update(*readings)
        np.testing.assert_allclose(q, q_ref, atol=1e-12)
        np.testing.assert_allclose(v, v_ref, atol=1e-9)
        assert mirror.down == reference.down and mirror.support == reference.support
        supports.add(reference.support)
        for foot in (0, 1):
            np.testing.assert_allclose(mirror.ground_pose(foot).homogeneous, reference.ground_pose(foot).homogeneous,
                                       atol=1e-12)
    assert supports == {0, 1}
    env.close()


# (timing, stiffness actions, ball observation, config): every branch of the compiled cycle
CYCLE_VARIANTS = {"cmm-blackbox": ("v5", False, "oracle", {}),
                  "blackbox-v6-blended-speed": ("v6", False, "oracle", {}),  # BLACKBOX_MEASURED_SPEED_SHARE["v6"] < 1
                  "cp-integration-v6-stiffness": ("v6", True, "oracle", {"balance": "cp", "interface": "integration"}),
                  "foot-above-balance": ("v5", False, "oracle", {"balance_first": False, "position_joints": ()}),
                  "torso-below-kick-without-balance": ("v5", False, "oracle", {"torso_below_kick": True,
                                                                               "balance_enabled": False}),
                  "no-torso-task": ("v5", False, "oracle", {"torso_gains": None}),
                  "support-cop-bounded": ("v5", False, "oracle", {"support_cop_margin": 0.0}),
                  "vision-model-support-steps": ("v5", False, "vision_model",
                                                 {"support_steps": ((0.02, 0.0), (-0.03, 0.0))}),
                  "far-ball": ("v5", False, "oracle", {}),
                  "one-cycle-more-latency": ("v5", False, "oracle", {})}
VARIANT_BALLS = {"far-ball": (0.305, -0.06)}  # [m] robot frame (the others: NEAR_BALL); far: the strike's CoM shift
# a robot of one cycle more command delay: the latency probe finds it, the measured speed share and the calibration
# change a few cycles in (the others: v1's randomization draws the delay)
VARIANT_DELAYS = {"one-cycle-more-latency": 1}
NEAR_BALL = (0.25, -0.06)


FALLING_TILT_DEG = 25.0  # [deg] torso roll or pitch


@needs_core
@pytest.mark.parametrize("variant", list(CYCLE_VARIANTS))
def test_compiled_and_python_controllers_command_the_same_kick_through_contact_to_the_end(variant):
    """Both backends read the same observations for a whole episode (randomized robot, nominal noise: the plan
    waits for touchdowns, the feet's contacts change) — the weight shift, the swing, the ball's contact, the
    put-down and the standing after — and command the same actions. Compared while the robot stands (sensed tilt
    under ``FALLING_TILT_DEG``): the robot without balance falls during the kick (without the torso task it may
    lean back and fall after the contact), and its solve then turns rounding into actions between the joint
    limits."""
    timing, stiffness, ball_obs, settings = CYCLE_VARIANTS[variant]
    extra = VARIANT_DELAYS.get(variant)
    robots = True if extra is None else dataclasses.replace(DomainRandomization(), extra_command_delay=(extra, extra))
    env = NaoKickEnv(ball_obs=ball_obs, randomize=robots, timing=timing, noise="nominal", control_stiffness=stiffness,
                     max_episode_s=4.5)
    python, mirror = (WboscKickController(env.robot_spec, WboscConfig(backend=b, **settings))
                      for b in ("python", "compiled"))
    assert python.backend == "python" and mirror.backend == "compiled" and mirror.cycle is not None
    ball = np.array(VARIANT_BALLS.get(variant, NEAR_BALL))
    obs, _ = env.reset(seed=6, options={"task": KickTask("right", ball, 0.1, 2.0)})
    python.reset(obs)
    mirror.reset(obs)
    worst, steps = 0.0, 0
    angles = env.robot_spec.observation_layout["torso_angles"]
    while True:
        standing = np.degrees(np.abs(obs[angles[0]:angles[1]])).max() < FALLING_TILT_DEG
        reference, action = python.act(obs), mirror.act(obs)
        assert action.dtype == np.float32 and action.shape == reference.shape
        if standing:
            worst = max(worst, float(np.abs(action - reference).max()))
        else:
            # only the robot without balance, or without the torso task (it leans back after the contact), falls
            assert not (python.config.balance_enabled and python.config.torso_gains is not None)
        assert mirror.plan_delay == pytest.approx(python.plan_delay, abs=1e-12)
        obs, _, terminated, truncated, info = env.step(reference)
        steps += 1
        if terminated or truncated:
            break
    assert worst < 1e-5
    if python.config.balance_enabled:  # (without balance the robot falls during the kick)
        assert info["ball_contacts"] >= 1  # through contact
    if python.config.balance_enabled and python.config.torso_gains is not None:  # past the plan (without the
        assert steps * env.dt > python.plan.t_done  # torso task the robot may lean back and fall after the contact)
    assert mirror.failures == python.failures == 0
    assert mirror.extra_delay == python.extra_delay == (extra if extra is not None else python.extra_delay)
    if python.step is None:  # (a support step moves the ball's offset)
        assert (python.plan.strike_com_shift > 0.0) == (variant in VARIANT_BALLS)
    env.close()


# kicks whose plans cover a support step, a turned kick and the strike's CoM shift of a far ball (ball position [m],
# direction [rad], distance [m])
REFERENCE_KICKS = {"straight": ((0.27, -0.055), 0.0, 1.5), "turned": ((0.25, 0.02), -0.35, 1.0),
                   "turned-after-a-support-step": ((0.27, 0.05), 0.35, 1.0), "far-ball": ((0.305, -0.055), 0.0, 1.0)}


@needs_core
@pytest.mark.parametrize("kick", list(REFERENCE_KICKS))
def test_compiled_cycle_references_equal_the_python_references(kick):
    ball, direction, distance = REFERENCE_KICKS[kick]
    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none", max_episode_s=1.0)
    ctrl = WboscKickController(env.robot_spec, WboscConfig(backend="compiled", support_steps=((0.02, 0.0),)))
    obs, _info = env.reset(seed=0, options={"task": KickTask("right", np.array(ball), direction, distance)})
    ctrl.reset(obs)
    assert (ctrl.step is not None) == kick.endswith("support-step")
    assert (abs(ctrl.plan.direction) > 0.2) == kick.startswith("turned")
    assert (ctrl.plan.strike_com_shift == pytest.approx(ctrl.config.strike_com_shift)) == (kick == "far-ball")
    sides = ("left", "right")
    phases = set()
    pitched = False
    for t in np.arange(0.0, ctrl.plan.t_done + 0.3, 0.002):
        python, mirror = ctrl.references(float(t)), ctrl.cycle.references(float(t))
        phases.add((python.single, python.swinging, python.stance, python.foot))
        assert (sides[mirror.stance], mirror.single, mirror.swinging) == (python.stance, python.single, python.swinging)
        np.testing.assert_allclose(mirror.com_xy, python.com_xy, atol=1e-12)
        assert mirror.crouch == pytest.approx(python.crouch, abs=1e-12)
        for k, side in enumerate(sides):
            np.testing.assert_allclose(mirror.feet[k], python.feet[side], atol=1e-15)
        if python.single:
            assert sides[mirror.foot] == python.foot
            for got, want in ((mirror.p, python.p), (mirror.v, python.v), (mirror.a, python.a)):
                np.testing.assert_allclose(got, want, atol=1e-9)
            assert (mirror.yaw, mirror.yaw_rate) == pytest.approx((python.yaw, python.yaw_rate), abs=1e-12)
        assert (mirror.pitch, mirror.pitch_rate, mirror.pitch_acceleration) == pytest.approx(
            (python.pitch, python.pitch_rate, python.pitch_acceleration), abs=1e-9)
        pitched |= abs(python.pitch) > 0.1
        assert mirror.torso_pitch == pytest.approx(python.torso_pitch, abs=1e-12)
    assert pitched  # the kick sole's pitch reference was compared where it is not 0
    # every stage was compared: double support, the kick foot lifted, swinging, and the stepping foot if any
    assert {(False, False), (True, False), (True, True)} <= {p[:2] for p in phases}
    if ctrl.step is not None:
        assert {(True, False, ctrl.plan.foot, ctrl.step.foot), (True, False, ctrl.step.foot, ctrl.plan.foot)} <= phases
    env.close()


@needs_core
def test_compiled_cycle_rejects_bad_settings_and_needs_a_plan(dyn, core):
    with pytest.raises(AttributeError, match="no setting 'kick_gain'"):
        compiled.make_kick_cycle(core, kick_gain=1.0)
    with pytest.raises(ValueError, match="need 25 values"):
        compiled.make_kick_cycle(core, posture_target=np.zeros(3))
    home = np.array([nao.HOME_POSE[n] for n in LOLA_JOINTS])
    settings = dict(posture_target=home, K=np.ones(25), D=np.zeros(25), home=home, lower=home - 1, upper=home + 1)
    for boxes in ([np.zeros(4)], [np.zeros(4), np.zeros(3)]):  # one per sole, four bounds each
        with pytest.raises(ValueError, match="cop_boxes"):
            compiled.make_kick_cycle(core, cop_boxes=boxes, **settings)
    cycle = compiled.make_kick_cycle(core, posture_target=home, K=np.ones(25), D=np.zeros(25), home=home,
                                     lower=home - 1, upper=home + 1)
    with pytest.raises(RuntimeError, match="no plan"):
        cycle.references(0.0)
    with pytest.raises(RuntimeError, match="no cycle solved"):
        cycle.replay()


def test_a_missing_core_is_reported_with_the_way_out(dyn, monkeypatch):
    monkeypatch.setattr(compiled, "_wbosc_core", None)
    monkeypatch.setattr(compiled, "IMPORT_ERROR", ImportError("no module"))
    assert not compiled.available()
    with pytest.raises(RuntimeError, match="backend='python'"):
        compiled.make_core(dyn, 0.01)
    with pytest.raises(ValueError, match="backend must be"):
        WboscConfig(backend="fortran")


@needs_core
def test_compiled_cycle_replay_repeats_the_last_solve_at_its_state():
    """(A CoP box 3 cm inside the sole's edges binds in that cycle: the replay must bound it too.)"""
    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="nominal", max_episode_s=1.5)
    ctrl = WboscKickController(env.robot_spec, WboscConfig(backend="compiled", support_cop_margin=0.03))
    obs, _info = env.reset(seed=2, options={"task": KickTask("right", np.array((0.27, -0.055)), 0.0, 1.5)})
    ctrl.reset(obs)
    for _ in range(round(1.0 / env.dt)):  # into single support
        obs, *_ = env.step(ctrl.act(obs))
    assert ctrl.plan.single_support(float(obs[env.observation_structure["time"][0]]) - env.dt)
    torques = [tau.copy() for tau in ctrl.core.task_torques]
    q, v = ctrl.cycle.last_state
    ctrl.core.update(q + 0.01 * (q != 0), v + 0.1)  # somewhere else, so the replay has to restore the state
    ctrl.cycle.replay()
    np.testing.assert_array_equal(ctrl.core.q, q)
    assert len(ctrl.core.task_torques) == len(torques) == 4  # balance, torso, kick foot, posture
    for got, want in zip(ctrl.core.task_torques, torques, strict=True):
        np.testing.assert_array_equal(got, want)
    stance = "left" if ctrl.plan.foot == "right" else "right"  # the replayed solve's CoP sits on its box's edge
    support = ctrl.soles[stance]
    rotation = ctrl.core.frame_pose(support).rotation
    yaw = np.arctan2(rotation[1, 0], rotation[0, 0])
    force = ctrl.core.contact_force
    cop = np.array((np.sin(yaw) * force[3] - np.cos(yaw) * force[4], np.cos(yaw) * force[3] + np.sin(yaw) * force[4]))
    lo, hi = sole_cop_box(1.0 if stance == "left" else -1.0, 0.03)
    cop /= force[2]
    assert np.all(cop >= lo - 1e-9) and np.all(cop <= hi + 1e-9)
    assert np.isclose(np.minimum(np.abs(cop - lo), np.abs(cop - hi)), 0.0, atol=1e-9).any()
    env.close()


@pytest.mark.slow
@needs_core
def test_the_robot_build_for_silvermont_commands_what_the_default_build_commands(tmp_path):
    """``NAO_KICK_TARGET_CPU=silvermont`` (the NAO V6's Atom: SSE4.2, no AVX) builds a core that, fed the same
    observations of a whole v6 kick, commands what this machine's build commands (to floating-point rounding:
    without FMA the products round differently)."""
    import os
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    from nao_kick.controllers import make_controller
    from nao_kick.env.kick_env import NaoKickEnv

    root = Path(__file__).resolve().parents[1]
    build = subprocess.run([sys.executable, "setup.py", "-q", "build_ext", "--build-lib", str(tmp_path / "lib"),
                            "--build-temp", str(tmp_path / "tmp")], cwd=root, capture_output=True, text=True,
                           env={**os.environ, "NAO_KICK_TARGET_CPU": "silvermont"}, timeout=1800)
    assert build.returncode == 0, build.stderr[-3000:]
    (core,) = (tmp_path / "lib").rglob("_wbosc_core*.so")
    if shutil.which("objdump"):  # no AVX in it: no instruction touches a 256-bit ymm register
        disassembly = subprocess.run(["objdump", "-d", str(core)], capture_output=True, text=True, timeout=600).stdout
        assert "%ymm" not in disassembly

    env = NaoKickEnv(timing="v6", noise="none", ball_obs="oracle", randomize=False)
    controller = make_controller("wbosc-cmm", env.robot_spec)
    obs, _ = env.reset(seed=1000)
    controller.reset(obs)
    observations = [obs]
    while True:
        obs, _, terminated, truncated, _ = env.step(controller.act(obs))
        observations.append(obs)
        if terminated or truncated:
            break
    np.save(tmp_path / "obs.npy", np.array(observations))
    helper = str(Path(__file__).with_name("core_variant_actions.py"))
    for name, extra in (("default", []), ("silvermont", [str(core)])):
        run = subprocess.run([sys.executable, helper, str(tmp_path / "obs.npy"), str(tmp_path / f"{name}.npy"), *extra],
                             capture_output=True, text=True, timeout=600)
        assert run.returncode == 0, run.stderr[-3000:]
    default, silvermont = np.load(tmp_path / "default.npy"), np.load(tmp_path / "silvermont.npy")
    assert default.shape == silvermont.shape and len(default) > 100
    assert np.abs(default - silvermont).max() < 1e-5  # normalized action units (≈ 1e-5 rad)


@needs_core
def test_both_backends_forget_the_blended_speed_at_a_new_episode():
    """The v6 black box carries its integrated speed from cycle to cycle: a second episode on the same controllers
    (after ``reset``) commands the same in both backends, as a first one does."""
    env = NaoKickEnv(ball_obs="oracle", randomize=True, timing="v6", noise="nominal", max_episode_s=1.0)
    python, mirror = (WboscKickController(env.robot_spec, WboscConfig(backend=b)) for b in ("python", "compiled"))
    assert python.interface.alpha < 1.0
    for seed in (6, 7):
        obs, _ = env.reset(seed=seed, options={"task": KickTask("left", np.array((0.25, 0.06)), 0.0, 2.0)})
        python.reset(obs)
        mirror.reset(obs)
        worst = 0.0
        while True:
            reference, action = python.act(obs), mirror.act(obs)
            worst = max(worst, float(np.abs(action - reference).max()))
            obs, _, terminated, truncated, _ = env.step(reference)
            if terminated or truncated:
                break
        assert worst < 1e-5, seed
    env.close()
