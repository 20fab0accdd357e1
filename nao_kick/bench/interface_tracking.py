"""``nao-kick bench interfaces``: the seed report's Fig. 3 experiment — a 1 Hz sinusoid on RShoulderPitch and
on a leg joint (LKneePitch), tracked through each τ → q_des interface in the 100 Hz loop, nominal sensor noise.

The robot hangs on the test stand (torso welded), so the WBOSC's support constraint is the torso itself. The
posture task carries the sinusoid (position, velocity and acceleration references). Reported per interface
and joint: RMS tracking error [rad] and the amplitude growth (peak-to-peak of the last 5 s over the first 5 s
after a 1 s settling), which stays ≈ 1 when the loop does not accumulate error.
"""

from __future__ import annotations

import math

import numpy as np

from nao_kick.controllers.interfaces import BlackBoxInterface, IntegrationInterface, ServoGains
from nao_kick.controllers.tasks import PostureTask
from nao_kick.controllers.wbosc import solve
from nao_kick.env import mjcf
from nao_kick.env.sensors.noise import noise_level
from nao_kick.env.sensors.sensors import SensorModel
from nao_kick.env.sim.simulator import NaoSim
from nao_kick.robot.action import HOME, LOWER, UPPER
from nao_kick.robot.dynamics import NaoDynamics
from nao_kick.robot.lola import LOLA_JOINTS
from nao_kick.robot.timing import TIMING_PRESETS

JOINTS = ("RShoulderPitch", "LKneePitch")
AMPLITUDE = 0.3  # [rad]
FREQUENCY = 1.0  # [Hz]


def track(interface_name: str, duration_s: float = 20.0, noise: str = "nominal", seed: int = 0) -> dict:
    timing = TIMING_PRESETS["v5"]
    sim = NaoSim(timing, scene="scene_stand")
    sim.reset()
    sensors = SensorModel(noise_level(noise), timing.sensor_delay)
    reading = sensors.reset(np.random.default_rng(seed), sim)
    dyn = NaoDynamics()
    gains = ServoGains.load()
    interface = BlackBoxInterface(gains) if interface_name == "blackbox" else IntegrationInterface(gains)
    posture = PostureTask(dyn, kp=100.0, kd=20.0)
    torso = dyn.frame_id(mjcf.ROBOT_ROOT)
    idx = [LOLA_JOINTS.index(j) for j in JOINTS]
    base = np.array((0.0, 0.0, mjcf.STAND_HEIGHT))
    last = reading.position.copy()
    qd_est = np.zeros(len(LOLA_JOINTS))
    w = 2 * math.pi * FREQUENCY
    times, actual, reference = [], [], []
    # the command acts one cycle later, for one cycle: aim the references at the middle of that cycle
    lookahead = (timing.command_delay + 0.5) * timing.control_dt
    for k in range(round(duration_s / timing.control_dt)):
        t = k * timing.control_dt + lookahead
        ref = HOME.copy()
        ref_v, ref_a = np.zeros(len(HOME)), np.zeros(len(HOME))
        for i in idx:
            ref[i] += AMPLITUDE * math.sin(w * t)
            ref_v[i] = AMPLITUDE * w * math.cos(w * t)
            ref_a[i] = -AMPLITUDE * w * w * math.sin(w * t)
        posture.target, posture.velocity_ref, posture.acceleration_ref = ref, ref_v, ref_a
        qd_est = 0.5 * (reading.position - last) / timing.control_dt + 0.5 * qd_est
        last = reading.position.copy()
        q = dyn.configuration(base, np.eye(3), reading.position)
        v = np.zeros(dyn.nv)
        v[dyn.lola_v] = qd_est
        for _, v_child, _, v_parent in dyn.coupled:
            v[v_child] = v[v_parent]
        dyn.update(q, v)
        sol = solve(dyn, [torso], [posture])
        target = interface.targets(reading.position, qd_est, sol.torque, sol.qdd[dyn.lola_v], timing.control_dt)
        sim.step(np.clip(target, LOWER, UPPER), np.ones(len(LOLA_JOINTS)))
        reading = sensors.read(sim)
        times.append((k + 1) * timing.control_dt)
        actual.append(sim.joint_positions()[idx])
        tt = (k + 1) * timing.control_dt
        reference.append(HOME[idx] + AMPLITUDE * math.sin(w * tt))
    times, actual, reference = np.array(times), np.array(actual), np.array(reference)
    out = {}
    for j, name in enumerate(JOINTS):
        err = actual[:, j] - reference[:, j]
        early = (times > 1.0) & (times <= 6.0)
        late = times > duration_s - 5.0
        growth = np.ptp(actual[late, j]) / max(np.ptp(actual[early, j]), 1e-9)
        out[name] = {"rms_error_rad": float(np.sqrt(np.mean(err[times > 1.0] ** 2))), "amplitude_growth": float(growth)}
    return out


def run(duration_s: float = 20.0, noise: str = "nominal") -> dict:
    return {"benchmark": "interfaces", "duration_s": duration_s, "noise": noise, "frequency_hz": FREQUENCY,
            "amplitude_rad": AMPLITUDE,
            "results": {name: track(name, duration_s, noise) for name in ("blackbox", "integration")}}
