"""Normalized actions ↔ joint targets, LoLA order.

An action a ∈ [−1, 1]²⁵ maps piecewise-linearly onto the joint range with 0 at the home posture:
q = home + a·(upper − home) for a ≥ 0 and q = home + a·(home − lower) for a < 0, so −1/+1 are the joint
limits. Stiffness actions map [−1, 1] → [0, 1].
"""

from __future__ import annotations

import numpy as np

from nao_kick.robot import nao_v5 as nao
from nao_kick.robot.lola import LOLA_JOINTS

HOME = np.array([nao.HOME_POSE[n] for n in LOLA_JOINTS])
LOWER = np.array([nao.joint(n).lower for n in LOLA_JOINTS])
UPPER = np.array([nao.joint(n).upper for n in LOLA_JOINTS])
_SPAN_UP = UPPER - HOME
_SPAN_DOWN = HOME - LOWER
_SPAN_CHANGE = _SPAN_UP - _SPAN_DOWN


def clamp(values: np.ndarray, lower: np.ndarray | float, upper: np.ndarray | float) -> np.ndarray:
    """``np.clip(values, lower, upper)`` (lower ≤ upper; NaN stays NaN; −0.0 at a 0.0 bound comes out +0.0) at a
    quarter of its cost on short arrays."""
    return np.minimum(np.maximum(values, lower), upper)


def action_to_targets(action: np.ndarray, clip: bool = True) -> np.ndarray:
    """Joint targets [rad] from a normalized action (clipped to [−1, 1]; ``clip=False``: already in it)."""
    a = clamp(action, -1.0, 1.0) if clip else action
    return HOME + a * _SPAN_DOWN + np.maximum(a, 0.0) * _SPAN_CHANGE


def targets_to_action(q_target: np.ndarray) -> np.ndarray:
    """The normalized action whose targets are ``q_target`` [rad] (clipped to the joint limits)."""
    d = clamp(q_target, LOWER, UPPER) - HOME
    return d / np.where(d >= 0.0, _SPAN_UP, _SPAN_DOWN)


def action_to_stiffness(action: np.ndarray) -> np.ndarray:
    """Stiffness in [0, 1] from a normalized action in [−1, 1]."""
    return 0.5 * (np.clip(action, -1.0, 1.0) + 1.0)


def stiffness_to_action(stiffness: np.ndarray) -> np.ndarray:
    return 2.0 * np.clip(stiffness, 0.0, 1.0) - 1.0
