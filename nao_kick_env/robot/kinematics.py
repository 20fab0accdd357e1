"""Forward kinematics of the NAO from joint readings (Pinocchio, fixed torso): what the robot computes
on board to know where its cameras and feet are relative to its torso."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from nao_kick_env.robot.lola import COUPLED_JOINTS, LOLA_JOINTS
from nao_kick_env.robot.urdf import urdf_xml


class TorsoKinematics:
    """Frame poses in the torso frame for joint angles given in LoLA order [rad]."""

    def __init__(self) -> None:
        self.model = pin.buildModelFromXML(urdf_xml())
        self.data = self.model.createData()
        q_index = {self.model.names[j]: self.model.joints[j].idx_q for j in range(1, self.model.njoints)}
        self._lola_to_q = np.array([q_index[n] for n in LOLA_JOINTS])
        self._coupled = [(q_index[child], LOLA_JOINTS.index(parent)) for child, parent in COUPLED_JOINTS.items()]
        self._q = pin.neutral(self.model)

    def frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            raise ValueError(f"no frame named {name!r} in the NAO model")
        return self.model.getFrameId(name)

    def update(self, lola_positions: np.ndarray) -> None:
        """Set the joint angles (25, LoLA order); RHipYawPitch follows LHipYawPitch."""
        q = self._q
        q[self._lola_to_q] = lola_positions
        for q_idx, lola_idx in self._coupled:
            q[q_idx] = lola_positions[lola_idx]
        pin.framesForwardKinematics(self.model, self.data, q)

    def pose(self, frame_id: int) -> tuple[np.ndarray, np.ndarray]:
        """Rotation (3, 3) and position (3,) [m] of a frame in the torso frame, after ``update``."""
        placement = self.data.oMf[frame_id]
        return placement.rotation, placement.translation
