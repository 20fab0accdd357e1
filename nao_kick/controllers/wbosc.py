"""The Whole-Body Operational Space Controller (after Sentis): strict task priorities by dynamically
consistent null-space projection, under the support contact constraint.

Dynamics with the support constraint J_s (contact frames, plus the hip yaw-pitch coupling row):

    A q̈ + b + g = Uᵀ Γ + J_sᵀ F_s,   J_s q̈ + J̇_s v = 0
    N_s = I − Ā_s J_s,   Ā_s = A⁻¹ J_sᵀ Λ_s,   Λ_s = (J_s A⁻¹ J_sᵀ)⁻¹
    q̈ = P Γ + q̈₀,   P = A⁻¹ N_sᵀ Uᵀ,   q̈₀ = −A⁻¹ N_sᵀ (b + g) − Ā_s J̇_s v

A task k has ẍ_k = T_k Γ + c_k with T_k = J_k P (Sentis: T_k = J*_k Φ*, Φ* = U N_s A⁻¹ N_sᵀ Uᵀ) and
c_k = J_k q̈₀ + J̇_k v. Tasks are solved in priority order with the metric W = Φ*⁺:

    T̃_k = T_k N_{k−1},   Γ_k = N_{k−1} W T̃_kᵀ (T̃_k W T̃_kᵀ)⁺ (ẍ*_k − c_k − T_k Σ_{j<k} Γ_j)
    N_k = N_{k−1} (I − W T̃_kᵀ (T̃_k W T̃_kᵀ)⁺ T̃_k)

so T_j Γ_k = 0 for j < k (the projector acts on the left, whatever the inverse): a task's torque never
accelerates a higher-priority task. Γ = Σ Γ_k.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nao_kick.controllers.tasks import Task
from nao_kick.robot.dynamics import NaoDynamics

REGULARIZATION = 1e-10  # relative damping of Φ* and of the task-space inertias (exactness ~ this)
PINV_CUTOFF = 1e-9  # relative eigenvalue cut-off of the last task's pseudo-inverse


@dataclass
class WboscSolution:
    torque: np.ndarray  # (25,) actuated torques [N·m], LoLA order
    task_torques: list[np.ndarray]  # per task, in priority order
    qdd: np.ndarray  # (nv,) constrained accelerations the torque produces
    P: np.ndarray  # q̈ = P Γ + qdd0
    qdd0: np.ndarray
    contact_force: np.ndarray = field(default_factory=lambda: np.zeros(0))  # F_s (constraint forces)


def _psd_pinv(mat: np.ndarray) -> np.ndarray:
    """Pseudo-inverse of a symmetric positive semi-definite matrix (eigen-decomposition, relative cut-off)."""
    w, vec = np.linalg.eigh(0.5 * (mat + mat.T))
    keep = w > PINV_CUTOFF * max(w[-1], 1e-300)
    return (vec[:, keep] / w[keep]) @ vec[:, keep].T


def support_jacobian(dyn: NaoDynamics, contact_frames: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Stacked support constraint (6 rows per contact foot + the coupling row) and its drift J̇_s v."""
    rows = [dyn.frame_jacobian(f) for f in contact_frames] + [dyn.coupling_row]
    drift = [dyn.frame_drift(f) for f in contact_frames] + [np.zeros(len(dyn.coupling_row))]
    return np.vstack(rows), np.concatenate(drift)


def solve(dyn: NaoDynamics, contact_frames: list[int], tasks: list[Task],
          contact_acceleration: np.ndarray | None = None) -> WboscSolution:
    """Torques for ``tasks`` (highest priority first) under the support constraint; ``dyn.update`` first.
    ``contact_acceleration``: the support frames' desired accelerations (6 per frame; default 0)."""
    A_inv = dyn.M_inv
    Js, Js_drift = support_jacobian(dyn, contact_frames)
    if contact_acceleration is not None:
        Js_drift = Js_drift.copy()
        Js_drift[:len(contact_acceleration)] -= contact_acceleration
    AJt = A_inv @ Js.T
    support_inertia = Js @ AJt
    try:
        lam_s = np.linalg.inv(support_inertia)
    except np.linalg.LinAlgError:  # a singular support (a stretched leg): damped, approximately consistent
        lam_s = np.linalg.inv(support_inertia + (1e-9 * np.trace(support_inertia)) * np.eye(len(Js)))
    Abar = AJt @ lam_s  # dynamically consistent inverse of J_s
    Ainv_NsT = A_inv - Abar @ AJt.T  # A⁻¹ N_sᵀ = A⁻¹ − A⁻¹ J_sᵀ Λ_s J_s A⁻¹
    act = dyn.lola_v
    P = Ainv_NsT[:, act]  # A⁻¹ N_sᵀ Uᵀ: Uᵀ selects the actuated columns
    qdd0 = -(Ainv_NsT @ dyn.nle) - Abar @ Js_drift
    phi = P[act]  # Φ* = U A⁻¹ N_sᵀ Uᵀ
    n_act = len(act)
    # Φ* is singular in double support (internal forces between the feet move nothing): a small damping
    # keeps W = (Φ* + εI)⁻¹ equal to Φ*⁺ on the range of Φ*, where every task torque lies.
    W = np.linalg.inv(phi + (REGULARIZATION * np.trace(phi) / n_act) * np.eye(n_act))

    projector = np.eye(n_act)
    torque = np.zeros(n_act)
    task_torques = []
    last = len(tasks) - 1
    for k, task in enumerate(tasks):
        J = task.compute_jacobian(dyn)
        T = J @ P
        residual = task.desired_acceleration(dyn, J) - (J @ qdd0 + task.compute_drift(dyn)) - T @ torque
        T_tilde = T @ projector
        WTt = W @ T_tilde.T
        inertia = T_tilde @ WTt
        if k == last:  # typically the posture: rank-deficient once projected, so a true pseudo-inverse
            lam = _psd_pinv(inertia)
        else:
            lam = np.linalg.inv(inertia + (REGULARIZATION * np.trace(inertia) / task.dim + 1e-14) * np.eye(task.dim))
        gain = WTt @ lam  # dynamically consistent generalized inverse of T̃
        gamma = projector @ (gain @ residual)
        if k < last:
            projector = projector - (projector @ gain) @ T_tilde
        torque = torque + gamma
        task_torques.append(gamma)
    qdd = P @ torque + qdd0
    force = lam_s @ (AJt.T @ (dyn.nle - dyn.U.T @ torque) - Js_drift)
    return WboscSolution(torque, task_torques, qdd, P, qdd0, force)
