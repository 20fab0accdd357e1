"""``vision_model``: a fast statistical stand-in for the rendered vision pipeline, fitted to its measurements.

Per bin of distance and bearing (robot frame) it stores the measurement bias and spread, radial and
tangential [m], and the dropout rate (frames without a detection). It is fitted to per-frame
measurements of the real pipeline (render → detect → project with the robot's estimated camera pose,
nominal sensor noise) by ``nao-kick vision fit-model``, and stored in ``models/vision/vision_model.json``.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from nao_kick.jsonio import write_json_atomic

DISTANCE_EDGES = (0.2, 0.35, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0)  # [m]
BEARING_EDGES_DEG = (-25.0, -12.5, 0.0, 12.5, 25.0)
MIN_SAMPLES_PER_BIN = 5
# The measurements are taken with the head straight, which sees no ball nearer than ≈ 0.2 m or further than
# 25° to the side; the controllers turn the head to the ball, which centres it in the image. ``sample`` gives a
# ball down to this distance [m] or beyond ±25° the statistics of the nearest measured bin.
NEAR_DISTANCE = 0.1


@dataclass
class Measurement:
    """One frame: the true ball (robot frame) and the measured one (``None`` = not detected)."""

    truth: tuple[float, float]
    measured: tuple[float, float] | None

    @property
    def distance(self) -> float:
        return math.hypot(*self.truth)

    @property
    def bearing_deg(self) -> float:
        return math.degrees(math.atan2(self.truth[1], self.truth[0]))

    def error_radial_tangential(self) -> tuple[float, float] | None:
        if self.measured is None:
            return None
        d = np.subtract(self.measured, self.truth)
        radial = np.array(self.truth) / self.distance
        return float(d @ radial), float(radial[0] * d[1] - radial[1] * d[0])


def bin_index(distance: float, bearing_deg: float) -> tuple[int, int] | None:
    """(distance bin, bearing bin) or ``None`` outside the modelled range."""
    i = int(np.searchsorted(DISTANCE_EDGES, distance, side="right")) - 1
    j = int(np.searchsorted(BEARING_EDGES_DEG, bearing_deg, side="right")) - 1
    if not (0 <= i < len(DISTANCE_EDGES) - 1 and 0 <= j < len(BEARING_EDGES_DEG) - 1):
        return None
    return i, j


@dataclass
class BinStats:
    samples: int
    dropout: float
    bias: tuple[float, float]  # radial, tangential [m]
    std: tuple[float, float]  # radial, tangential [m]


def bin_statistics(measurements: list[Measurement], by_bearing: bool = True) -> dict[tuple[int, int], BinStats]:
    """Bias, spread and dropout of measurements, per bin with enough samples (per distance bin only, key
    (i, 0), with ``by_bearing=False``)."""
    groups: dict[tuple[int, int], list[Measurement]] = {}
    for m in measurements:
        key = bin_index(m.distance, m.bearing_deg)
        if key is not None:
            groups.setdefault(key if by_bearing else (key[0], 0), []).append(m)
    stats = {}
    for key, group in groups.items():
        errors = np.array([e for m in group if (e := m.error_radial_tangential()) is not None])
        if len(group) < MIN_SAMPLES_PER_BIN:
            continue
        dropout = 1.0 - len(errors) / len(group)
        if len(errors) >= 2:
            bias, std = tuple(errors.mean(axis=0)), tuple(errors.std(axis=0, ddof=1))
        else:
            bias, std = (0.0, 0.0), (0.0, 0.0)
        stats[key] = BinStats(len(group), dropout, (float(bias[0]), float(bias[1])),
                              (float(std[0]), float(std[1])))
    return stats


class VisionErrorModel:
    """Samples vision measurements from fitted per-bin statistics."""

    def __init__(self, bins: dict[tuple[int, int], BinStats], meta: dict | None = None) -> None:
        self.bins = bins
        self.meta = meta or {}

    @classmethod
    def fit(cls, measurements: list[Measurement], meta: dict | None = None) -> VisionErrorModel:
        return cls(bin_statistics(measurements), meta)

    def sample(self, truth_xy: np.ndarray, rng: np.random.Generator) -> np.ndarray | None:
        """A measured ball position [m] for the true one, or ``None`` (dropout, nearer than ``NEAR_DISTANCE``
        or beyond the measured distances)."""
        distance = math.hypot(truth_xy[0], truth_xy[1])
        bearing = min(max(math.degrees(math.atan2(truth_xy[1], truth_xy[0])), BEARING_EDGES_DEG[0]),
                      BEARING_EDGES_DEG[-1] - 1e-9)
        key = bin_index(max(distance, DISTANCE_EDGES[0]) if distance >= NEAR_DISTANCE else distance, bearing)
        stats = self.bins.get(key) if key is not None else None
        if stats is None or rng.random() < stats.dropout:
            return None
        radial = truth_xy / distance
        tangential = np.array((-radial[1], radial[0]))
        er, et = rng.normal(stats.bias, stats.std)
        return truth_xy + er * radial + et * tangential

    def to_json(self) -> dict:
        return {"distance_edges_m": DISTANCE_EDGES, "bearing_edges_deg": BEARING_EDGES_DEG, "meta": self.meta,
                "bins": [{"distance_bin": i, "bearing_bin": j, **asdict(s)} for (i, j), s in sorted(self.bins.items())]}

    def save(self, path: Path) -> None:
        write_json_atomic(path, self.to_json(), indent=1)

    @classmethod
    def load(cls, path: Path | None = None) -> VisionErrorModel:
        path = Path(path) if path is not None else default_model_path()
        if not path.exists():
            raise FileNotFoundError(f"no vision error model at {path}; create it with `nao-kick vision fit-model`")
        data = json.loads(path.read_text())
        if tuple(data["distance_edges_m"]) != DISTANCE_EDGES or tuple(data["bearing_edges_deg"]) != BEARING_EDGES_DEG:
            raise ValueError(f"{path}: bins differ from this code's; regenerate with `nao-kick vision fit-model`")
        bins = {(b["distance_bin"], b["bearing_bin"]): BinStats(b["samples"], b["dropout"], tuple(b["bias"]),
                                                                tuple(b["std"])) for b in data["bins"]}
        return cls(bins, data.get("meta", {}))


def default_model_path() -> Path:
    return Path(str(resources.files("nao_kick.models") / "vision" / "vision_model.json"))
