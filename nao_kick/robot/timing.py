"""Control timing presets: the NAO V5 DCM (100 Hz) and the NAO V6 LoLA (83.3 Hz, ≈36 ms round trip)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Timing:
    """Physics and control periods [s] and latencies [control cycles].

    A command sent at the end of cycle k drives the servos during cycle k + 1 + ``command_delay``; the
    sensor values reported at the end of cycle k were measured at the end of cycle k − ``sensor_delay``.
    A command is thus first visible in the measurements ``command_delay + sensor_delay + 1`` cycles after it
    was sent (``round_trip_cycles``).
    """

    name: str
    physics_dt: float
    control_dt: float
    command_delay: int
    sensor_delay: int

    def __post_init__(self) -> None:
        if self.physics_dt <= 0 or self.control_dt <= 0:
            raise ValueError(f"timing {self.name!r}: physics_dt and control_dt must be positive")
        ratio = self.control_dt / self.physics_dt
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(f"timing {self.name!r}: control_dt ({self.control_dt}) must be a whole multiple "
                             f"of physics_dt ({self.physics_dt})")
        if self.command_delay < 0 or self.sensor_delay < 0:
            raise ValueError(f"timing {self.name!r}: delays must be ≥ 0 cycles")

    @property
    def substeps(self) -> int:
        """Physics steps per control cycle."""
        return round(self.control_dt / self.physics_dt)

    @property
    def control_hz(self) -> float:
        return 1.0 / self.control_dt

    @property
    def round_trip_cycles(self) -> int:
        """Control cycles from sending a command to the first measurement that shows it."""
        return self.command_delay + self.sensor_delay + 1

    @property
    def round_trip_s(self) -> float:
        """Time from sending a command to seeing it in the measurements [s]."""
        return self.round_trip_cycles * self.control_dt


# Physics runs at 500 Hz: `bench/timestep_accuracy.py` and tests/test_timestep.py show it tracks 1 kHz
# well within the encoder resolution and the ball-model tolerance, at half the cost.
PHYSICS_DT = 0.002

TIMING_PRESETS: dict[str, Timing] = {
    # NAO V5 DCM: the command is taken at the next 10 ms cycle; measurements are current (20 ms round trip).
    "v5": Timing("v5", PHYSICS_DT, 0.010, command_delay=1, sensor_delay=0),
    # NAO V6 LoLA: 12 ms cycles, a command shows in the measurements 3 cycles later (≈ 36 ms, B-Human).
    "v6": Timing("v6", PHYSICS_DT, 0.012, command_delay=1, sensor_delay=1),
}


def timing_preset(name: str | Timing) -> Timing:
    """A preset by name (``v5``, ``v6``) or a ``Timing`` passed through; ``ValueError`` names the argument."""
    if isinstance(name, Timing):
        return name
    if name not in TIMING_PRESETS:
        raise ValueError(f"timing must be one of {sorted(TIMING_PRESETS)} or a Timing, got {name!r}")
    return TIMING_PRESETS[name]
