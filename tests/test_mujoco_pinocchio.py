"""MuJoCo ≡ Pinocchio: mass matrix, bias forces, CoM, sole and camera frames at random states.

Conventions: MuJoCo's free joint has the quaternion (w, x, y, z), the linear velocity in the world and the
angular velocity in the body frame; Pinocchio's free-flyer has (x, y, z, w) and both velocities in the
body frame. With qvel_mj = S·v_pin, S = blockdiag(R, I, P): M_pin = SᵀM_mjS and
b_pin = Sᵀ(b_mj + M_mj·Ṡv), Ṡv = (R(ω × v), 0, 0).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from nao_kick.env.assets import load_mj_model
from nao_kick.robot import nao_v5 as nao
from nao_kick.robot.urdf import urdf_xml

N_STATES = 24


@pytest.fixture(scope="module")
def models():
    mj = load_mj_model("scene")
    pm = pin.buildModelFromXML(urdf_xml(), pin.JointModelFreeFlyer())
    joint_names = [j.name for j in nao.JOINTS]
    mj_q = np.array([mj.joint(n).qposadr[0] for n in joint_names])
    mj_v = np.array([mj.joint(n).dofadr[0] for n in joint_names])
    pin_q = np.array([pm.joints[pm.getJointId(n)].idx_q for n in joint_names])
    pin_v = np.array([pm.joints[pm.getJointId(n)].idx_v for n in joint_names])
    pm.armature[pin_v] = mj.dof_armature[mj_v]
    return mj, pm, mj_q, mj_v, pin_q, pin_v


def _rel(a, b):
    return np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-12)


def test_dynamics_and_frames_agree(models):
    mj, pm, mj_q, mj_v, pin_q, pin_v = models
    md, pd = mujoco.MjData(mj), pm.createData()
    rng = np.random.default_rng(7)
    lower = np.array([j.lower for j in nao.JOINTS])
    upper = np.array([j.upper for j in nao.JOINTS])
    frame_ids = {name: pm.getFrameId(name) for name in ("l_sole", "r_sole", "CameraTop_frame", "CameraBottom_frame")}
    for _ in range(N_STATES):
        joints = rng.uniform(lower, upper)
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)  # w, x, y, z
        pos = rng.uniform(-1, 1, 3)
        v_lin, omega, qd = rng.normal(size=3), rng.normal(size=3), rng.normal(size=len(joints))

        q_pin = np.zeros(pm.nq)
        q_pin[:3], q_pin[3:7] = pos, (*quat[1:], quat[0])
        q_pin[pin_q] = joints
        v_pin = np.zeros(pm.nv)
        v_pin[:3], v_pin[3:6], v_pin[pin_v] = v_lin, omega, qd

        rot = pin.Quaternion(*quat).toRotationMatrix()  # Quaternion(w, x, y, z)
        md.qpos[:3], md.qpos[3:7] = pos, quat
        md.qpos[mj_q] = joints
        md.qvel[:3], md.qvel[3:6] = rot @ v_lin, omega
        md.qvel[mj_v] = qd
        mujoco.mj_forward(mj, md)

        S = np.zeros((mj.nv, pm.nv))
        S[:3, :3], S[3:6, 3:6] = rot, np.eye(3)
        S[mj_v, pin_v] = 1.0
        M_mj = np.zeros((mj.nv, mj.nv))
        mujoco.mj_fullM(mj, md, M_mj)

        M_pin = pin.crba(pm, pd, q_pin)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        assert _rel(S.T @ M_mj @ S, M_pin) <= 1e-6

        sdot_v = np.zeros(mj.nv)
        sdot_v[:3] = rot @ np.cross(omega, v_lin)
        b_pin = pin.nonLinearEffects(pm, pd, q_pin, v_pin)
        assert _rel(S.T @ (md.qfrc_bias + M_mj @ sdot_v), b_pin) <= 1e-6

        com = pin.centerOfMass(pm, pd, q_pin)
        assert _rel(md.subtree_com[mj.body("torso").id], com) <= 1e-6

        pin.framesForwardKinematics(pm, pd, q_pin)
        for name, fid in frame_ids.items():
            site = mj.site(name).id
            assert _rel(md.site_xpos[site], pd.oMf[fid].translation) <= 1e-6, name
            assert _rel(md.site_xmat[site].reshape(3, 3), pd.oMf[fid].rotation) <= 1e-6, name
