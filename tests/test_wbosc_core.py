"""The compiled WBOSC core against the Python reference it mirrors: dynamics terms, the prioritized solve, the
state estimator, and whole controller steps."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from controllers import compiled
from controllers.dynamics import NaoDynamics
from controllers.estimation import StateEstimator
from controllers.tasks import ComTask, FrameTask, MomentumTask, OrientationTask, PostureTask, Task
from controllers.wbosc import solve
from controllers.wbosc_kick import WboscConfig, WboscKickController
from nao_kick_env.kick_env import NaoKickEnv
from nao_kick_env.robot import nao_v5 as nao
from nao_kick_env.robot.lola import LOLA_JOINTS
from nao_kick_env.scenario import KickTask

needs_core = pytest.mark.skipif(not compiled.available(), reason=f"compiled core not built: {compiled.IMPORT_ERROR}")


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
    rng = np.random.default_rng(1)
    contacts = [dyn.frame_id("l_sole")] + ([] if single else [dyn.frame_id("r_sole")])
    for q, v in _states(dyn, 2, 6, 0.05):
        tasks = _tasks(dyn, rng, single)
        reference = solve(dyn, contacts, tasks)
        core.update(q, v)
        torque, qdd = compiled.solve(core, contacts, tasks)
        scale = np.abs(reference.torque).max()
        np.testing.assert_allclose(torque, reference.torque, atol=1e-7 * scale)
        np.testing.assert_allclose(qdd, reference.qdd, atol=1e-7 * np.abs(reference.qdd).max())
        np.testing.assert_allclose(core.contact_force, reference.contact_force,
                                   atol=1e-7 * np.abs(reference.contact_force).max())
        np.testing.assert_allclose(core.P, reference.P, atol=1e-9 * np.abs(reference.P).max())
        assert len(core.task_torques) == len(tasks)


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
    env = NaoKickEnv(noise="nominal", episode_duration_s=1.0)
    slices = {k: slice(*v) for k, v in env.observation_structure.items()}
    obs, _ = env.reset(seed=4)
    reference, mirror = StateEstimator(NaoDynamics(), env.dt), compiled.CompiledEstimator(core)
    for estimator in (reference, mirror):
        estimator.set_support(0)
        estimator.reset(obs[slices["joint_position"]].astype(float), obs[slices["torso_angles"]].astype(float))
    rng = np.random.default_rng(5)
    for k in range(40):
        obs, *_ = env.step(rng.uniform(-0.05, 0.05, env.action_space.shape).astype(np.float32))
        readings = [obs[slices[n]].astype(float) for n in ("joint_position", "gyroscope", "torso_angles")]
        if k == 20:  # the right foot takes over
            reference.set_support(1)
            mirror.set_support(1)
        q_ref, v_ref = reference.update(*readings)
        q, v = mirror.update(*readings)
        np.testing.assert_allclose(q, q_ref, atol=1e-12)
        np.testing.assert_allclose(v, v_ref, atol=1e-9)
    assert mirror.support == 1
    env.close()


# (timing, stiffness actions, config): every branch of the compiled cycle. The torso task goes without the balance
# task: with it the two are nearly dependent (roll/pitch of the torso vs. the angular momentum), and their
# damped inverses differ between the backends by ~1e-5 of the torque (NaoCore.solve itself, not the cycle)
CYCLE_VARIANTS = {"cmm-blackbox": ("v5", False, {}),
                  "cp-integration-v6-stiffness": ("v6", True, {"balance": "cp", "interface": "integration"}),
                  "foot-above-balance": ("v5", False, {"balance_first": False}),
                  "torso-without-balance": ("v5", False, {"torso_gains": (20.0, 6.0), "torso_below_kick": True,
                                                          "balance_enabled": False}),
                  "oracle-state": ("v5", False, {"oracle_state": True})}


@needs_core
@pytest.mark.parametrize("variant", list(CYCLE_VARIANTS))
def test_compiled_and_python_controllers_command_the_same_kick(variant):
    timing, stiffness, settings = CYCLE_VARIANTS[variant]
    actions, failures = {}, {}
    for backend in ("python", "compiled"):
        env = NaoKickEnv(timing=timing, noise="nominal", control_stiffness=stiffness, episode_duration_s=1.5)
        ctrl = WboscKickController(env, WboscConfig(backend=backend, **settings))
        assert ctrl.backend == backend and (ctrl.cycle is not None) == (backend == "compiled")
        obs, info = env.reset(seed=6, options={"task": KickTask("right", np.array((0.27, -0.055)), 0.0, 1.5)})
        ctrl.reset(obs, info)
        actions[backend] = []
        for _ in range(round(1.2 / env.dt)):  # weight shift, lift and the swing's start: double and single support
            action = ctrl.act(obs)
            actions[backend].append(action)
            obs, *_ = env.step(action)
        failures[backend] = ctrl.failures
        env.close()
    compiled_actions, python_actions = np.array(actions["compiled"]), np.array(actions["python"])
    assert compiled_actions.dtype == np.float32 and compiled_actions.shape == python_actions.shape
    np.testing.assert_allclose(compiled_actions, python_actions, atol=1e-5)
    assert failures["compiled"] == failures["python"] == 0


# kicks whose plans cover a support step and a turned kick (ball position [m], direction [rad], distance [m])
REFERENCE_KICKS = {"straight": ((0.27, -0.055), 0.0, 1.5), "turned": ((0.25, 0.02), -0.35, 1.0),
                   "turned-after-a-support-step": ((0.27, 0.05), 0.35, 1.0)}


@needs_core
@pytest.mark.parametrize("kick", list(REFERENCE_KICKS))
def test_compiled_cycle_references_equal_the_python_references(kick):
    ball, direction, distance = REFERENCE_KICKS[kick]
    env = NaoKickEnv(noise="none", episode_duration_s=1.0)
    ctrl = WboscKickController(env, WboscConfig(backend="compiled"))
    obs, info = env.reset(seed=0, options={"task": KickTask("right", np.array(ball), direction, distance)})
    ctrl.reset(obs, info)
    assert (ctrl.step is not None) == kick.endswith("support-step")
    assert (abs(ctrl.plan.direction) > 0.2) == kick.startswith("turned")
    sides = ("left", "right")
    phases = set()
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
    env = NaoKickEnv(noise="nominal", episode_duration_s=1.5)
    ctrl = WboscKickController(env, WboscConfig(backend="compiled"))
    obs, info = env.reset(seed=2, options={"task": KickTask("right", np.array((0.27, -0.055)), 0.0, 1.5)})
    ctrl.reset(obs, info)
    for _ in range(round(1.0 / env.dt)):  # into single support
        obs, *_ = env.step(ctrl.act(obs))
    assert ctrl.plan.single_support(float(obs[env.observation_structure["time"][0]]) - env.dt)
    torques = [tau.copy() for tau in ctrl.core.task_torques]
    q, v = ctrl.cycle.last_state
    ctrl.core.update(q + 0.01 * (q != 0), v + 0.1)  # somewhere else, so the replay has to restore the state
    ctrl.cycle.replay()
    np.testing.assert_array_equal(ctrl.core.q, q)
    assert len(ctrl.core.task_torques) == len(torques) == 3  # balance, kick foot, posture
    for got, want in zip(ctrl.core.task_torques, torques, strict=True):
        np.testing.assert_array_equal(got, want)
    env.close()
