"""The command latency of the robot at hand, measured at the start of a kick (the latency probe).

A robot's command round trip is not a constant (DCM/LoLA timing, a loaded CPU: v1 randomizes it by a control cycle,
``DomainRandomization.extra_command_delay``), and one cycle more changes how the WBOSC's command lands (the kick
controller's ``BLACKBOX_MEASURED_SPEED_SHARE`` and kick calibration are per extra cycle). The probe measures it: for
the first ``PROBE_CYCLES`` control cycles of a kick it steps one light, free joint's target by ``PROBE_RAD``
(``PROBE_JOINT``, a wrist yaw the WBOSC holds at a fixed position) and watches the joint's encoder; the first
reading that has moved more than ``PROBE_THRESHOLD_RAD`` from the first one shows when the step took effect. On a
timing whose commands show in the measurements after ``Timing.round_trip_cycles`` cycles, the reading after the
command of cycle k (k = 0 the first) that first moves is k = round trip − 1 + extra.

The threshold is 7 σ of two ``harsh`` encoder readings' difference and under 0.6 of the smallest first move
measured (0.071 rad of the 0.15 step: the randomized servos, v5 and v6, harsh noise). The step stops once the
probe has its answer (after 3 cycles at v5 without an extra one). A joint that does not
answer within the probe's readings (a servo off or stuck) reads as no extra cycle; one later than the most the
probe knows reads as the most (``MAX_EXTRA_CYCLES``).
"""

from __future__ import annotations

import math

from nao_kick.robot.lola import LOLA_JOINTS

PROBE_JOINT = "LWristYaw"
PROBE_RAD = 0.15  # [rad] the step on the probe joint's target
PROBE_CYCLES = 4  # control cycles the step is held
PROBE_THRESHOLD_RAD = 0.04  # [rad] a reading this far from the first has moved
MAX_EXTRA_CYCLES = 1  # the most extra cycles the probe tells apart (v1's randomization: 0 or 1)


class LatencyProbe:
    """One kick's latency probe on a robot whose commands show in its readings ``round_trip_cycles`` after they are
    sent (``Timing.round_trip_cycles``: command delay + sensor delay + 1): ``target(k, q)`` is the probe joint's
    target for the command of cycle ``k`` (``q`` [rad] the target it would have otherwise), ``observe(k, encoder)``
    takes the probe joint's encoder reading [rad] after the command of cycle ``k`` and returns the extra command
    delay [cycles] once it is known (None before, and None again after)."""

    joint = LOLA_JOINTS.index(PROBE_JOINT)

    def __init__(self, round_trip_cycles: int) -> None:
        if round_trip_cycles < 1:
            raise ValueError(f"round_trip_cycles must be ≥ 1, got {round_trip_cycles}")
        self.first_moving = round_trip_cycles - 1  # the reading that moves first without an extra cycle
        self.last_reading = self.first_moving + PROBE_CYCLES + MAX_EXTRA_CYCLES  # unmoved by then: no answer
        self.extra_cycles: int | None = None  # the answer, once known
        self._start = math.nan  # [rad] the probe joint's reading before the step

    def start(self, encoder: float) -> None:
        """The probe joint's encoder reading [rad] before the first command."""
        self._start = float(encoder)

    def target(self, cycle: int, q: float) -> float:
        """The probe joint's target [rad] for the command of ``cycle``: stepped for the first ``PROBE_CYCLES`` (the
        controller asks only while the probe is ``active``)."""
        return q + PROBE_RAD if cycle < PROBE_CYCLES else q

    @property
    def active(self) -> bool:
        """Whether the probe still steps or watches."""
        return self.extra_cycles is None

    def observe(self, cycle: int, encoder: float) -> int | None:
        """The reading [rad] after the command of ``cycle``: the extra delay [cycles] when it decides (once)."""
        if self.extra_cycles is not None or cycle < self.first_moving:
            return None
        moved = abs(float(encoder) - self._start) > PROBE_THRESHOLD_RAD
        if moved or cycle >= self.last_reading:  # unmoved at the last reading: the joint did not answer
            self.extra_cycles = min(cycle - self.first_moving, MAX_EXTRA_CYCLES) if moved else 0
            return self.extra_cycles
        return None
