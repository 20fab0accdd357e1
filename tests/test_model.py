"""The generated model: facts from the table, agreement with the reference URDF, Menagerie-style checks."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from nao_kick.env.assets import SCENES, generated_files, load_mj_model, model_dir
from nao_kick.robot import nao_v5 as nao
from nao_kick.robot.lola import LOLA_FSRS, LOLA_JOINTS


def test_total_mass_of_table_and_models():
    assert abs(nao.total_mass() - 5.305) <= 0.005
    for scene in SCENES:
        model = load_mj_model(scene)
        torso = model.body("torso").id
        assert model.body_subtreemass[torso] == pytest.approx(nao.total_mass(), abs=1e-9)


def test_joints_equal_reference_urdf(reference_urdf):
    root = ET.parse(reference_urdf).getroot()
    ref = {j.get("name"): j for j in root.findall("joint") if j.get("type") == "revolute"}
    assert set(ref) == {j.name for j in nao.JOINTS}
    model = load_mj_model("scene")
    for j in nao.JOINTS:
        r = ref[j.name]
        axis = np.array(r.find("axis").get("xyz").split(), float)
        np.testing.assert_allclose(j.axis, axis / np.linalg.norm(axis), atol=1e-12)
        np.testing.assert_allclose(j.origin, np.array(r.find("origin").get("xyz").split(), float), atol=1e-12)
        lim = r.find("limit")
        assert (j.lower, j.upper) == (float(lim.get("lower")), float(lim.get("upper")))
        assert r.find("parent").get("link") == j.parent and r.find("child").get("link") == j.child
        # the compiled MuJoCo model carries the same numbers
        mj = model.joint(j.name)
        np.testing.assert_allclose(model.jnt_range[mj.id], (j.lower, j.upper))
        np.testing.assert_allclose(model.jnt_axis[mj.id], j.axis, atol=1e-9)
        np.testing.assert_allclose(model.body_pos[model.jnt_bodyid[mj.id]], j.origin, atol=1e-12)


def test_link_inertials_equal_reference_urdf(reference_urdf):
    root = ET.parse(reference_urdf).getroot()
    for lk in nao.LINKS:
        inertial = root.find(f"link[@name='{lk.name}']/inertial")
        assert float(inertial.find("mass").get("value")) == lk.mass
        origin = inertial.find("origin")
        com = np.array(origin.get("xyz").split(), float) if origin is not None else np.zeros(3)
        np.testing.assert_allclose(lk.com, com)
        inertia = inertial.find("inertia")
        ref = [float(inertia.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")]
        np.testing.assert_allclose(lk.inertia, ref, atol=1e-12)


def test_model_folder_has_its_files_and_matches_the_table():
    folder = model_dir()
    for name, text in generated_files().items():
        path = folder / name
        assert path.exists(), f"{name} missing from models/nao"
        assert path.read_text() == text, f"{name} differs from a fresh generation: run `nao-kick model`"


def test_robot_interface():
    model = load_mj_model("scene_kick")
    assert tuple(model.actuator(i).name for i in range(model.nu)) == LOLA_JOINTS
    assert "RHipYawPitch" not in LOLA_JOINTS
    eq = model.equality("hip_yaw_pitch_coupling")
    assert {model.joint(model.eq_obj1id[eq.id]).name, model.joint(model.eq_obj2id[eq.id]).name} == \
        {"LHipYawPitch", "RHipYawPitch"}
    touch_type = mujoco.mjtSensor.mjSENS_TOUCH
    touch = [model.sensor(i).name for i in range(model.nsensor) if model.sensor_type[i] == touch_type]
    assert tuple(touch) == LOLA_FSRS
    for cam, pitch in (("CameraTop", 0.0209435), ("CameraBottom", 0.692896)):
        c = model.camera(cam)
        assert model.cam_fovy[c.id] == pytest.approx(nao.CAMERA_FOVY_DEG)
        # optical axis (−z of the MuJoCo camera) pitched down by the documented angle at q = 0
        quat = model.cam_quat[c.id]
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, quat)
        forward = -mat.reshape(3, 3)[:, 2]
        assert np.degrees(np.arctan2(-forward[2], forward[0])) == pytest.approx(np.degrees(pitch), abs=1e-6)
    assert model.key("home").id >= 0
    for name in ("gyro", "accelerometer", "orientation"):
        assert model.sensor(name).id >= 0


def test_home_keyframe_stands_with_knees_bent():
    model = load_mj_model("scene")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    for side in ("L", "R"):
        assert data.qpos[model.joint(f"{side}KneePitch").qposadr[0]] > 0.5
    soles = data.site_xpos[[model.site("l_sole").id, model.site("r_sole").id], 2]
    np.testing.assert_allclose(soles, 0.0, atol=1e-9)


@pytest.mark.parametrize("scene", SCENES)
def test_scene_steps_one_second_under_random_controls_without_warnings(scene):
    model = load_mj_model(scene)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    rng = np.random.default_rng(0)
    lo, hi = model.actuator_ctrlrange.T if model.actuator_ctrllimited.all() else model.jnt_range[
        model.actuator_trnid[:, 0]].T
    while data.time < 1.0:
        data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data, 10)
    assert all(w.number == 0 for w in data.warning), [(i, w.number) for i, w in enumerate(data.warning) if w.number]
    assert np.isfinite(data.qpos).all()
