"""Sensor noise levels: one table, three levels.

The NAO's IMU noise density and bias are not published (FACTS §7, §9.10); ``nominal`` values are chosen to
match what SPL teams see on the robot (gyro noise ≈ 0.5 °/s, accelerometer ≈ 0.05 m/s², FSR ±40 g), and
``harsh`` roughly triples them. Per-episode biases are drawn once at reset (standard deviations below).

| field | unit | none | nominal | harsh |
|---|---|---|---|---|
| encoder_std | rad | 0 | 0.0015 | 0.004 |
| encoder_offset_std | rad | 0 | 0.002 | 0.006 |
| gyro_std | rad/s | 0 | 0.01 | 0.03 |
| gyro_bias_std | rad/s | 0 | 0.005 | 0.02 |
| accelerometer_std | m/s² | 0 | 0.05 | 0.15 |
| accelerometer_bias_std | m/s² | 0 | 0.05 | 0.2 |
| angle_std | rad | 0 | 0.005 | 0.015 |
| angle_bias_std | rad | 0 | 0.01 | 0.03 |
| fsr_std | kg | 0 | 0.04 | 0.12 |
| fsr_scale_std | 1 | 0 | 0.05 | 0.15 |
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class NoiseLevel:
    """Standard deviations of white noise (per reading) and of per-episode biases."""

    name: str
    encoder_std: float  # [rad] before 12-bit quantization
    encoder_offset_std: float  # [rad] calibration offset per joint
    gyro_std: float  # [rad/s]
    gyro_bias_std: float  # [rad/s]
    accelerometer_std: float  # [m/s²]
    accelerometer_bias_std: float  # [m/s²]
    angle_std: float  # [rad] torso AngleX/AngleY estimate
    angle_bias_std: float  # [rad]
    fsr_std: float  # [kg]
    fsr_scale_std: float  # relative gain error per FSR


NOISE_LEVELS: dict[str, NoiseLevel] = {
    "none": NoiseLevel("none", 0, 0, 0, 0, 0, 0, 0, 0, 0, 0),
    "nominal": NoiseLevel("nominal", 0.0015, 0.002, 0.01, 0.005, 0.05, 0.05, 0.005, 0.01, 0.04, 0.05),
    "harsh": NoiseLevel("harsh", 0.004, 0.006, 0.03, 0.02, 0.15, 0.2, 0.015, 0.03, 0.12, 0.15),
}


def noise_level(name: str | NoiseLevel) -> NoiseLevel:
    """A level by name or passed through; ``ValueError`` names the argument."""
    if isinstance(name, NoiseLevel):
        return name
    if name not in NOISE_LEVELS:
        raise ValueError(f"noise must be one of {list(NOISE_LEVELS)} or a NoiseLevel, got {name!r}")
    return NOISE_LEVELS[name]
