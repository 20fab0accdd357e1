"""NaoKick-v1's observation, built from a LoLA sensor packet: the env and the robot runtime share this one builder,
so a policy sees on the robot exactly what it saw in simulation.

The packet (``PACKET_SIZE`` floats) is LoLA's sensor data flat, in LoLA's units and signs: ``Position`` (25,
[rad]), ``Gyroscope`` (3, [rad/s]), ``Accelerometer`` (3, [m/s²], −g on z upright), ``Angles`` (2, [rad]),
``FSR`` (8, [kg]). The observation (``NaoKickEnv``'s layout): joint positions, joint velocities (the encoders'
difference over one cycle; 0 after a reset), gyroscope, accelerometer, angles, FSR, the previous action, the ball
(position [m], velocity [m/s], robot frame; visible 0/1), the command (cos, sin of the direction, distance [m])
and the time since the command [s].
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from nao_kick.robot.lola import NUM_LOLA_JOINTS

PACKET_SIZE = NUM_LOLA_JOINTS + 3 + 3 + 2 + 8  # one reading, flat: position, gyroscope, accelerometer, angles, FSR


def observation_size(n_action: int) -> int:
    """The observation's length for an action of ``n_action`` entries."""
    return NUM_LOLA_JOINTS + PACKET_SIZE + n_action + 5 + 3 + 1


class ObservationBuilder:
    """Builds one observation per control cycle (float32, a new array each time)."""

    def __init__(self, n_action: int, control_dt: float) -> None:
        self.size = observation_size(n_action)
        self._inv_dt = 1.0 / control_dt
        self._last_encoder: np.ndarray | None = None
        # filled in place and handed out as copies; views of its parts
        n, i = NUM_LOLA_JOINTS, NUM_LOLA_JOINTS + PACKET_SIZE
        self._obs = np.empty(self.size, np.float32)
        self._position, self._velocity, self._sensors = self._obs[:n], self._obs[n:2 * n], self._obs[2 * n:i]
        self._action, self._rest = self._obs[i:i + n_action], self._obs[i + n_action:]

    def reset(self, packet: np.ndarray) -> None:
        """A new episode: the next observation's joint velocities are 0."""
        self._last_encoder = np.asarray(packet[:NUM_LOLA_JOINTS])

    def build(self, packet: np.ndarray, prev_action: np.ndarray, ball_position: Sequence[float],
              ball_velocity: Sequence[float], ball_visible: bool, command: Sequence[float], time: float) -> np.ndarray:
        n = NUM_LOLA_JOINTS
        encoder = packet[:n]
        self._position[:] = encoder
        self._velocity[:] = encoder - self._last_encoder  # rounded to float32, as the observation keeps it …
        self._velocity *= self._inv_dt  # … and scaled in float32
        self._last_encoder = encoder
        self._sensors[:] = packet[n:]  # gyroscope, accelerometer, torso angles, FSR: the packet's order
        self._action[:] = prev_action
        # one assignment checks only the total (9): ball position and velocity 2 each, the command 3 (as callers pass)
        self._rest[:] = (*ball_position, *ball_velocity, float(ball_visible), *command, time)
        return self._obs.copy()
