"""``nao-kick bench vision`` and ``nao-kick vision fit-model``: per-frame measurements of the vision pipeline.

A measurement: the robot stands in ``home`` (fresh sensor biases every sample), the ball lies still at a
random distance and bearing (robot frame), the camera that sees it is rendered, the ball detected and
projected through the robot's *estimated* camera pose. The same measurements give the benchmark's
figures (render and detect time, detection rate, position error by distance) and the ``vision_model``
error model.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass

import numpy as np

from nao_kick.env import mjcf
from nao_kick.env.sensors.noise import noise_level
from nao_kick.env.sensors.sensors import SensorModel
from nao_kick.env.sim.simulator import NaoSim
from nao_kick.env.vision.camera import CameraRig
from nao_kick.env.vision.detector import BallDetector
from nao_kick.env.vision.error_model import DISTANCE_EDGES, Measurement, VisionErrorModel, bin_statistics
from nao_kick.env.vision.observers import VisionConfig
from nao_kick.env.vision.projection import CameraPoseEstimator, ball_on_ground, expected_radius_px
from nao_kick.robot.timing import TIMING_PRESETS

BENCH_DISTANCE_EDGES = (0.2, 0.5, 1.0, 1.5, 2.0, 3.0)
DETECT_REPEATS = 3  # a frame's detect time is the best of this many runs (the algorithm, not the machine's noise)
_MODEL_DRAWS = 10


@dataclass
class FrameRecord:
    measurement: Measurement
    camera: str
    render_ms: float
    detect_ms: float


class VisionBench:
    """The pipeline's parts on a standing robot, for controlled measurements."""

    def __init__(self, noise: str = "nominal", config: VisionConfig | None = None) -> None:
        self.config = config or VisionConfig()
        self.sim = NaoSim(TIMING_PRESETS["v5"])
        self.cameras = self.config.cameras()
        self.rig = CameraRig(self.sim.model, self.cameras)
        self.detector = BallDetector()
        self.pose = CameraPoseEstimator(self.cameras)
        self.sensors = SensorModel(noise_level(noise), delay=0)

    def start(self, seed: int) -> None:
        """New episode: robot at home, fresh sensor biases, robot frame defined."""
        self.sim.reset()
        self.sim.place_robot(*mjcf.KICK_SCENE_ROBOT_XY, 0.0)
        torso = self.sim.torso_position()
        self.origin = torso[:2].copy()
        self.reading = self.sensors.reset(np.random.default_rng(seed), self.sim)
        self.pose.reset(self.reading)

    def place_ball(self, p_robot: np.ndarray) -> None:
        self.sim.place_ball(self.origin + p_robot)  # the robot faces +x: robot and world axes agree

    def camera_for(self, p_robot: np.ndarray) -> str | None:
        """The camera whose image contains the ball (true poses; bottom preferred)."""
        p_world = np.array((*(self.origin + p_robot), 0.05))
        for name in ("bottom", "top"):
            rot, pos = self.rig.true_pose(self.sim.data, name)
            pixel = self.cameras[name].project(rot.T @ (p_world - pos))
            spec = self.cameras[name]
            if pixel is not None and 0 <= pixel[0] < spec.width and 0 <= pixel[1] < spec.height:
                return name
        return None

    def measure(self, p_robot: np.ndarray) -> FrameRecord | None:
        camera = self.camera_for(p_robot)
        if camera is None:
            return None
        t0 = time.perf_counter()
        rgb = self.rig.render(self.sim.data, camera)
        t1 = time.perf_counter()
        detect_s = []
        for _ in range(DETECT_REPEATS):
            d0 = time.perf_counter()
            det = self.detect(camera, rgb)
            detect_s.append(time.perf_counter() - d0)
        measured = None
        if det is not None:
            p = ball_on_ground(det, self.cameras[camera], self.pose.camera_pose(camera))
            measured = None if p is None else (float(p[0]), float(p[1]))
        return FrameRecord(Measurement((float(p_robot[0]), float(p_robot[1])), measured), camera,
                           (t1 - t0) * 1e3, min(detect_s) * 1e3)

    def detect(self, camera: str, rgb: np.ndarray):
        """Detect as the pipeline does: with the ball size the estimated camera pose expects."""
        spec, pose = self.cameras[camera], self.pose.camera_pose(camera)
        return self.detector.detect(rgb, lambda u, v: expected_radius_px(spec, pose, u, v))

    def close(self) -> None:
        self.rig.close()


def collect(samples: int, seed: int = 0, noise: str = "nominal", distance: tuple[float, float] = (0.2, 3.0),
            bearing_deg: tuple[float, float] = (-25.0, 25.0), config: VisionConfig | None = None,
            progress: bool = False) -> list[FrameRecord]:
    """``samples`` measurements at uniformly random ball positions, one robot episode each."""
    from tqdm import tqdm

    bench = VisionBench(noise, config)
    rng = np.random.default_rng(seed)
    records = []
    for k in tqdm(range(samples), disable=not progress, desc="vision frames", unit="frame"):
        bench.start(seed * 1_000_003 + k)
        d, b = rng.uniform(*distance), math.radians(rng.uniform(*bearing_deg))
        p = np.array((d * math.cos(b), d * math.sin(b)))
        bench.place_ball(p)
        rec = bench.measure(p)
        if rec is not None:
            records.append(rec)
    bench.close()
    return records


def summarize(records: list[FrameRecord]) -> dict:
    """Benchmark figures: timing medians per camera, detection rate, position error by distance bin."""
    out: dict = {"frames": len(records)}
    for cam in ("bottom", "top"):
        rs = [r for r in records if r.camera == cam]
        if rs:
            out[f"{cam}_frames"] = len(rs)
            out[f"{cam}_render_ms_median"] = float(np.median([r.render_ms for r in rs]))
            out[f"{cam}_detect_ms_median"] = float(np.median([r.detect_ms for r in rs]))
    out["detection_rate"] = float(np.mean([r.measurement.measured is not None for r in records]))
    bins = []
    for lo, hi in itertools.pairwise(BENCH_DISTANCE_EDGES):
        rs = [r for r in records if lo <= r.measurement.distance < hi]
        errors = [math.dist(r.measurement.measured, r.measurement.truth) for r in rs if r.measurement.measured]
        rel = [math.dist(r.measurement.measured, r.measurement.truth) / r.measurement.distance
               for r in rs if r.measurement.measured]
        bins.append({"distance_m": [lo, hi], "frames": len(rs),
                     "detection_rate": len(errors) / len(rs) if rs else None,
                     "error_m_median": float(np.median(errors)) if errors else None,
                     "error_m_p95": float(np.percentile(errors, 95)) if errors else None,
                     "error_rel_median": float(np.median(rel)) if rel else None})
    out["by_distance"] = bins
    return out


def run(samples: int = 400, seed: int = 0, noise: str = "nominal") -> dict:
    """Figures for the default cameras: bottom 320×240 (balls up to ≈ 0.7 m), top 640×480 (beyond)."""
    records = collect(samples, seed, noise, progress=True)
    return {"benchmark": "vision", "noise": noise, "samples": samples, **summarize(records)}


def fit_error_model(samples: int = 3000, seed: int = 12345, noise: str = "nominal") -> VisionErrorModel:
    """Fit ``vision_model`` to fresh pipeline measurements (``nao-kick vision fit-model``)."""
    records = collect(samples, seed, noise, distance=(DISTANCE_EDGES[0], DISTANCE_EDGES[-1]), progress=True)
    meta = {"samples": samples, "seed": seed, "noise": noise, "command": "nao-kick vision fit-model"}
    return VisionErrorModel.fit([r.measurement for r in records], meta)


def compare_with_model(model: VisionErrorModel, records: list[FrameRecord], rng: np.random.Generator) -> list[dict]:
    """Per distance bin: statistics of the pipeline's measurements and of the model drawn at the same true
    positions (several draws per position, so the comparison's noise is the pipeline sample's)."""
    vision = bin_statistics([r.measurement for r in records], by_bearing=False)
    sampled = []
    for r in records:
        for _ in range(_MODEL_DRAWS):
            m = model.sample(np.array(r.measurement.truth), rng)
            sampled.append(Measurement(r.measurement.truth, None if m is None else (float(m[0]), float(m[1]))))
    synthetic = bin_statistics(sampled, by_bearing=False)
    rows = []
    for key in sorted(set(vision) & set(synthetic)):
        rows.append({"bin": key, "vision": vision[key], "model": synthetic[key]})
    return rows
