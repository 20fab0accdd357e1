"""Rigid-body dynamics of the NAO on Pinocchio, from the project's own model (``nao_kick.robot.urdf``).

Configuration ``q`` (33) = free-flyer (position [m], quaternion x, y, z, w) + 26 joints; velocity ``v`` (32) =
free-flyer (linear, angular, both in the torso frame) + 26 joints. RHipYawPitch is an independent joint here;
its tie to LHipYawPitch (one motor) is a constraint row (``coupling_row``) that joins the contact constraints,
and the actuation matrix ``U`` (25 × 32, LoLA order) gives the shared motor one column acting on LHipYawPitch,
as the simulator's actuator does.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from nao_kick.robot.lola import COUPLED_JOINTS, LOLA_JOINTS
from nao_kick.robot.urdf import urdf_xml

WORLD = pin.LOCAL_WORLD_ALIGNED  # frame Jacobians: velocities at the frame origin, world axes


class NaoDynamics:
    """Pinocchio model + data and the NAO-specific index maps; ``update`` computes every term at (q, v)."""

    def __init__(self) -> None:
        self.model = pin.buildModelFromXML(urdf_xml(), pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        m = self.model
        self.nq, self.nv = m.nq, m.nv
        self.mass = float(sum(inertia.mass for inertia in m.inertias))
        joint = {m.names[j]: m.joints[j] for j in range(2, m.njoints)}  # 0 universe, 1 root_joint
        self.lola_q = np.array([joint[n].idx_q for n in LOLA_JOINTS])
        self.lola_v = np.array([joint[n].idx_v for n in LOLA_JOINTS])
        # (q index of the tied joint, its v index, q and v index of the joint it follows)
        self.coupled = [(joint[child].idx_q, joint[child].idx_v, joint[parent].idx_q, joint[parent].idx_v)
                        for child, parent in COUPLED_JOINTS.items()]
        self.U = np.zeros((len(LOLA_JOINTS), self.nv))
        self.U[np.arange(len(LOLA_JOINTS)), self.lola_v] = 1.0
        self.coupling_row = np.zeros((len(self.coupled), self.nv))
        for k, (_, v_child, _, v_parent) in enumerate(self.coupled):
            self.coupling_row[k, v_child], self.coupling_row[k, v_parent] = 1.0, -1.0
        self.lower = m.lowerPositionLimit.copy()
        self.upper = m.upperPositionLimit.copy()
        self._zero_v = np.zeros(self.nv)
        self.q = pin.neutral(m)
        self.v = np.zeros(self.nv)

    def frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            raise ValueError(f"no frame {name!r} in the NAO model")
        return self.model.getFrameId(name)

    def configuration(self, base_position: np.ndarray, base_rotation: np.ndarray, lola_positions: np.ndarray
                      ) -> np.ndarray:
        """q from a torso pose (world) and joint angles in LoLA order (RHipYawPitch follows LHipYawPitch)."""
        q = np.empty(self.nq)
        q[:3] = base_position
        q[3:7] = pin.Quaternion(base_rotation).coeffs()  # x, y, z, w
        q[self.lola_q] = lola_positions
        for q_child, _, q_parent, _ in self.coupled:
            q[q_child] = q[q_parent]
        return q

    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        """All terms at (q, v): mass matrix, nonlinear effects, Jacobians, CoM, centroidal momentum and the
        velocity-product ('drift') accelerations of frames, CoM and momentum."""
        m, d = self.model, self.data
        self.q, self.v = q, v
        pin.computeAllTerms(m, d, q, v)  # M (upper triangle), nle, joint Jacobians, CoM, Jcom, A_G
        pin.cholesky.decompose(m, d)
        self.M_inv = pin.cholesky.computeMinv(m, d).copy()  # full and symmetric
        self.nle = d.nle.copy()
        self.com = d.com[0].copy()
        self.Jcom = d.Jcom.copy()
        self.com_velocity = d.vcom[0].copy()
        self.Ag = d.Ag.copy()
        # with q̈ = 0: Ȧ_G v, and the frame accelerations (J̇v) left in data.a
        pin.computeCentroidalMomentumTimeVariation(m, d, q, v, self._zero_v)
        pin.updateFramePlacements(m, d)
        self.hg = d.hg.vector.copy()  # (linear, angular) about the CoM
        self.hg_drift = d.dhg.vector.copy()
        self.com_drift = self.hg_drift[:3] / self.mass  # m·c̈ = linear momentum rate

    @property
    def M(self) -> np.ndarray:
        """Joint-space inertia matrix (full, symmetric)."""
        upper = self.data.M
        return np.triu(upper) + np.triu(upper, 1).T

    def frame_jacobian(self, frame_id: int) -> np.ndarray:
        """6 × nv Jacobian of a frame (linear, angular; world axes at the frame origin)."""
        return pin.getFrameJacobian(self.model, self.data, frame_id, WORLD)

    def frame_drift(self, frame_id: int) -> np.ndarray:
        """J̇v of a frame (classical acceleration at q̈ = 0; linear, angular; world axes)."""
        return pin.getFrameClassicalAcceleration(self.model, self.data, frame_id, WORLD).vector

    def frame_pose(self, frame_id: int) -> pin.SE3:
        return self.data.oMf[frame_id]
