"""The stepping loop: one control cycle of NAO servos over MuJoCo physics, with command latency.

``NaoSim`` owns the ``MjModel``/``MjData`` pair and knows the model's names. It does not add sensor noise
(``nao_kick.env.sensors``) or compute rewards (the env): it is the robot's body.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import mujoco
import numpy as np

from nao_kick.env import mjcf
from nao_kick.env.assets import load_mj_model
from nao_kick.env.sim.servo import ServoBank
from nao_kick.robot import nao_v5 as nao
from nao_kick.robot.lola import LOLA_FSRS, LOLA_JOINTS, NUM_LOLA_JOINTS
from nao_kick.robot.timing import Timing

SETTLE_S = 0.1  # [s] the keyframe's feet touch the floor without load: let contacts take the weight
RAW_SENSOR_SIZE = NUM_LOLA_JOINTS + 3 + 3 + 4 + 8
# Warnings that mean the physics state can no longer be trusted.
_FATAL_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                   mujoco.mjtWarning.mjWARN_BADQVEL)


@dataclass(slots=True)
class CycleResult:
    """What happened during one control cycle."""

    ball_touched: bool  # a robot–ball contact existed at some physics step of the cycle
    physics_error: str | None  # set when MuJoCo warned or the state became non-finite


class NaoSim:
    """The NAO in a MuJoCo scene, stepped one control cycle at a time.

    Args:
        timing: physics/control periods and command latency.
        scene: ``scene_kick`` (field + ball), ``scene_kick_push`` (and a projectile), ``scene`` (plain floor) or
            ``scene_stand`` (the torso welded in the air).
    """

    def __init__(self, timing: Timing, scene: str = "scene_kick") -> None:
        self.timing = timing
        self.model = load_mj_model(scene)
        self.model.opt.timestep = timing.physics_dt
        self.data = mujoco.MjData(self.model)
        self.servos = ServoBank(self.model)
        m = self.model
        self.home_key = m.key("home").id
        sensor = {m.sensor(i).name: (m.sensor_adr[i], m.sensor_dim[i]) for i in range(m.nsensor)}
        self._adr_joint = sensor[f"pos_{LOLA_JOINTS[0]}"][0]
        adr_fsr = sensor[LOLA_FSRS[0]][0]
        expected = [f"pos_{n}" for n in LOLA_JOINTS] + ["gyro", "accelerometer", "orientation", *LOLA_FSRS]
        if [m.sensor(i).name for i in range(len(expected))] != expected:
            raise ValueError("model sensors are not in the layout raw_sensors() assumes")
        self._adr_ball_contact = sensor[mjcf.SENSOR_BALL_CONTACT][0] if mjcf.SENSOR_BALL_CONTACT in sensor else None
        self.torso_body = m.body(mjcf.ROBOT_ROOT).id
        self.has_ball = self._adr_ball_contact is not None
        if self.has_ball:
            ball_joint = m.joint("ball")
            self._ball_qpos = slice(ball_joint.qposadr[0], ball_joint.qposadr[0] + 7)
            self._ball_qvel = slice(ball_joint.dofadr[0], ball_joint.dofadr[0] + 6)
            # views into this MjData's buffers (it lives as long as the sim): read every control cycle
            self._ball_xy_view = self.data.qpos[self._ball_qpos.start:self._ball_qpos.start + 2]
            self._ball_vxy_view = self.data.qvel[self._ball_qvel.start:self._ball_qvel.start + 2]
            self._ball_qvel_view = self.data.qvel[self._ball_qvel]
        self.has_projectile = mjcf.PROJECTILE_BODY in {m.body(i).name for i in range(m.nbody)}
        if self.has_projectile:
            joint = m.joint(mjcf.PROJECTILE_BODY)
            self._projectile_qpos = slice(joint.qposadr[0], joint.qposadr[0] + 7)
            self._projectile_qvel = slice(joint.dofadr[0], joint.dofadr[0] + 6)
        # views of the ideal sensors' block (see ``raw_sensors``) and of its FSRs, read every control cycle
        self.raw_sensor_view = self.data.sensordata[self._adr_joint:self._adr_joint + RAW_SENSOR_SIZE]
        self.raw_sensor_view.flags.writeable = False  # a read-only window on MjData (a deep copy would not follow it)
        self._fsr_view = self.data.sensordata[adr_fsr:adr_fsr + 8]
        self.lola_qpos_adr = np.array([m.joint(n).qposadr[0] for n in LOLA_JOINTS])
        self.sole_sites = (m.site("l_sole").id, m.site("r_sole").id)
        self._pending: deque[tuple[np.ndarray, np.ndarray]] = deque()
        self._stiffness: np.ndarray | None = None
        self._warning_count = 0
        self._cycle_end = 0.0
        self._substeps, self._control_dt = timing.substeps, timing.control_dt

    # ----------------------------------------------------------------- state
    def reset(self, extra_command_delay: int = 0) -> None:
        """Home keyframe, settled for ``SETTLE_S`` on its feet, then time 0; full stiffness, command queue
        filled with the home posture. ``extra_command_delay`` [cycles] adds to the timing's command delay.
        """
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.home_key)
        ones = np.ones(NUM_LOLA_JOINTS)
        self.servos.set_stiffness(ones)
        mujoco.mj_step(self.model, self.data, round(SETTLE_S / self.model.opt.timestep))
        self.data.time = 0.0
        mujoco.mj_forward(self.model, self.data)
        home = self.data.ctrl.copy()
        self._pending = deque([(home, ones)] * (self.timing.command_delay + extra_command_delay))
        self._stiffness = ones
        self._warning_count = self._fatal_warnings()
        self._cycle_end = self.data.time

    def place_robot(self, x: float, y: float, yaw: float) -> None:
        """Put the torso at ground position (x, y) [m] with heading ``yaw`` [rad], keeping its height."""
        qpos = self.data.qpos
        qpos[0], qpos[1] = x, y
        qpos[3:7] = (np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2))
        mujoco.mj_forward(self.model, self.data)

    def place_ball(self, p_world: np.ndarray, v_world: np.ndarray | None = None) -> None:
        """Ball centre at ``p_world`` (x, y) [m] on the ground, optional linear velocity [m/s]."""
        qpos = self.data.qpos[self._ball_qpos]
        qpos[:] = (p_world[0], p_world[1], nao.BALL_RADIUS, 1.0, 0.0, 0.0, 0.0)
        qvel = self.data.qvel[self._ball_qvel]
        qvel[:] = 0.0
        if v_world is not None:
            qvel[:2] = v_world[:2]
            # rolling without slipping: ω = ẑ × v / r
            qvel[3:5] = (-v_world[1] / nao.BALL_RADIUS, v_world[0] / nao.BALL_RADIUS)
        mujoco.mj_forward(self.model, self.data)

    def throw_projectile(self, p_world: np.ndarray, v_world: np.ndarray) -> None:
        """Put the projectile's centre at ``p_world`` (3,) [m] with linear velocity ``v_world`` (3,) [m/s], not
        spinning (``scene_kick_push`` only)."""
        if not self.has_projectile:
            raise ValueError("this scene has no projectile; the push disturbance needs scene_kick_push")
        self.data.qpos[self._projectile_qpos] = (*p_world[:3], 1.0, 0.0, 0.0, 0.0)
        qvel = self.data.qvel[self._projectile_qvel]
        qvel[:] = 0.0
        qvel[:3] = v_world[:3]
        mujoco.mj_forward(self.model, self.data)

    def projectile_position(self) -> np.ndarray:
        """The projectile's centre in the world [m] (3,)."""
        return self.data.qpos[self._projectile_qpos][:3].copy()

    @property
    def time(self) -> float:
        return float(self.data.time)

    def ball_position(self) -> np.ndarray:
        """Ball centre in the world [m] (3,)."""
        return self.data.qpos[self._ball_qpos][:3].copy()

    def ball_velocity(self) -> np.ndarray:
        """Ball linear velocity in the world [m/s] (3,)."""
        return self.data.qvel[self._ball_qvel][:3].copy()

    def ball_xy_and_velocity(self) -> tuple[np.ndarray, np.ndarray]:
        """Ball ground position [m] and linear velocity [m/s], world x-y (copies)."""
        return self.data.qpos[self._ball_qpos.start:self._ball_qpos.start + 2].copy(), \
            self.data.qvel[self._ball_qvel.start:self._ball_qvel.start + 2].copy()

    def ball_state_xy(self) -> tuple[float, float, float, float]:
        """Ball x, y [m] and vx, vy [m/s] in the world, as floats."""
        (px, py), (vx, vy) = self._ball_xy_view.tolist(), self._ball_vxy_view.tolist()
        return px, py, vx, vy

    def ball_resting(self, speed: float) -> bool:
        """Whether the ball moves slower than ``speed`` [m/s] over the ground and spins slower than ``speed`` / its
        radius [rad/s] (its vertical speed aside: it settles onto the carpet with a few mm/s)."""
        vx, vy, _, wx, wy, wz = self._ball_qvel_view.tolist()
        limit = speed * speed
        return vx * vx + vy * vy < limit and (wx * wx + wy * wy + wz * wz) * nao.BALL_RADIUS * nao.BALL_RADIUS < limit

    def torso_position(self) -> np.ndarray:
        return self.data.qpos[:3].copy()

    def torso_rotation(self) -> np.ndarray:
        """Torso orientation, world from torso (3, 3)."""
        return self.data.xmat[self.torso_body].reshape(3, 3).copy()

    def sole_positions(self) -> np.ndarray:
        """Left and right sole frames in the world [m] (2, 3)."""
        return self.data.site_xpos[list(self.sole_sites)].copy()

    def joint_positions(self) -> np.ndarray:
        """True joint angles in LoLA order [rad] (25,)."""
        return self.data.qpos[self.lola_qpos_adr].copy()

    # --------------------------------------------------------------- sensors
    def raw_sensors(self) -> np.ndarray:
        """The ideal robot sensors as one copied block (43,): joint angles in LoLA order [rad] (25), gyro
        [rad/s] (3), accelerometer (proper acceleration, +g upright) [m/s²] (3), IMU orientation quaternion
        w, x, y, z (4), FSR quadrant normal forces in LoLA order [N] (8)."""
        return self.raw_sensor_view.copy()

    def sole_loads(self) -> tuple[float, float]:
        """The true normal forces [N] on the left and right sole (the sums of their FSR quadrants)."""
        a, b, c, d, e, f, g, h = self._fsr_view.tolist()
        return a + b + c + d, e + f + g + h  # summed in order, as numpy sums 4 values

    # ----------------------------------------------------------------- step
    def step(self, q_target: np.ndarray, stiffness: np.ndarray, watch_ball: bool = True) -> CycleResult:
        """Send one command (LoLA order, [rad] and [0, 1]) and advance one control cycle.

        With ``watch_ball`` the robot–ball contact sensor is read after every physics step (a kick's
        contact lasts a few ms); without it only after the last one, which is cheaper.
        """
        self._pending.append((q_target, stiffness))
        target, stiff = self._pending.popleft()
        data = self.data
        data.ctrl[:] = target
        if stiff is not self._stiffness:
            self.servos.set_stiffness(stiff)
            self._stiffness = stiff
        touched = False
        model, adr = self.model, self._adr_ball_contact
        if adr is None or not watch_ball:
            mujoco.mj_step(model, data, self._substeps)
            touched = adr is not None and data.sensordata[adr] > 0.0
        else:
            sensordata = data.sensordata
            for _ in range(self._substeps):
                mujoco.mj_step(model, data)
                touched = touched or sensordata[adr] > 0.0
        # MuJoCo warns and resets the state (time 0) when it finds NaN or overflow in qpos, qvel or qacc. The
        # time then falls short of the cycle's end, except in an episode's first cycle: count warnings there.
        self._cycle_end += self._control_dt
        first_cycle = self._cycle_end <= self._control_dt + 1e-9
        suspicious = first_cycle or data.time < self._cycle_end - 0.5 * self.timing.physics_dt
        error = self._physics_error() if suspicious and self._fatal_warnings() != self._warning_count else None
        return CycleResult(touched, error)

    def _fatal_warnings(self) -> int:
        warning = self.data.warning
        return warning[_FATAL_WARNINGS[0]].number + warning[_FATAL_WARNINGS[1]].number + \
            warning[_FATAL_WARNINGS[2]].number

    def _physics_error(self) -> str:
        """Describe the failure after MuJoCo warned and reset the state."""
        self._warning_count = self._fatal_warnings()
        self._cycle_end = self.data.time
        names = [w.name for w in _FATAL_WARNINGS if self.data.warning[w].number]
        return f"MuJoCo warning {', '.join(names)} (physics state was reset by MuJoCo)"
