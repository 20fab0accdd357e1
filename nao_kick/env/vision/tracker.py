"""Ball tracking: a constant-velocity Kalman filter (OpenCV's ``cv2.KalmanFilter``) in the robot frame.

The filter is predicted every control cycle (100 or 83.3 Hz) and corrected whenever a measurement arrives
(30 Hz frames, some missed). A measurement taken at time t_c that arrives later, at t, is moved to t with the
estimated velocity before the correction (latency compensation).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

PROCESS_ACCEL_STD = 3.0  # [m/s²] white acceleration noise (kicks are impulses; rolling decelerates 0.3 m/s²)
INITIAL_VELOCITY_STD = 1.0  # [m/s]
VISIBLE_TIMEOUT_S = 0.2  # a measurement within this long makes the ball "visible"
RESET_INNOVATION_M = 0.5  # a measurement this far from the estimate restarts the track


@dataclass(frozen=True)
class BallEstimate:
    position: np.ndarray | tuple[float, float]  # (2,) [m] robot frame
    velocity: np.ndarray | tuple[float, float]  # (2,) [m/s]
    visible: bool


class BallTracker:
    def __init__(self) -> None:
        self.kf = cv2.KalmanFilter(4, 2, 0, cv2.CV_64F)
        self.kf.measurementMatrix = np.array(((1, 0, 0, 0), (0, 1, 0, 0)), np.float64)
        self.reset()

    def reset(self) -> None:
        self.initialized = False
        self.time = 0.0
        self.last_measurement_time = -np.inf

    def _start(self, p_xy: np.ndarray, std: float, t: float) -> None:
        self.kf.statePost = np.array((p_xy[0], p_xy[1], 0.0, 0.0), np.float64).reshape(4, 1)
        self.kf.errorCovPost = np.diag((std**2, std**2, INITIAL_VELOCITY_STD**2, INITIAL_VELOCITY_STD**2))
        self.initialized = True
        self.time = t

    def predict(self, t: float) -> None:
        """Advance the estimate to time ``t`` [s]."""
        dt = t - self.time
        self.time = t
        if not self.initialized or dt <= 0:
            return
        self.kf.transitionMatrix = np.array(((1, 0, dt, 0), (0, 1, 0, dt), (0, 0, 1, 0), (0, 0, 0, 1)), np.float64)
        q = PROCESS_ACCEL_STD**2
        g = np.array(((dt * dt / 2, 0), (0, dt * dt / 2), (dt, 0), (0, dt)))
        self.kf.processNoiseCov = q * g @ g.T
        self.kf.predict()
        self.kf.statePost = self.kf.statePre.copy()
        self.kf.errorCovPost = self.kf.errorCovPre.copy()

    def correct(self, p_xy: np.ndarray, std: float, t_capture: float) -> None:
        """A measurement of the ball position [m] (std [m]) taken at ``t_capture``, arriving now."""
        if not self.initialized:
            self._start(p_xy, std, self.time)
        else:
            state = self.kf.statePost[:, 0]
            shifted = p_xy + state[2:] * (self.time - t_capture)
            if np.hypot(*(shifted - state[:2])) > RESET_INNOVATION_M:
                self._start(p_xy, std, self.time)
            else:
                self.kf.measurementNoiseCov = np.eye(2) * std**2
                self.kf.correct(shifted.reshape(2, 1))
        self.last_measurement_time = self.time

    def estimate(self) -> BallEstimate:
        if not self.initialized:
            return BallEstimate(np.zeros(2), np.zeros(2), False)
        s = self.kf.statePost[:, 0]
        return BallEstimate(s[:2].copy(), s[2:].copy(), self.time - self.last_measurement_time <= VISIBLE_TIMEOUT_S)
