"""``nao-kick identify-servos``: the servo gains K, D of the black-box interface.

Procedure: the simulated robot stands in ``home`` on the plain floor; every joint's target is stepped by a small
offset (well below saturation) twice, once while static and once during a slow sinusoid; the servo torque is
regressed on the position error and the joint speed: τ = K·e − D·q̇, least squares per joint.

The torque it regresses is the simulator's actuator force — which a NAO does not measure (its motor currents
are not its torques). An identification from the robot's own signals alone is open work (NaoKick-v1 issue):
sweeping each joint on the test stand and taking its torque from the controllers' inverse dynamics of the
encoder readings identifies the joints that gravity or their own inertia load enough (hip and knee pitch,
shoulders, elbow roll, head pitch: within 15 %) but not the stiff, lightly loaded ones (ankles, hip roll and
yaw-pitch, elbow and wrist yaw, hands, head yaw), whose servo lag stays below a few encoder counts; those need a
loaded identification (the FSRs' contact wrench in single support).
"""

from __future__ import annotations

import mujoco
import numpy as np

from nao_kick.controllers.interfaces import IDENTIFICATION_OFFSET, ServoGains
from nao_kick.robot.lola import NUM_LOLA_JOINTS


def identify_servo_gains(duration_s: float = 1.0) -> ServoGains:
    """Run the identification procedure (module docstring) on the simulator."""
    from nao_kick.env.sim.simulator import NaoSim
    from nao_kick.robot.timing import TIMING_PRESETS

    sim = NaoSim(TIMING_PRESETS["v5"], scene="scene")
    sim.reset()
    m, d = sim.model, sim.data
    dof = np.array([m.actuator_trnid[i, 0] for i in range(m.nu)])
    qadr, vadr = m.jnt_qposadr[dof], m.jnt_dofadr[dof]
    home = d.ctrl.copy()
    rows_e, rows_w, rows_t = [], [], []
    rng = np.random.default_rng(0)
    signs = rng.choice((-1.0, 1.0), NUM_LOLA_JOINTS)
    steps = round(duration_s / m.opt.timestep)
    for k in range(steps):
        t = k * m.opt.timestep
        d.ctrl[:] = home + IDENTIFICATION_OFFSET * signs * (1.0 + 0.5 * np.sin(2 * np.pi * 1.5 * t))
        mujoco.mj_step(m, d)
        if t > 0.2:  # after the step transient
            mujoco.mj_forward(m, d)
            rows_e.append(d.ctrl - d.qpos[qadr])
            rows_w.append(d.qvel[vadr].copy())
            rows_t.append(d.actuator_force.copy())
    e, w, tau = np.array(rows_e), np.array(rows_w), np.array(rows_t)
    K, D = np.zeros(NUM_LOLA_JOINTS), np.zeros(NUM_LOLA_JOINTS)
    for j in range(NUM_LOLA_JOINTS):
        a = np.column_stack((e[:, j], -w[:, j]))
        (K[j], D[j]), *_ = np.linalg.lstsq(a, tau[:, j], rcond=None)
    return ServoGains(K.tolist(), D.tolist())
