"""The servo model: torque–speed envelope, current limit (stiffness), gains where the code expects them."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from nao_kick.env.sim.servo import GAINPRM_KD, GAINPRM_KP, STALL_TORQUE, torque_envelope
from nao_kick.env.sim.simulator import NaoSim
from nao_kick.robot.action import HOME
from nao_kick.robot.lola import LOLA_JOINTS
from nao_kick.robot.timing import TIMING_PRESETS


@pytest.fixture()
def sim():
    s = NaoSim(TIMING_PRESETS["v5"], scene="scene")
    s.reset()
    return s


def _forces_and_speeds(sim):
    """Actuator torque and joint speed of the same state (LoLA order)."""
    mujoco.mj_forward(sim.model, sim.data)
    dof = [sim.model.joint(n).dofadr[0] for n in LOLA_JOINTS]
    return sim.data.actuator_force.copy(), sim.data.qvel[dof].copy()


def test_torque_never_exceeds_envelope_under_bang_bang_commands(sim):
    rng = np.random.default_rng(1)
    lower = sim.model.jnt_range[[sim.model.joint(n).id for n in LOLA_JOINTS], 0]
    upper = sim.model.jnt_range[[sim.model.joint(n).id for n in LOLA_JOINTS], 1]
    saturated_driving = 0
    for k in range(300):
        target = np.where(rng.random(25) < 0.5, lower, upper)
        stiffness = rng.uniform(0.2, 1.0, 25) if k % 2 else np.ones(25)
        sim.step(target, stiffness)
        tau, omega = _forces_and_speeds(sim)
        lo, hi = torque_envelope(omega, sim._stiffness)
        assert np.all(tau <= hi + 1e-9) and np.all(tau >= lo - 1e-9)
        # the motor drives at speed on its torque–speed line (below the current limit)
        line = np.abs(tau) < STALL_TORQUE * sim._stiffness - 1e-6
        on_line = (np.abs(omega) > 0.5) & (tau * omega > 0) & line & (np.isclose(tau, hi) | np.isclose(tau, lo))
        saturated_driving += int(on_line.sum())
    assert saturated_driving > 0, "the test never drove a motor onto its envelope"


def test_envelope_formula():
    omega = np.full(25, 2.0)
    lo, hi = torque_envelope(omega, 1.0)
    from nao_kick.env.sim.servo import NO_LOAD_SPEED
    np.testing.assert_allclose(hi, STALL_TORQUE * (1 - 2.0 / NO_LOAD_SPEED))  # τ_stall·(1 − |ω|/ω₀) when driving
    np.testing.assert_allclose(lo, -STALL_TORQUE)  # braking: current limit
    lo0, hi0 = torque_envelope(omega, 0.0)
    np.testing.assert_allclose(np.concatenate([lo0, hi0]), 0.0)
    lo_fast, hi_fast = torque_envelope(2.0 * NO_LOAD_SPEED, 1.0)  # overspeed: braking at the current limit only
    np.testing.assert_allclose(lo_fast, -STALL_TORQUE)
    np.testing.assert_allclose(hi_fast, -STALL_TORQUE)


def test_unsaturated_torque_is_kp_error_minus_kd_speed(sim):
    m = sim.model
    target = HOME.copy()
    target[LOLA_JOINTS.index("HeadYaw")] += 0.01  # small error: far from saturation
    sim.step(target, np.ones(25))
    tau, omega = _forces_and_speeds(sim)
    i = LOLA_JOINTS.index("HeadYaw")
    q = sim.data.qpos[m.joint("HeadYaw").qposadr[0]]
    expected = m.actuator_gainprm[i, GAINPRM_KP] * (sim.data.ctrl[i] - q) - m.actuator_gainprm[i, GAINPRM_KD] * omega[i]
    assert tau[i] == pytest.approx(expected, rel=1e-9, abs=1e-12)


def test_stiffness_zero_gives_zero_torque_one_cycle_later(sim):
    assert sim.timing.command_delay == 1
    target = HOME + 0.3
    sim.step(target, np.zeros(25))
    tau, _ = _forces_and_speeds(sim)
    assert np.abs(tau).max() > 0.1, "the previous command (full stiffness) still holds during the delay"
    sim.step(target, np.zeros(25))
    tau, _ = _forces_and_speeds(sim)
    np.testing.assert_allclose(tau, 0.0, atol=1e-12)
