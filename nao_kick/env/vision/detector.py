"""Finding the SPL ball (white with black patches) on the green carpet with OpenCV.

1. Pixels are classified by RGB: *white* (every channel bright), *black* (every channel dark). Only the
   ball has black on the field (robot plastic is grey, lines and goals white, the hall light).
2. Each black blob seeds a region of interest; inside it the white-or-black component containing the blob
   is the ball candidate, whatever part of it is occluded (by a foot) or cut by the image border.
3. A circle is fitted to the candidate's outline where it borders the carpet (not the image border, not an
   occluder), by algebraic least squares with a round of outlier trimming, for a sub-pixel centre and
   radius. A poor fit (a field line touching the ball) is redone with RANSAC after a morphological opening
   that cuts thin lines away.
4. A candidate is a ball only if its circle is filled mostly by white and black pixels with both present;
   otherwise the detector reports no ball.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

_MAX_FIT_POINTS = 40  # outline points used by the circle fit (evenly subsampled)
_PROBE_PX = 2.5  # outline points are kept if the pixel this far outside is carpet
_GREEN_MARGIN = 25  # carpet: green exceeds red and blue by this much
_CLEAN_FIT_SCORE = 0.8  # below this inlier fraction the candidate is refitted with field lines cut away


@dataclass(frozen=True)
class Detection:
    """A ball in an image: circle centre (u, v) and radius [px] (pixel centres at i + 0.5)."""

    u: float
    v: float
    radius: float
    score: float  # fraction of outline points on the fitted circle


@dataclass(frozen=True)
class DetectorParams:
    white_min_v: int = 135  # every RGB channel at least this (the ball's shaded side included)
    black_max_v: int = 60  # every RGB channel at most this
    min_black_area: int = 2  # [px]
    min_radius: float = 2.0  # [px]
    max_radius: float = 200.0  # [px]
    min_outline_points: int = 8
    min_inlier_fraction: float = 0.35
    min_ball_fill: float = 0.6  # white-or-black fraction inside the fitted circle
    min_black_fill: float = 0.04
    min_white_fill: float = 0.10
    max_candidates: int = 4


def fit_circle(points: np.ndarray) -> tuple[float, float, float]:
    """Algebraic (Kåsa) least-squares circle through points (N, 2): centre x, y and radius."""
    n = len(points)
    mean = np.add.reduce(points, axis=0) / n
    a = np.empty((n, 3))
    a[:, :2] = points - mean  # centred: the normal equations decouple (Σx = Σy = 0)
    a[:, 2] = a[:, 0] ** 2 + a[:, 1] ** 2
    (sxx, sxy, bx), (_, syy, by), (_, _, _) = (a.T @ a).tolist()
    det = sxx * syy - sxy * sxy
    mx, my = mean.tolist()
    if det <= 1e-12:
        return mx, my, 0.0
    cx, cy = 0.5 * (bx * syy - by * sxy) / det, 0.5 * (sxx * by - sxy * bx) / det
    return cx + mx, cy + my, math.sqrt(max(float(a[:, 2].sum()) / n + cx * cx + cy * cy, 0.0))


def _borders_carpet(roi: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Which outline points (ROI pixel coordinates, int) have carpet just outside them (not an occluder)."""
    if len(pts) == 0:
        return np.zeros(0, bool)
    # (ufuncs rather than mean/clip: these run on ~40 points, where numpy's wrappers cost more than the work)
    normal = pts - np.add.reduce(pts, axis=0) / len(pts)
    scale = _PROBE_PX / (np.maximum.reduce(np.abs(normal), axis=1) + 1e-9)
    probe = pts + np.rint(normal * scale[:, None]).astype(pts.dtype)
    h, w = roi.shape[:2]
    px = np.minimum(np.maximum(probe[:, 0], 0), w - 1)
    py = np.minimum(np.maximum(probe[:, 1], 0), h - 1)
    rgb = roi[py, px].astype(np.int16)
    g = rgb[:, 1]
    return (g - rgb[:, 0] > _GREEN_MARGIN) & (g - rgb[:, 2] > _GREEN_MARGIN)


def ransac_circle(points: np.ndarray, tolerance: float, radius_range: tuple[float, float] | None = None,
                  hypotheses: int = 32) -> np.ndarray:
    """Inlier mask of the circle through 3 of ``points`` (N, 2) that most points lie on (within
    ``tolerance`` [px]), its radius in ``radius_range`` if given. Deterministic: the triplets depend only
    on N."""
    n = len(points)
    idx = np.random.default_rng(n).integers(0, n, (hypotheses, 3))
    a, b, c = points[idx[:, 0]], points[idx[:, 1]], points[idx[:, 2]]
    # circumcentre of each triangle
    d = 2.0 * (a[:, 0] * (b[:, 1] - c[:, 1]) + b[:, 0] * (c[:, 1] - a[:, 1]) + c[:, 0] * (a[:, 1] - b[:, 1]))
    ok = np.abs(d) > 1e-9
    d = np.where(ok, d, 1.0)
    sa, sb, sc = (a * a).sum(1), (b * b).sum(1), (c * c).sum(1)
    ux = (sa * (b[:, 1] - c[:, 1]) + sb * (c[:, 1] - a[:, 1]) + sc * (a[:, 1] - b[:, 1])) / d
    uy = (sa * (c[:, 0] - b[:, 0]) + sb * (a[:, 0] - c[:, 0]) + sc * (b[:, 0] - a[:, 0])) / d
    r = np.hypot(a[:, 0] - ux, a[:, 1] - uy)
    if radius_range is not None:
        ok &= (r >= radius_range[0]) & (r <= radius_range[1])
    dist = np.abs(np.hypot(points[None, :, 0] - ux[:, None], points[None, :, 1] - uy[:, None]) - r[:, None])
    counts = np.where(ok, (dist <= tolerance).sum(1), -1)
    return dist[int(np.argmax(counts))] <= tolerance


class BallDetector:
    """Stateless SPL-ball detector; ``detect`` returns the best ball or ``None``.

    Black blobs are found on the whole image (an empty frame costs two OpenCV calls); the rest runs in a
    region around each blob.
    """

    def __init__(self, params: DetectorParams | None = None) -> None:
        self.p = params or DetectorParams()
        self._kernel = np.ones((3, 3), np.uint8)

    def detect(self, rgb: np.ndarray, expected_radius: Callable[[float, float], float | None] | None = None
               ) -> Detection | None:
        """The best ball in ``rgb``, or ``None``. ``expected_radius(u, v)`` [px], if given, is the radius a
        ball at pixel (u, v) would have (from the camera pose): circles off by more than 30 % are rejected."""
        p = self.p
        h, w = rgb.shape[:2]
        # search on the green channel alone (every dark pixel has a dark green); refine per region below
        _, dark = cv2.threshold(cv2.extractChannel(rgb, 1), p.black_max_v, 255, cv2.THRESH_BINARY_INV)
        if cv2.countNonZero(dark) == 0:
            return None
        blobs, _ = cv2.findContours(dark, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        blobs = sorted(blobs, key=len, reverse=True)[: p.max_candidates]
        best: Detection | None = None
        for blob in blobs:
            x, y, bw, bh = cv2.boundingRect(blob)
            if best is not None and (x + bw / 2 - best.u) ** 2 + (y + bh / 2 - best.v) ** 2 <= (1.5 * best.radius) ** 2:
                continue  # another patch (or a shaded rim pixel) of the ball already found
            size = max(bw, bh)
            # a black patch spans at least half the ball's width: the ball lies within one patch size of it
            margin = size + 4
            x0, y0 = max(x - margin, 0), max(y - margin, 0)
            x1, y1 = min(x + bw + margin, w), min(y + bh + margin, h)
            roi = rgb[y0:y1, x0:x1]
            black = cv2.inRange(roi, (0, 0, 0), (p.black_max_v,) * 3)
            patch = black[y - y0:y - y0 + bh, x - x0:x - x0 + bw]
            first = int(np.argmax(patch))  # a black pixel of this patch at full resolution
            if patch.flat[first] == 0:
                continue
            seed = (x - x0 + first % patch.shape[1], y - y0 + first // patch.shape[1])
            r_exp = expected_radius(x + bw / 2, y + bh / 2) if expected_radius is not None else None
            det = self._fit_candidate(roi, black, seed, x0, y0, (w, h), size, r_exp)
            if det is not None and (best is None or det.score > best.score):
                best = det
        return best

    def _fit_candidate(self, roi: np.ndarray, black: np.ndarray, seed: tuple[int, int], x0: int, y0: int,
                       image_size: tuple[int, int], patch_size: int, r_exp: float | None) -> Detection | None:
        white = cv2.inRange(roi, (self.p.white_min_v,) * 3, (255, 255, 255))
        ball = cv2.morphologyEx(cv2.bitwise_or(white, black), cv2.MORPH_CLOSE, self._kernel)
        radius_range = None if r_exp is None else (0.7 * r_exp - 1.0, 1.3 * r_exp + 1.0)
        det = self._fit_mask(roi, ball.copy(), black, seed, x0, y0, image_size, radius_range)
        if det is None or det.score < _CLEAN_FIT_SCORE:
            # A field line or an occluder on the outline: fit robustly (RANSAC) to the outline after an opening
            # with a disc about half the patch size, which cuts lines away (they are thinner than the ball).
            k = int(np.clip(patch_size // 2, 3, 15)) | 1
            opened = cv2.morphologyEx(ball, cv2.MORPH_OPEN, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)))
            retry = self._fit_mask(roi, opened, black, seed, x0, y0, image_size, radius_range, robust=True)
            if retry is not None:  # its outline is the carpet border only: scores are not comparable
                det = retry
        return det

    def _fit_mask(self, roi: np.ndarray, ball: np.ndarray, black: np.ndarray, seed: tuple[int, int], x0: int,
                  y0: int, image_size: tuple[int, int], radius_range: tuple[float, float] | None,
                  robust: bool = False) -> Detection | None:
        """Fit the circle to the component of ``ball`` (modified) that holds the black seed pixel."""
        p = self.p
        if ball[seed[1], seed[0]] == 0:  # the seed is dark but not black (e.g. a shadowed robot part)
            return None
        cv2.floodFill(ball, None, seed, 128)
        component = cv2.compare(ball, 128, cv2.CMP_EQ)
        contours, _ = cv2.findContours(component, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        if not contours:
            return None
        pts = max(contours, key=len)[:, 0, :] + (x0, y0)
        w, h = image_size
        inside = (pts[:, 0] > 0) & (pts[:, 1] > 0) & (pts[:, 0] < w - 1) & (pts[:, 1] < h - 1)
        outline = pts[inside]
        outline = outline[:: max(1, len(outline) // _MAX_FIT_POINTS)]
        # drop the outline along an occluder (a foot): only carpet borders the ball
        outline = outline[_borders_carpet(roi, outline - (x0, y0))].astype(np.float64)
        if len(outline) < p.min_outline_points:
            return None
        if robust:
            inliers = outline[ransac_circle(outline, 1.5, radius_range)]
        else:
            cx, cy, r = fit_circle(outline)
            d = np.abs(np.hypot(outline[:, 0] - cx, outline[:, 1] - cy) - r)
            inliers = outline[d <= max(1.5, 0.15 * r)]  # pixel quantization: ±1 px on small balls
        if len(inliers) < p.min_outline_points:
            return None
        if robust or len(inliers) < len(outline):  # refit on the inliers (unchanged when all are)
            cx, cy, r = fit_circle(inliers)
        r += 0.5  # the contour runs along the outermost ball pixels: the edge lies half a pixel further out
        score = len(inliers) / len(outline)
        if not (p.min_radius <= r <= p.max_radius) or score < p.min_inlier_fraction:
            return None
        if radius_range is not None and not radius_range[0] <= r <= radius_range[1]:
            return None
        if not self._filled_like_a_ball(component, black, cx - x0, cy - y0, r):
            return None
        return Detection(cx + 0.5, cy + 0.5, r, score)

    def _filled_like_a_ball(self, component: np.ndarray, black: np.ndarray, cx: float, cy: float, r: float) -> bool:
        """Inside the circle (within the ROI), is the candidate mostly white-and-black with both present?"""
        inside = np.zeros_like(component)
        cv2.circle(inside, (round(cx), round(cy)), max(round(0.85 * r), 1), 255, -1)
        fill = cv2.mean(component, mask=inside)[0] / 255.0
        black_fill = cv2.mean(black, mask=inside)[0] / 255.0
        white_fill = fill - black_fill
        return (fill >= self.p.min_ball_fill and black_fill >= self.p.min_black_fill
                and white_fill >= self.p.min_white_fill)
