"""Ball observation modes for ``NaoKick-v0`` (``ball_obs=``).

- ``oracle``: the true ball, robot frame, every cycle (debugging, upper bounds).
- ``vision``: camera frames rendered at ``frame_rate_hz`` of simulated time, the ball detected (OpenCV) and
  projected through the robot's estimated camera pose; results arrive ``latency_s`` after capture and feed
  the tracker.
- ``vision_model``: the same frame schedule, latency and tracker, with measurements drawn from the fitted
  error model instead of rendering (fast, for training).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from nao_kick.env.sensors.sensors import SensorReading
from nao_kick.env.sim.simulator import NaoSim
from nao_kick.env.vision.camera import CameraRig, CameraSpec, default_cameras
from nao_kick.env.vision.detector import BallDetector
from nao_kick.env.vision.error_model import VisionErrorModel
from nao_kick.env.vision.projection import CameraPoseEstimator, ball_on_ground, expected_radius_px
from nao_kick.env.vision.tracker import BallEstimate, BallTracker

BALL_OBS_MODES = ("oracle", "vision", "vision_model")


@dataclass(frozen=True)
class VisionConfig:
    """Camera resolutions (width, height) [px], frame rate [Hz] and processing latency [s]."""

    top_size: tuple[int, int] = (640, 480)
    bottom_size: tuple[int, int] = (320, 240)
    frame_rate_hz: float = 30.0
    latency_s: float = 0.035

    def __post_init__(self) -> None:
        if not self.frame_rate_hz > 0 or self.latency_s < 0:
            raise ValueError(f"vision: frame_rate_hz must be > 0 and latency_s ≥ 0, got {self}")

    def cameras(self) -> dict[str, CameraSpec]:
        return default_cameras(self.top_size, self.bottom_size)


def measurement_std(distance: float) -> float:
    """Assumed measurement standard deviation [m] for the tracker: 1 cm + 3 % of the distance."""
    return 0.01 + 0.03 * distance


class RobotFrame:
    """World ↔ robot frame (the episode frame: torso ground projection and heading at reset)."""

    def __init__(self, origin: np.ndarray, rotation: np.ndarray) -> None:
        self.origin, self.rotation = origin, rotation

    def to_robot(self, p_world_xy: np.ndarray) -> np.ndarray:
        return self.rotation.T @ (p_world_xy - self.origin)


class OracleObserver:
    """The true ball (scalar arithmetic: this runs every control cycle of every training step)."""

    def reset(self, sim: NaoSim, reading: SensorReading, frame: RobotFrame, rng: np.random.Generator) -> None:
        self.sim, self.frame = sim, frame
        (self._c, _), (self._s, _) = frame.rotation.tolist()
        self._ox, self._oy = frame.origin.tolist()

    def observe(self, reading: SensorReading) -> BallEstimate:
        px, py, vx, vy = self.sim.ball_state_xy()
        c, s = self._c, self._s
        px, py = px - self._ox, py - self._oy
        return BallEstimate((c * px + s * py, c * py - s * px), (c * vx + s * vy, c * vy - s * vx), True)

    def close(self) -> None:
        pass


class _FrameObserver:
    """Shared frame schedule, latency queue and tracker; subclasses produce one measurement per frame."""

    def __init__(self, config: VisionConfig) -> None:
        self.config = config
        self.tracker = BallTracker()
        self._pending: deque[tuple[float, float, np.ndarray]] = deque()  # (t_available, t_capture, p_xy)
        self.frames = 0
        self.detections = 0

    def reset(self, sim: NaoSim, reading: SensorReading, frame: RobotFrame, rng: np.random.Generator) -> None:
        self.sim, self.frame, self.rng = sim, frame, rng
        self.tracker.reset()
        self._pending.clear()
        self._next_frame = 0.0
        self.frames = self.detections = 0
        self._start(reading)

    def _start(self, reading: SensorReading) -> None:
        pass

    def observe(self, reading: SensorReading) -> BallEstimate:
        t = self.sim.time
        period = 1.0 / self.config.frame_rate_hz
        while self._next_frame <= t + 1e-9:
            self.frames += 1
            p = self._measure(reading)
            if p is not None:
                self.detections += 1
                self._pending.append((self._next_frame + self.config.latency_s, self._next_frame, p))
            self._next_frame += period
        self.tracker.predict(t)
        while self._pending and self._pending[0][0] <= t + 1e-9:
            _, t_capture, p = self._pending.popleft()
            self.tracker.correct(p, measurement_std(float(np.hypot(*p))), t_capture)
        return self.tracker.estimate()

    def _measure(self, reading: SensorReading) -> np.ndarray | None:
        raise NotImplementedError

    def close(self) -> None:
        pass


class VisionObserver(_FrameObserver):
    """Render → detect → project → track."""

    def __init__(self, model, config: VisionConfig) -> None:
        super().__init__(config)
        self.cameras = config.cameras()
        self.rig = CameraRig(model, self.cameras)
        self.detector = BallDetector()
        self.pose = CameraPoseEstimator(self.cameras)
        self._alternate = "bottom"
        self.last_frame: tuple[str, np.ndarray] | None = None  # (camera, rgb), for debugging views
        self.last_detection = None

    def _start(self, reading: SensorReading) -> None:
        self.pose.reset(reading)
        self._alternate = "bottom"  # per episode: which camera a lost ball is looked for in next
        self.last_frame = self.last_detection = None

    def choose_camera(self) -> str:
        """The camera that should see the predicted ball (bottom preferred); alternate when lost."""
        est = self.tracker.estimate()
        if self.tracker.initialized:
            p = np.array((est.position[0], est.position[1], 0.05))
            for name in ("bottom", "top"):
                pose = self.pose.camera_pose(name)
                pixel = self.cameras[name].project(pose.rotation.T @ (p - pose.position))
                spec = self.cameras[name]
                if pixel is not None and 0 <= pixel[0] < spec.width and 0 <= pixel[1] < spec.height:
                    return name
        self._alternate = "top" if self._alternate == "bottom" else "bottom"
        return self._alternate

    def _measure(self, reading: SensorReading) -> np.ndarray | None:
        self.pose.update(reading)
        camera = self.choose_camera()
        rgb = self.rig.render(self.sim.data, camera)
        spec, pose = self.cameras[camera], self.pose.camera_pose(camera)
        det = self.detector.detect(rgb, lambda u, v: expected_radius_px(spec, pose, u, v))
        self.last_frame, self.last_detection = (camera, rgb), det
        if det is None:
            return None
        return ball_on_ground(det, spec, pose)

    def close(self) -> None:
        self.rig.close()


class VisionModelObserver(_FrameObserver):
    """Measurements drawn from the fitted error model around the true ball."""

    def __init__(self, config: VisionConfig, error_model: VisionErrorModel | None = None) -> None:
        super().__init__(config)
        self.error_model = error_model or VisionErrorModel.load()

    def _measure(self, reading: SensorReading) -> np.ndarray | None:
        p_world, _ = self.sim.ball_xy_and_velocity()
        return self.error_model.sample(self.frame.to_robot(p_world), self.rng)


def make_ball_observer(mode: str, model, config: VisionConfig | None = None):
    """The observer for ``ball_obs=mode``; ``ValueError`` naming the argument otherwise."""
    config = config or VisionConfig()
    if mode == "oracle":
        return OracleObserver()
    if mode == "vision":
        return VisionObserver(model, config)
    if mode == "vision_model":
        return VisionModelObserver(config)
    raise ValueError(f"ball_obs must be one of {BALL_OBS_MODES}, got {mode!r}")
