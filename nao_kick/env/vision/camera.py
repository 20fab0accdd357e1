"""The NAO's two cameras: intrinsics, frames, and offscreen rendering of their images.

Pixel coordinates (u, v) are continuous with pixel centres at i + 0.5, u right, v down. The optical frame is
x right, y down, z forward; the NAO camera frame (URDF ``Camera*_frame``) is x forward, y left, z up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from nao_kick.env.rendering import make_renderer
from nao_kick.robot import nao_v5 as nao


@dataclass(frozen=True)
class CameraSpec:
    """One camera: its MuJoCo camera, its URDF frame and image size [px]."""

    name: str  # "top" | "bottom"
    mj_camera: str
    frame: str
    width: int
    height: int

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0 or self.width * 3 != self.height * 4:
            raise ValueError(f"camera {self.name}: image size must be positive and 4:3, got {self.width}×{self.height}")

    @property
    def focal_px(self) -> float:
        """Focal length [px] (square pixels), from the vertical field of view."""
        return (self.height / 2) / math.tan(math.radians(nao.CAMERA_FOVY_DEG) / 2)

    def project(self, p_cam: np.ndarray) -> tuple[float, float] | None:
        """Pixel of a point given in the NAO camera frame [m]; ``None`` behind the camera."""
        if p_cam[0] <= 1e-6:
            return None
        f = self.focal_px
        return self.width / 2 - f * p_cam[1] / p_cam[0], self.height / 2 - f * p_cam[2] / p_cam[0]


def default_cameras(top: tuple[int, int] = (640, 480), bottom: tuple[int, int] = (320, 240)) -> dict[str, CameraSpec]:
    """The NAO V5 cameras at the given resolutions (width, height)."""
    return {"top": CameraSpec("top", "CameraTop", "CameraTop_frame", *top),
            "bottom": CameraSpec("bottom", "CameraBottom", "CameraBottom_frame", *bottom)}


class CameraRig:
    """Renders camera images from a simulation, one renderer per image size, reused across frames and episodes."""

    def __init__(self, model: mujoco.MjModel, cameras: dict[str, CameraSpec]) -> None:
        self.model, self.cameras = model, cameras
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
        for spec in cameras.values():
            key = (spec.height, spec.width)
            if key not in self._renderers:
                self._renderers[key] = make_renderer(model, *key)

    def render(self, data: mujoco.MjData, camera: str) -> np.ndarray:
        """RGB image (height, width, 3) uint8 of ``camera`` ("top" | "bottom")."""
        spec = self.cameras[camera]
        renderer = self._renderers[(spec.height, spec.width)]
        renderer.update_scene(data, camera=spec.mj_camera)
        return renderer.render()

    def true_pose(self, data: mujoco.MjData, camera: str) -> tuple[np.ndarray, np.ndarray]:
        """World rotation and position of the camera's NAO frame (ground truth, for tests and benchmarks)."""
        site = self.model.site(self.cameras[camera].frame).id
        return data.site_xmat[site].reshape(3, 3).copy(), data.site_xpos[site].copy()

    def close(self) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()


def sphere_image(spec: CameraSpec, p_cam: np.ndarray, radius: float) -> tuple[float, float, float] | None:
    """Exact image of a sphere centred at ``p_cam`` (NAO camera frame) [m]: the centre of its elliptical
    silhouette (u, v) and its radial semi-axis [px]. ``None`` if the camera is inside or behind it."""
    dist = float(np.linalg.norm(p_cam))
    if dist <= radius or p_cam[0] <= 0:
        return None
    theta = math.acos(p_cam[0] / dist)  # polar angle from the optical axis
    alpha = math.asin(radius / dist)  # angular radius
    if theta + alpha >= math.pi / 2:
        return None
    f = spec.focal_px
    lateral = math.hypot(p_cam[1], p_cam[2])
    azimuth = (-p_cam[1] / lateral, -p_cam[2] / lateral) if lateral > 1e-12 else (1.0, 0.0)  # image right, down
    near, far = math.tan(theta - alpha), math.tan(theta + alpha)
    rho = f * (near + far) / 2
    return spec.width / 2 + rho * azimuth[0], spec.height / 2 + rho * azimuth[1], f * (far - near) / 2


def sphere_from_image(spec: CameraSpec, u: float, v: float, radius_px: float, radius: float
                      ) -> tuple[np.ndarray, float]:
    """Invert ``sphere_image``: unit direction to the sphere centre (NAO camera frame) and its distance [m]."""
    f = spec.focal_px
    du, dv = u - spec.width / 2, v - spec.height / 2
    rho = math.hypot(du, dv) / f
    r = radius_px / f
    near, far = math.atan(rho - r), math.atan(rho + r)
    theta, alpha = (near + far) / 2, max((far - near) / 2, 1e-6)
    azimuth = (du, dv) if rho > 1e-12 else (0.0, 0.0)
    norm = math.hypot(*azimuth) or 1.0
    s = math.sin(theta)
    direction = np.array((math.cos(theta), -s * azimuth[0] / norm, -s * azimuth[1] / norm))
    return direction, radius / math.sin(alpha)
