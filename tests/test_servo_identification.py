"""Servo identification from the robot's own signals (targets, encoders, FSRs) and the rigid-body model."""

from __future__ import annotations

import copy
import pickle
import subprocess
import sys

import numpy as np
import pytest

from nao_kick.calibration.servos import fit_servo_gains, record_experiment
from nao_kick.controllers.interfaces import ServoGains
from nao_kick.env.sim.servo import GAINPRM_KD, GAINPRM_KP
from nao_kick.robot import nao_v5 as nao
from nao_kick.robot.lola import LOLA_JOINTS

GEARBOX_DAMPING = np.array([nao.MOTOR_CLASSES[nao.joint(n).motor].damping for n in LOLA_JOINTS])


def _true_gains(sim) -> tuple[np.ndarray, np.ndarray]:
    """The simulated robot's servo stiffness and its total damping (servo loop + gearbox)."""
    gains = sim.model.actuator_gainprm
    return gains[:, GAINPRM_KP].copy(), gains[:, GAINPRM_KD] + GEARBOX_DAMPING


@pytest.fixture(scope="module")
def nominal():
    rec, sim = record_experiment()
    return rec, fit_servo_gains(rec), _true_gains(sim)


def test_identification_recovers_the_nominal_robots_servos_and_is_the_shipped_one(nominal):
    _, ident, (K_true, D_true) = nominal
    K, D = np.array(ident.gains.K), np.array(ident.gains.D)
    loaded = np.array([ident.joints[n].source == "joint" for n in LOLA_JOINTS])
    assert loaded.sum() >= 20  # every leg joint, shoulders, elbows, head pitch
    np.testing.assert_allclose(K[loaded], K_true[loaded], rtol=0.08)
    damped = np.array([nao.joint(n).motor in ident.damping_ratio for n in LOLA_JOINTS])
    np.testing.assert_allclose(D[damped], D_true[damped], rtol=0.15)
    for name in ("LHand", "RHand"):  # never loaded: the parameter table's design value
        assert ident.joints[name].source == "design"
        assert pytest.approx(nao.MOTOR_CLASSES[nao.joint(name).motor].design_stiffness) == ident.joints[name].K
    shipped = ServoGains.load()
    np.testing.assert_allclose(shipped.K, K, rtol=1e-9)
    np.testing.assert_allclose(shipped.D, D, rtol=1e-9)


def test_identification_measures_the_robot_it_runs_on():
    """A randomized robot (masses, CoMs, servo gains ×0.8…1.2): the identified K follow that robot's servos,
    not the nominal ones the model and the design assume."""
    rec, sim = record_experiment(randomization_seed=7)
    ident = fit_servo_gains(rec)
    K_true, _ = _true_gains(sim)
    K_nominal = np.array(sim.servos.nominal_kp)
    K = np.array(ident.gains.K)
    loaded = np.array([ident.joints[n].source == "joint" for n in LOLA_JOINTS])
    error = np.abs(K[loaded] / K_true[loaded] - 1.0)
    named = dict(zip(np.array(LOLA_JOINTS)[loaded], error.round(3), strict=True))
    assert np.median(error) < 0.08 and error.max() < 0.2, named
    assert np.abs(K[loaded] - K_true[loaded]).mean() < 0.5 * np.abs(K_nominal[loaded] - K_true[loaded]).mean()


def test_a_robot_not_on_its_support_foot_fails_the_identification(nominal):
    rec = copy.deepcopy(nominal[0])
    k = next(i for i, s in enumerate(rec.segments) if s.support == 0 and not s.sine)
    rec.fsr[rec.segment == k] = 0.5  # both feet loaded alike: not standing on the left foot
    with pytest.raises(RuntimeError, match="not on the one foot"):
        fit_servo_gains(rec)


def test_the_fit_needs_no_simulator(nominal, tmp_path):
    """The fit runs on a recording alone (as it would on a real robot's log) without importing the simulator."""
    rec, ident, _ = nominal
    path = tmp_path / "recording.pkl"
    path.write_bytes(pickle.dumps(rec))
    code = ("import pickle, sys; from nao_kick.calibration.servos import fit_servo_gains; "
            f"K = fit_servo_gains(pickle.loads(open({str(path)!r}, 'rb').read())).gains.K; "
            "print(sorted(m for m in ('mujoco', 'gymnasium', 'cv2', 'torch') if m in sys.modules), K[9])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out[0] == "[]" and float(out[1]) == pytest.approx(ident.gains.K[9])
