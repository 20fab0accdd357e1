"""Vision on rendered frames: detection accuracy, no false positives, hard cases, projection, tracking, the
fitted error model, and the env's vision modes."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from nao_kick.bench.vision import VisionBench, collect, compare_with_model
from nao_kick.env import mjcf
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.rendering import make_renderer
from nao_kick.env.vision.camera import default_cameras, sphere_from_image, sphere_image
from nao_kick.env.vision.detector import Detection
from nao_kick.env.vision.error_model import VisionErrorModel
from nao_kick.env.vision.projection import ball_on_ground
from nao_kick.env.vision.tracker import BallTracker


@pytest.fixture(scope="module")
def bench():
    b = VisionBench("none")
    b.start(0)
    yield b
    b.close()


def _truth_pixel(bench, camera):
    rot, pos = bench.rig.true_pose(bench.sim.data, camera)
    return sphere_image(bench.cameras[camera], rot.T @ (bench.sim.ball_position() - pos), 0.05)


def _detect_at(bench, p):
    bench.place_ball(p)
    camera = bench.camera_for(p)
    assert camera is not None
    return camera, bench.detect(camera, bench.rig.render(bench.sim.data, camera))


def test_ball_found_within_2px_across_a_grid(bench):
    bench.start(0)
    worst = 0.0
    for d in (0.25, 0.4, 0.6, 0.9, 1.3, 1.8, 2.4, 3.0):
        for bearing in (-20.0, 0.0, 20.0):
            p = d * np.array((math.cos(math.radians(bearing)), math.sin(math.radians(bearing))))
            camera, det = _detect_at(bench, p)
            assert det is not None, f"no ball at {d} m, {bearing}°"
            u, v, _ = _truth_pixel(bench, camera)
            err = math.hypot(det.u - u, det.v - v)
            worst = max(worst, err)
            assert err <= 2.0, f"{err:.2f} px off at {d} m, {bearing}° ({camera})"
    assert worst > 0.0


def test_no_false_positives_without_a_ball(bench):
    rng = np.random.default_rng(1)
    m, data = bench.sim.model, bench.sim.data
    head_yaw, head_pitch = m.joint("HeadYaw").qposadr[0], m.joint("HeadPitch").qposadr[0]
    false_positives = frames = 0
    for k in range(100):
        bench.start(k)
        bench.sim.place_robot(rng.uniform(-4, 4), rng.uniform(-2.5, 2.5), rng.uniform(-np.pi, np.pi))
        bench.sim.place_ball(np.array((20.0, 20.0)))  # far outside the field and every view
        data.qpos[head_yaw], data.qpos[head_pitch] = rng.uniform(-1.5, 1.5), rng.uniform(-0.6, 0.5)
        mujoco.mj_forward(m, data)
        for camera in ("top", "bottom"):
            frames += 1
            false_positives += bench.detect(camera, bench.rig.render(data, camera)) is not None
    assert frames >= 200
    assert false_positives / frames <= 0.01, f"{false_positives} false positives in {frames} frames"


def test_ball_cut_by_the_image_border_is_found(bench):
    bench.start(0)
    spec = bench.cameras["bottom"]
    for bearing in np.linspace(0.0, 40.0, 161):  # walk the ball to the image's left border
        p = 0.45 * np.array((math.cos(math.radians(bearing)), math.sin(math.radians(bearing))))
        bench.place_ball(p)
        u, v, r = _truth_pixel(bench, "bottom")
        if u - r < -0.3 * r:  # about a third of the ball outside
            break
    else:
        pytest.fail("never reached the border")
    assert 0 < u < spec.width
    det = bench.detect("bottom", bench.rig.render(bench.sim.data, "bottom"))
    assert det is not None
    assert math.hypot(det.u - u, det.v - v) <= max(2.0, 0.15 * r)


def test_ball_partly_occluded_by_the_kicking_foot_is_found(bench):
    bench.start(0)
    m, data = bench.sim.model, bench.sim.data
    seg = make_renderer(m, 240, 320)
    seg.enable_segmentation_rendering()
    ball_geom = m.geom(mjcf.BALL_GEOM).id
    leg = {"LHipPitch": -1.0, "LKneePitch": 0.7, "LAnklePitch": -0.2, "LHipRoll": 0.05}

    def visible_pixels():
        seg.update_scene(data, camera="CameraBottom")
        ids = seg.render()
        return int(((ids[..., 0] == ball_geom) & (ids[..., 1] == mujoco.mjtObj.mjOBJ_GEOM)).sum())

    home = {n: data.qpos[m.joint(n).qposadr[0]] for n in leg}
    found = None
    for x in np.linspace(0.16, 0.36, 21):
        for y in np.linspace(0.0, 0.12, 7):
            bench.place_ball(np.array((x, y)))
            for n, q in home.items():
                data.qpos[m.joint(n).qposadr[0]] = q
            mujoco.mj_forward(m, data)
            full = visible_pixels()
            for n, q in leg.items():
                data.qpos[m.joint(n).qposadr[0]] = q
            mujoco.mj_forward(m, data)
            if full > 200 and 0.2 <= 1 - visible_pixels() / full <= 0.45:
                found = (x, y)
                break
        if found:
            break
    seg.close()
    assert found is not None, "no partly occluded configuration found"
    det = bench.detect("bottom", bench.rig.render(data, "bottom"))
    u, v, r = _truth_pixel(bench, "bottom")
    assert det is not None
    assert math.hypot(det.u - u, det.v - v) <= 0.2 * r


def test_sphere_image_round_trip():
    spec = default_cameras()["top"]
    for p in (np.array((1.0, 0.2, -0.3)), np.array((0.5, -0.1, 0.05)), np.array((3.0, 0.0, -0.4))):
        u, v, r = sphere_image(spec, p, 0.05)
        direction, distance = sphere_from_image(spec, u, v, r, 0.05)
        np.testing.assert_allclose(direction * distance, p, rtol=1e-9, atol=1e-9)


def test_projection_through_the_estimated_pose(bench):
    bench.start(0)
    for p in (np.array((0.3, 0.05)), np.array((1.2, -0.3)), np.array((2.5, 0.4))):
        bench.place_ball(p)
        camera = bench.camera_for(p)
        u, v, r = _truth_pixel(bench, camera)
        est = ball_on_ground(Detection(u, v, r, 1.0), bench.cameras[camera], bench.pose.camera_pose(camera))
        # only the encoders' 12-bit quantization separates the estimated from the true camera pose
        assert np.linalg.norm(est - p) <= 0.005 * np.linalg.norm(p) + 0.002


def test_tracker_follows_a_rolling_ball_with_latency_compensation():
    tracker = BallTracker()
    rng = np.random.default_rng(0)
    latency, v = 0.035, np.array((1.0, 0.2))
    errors = []
    for k in range(100):  # 100 Hz control, 30 Hz measurements arriving 35 ms late
        t = k * 0.01
        tracker.predict(t)
        t_capture = math.floor((t - latency) * 30) / 30
        if t_capture >= 0 and abs(t - latency - t_capture) < 0.005:
            tracker.correct(v * t_capture + rng.normal(0, 0.01, 2), 0.01, t_capture)
        if k > 50:
            errors.append(np.linalg.norm(tracker.estimate().position - v * t))
    est = tracker.estimate()
    assert est.visible and np.linalg.norm(est.velocity - v) < 0.15
    assert np.median(errors) < 0.02  # without compensation the lag alone would be 3.5 cm


def test_vision_model_reproduces_vision_statistics():
    """Per distance bin, the model's spread and dropout are within 20 % of the pipeline's, its bias within
    20 % of the pipeline's error or, where that is finer than a sample of this size resolves, within three
    standard errors of the difference of two bias estimates (√2·σ/√n)."""
    model = VisionErrorModel.load()
    records = collect(1500, seed=777, noise="nominal")
    rows = compare_with_model(model, records, np.random.default_rng(0))
    assert len(rows) >= 6
    for row in rows:
        vis, mod = row["vision"], row["model"]
        if vis.samples < 40:
            continue
        spread = math.hypot(*vis.std)
        assert math.hypot(*mod.std) == pytest.approx(spread, rel=0.2), row
        for k in range(2):
            resolution = 3 * math.sqrt(2) * vis.std[k] / math.sqrt(vis.samples)
            tolerance = max(0.2 * math.hypot(vis.bias[k], vis.std[k]), resolution)
            assert abs(mod.bias[k] - vis.bias[k]) <= tolerance, row
        assert abs(mod.dropout - vis.dropout) <= max(0.2 * vis.dropout, 0.02), row


@pytest.mark.parametrize("mode", ["vision", "vision_model"])
def test_env_vision_modes_track_the_ball(mode):
    env = NaoKickEnv(randomize=False, ball_obs=mode, noise="nominal")
    obs, info = env.reset(seed=0)
    layout = env.observation_structure
    assert obs[slice(*layout["ball_visible"])][0] == 0.0  # nothing seen before the first frame arrives
    for _ in range(30):
        obs, *_ = env.step(np.zeros(25, np.float32))
    est = obs[slice(*layout["ball_position"])]
    assert obs[slice(*layout["ball_visible"])][0] == 1.0
    assert np.linalg.norm(est - info["task"].ball_xy) < 0.02
    env.close()


def test_camera_pose_estimate_follows_a_support_step():
    """The WBOSC kick (configured to step) steps the support foot 2 cm forward first: once that foot carries the
    robot, the camera pose comes from where it landed, not from where it stood at reset."""
    from nao_kick.controllers.wbosc_kick import WboscConfig, WboscKickController
    from nao_kick.env.scenario import KickTask
    from nao_kick.env.vision.projection import CameraPoseEstimator

    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none")
    ctrl = WboscKickController(env.robot_spec, WboscConfig(support_steps=((0.02, 0.0), (-0.03, 0.0))))
    readings = []
    observe = env.ball_observer.observe
    env.ball_observer.observe = lambda reading: (readings.append(reading), observe(reading))[1]
    obs, _ = env.reset(seed=0, options={"task": KickTask("right", np.array((0.2441, -0.0502)),
                                                         math.radians(-17.4), 1.88)})
    ctrl.reset(obs)
    assert ctrl.step is not None
    while env.sim.time < ctrl.plan.t_lift + 0.05:  # stepped, weight moved onto the stepped foot, kick foot up
        obs, *_ = env.step(ctrl.act(obs))
    pose = CameraPoseEstimator(default_cameras())
    pose.reset(readings[0])
    for reading in readings[1:]:
        pose.update(reading)
    frame = (env._robot_origin, env._robot_rot)
    stepped = 0 if ctrl.step.foot == "left" else 1
    true_foot = frame[1].T @ (env.sim.sole_positions()[stepped, :2] - frame[0])
    np.testing.assert_allclose(pose.estimator.ground_pose(stepped).translation[:2], true_foot, atol=0.003)
    site = env.sim.model.site(pose.cameras["bottom"].frame).id
    true_cam = frame[1].T @ (env.sim.data.site_xpos[site, :2] - frame[0])
    assert np.linalg.norm(pose.camera_pose("bottom").position[:2] - true_cam) < 0.005


def test_an_episode_seen_through_the_cameras_does_not_depend_on_the_one_before():
    """Seeded determinism with ``ball_obs="vision"``: the same seed gives the same observations in a fresh env
    and in one that ran another episode first (state left over from it — which camera to try next — changed
    a kick's outcome in multi-episode evaluation)."""
    def observations(env: NaoKickEnv, seed: int, steps: int) -> np.ndarray:
        obs, _ = env.reset(seed=seed)
        rows = [obs]
        for _ in range(steps):
            obs, *_ = env.step(np.zeros(25, np.float32))
            rows.append(obs)
        return np.array(rows)

    used = NaoKickEnv(randomize=False, noise="none", ball_obs="vision")
    fresh = NaoKickEnv(randomize=False, noise="none", ball_obs="vision")
    try:
        used.reset(seed=5)
        used.ball_observer._alternate = "top"  # as the ball lost at the end of an episode can leave it
        np.testing.assert_array_equal(observations(used, 43, 60), observations(fresh, 43, 60))
    finally:
        used.close()
        fresh.close()
