"""500 Hz physics tracks a 4 kHz reference below what the robot's sensors resolve (why PHYSICS_DT = 2 ms)."""

from __future__ import annotations

from nao_kick.bench.timestep_accuracy import run
from nao_kick.env.sensors.sensors import ENCODER_RESOLUTION
from nao_kick.robot.timing import PHYSICS_DT


def test_500hz_is_as_accurate_as_the_sensors_resolve():
    assert PHYSICS_DT == 0.002
    out = run(physics_dts=(0.002, 0.001))["results"]
    r500, r1000 = out["500Hz"], out["1000Hz"]
    assert r500["joint_rms_error_rad"] < 0.5 * ENCODER_RESOLUTION
    assert r500["joint_max_error_rad"] < 3 * ENCODER_RESOLUTION
    assert r500["torso_max_error_m"] < 0.001
    assert r500["ball_final_error_m"] < 0.005
    # and the error shrinks with the step, so the reference is converged
    assert r1000["joint_rms_error_rad"] < r500["joint_rms_error_rad"]
