"""The NAO's sensor readings as LoLA reports them, from the simulator's ideal sensors.

Keys and orders follow LoLA (``shared/reference/LOLA.md``): ``Position`` (25, LoLA joint order, [rad]),
``Gyroscope`` (3, [rad/s]), ``Accelerometer`` (3, [m/s²], LoLA sign: −g on z when upright), ``Angles``
(2, torso roll/pitch estimate [rad]), ``FSR`` (8, [kg]). There is no joint velocity sensor.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from nao_kick.env.sensors.noise import NoiseLevel
from nao_kick.env.sim.simulator import RAW_SENSOR_SIZE, NaoSim
from nao_kick.robot.lola import NUM_LOLA_JOINTS
from nao_kick.robot.nao_v5 import ENCODER_BITS, ENCODER_RESOLUTION  # noqa: F401  (re-exported)
from nao_kick.robot.observation import PACKET_SIZE  # one reading, flat: position, gyroscope, …, FSR

GRAVITY = 9.81  # [m/s²] FSRs report kilograms
# LoLA's accelerometer has the opposite sign of a proper-acceleration sensor (B-Human negates it on read).
# This is the one place the sign is flipped.
LOLA_ACCELEROMETER_SIGN = -1.0
_NOISE_BLOCK = 256  # control cycles of white noise drawn at once




@dataclass(slots=True)
class SensorReading:
    """One LoLA sensor packet's worth of data; the fields are views into ``packet`` (a new array per reading,
    safe to keep)."""

    packet: np.ndarray  # (41,) the fields below, in this order

    @property
    def position(self) -> np.ndarray:
        """(25,) joint angles, LoLA order [rad]."""
        return self.packet[:NUM_LOLA_JOINTS]

    @property
    def gyroscope(self) -> np.ndarray:
        """(3,) [rad/s]."""
        return self.packet[NUM_LOLA_JOINTS:NUM_LOLA_JOINTS + 3]

    @property
    def accelerometer(self) -> np.ndarray:
        """(3,) [m/s²], LoLA sign."""
        return self.packet[NUM_LOLA_JOINTS + 3:NUM_LOLA_JOINTS + 6]

    @property
    def angles(self) -> np.ndarray:
        """(2,) [rad] torso roll (AngleX), pitch (AngleY)."""
        return self.packet[NUM_LOLA_JOINTS + 6:NUM_LOLA_JOINTS + 8]

    @property
    def fsr(self) -> np.ndarray:
        """(8,) [kg] LoLA order."""
        return self.packet[NUM_LOLA_JOINTS + 8:]


def quantize_encoder(angle: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Round angles [rad] to whole 12-bit encoder counts (into the array ``out``, else a new value)."""
    if out is None:
        return np.round(angle / ENCODER_RESOLUTION) * ENCODER_RESOLUTION
    np.divide(angle, ENCODER_RESOLUTION, out=out)
    np.rint(out, out=out)
    out *= ENCODER_RESOLUTION
    return out


def roll_pitch(quat_wxyz: np.ndarray) -> tuple[float, float]:
    """Roll (about x) and pitch (about y) [rad] of a world-from-body quaternion, ZYX convention."""
    w, x, y, z = quat_wxyz.tolist()
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(min(1.0, max(-1.0, 2.0 * (w * y - z * x))))
    return roll, pitch


class SensorModel:
    """Noise, bias, quantization and delay between the simulator and what the robot reads.

    Args:
        noise: the noise level (biases are redrawn at every ``reset``).
        delay: sensor delay [control cycles]: ``read`` returns what was measured that many cycles ago.
    """

    def __init__(self, noise: NoiseLevel, delay: int) -> None:
        self.noise = noise
        self.delay = delay
        self._history: deque[SensorReading] = deque(maxlen=delay + 1)
        self._rng = np.random.default_rng(0)
        self._draw_biases()
        # scratch: the raw block and the packet, with views of their parts (a reading gets a copy of the packet)
        j = NUM_LOLA_JOINTS
        self._raw, self._packet = np.empty(RAW_SENSOR_SIZE), np.empty(PACKET_SIZE)
        self._raw_joints, self._raw_imu = self._raw[:j], self._raw[j:j + 6]
        self._raw_quaternion, self._raw_fsr = self._raw[j + 6:j + 10], self._raw[j + 10:]
        self._packet_joints, self._packet_imu, self._packet_fsr = (self._packet[:j], self._packet[j:j + 6],
                                                                   self._packet[j + 8:])

    def _draw_biases(self) -> None:
        """Per-episode gain, bias and white-noise vectors over the raw sensor block (see ``NaoSim.raw_sensors``)."""
        n, rng, j = self.noise, self._rng, NUM_LOLA_JOINTS

        def draw(std: float, size: int) -> np.ndarray:
            return rng.normal(0.0, std, size) if std else np.zeros(size)

        # Raw block: joints (25), gyro (3), accelerometer (3), orientation quaternion (4), FSR forces (8).
        self._gain = np.concatenate([np.ones(j + 3), np.full(3, LOLA_ACCELEROMETER_SIGN), np.ones(4),
                                     (1.0 + draw(n.fsr_scale_std, 8)) / GRAVITY])
        self._bias = np.concatenate([draw(n.encoder_offset_std, j), draw(n.gyro_bias_std, 3),
                                     LOLA_ACCELEROMETER_SIGN * draw(n.accelerometer_bias_std, 3), np.zeros(12)])
        self._white_std = np.concatenate([np.full(j, n.encoder_std), np.full(3, n.gyro_std),
                                          np.full(3, n.accelerometer_std), np.zeros(4), np.full(8, n.fsr_std),
                                          np.full(2, n.angle_std)])
        self._noisy = bool(self._white_std.any())
        self._angle_bias = draw(n.angle_bias_std, 2).tolist()
        self._bias_and_angle_bias = np.concatenate([self._bias, self._angle_bias])
        self._noise_block = np.zeros((0, RAW_SENSOR_SIZE))
        self._angle_noise: list[list[float]] = []
        self._noise_row = 0

    def _white_noise(self) -> tuple[np.ndarray, list[float]]:
        """The next white-noise vector plus the biases: over the raw block, and roll and pitch as floats; drawn in
        blocks of ``_NOISE_BLOCK`` cycles (one RNG call each)."""
        if self._noise_row >= len(self._angle_noise):
            block = self._rng.standard_normal((_NOISE_BLOCK, self._white_std.size)) * self._white_std
            block += self._bias_and_angle_bias
            self._noise_block, self._angle_noise = block[:, :-2], block[:, -2:].tolist()
            self._noise_row = 0
        row = self._noise_row
        self._noise_row += 1
        return self._noise_block[row], self._angle_noise[row]

    def reset(self, rng: np.random.Generator, sim: NaoSim) -> SensorReading:
        """New biases from ``rng``, history filled with the current measurement; returns it."""
        self._rng = rng
        self._draw_biases()
        self._history.clear()
        reading = self._measure(sim)
        for _ in range(self.delay + 1):
            self._history.append(reading)
        return reading

    def read(self, sim: NaoSim) -> SensorReading:
        """Measure now, return the reading from ``delay`` cycles ago."""
        self._history.append(self._measure(sim))
        return self._history[0]

    def _measure(self, sim: NaoSim) -> SensorReading:
        v, packet, j = self._raw, self._packet, NUM_LOLA_JOINTS
        np.multiply(sim.raw_sensor_view, self._gain, out=v)
        if self._noisy:
            noise, (roll_noise, pitch_noise) = self._white_noise()  # the biases included
            v += noise
        else:
            v += self._bias
            roll_noise, pitch_noise = self._angle_bias
        roll, pitch = roll_pitch(self._raw_quaternion)
        quantize_encoder(self._raw_joints, out=self._packet_joints)
        self._packet_imu[:] = self._raw_imu
        packet[j + 6] = roll + roll_noise
        packet[j + 7] = pitch + pitch_noise
        np.maximum(self._raw_fsr, 0.0, out=self._packet_fsr)
        return SensorReading(packet.copy())
