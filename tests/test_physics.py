"""Physics sanity of the simulated NAO and ball."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from nao_kick.env.ball import ROLLING_DECELERATION, rest_position
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.sensors.sensors import ENCODER_RESOLUTION, GRAVITY
from nao_kick.env.sim.simulator import NaoSim
from nao_kick.robot import nao_v5 as nao
from nao_kick.robot.timing import TIMING_PRESETS


def test_standing_ten_seconds_at_nominal_noise():
    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="nominal", max_episode_s=10.0)
    env.reset(seed=3)
    start = env.sim.torso_position()
    action = np.zeros(25, np.float32)
    for _ in range(1000):
        _, _, terminated, truncated, info = env.step(action)
        assert not terminated, "the robot fell while standing"
    assert truncated and not info["fell"]
    drift = np.linalg.norm(env.sim.torso_position()[:2] - start[:2])
    assert drift < 0.01, f"torso drifted {drift * 1000:.1f} mm"
    assert abs(env.sim.torso_position()[2] - start[2]) < 0.01


def test_zero_stiffness_collapses():
    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none", control_stiffness=True, max_episode_s=3.0)
    env.reset(seed=0)
    start_z = env.sim.torso_position()[2]
    action = np.concatenate([np.zeros(25), -np.ones(25)]).astype(np.float32)  # stiffness 0
    fell = False
    for _ in range(300):
        _, _, terminated, _, info = env.step(action)
        if terminated:
            fell = info["fell"]
            break
    assert fell, "the robot stayed up without motor torque"
    assert env.sim.torso_position()[2] < start_z - 0.1


def test_fsr_sum_is_body_weight_when_standing():
    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise="none")
    env.reset(seed=0)
    for _ in range(100):
        obs, *_ = env.step(np.zeros(25, np.float32))
    fsr = obs[slice(*env.observation_structure["fsr"])]
    assert fsr.sum() * GRAVITY == pytest.approx(nao.total_mass() * GRAVITY, rel=0.05)
    assert np.all(fsr > 0.05), "every FSR of a flat-standing foot carries load"


def test_ball_rolled_at_two_metres_per_second_decelerates_like_carpet():
    sim = NaoSim(TIMING_PRESETS["v5"])
    sim.reset()
    start = sim.torso_position()[:2] + np.array((1.0, 0.0))
    sim.place_ball(start, np.array((2.0, 0.0)))
    speeds, times = [], []
    stiffness = np.ones(25)
    for _ in range(300):
        sim.step(sim.data.ctrl.copy(), stiffness)
        speeds.append(np.linalg.norm(sim.ball_velocity()[:2]))
        times.append(sim.time)
    speeds, times = np.array(speeds), np.array(times)
    rolling = (times > times[0] + 0.2) & (speeds > 0.3)  # after the initial slip/settle
    decel = -np.polyfit(times[rolling], speeds[rolling], 1)[0]
    assert 0.2 <= decel <= 0.4, f"deceleration {decel:.3f} m/s²"
    assert decel == pytest.approx(ROLLING_DECELERATION, rel=0.15), "ball.ROLLING_DECELERATION disagrees with the sim"


def test_a_ball_struck_without_spin_slides_and_then_rolls_at_five_sevenths_of_its_speed():
    """A kick at the ball's centre height gives it speed but no spin: it slides until friction has spun it up to
    rolling, keeping 5/7 of its speed (a solid sphere, I = 2/5·m·r²; a hollow one would keep 3/5). This bounds
    the range: the rest distance follows from the rolling speed, not the speed off the foot."""
    sim = NaoSim(TIMING_PRESETS["v5"])
    sim.reset()
    sim.place_ball(sim.torso_position()[:2] + np.array((1.0, 0.0)), np.array((2.5, 0.0)))
    sim.data.qvel[sim._ball_qvel][3:] = 0.0  # no spin
    speeds, times = [], []
    for _ in range(100):
        sim.step(sim.data.ctrl.copy(), np.ones(25))
        speeds.append(np.linalg.norm(sim.ball_velocity()[:2]))
        times.append(sim.time - 0.01)
    speeds, times = np.array(speeds), np.array(times) - times[0]
    rolling = times > 0.3
    slope, at_launch = np.polyfit(times[rolling], speeds[rolling], 1)  # the rolling line, back to the launch
    assert -slope == pytest.approx(ROLLING_DECELERATION, rel=0.15)
    assert 0.69 <= at_launch / 2.5 <= 0.76, f"rolls at {at_launch / 2.5:.3f} of its launch speed (5/7 = 0.714)"


@pytest.mark.parametrize("drop_height", [0.1, 0.3])
def test_ball_dropped_on_the_carpet_rebounds_with_the_foam_restitution(drop_height):
    """Coefficient of restitution 0.4–0.5 (mjcf.BALL_DAMPING_RATIO; lower at slower impacts, as a foam ball's).
    A contact time constant close to the physics step made the rebound depend on one step's penetration and
    created energy (e ≈ 1.3 from 0.3 m)."""
    sim = NaoSim(TIMING_PRESETS["v5"])
    sim.reset()
    joint = sim.model.joint("ball")
    start = (*(sim.torso_position()[:2] + np.array((1.0, 0.0))), nao.BALL_RADIUS + drop_height)
    sim.data.qpos[joint.qposadr[0]:joint.qposadr[0] + 3] = start
    sim.data.qvel[joint.dofadr[0]:joint.dofadr[0] + 6] = 0.0
    vz = []
    for _ in range(round(0.6 / sim.model.opt.timestep)):
        mujoco.mj_step(sim.model, sim.data)
        vz.append(sim.data.qvel[joint.dofadr[0] + 2])
    vz = np.array(vz)
    impact = int(np.argmin(vz))
    restitution = vz[impact:].max() / -vz[impact]
    assert 0.35 <= restitution <= 0.6, f"restitution {restitution:.3f}"


def test_rest_position_model():
    p = rest_position(np.zeros(2), np.array((1.55, 0.0)))
    assert p[0] == pytest.approx(1.55**2 / (2 * ROLLING_DECELERATION))


@pytest.mark.parametrize("noise", ["none", "nominal", "harsh"])
def test_encoder_readings_are_whole_counts(noise):
    env = NaoKickEnv(ball_obs="oracle", randomize=False, noise=noise)
    obs, _ = env.reset(seed=1)
    sl = slice(*env.observation_structure["joint_position"])
    readings = [obs[sl]]
    for _ in range(20):
        obs, *_ = env.step(np.zeros(25, np.float32))
        readings.append(obs[sl])
    counts = np.array(readings, dtype=np.float64) / ENCODER_RESOLUTION
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-3)  # float32 observation rounding
    if noise != "none":
        assert np.ptp(np.array(readings), axis=0).max() >= ENCODER_RESOLUTION * 0.99, "noise never changed a count"
