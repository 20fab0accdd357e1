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


@needs_core
def test_compiled_and_python_controllers_command_the_same_kick():
    actions = {}
    for backend in ("python", "compiled"):
        env = NaoKickEnv(noise="nominal", episode_duration_s=1.5)
        ctrl = WboscKickController(env, WboscConfig(backend=backend))
        assert ctrl.backend == backend
        obs, info = env.reset(seed=6, options={"task": KickTask("right", np.array((0.27, -0.055)), 0.0, 1.5)})
        ctrl.reset(obs, info)
        actions[backend] = []
        for _ in range(120):  # weight shift, lift and the swing's start: double and single support
            action = ctrl.act(obs)
            actions[backend].append(action)
            obs, *_ = env.step(action)
        env.close()
    np.testing.assert_allclose(np.array(actions["compiled"]), np.array(actions["python"]), atol=1e-5)


def test_a_missing_core_is_reported_with_the_way_out(dyn, monkeypatch):
    monkeypatch.setattr(compiled, "_wbosc_core", None)
    monkeypatch.setattr(compiled, "IMPORT_ERROR", ImportError("no module"))
    assert not compiled.available()
    with pytest.raises(RuntimeError, match="backend='python'"):
        compiled.make_core(dyn, 0.01)
    with pytest.raises(ValueError, match="backend must be"):
        WboscConfig(backend="fortran")
