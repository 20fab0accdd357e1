"""``nao-kick vision``: annotated camera frames and a short video of the vision pipeline in an episode.

The robot stands (``stand`` controller); half a second in, the ball is rolled away from the robot so the
tracker has something to follow. Each camera frame is annotated with the detection (green circle), the
tracker's estimate projected back through the *estimated* camera pose (red cross) and the truth through the
true camera pose (blue cross).
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.vision.observers import VisionObserver

GREEN, RED, BLUE = (0, 220, 0), (255, 40, 40), (60, 120, 255)


def _cross(img: np.ndarray, uv: tuple[float, float] | None, color: tuple[int, int, int]) -> None:
    if uv is None or not (0 <= uv[0] < img.shape[1] and 0 <= uv[1] < img.shape[0]):
        return
    cv2.drawMarker(img, (round(uv[0] - 0.5), round(uv[1] - 0.5)), color, cv2.MARKER_CROSS, 12, 2)


def run_episode(out_dir: Path, seed: int = 0, noise: str = "nominal", roll_speed: float = 1.0,
                duration_s: float = 2.0) -> dict:
    """One episode; writes ``frames/NNNN_<camera>.png``, ``vision.mp4`` and ``summary.json`` into ``out_dir``."""
    out_dir = Path(out_dir)
    frames_dir = out_dir / "frames"
    frames_dir.mkdir(parents=True, exist_ok=True)
    env = NaoKickEnv(noise=noise, ball_obs="vision", max_episode_s=duration_s)
    observer = env.ball_observer
    assert isinstance(observer, VisionObserver)
    env.reset(seed=seed)
    action = np.zeros(env.action_space.shape, np.float32)
    size = (observer.cameras["top"].width, observer.cameras["top"].height)
    writer = cv2.VideoWriter(str(out_dir / "vision.mp4"), cv2.VideoWriter_fourcc(*"mp4v"), 30.0, size)
    errors, seen = [], 0
    rolled = False
    while True:
        if not rolled and env.sim.time >= 0.5:
            p, _ = env.sim.ball_xy_and_velocity()
            direction = env._robot_rot @ np.array((1.0, 0.0))
            env.sim.place_ball(p, roll_speed * direction)
            rolled = True
        frames_before = observer.frames
        _, _, terminated, truncated, _ = env.step(action)
        if observer.frames != frames_before and observer.last_frame is not None:
            camera, rgb = observer.last_frame
            img = np.ascontiguousarray(rgb)
            spec = observer.cameras[camera]
            det = observer.last_detection
            if det is not None:
                cv2.circle(img, (round(det.u - 0.5), round(det.v - 0.5)), max(round(det.radius), 1), GREEN, 1)
                seen += 1
            est = observer.tracker.estimate()
            pose = observer.pose.camera_pose(camera)
            if observer.tracker.initialized:
                p_est = np.array((est.position[0], est.position[1], 0.05))
                _cross(img, spec.project(pose.rotation.T @ (p_est - pose.position)), RED)
            rot, pos = observer.rig.true_pose(env.sim.data, camera)
            _cross(img, spec.project(rot.T @ (env.sim.ball_position() - pos)), BLUE)
            cv2.putText(img, f"{camera} t={env.sim.time:.2f}s", (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255,) * 3, 1)
            bgr = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
            cv2.imwrite(str(frames_dir / f"{observer.frames:04d}_{camera}.png"), bgr)
            writer.write(cv2.resize(bgr, size, interpolation=cv2.INTER_NEAREST))
            truth = env._robot_rot.T @ (env.sim.ball_xy_and_velocity()[0] - env._robot_origin)
            if observer.tracker.initialized:
                errors.append(float(np.hypot(*(est.position - truth))))
        if terminated or truncated:
            break
    writer.release()
    env.close()
    summary = {"seed": seed, "noise": noise, "roll_speed_mps": roll_speed, "frames": observer.frames,
               "detections": seen, "tracker_error_m_median": float(np.median(errors)) if errors else None,
               "tracker_error_m_max": float(np.max(errors)) if errors else None}
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary


def run(out_dir: Path, episodes: int = 1, seed: int = 0, noise: str = "nominal") -> list[dict]:
    if episodes < 1:
        raise ValueError(f"episodes must be ≥ 1, got {episodes}")
    return [run_episode(Path(out_dir) / f"episode_{seed + k:03d}" if episodes > 1 else Path(out_dir), seed + k, noise)
            for k in range(episodes)]
