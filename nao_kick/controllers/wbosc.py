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
accelerates a higher-priority task. Γ = Σ Γ_k (+ Γ₀ under a CoP bound, below).

The support constraint alone lets the ground pull and twist: on one foot the solution may ask the ground for a
CoP far outside the sole (up to 0.5 m in the randomized robot's kicks), which the real foot answers by tipping
onto an edge. With ``cop_box`` the single support sole's CoP p = (−m_y, m_x)/f_z (its contact wrench F_s = F₀ − G Γ,
sole axes) is kept in the box: each violated bound becomes an equality a·F_s = 0 on Γ, C Γ = d, solved above every
task (Γ₀ = W Cᵀ (C W Cᵀ)⁻¹ d, N₀ = I − W Cᵀ (C W Cᵀ)⁻¹ C), and the tasks are solved again under it; an axis the
new solution leaves is bounded the same way (at most three passes of the task loop). A bound, once set, holds for
the cycle (an equality, not an inequality).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from nao_kick.controllers.tasks import Task
from nao_kick.robot.dynamics import NaoDynamics

REGULARIZATION = 1e-10  # relative damping of Φ* and of the task-space inertias (exactness ~ this)
PINV_CUTOFF = 1e-9  # relative eigenvalue cut-off of the last task's pseudo-inverse


@dataclass
class WboscSolution:
    torque: np.ndarray  # (25,) actuated torques [N·m], LoLA order
    task_torques: list[np.ndarray]  # per task, in priority order (a bound CoP adds its Γ₀ to their sum)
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


def _prioritize(tasks: list[Task], terms: list[tuple[np.ndarray, np.ndarray]], W: np.ndarray, torque: np.ndarray,
                projector: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """The tasks' torques in priority order, from the torque and null-space projector of what is above them;
    ``terms``: each task's T = J P and the residual ẍ* − c at zero torque."""
    task_torques = []
    last = len(tasks) - 1
    for k, (task, (T, residual0)) in enumerate(zip(tasks, terms, strict=True)):
        residual = residual0 - T @ torque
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
    return torque, task_torques


def _cop_rows(force: np.ndarray, yaw: float, cop_box: tuple[np.ndarray, np.ndarray], bounded: dict[int, np.ndarray]
              ) -> bool:
    """Add to ``bounded`` (axis → row a with a·F_s = 0) the CoP bounds that ``force`` (the sole's wrench, world axes
    at its origin) violates on axes not yet bounded; whether any was added."""
    c, s = math.cos(yaw), math.sin(yaw)
    ex, ey, ez = np.array((c, s, 0.0)), np.array((-s, c, 0.0)), np.array((0.0, 0.0, 1.0))
    fz = float(ez @ force[:3])
    if fz <= 0.0:  # the foot is pulled, not pressed: no CoP to bound
        return False
    cop = (-float(ey @ force[3:6]) / fz, float(ex @ force[3:6]) / fz)
    added = False
    for axis, moment_row in ((0, -ey), (1, ex)):  # p_x f_z = −m_y, p_y f_z = m_x
        if axis in bounded:
            continue
        lo, hi = cop_box[0][axis], cop_box[1][axis]
        bound = hi if cop[axis] > hi else lo if cop[axis] < lo else None
        if bound is not None:
            bounded[axis] = np.concatenate((-bound * ez, moment_row))
            added = True
    return added


def solve(dyn: NaoDynamics, contact_frames: list[int], tasks: list[Task],
          contact_acceleration: np.ndarray | None = None,
          cop_box: tuple[np.ndarray, np.ndarray] | None = None) -> WboscSolution:
    """Torques for ``tasks`` (highest priority first) under the support constraint; ``dyn.update`` first.
    ``contact_acceleration``: the support frames' desired accelerations (6 per frame; default 0). ``cop_box``:
    (lo, hi) [m] of the CoP in the sole frame of a single support foot (x forward, y left, turned by the sole's
    yaw), enforced above every task; None, or two support feet: the CoP is left free."""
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
    terms = []
    for task in tasks:
        J = task.compute_jacobian(dyn)
        terms.append((J @ P, task.desired_acceleration(dyn, J) - (J @ qdd0 + task.compute_drift(dyn))))
    torque, task_torques = _prioritize(tasks, terms, W, np.zeros(n_act), np.eye(n_act))
    G = lam_s @ AJt.T[:, act]  # F_s = F₀ − G Γ
    force0 = lam_s @ (AJt.T @ dyn.nle - Js_drift)
    if cop_box is not None and len(contact_frames) == 1:
        rotation = dyn.frame_pose(contact_frames[0]).rotation
        yaw = math.atan2(rotation[1, 0], rotation[0, 0])
        bounded: dict[int, np.ndarray] = {}
        while _cop_rows(force0 - G @ torque, yaw, cop_box, bounded):  # at most twice: x, then y (or both at once)
            rows = np.zeros((len(bounded), len(force0)))
            rows[:, :6] = np.array(list(bounded.values()))
            C, d = rows @ G, rows @ force0
            WCt = W @ C.T
            gain = WCt @ np.linalg.inv(C @ WCt)
            torque, task_torques = _prioritize(tasks, terms, W, gain @ d, np.eye(n_act) - gain @ C)
    qdd = P @ torque + qdd0
    return WboscSolution(torque, task_torques, qdd, P, qdd0, force0 - G @ torque)
