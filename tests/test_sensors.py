"""Sensors as LoLA reports them; the noise table's documentation matches the code."""

from __future__ import annotations

import re

import numpy as np

from nao_kick.env.sensors import noise as noise_module
from nao_kick.env.sensors.noise import NOISE_LEVELS
from nao_kick.env.sensors.sensors import LOLA_ACCELEROMETER_SIGN, SensorModel, quantize_encoder, roll_pitch
from nao_kick.env.sim.simulator import NaoSim
from nao_kick.robot.timing import TIMING_PRESETS


def test_noise_table_in_docstring_matches_code():
    rows = re.findall(r"^\| (\w+) \| [^|]+ \| ([^|]+) \| ([^|]+) \| ([^|]+) \|$", noise_module.__doc__, re.M)
    rows = [r for r in rows if r[0] != "field"]
    assert len(rows) == 10
    for field, *values in rows:
        for level, text in zip(("none", "nominal", "harsh"), values, strict=True):
            assert getattr(NOISE_LEVELS[level], field) == float(text), (field, level)


def test_accelerometer_sign_is_lola_and_flipped_once():
    sim = NaoSim(TIMING_PRESETS["v5"])
    sim.reset()
    raw = sim.raw_sensors()
    assert raw[25 + 3 + 2] > 9.0  # MuJoCo: +g upright
    reading = SensorModel(NOISE_LEVELS["none"], delay=0).reset(np.random.default_rng(0), sim)
    assert LOLA_ACCELEROMETER_SIGN == -1.0
    np.testing.assert_allclose(reading.accelerometer, -raw[28:31])


def test_roll_pitch_of_known_rotations():
    half = np.deg2rad(10) / 2
    assert np.allclose(roll_pitch(np.array((np.cos(half), np.sin(half), 0, 0))), (np.deg2rad(10), 0))
    assert np.allclose(roll_pitch(np.array((np.cos(half), 0, np.sin(half), 0))), (0, np.deg2rad(10)))


def test_sensor_delay_returns_older_measurements():
    sim = NaoSim(TIMING_PRESETS["v5"], scene="scene")
    sim.reset()
    model = SensorModel(NOISE_LEVELS["none"], delay=2)
    model.reset(np.random.default_rng(0), sim)
    target = sim.data.ctrl.copy()
    target[0] += 0.5  # HeadYaw moves: every cycle measures a different angle
    truth, readings = [], []
    for _ in range(8):
        sim.step(target, np.ones(25))
        truth.append(quantize_encoder(sim.raw_sensors()[0]))
        readings.append(model.read(sim).position[0])
    assert len(set(truth)) > 4
    np.testing.assert_array_equal(readings[2:], truth[:-2])
