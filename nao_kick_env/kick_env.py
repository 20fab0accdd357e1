"""``NaoKick-v0``: a NAO standing in front of the SPL ball, commanded to kick it a given direction and distance."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from nao_kick_env.action import action_to_stiffness, action_to_targets
from nao_kick_env.ball import rest_position
from nao_kick_env.kick_metrics import KickTracker
from nao_kick_env.randomization import DomainRandomization, Randomizer
from nao_kick_env.robot import mjcf
from nao_kick_env.robot.lola import NUM_LOLA_JOINTS
from nao_kick_env.scenario import KickScenario, KickTask
from nao_kick_env.sensors.noise import noise_level
from nao_kick_env.sensors.sensors import SensorModel, SensorReading
from nao_kick_env.sim.simulator import NaoSim
from nao_kick_env.sim.timing import timing_preset
from nao_kick_env.vision.observers import BALL_OBS_MODES, RobotFrame, VisionConfig, make_ball_observer
from nao_kick_env.vision.tracker import BallEstimate

# In the order the terms are computed in ``step`` (their info keys are derived from it).
DEFAULT_REWARD_WEIGHTS: Mapping[str, float] = {
    "alive": 0.05, "approach": 2.0, "progress": 10.0, "action_rate": 0.05, "fall": 5.0, "extra_touch": 2.0,
    "success": 10.0,
}
_HAS_DISPLAY = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
# The toe: the front edge of the sole, this far ahead of the sole frame along its x axis [m].
_TOE_DISTANCE = 0.11
# Closer than this [m], a toe could touch the ball within one control cycle (feet move < 5 m/s; the
# nearest robot geom to the ball is always within this of a toe or the ball is out of reach).
_BALL_WATCH_DISTANCE = 0.5


def _observation_layout(n_action: int) -> dict[str, tuple[int, int]]:
    sizes = [("joint_position", NUM_LOLA_JOINTS), ("joint_velocity_estimate", NUM_LOLA_JOINTS),
             ("gyroscope", 3), ("accelerometer", 3), ("torso_angles", 2), ("fsr", 8),
             ("previous_action", n_action), ("ball_position", 2), ("ball_velocity", 2), ("ball_visible", 1),
             ("command", 3), ("time", 1)]
    layout, start = {}, 0
    for name, size in sizes:
        layout[name] = (start, start + size)
        start += size
    return layout


class NaoKickEnv(gym.Env, EzPickle):
    """NAO V5 kicking the SPL ball, with the robot's own interface: position servos, 100 Hz, noisy sensors.

    ## Action Space
    ``Box(-1, 1, (25,), float32)``: joint position targets in LoLA joint order, mapped piecewise-linearly so
    that 0 is the ``home`` posture and ±1 the joint limits (``nao_kick_env.action``). With
    ``control_stiffness=True`` the action has 50 entries; entries 25–49 are stiffness, [−1, 1] → [0, 1].
    Out-of-range values are clipped to [−1, 1]; NaN/inf or a wrong shape raise ``ValueError``.

    ## Observation Space
    ``Box(-inf, inf, float32)`` of what the robot senses (``observation_structure`` gives the slices):

    | name | size | unit | what |
    |---|---|---|---|
    | joint_position | 25 | rad | 12-bit encoders, LoLA order, noisy and delayed |
    | joint_velocity_estimate | 25 | rad/s | difference of consecutive encoder readings / control period |
    | gyroscope | 3 | rad/s | torso gyro |
    | accelerometer | 3 | m/s² | torso accelerometer, LoLA sign (≈ −9.81 on z upright) |
    | torso_angles | 2 | rad | on-board roll/pitch estimate (LoLA ``Angles``) |
    | fsr | 8 | kg | foot pressure sensors, LoLA order |
    | previous_action | 25 or 50 | 1 | the last action |
    | ball_position | 2 | m | ball estimate, robot frame (``ball_obs`` mode) |
    | ball_velocity | 2 | m/s | ball velocity estimate, robot frame |
    | ball_visible | 1 | 1 | 1 when a measurement arrived within 0.2 s (always 1 for ``oracle``) |
    | command | 3 | 1, 1, m | cos and sin of the target direction (robot frame), target distance |
    | time | 1 | s | time since the kick command (episode start) |

    The robot frame is fixed per episode: the torso's ground projection and heading at reset.

    ## Rewards
    Each term is in ``info`` as ``reward_<name>``; weights ``w`` are the ``reward_weights`` argument:

    - ``alive`` = w·1 each step;
    - ``approach`` = w·(d_{t−1} − d_t) before the first touch, d = distance [m] from the nearer toe to the ball;
    - ``progress`` = w·(e_{t−1} − e_t)/D, e = distance [m] from the ball's predicted rest point (rolling model)
      to the target, D the target distance;
    - ``action_rate`` = −w·mean((a_t − a_{t−1})²);
    - ``fall`` = −w once when the robot falls; ``extra_touch`` = −w for every touch after the first;
    - ``success`` = +w at the last step of an episode whose kick succeeded (``info["is_success"]``).

    ## Starting State
    The ``home`` keyframe (standing, knees bent) at the field position (−2, 0) facing +x, the ball at the
    nominal kick spot of a random foot plus a uniform offset, target direction and distance uniform
    (``KickScenario``: x −100…+40 mm, y ±40 mm, ±30°, 1–4 m).

    ## Episode End
    Terminates when the robot falls (torso below ``fall_height`` or tilted beyond ``fall_tilt_deg``) or the
    physics fails (``info["physics_error"]`` holds the reason). Truncates after ``episode_duration_s``.
    Kick metrics (``is_success``, ``direction_error_deg``, ``direction_offset_deg`` (signed, + = left of the
    target direction), ``ball_speed_mps``, ``ball_travel_m``,
    ``rest_distance_to_target_m``, ``fell``, ``time_to_contact_s``, ``ball_contacts``) are in ``info`` at every
    step; the rest point is extrapolated with the rolling model.

    ## Arguments
    - ``timing``: ``"v5"`` (100 Hz, a command shows in the measurements after 2 cycles = 20 ms) or ``"v6"``
      (83.3 Hz, 3 cycles ≈ 36 ms) or a ``Timing``.
    - ``noise``: ``"none"``, ``"nominal"``, ``"harsh"`` (``nao_kick_env.sensors.noise``) or a ``NoiseLevel``.
    - ``randomize``: ``False``, ``True`` (default ranges) or a ``DomainRandomization``.
    - ``ball_obs``: ``"oracle"`` (ground truth), ``"vision"`` (rendered cameras → OpenCV → projection →
      tracker) or ``"vision_model"`` (the fitted error model of ``vision``, fast); ``vision``: a
      ``VisionConfig`` (resolutions, frame rate, latency).
    - ``control_stiffness``: add 25 stiffness entries to the action.
    - ``episode_duration_s``: time limit [s]. ``scenario``: a ``KickScenario``.
    - ``reward_weights``: overrides of ``DEFAULT_REWARD_WEIGHTS`` by name.
    - ``fall_height`` [m], ``fall_tilt_deg`` [deg]: fall detection.
    - ``render_mode``: ``"rgb_array"`` or ``"human"`` (a viewer window; only where a display exists);
      ``render_width``/``render_height`` [px].

    ## Version History
    - v0: first version.
    """

    # "human" opens MuJoCo's viewer window, so it is offered only where a display exists.
    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array", *(["human"] if _HAS_DISPLAY else [])], "render_fps": 100}

    def __init__(
        self,
        timing: Any = "v5",
        noise: Any = "nominal",
        randomize: bool | DomainRandomization = False,
        ball_obs: str = "oracle",
        control_stiffness: bool = False,
        episode_duration_s: float = 3.0,
        scenario: KickScenario | None = None,
        reward_weights: Mapping[str, float] | None = None,
        fall_height: float = 0.2,
        fall_tilt_deg: float = 50.0,
        render_mode: str | None = None,
        render_width: int = 320,
        render_height: int = 240,
        vision: VisionConfig | None = None,
    ) -> None:
        EzPickle.__init__(self, timing, noise, randomize, ball_obs, control_stiffness, episode_duration_s,
                          scenario, reward_weights, fall_height, fall_tilt_deg, render_mode, render_width,
                          render_height, vision)
        self.timing = timing_preset(timing)
        self.noise = noise_level(noise)
        if ball_obs not in BALL_OBS_MODES:
            raise ValueError(f"ball_obs must be one of {BALL_OBS_MODES}, got {ball_obs!r}")
        if not episode_duration_s > 0:
            raise ValueError(f"episode_duration_s must be positive, got {episode_duration_s!r}")
        if scenario is not None and not isinstance(scenario, KickScenario):
            raise ValueError(f"scenario must be a KickScenario or None, got {type(scenario).__name__}")
        weights = dict(DEFAULT_REWARD_WEIGHTS)
        for name, value in (reward_weights or {}).items():
            if name not in weights:
                raise ValueError(f"reward_weights: unknown term {name!r}; terms are {sorted(weights)}")
            weights[name] = float(value)
        if not fall_height > 0 or not 0 < fall_tilt_deg < 180:
            raise ValueError(f"fall_height must be > 0 and fall_tilt_deg in (0, 180), got {fall_height}, "
                             f"{fall_tilt_deg}")
        if render_mode == "human" and not _HAS_DISPLAY:
            raise ValueError("render_mode='human' needs a display (DISPLAY or WAYLAND_DISPLAY); "
                             "use render_mode='rgb_array' on headless machines")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, "
                             f"got {render_mode!r}")
        if int(render_width) <= 0 or int(render_height) <= 0:
            raise ValueError(f"render_width and render_height must be positive, got {render_width}×{render_height}")
        if randomize is True:
            randomize = DomainRandomization()
        elif randomize is not False and not isinstance(randomize, DomainRandomization):
            raise ValueError(f"randomize must be a bool or a DomainRandomization, got {randomize!r}")
        if vision is not None and not isinstance(vision, VisionConfig):
            raise ValueError(f"vision must be a VisionConfig or None, got {type(vision).__name__}")

        self.ball_obs = ball_obs
        self.control_stiffness = bool(control_stiffness)
        self.scenario = scenario or KickScenario()
        self.reward_weights = weights
        self._reward_keys = tuple(f"reward_{k}" for k in DEFAULT_REWARD_WEIGHTS)
        self.fall_height = float(fall_height)
        self.fall_cos_tilt = float(np.cos(np.deg2rad(fall_tilt_deg)))
        self.render_mode = render_mode
        self.render_size = (int(render_height), int(render_width))
        self.metadata = {**self.metadata, "render_fps": round(self.timing.control_hz)}

        self.sim = NaoSim(self.timing, scene="scene_kick")
        self.sensors = SensorModel(self.noise, self.timing.sensor_delay)
        self.randomizer = Randomizer(self.sim, randomize) if randomize else None
        self.ball_observer = make_ball_observer(ball_obs, self.sim.model, vision)
        self.dt = self.timing.control_dt
        self.max_steps = round(episode_duration_s / self.dt)

        n_action = NUM_LOLA_JOINTS * (2 if self.control_stiffness else 1)
        self.action_space = spaces.Box(-1.0, 1.0, (n_action,), np.float32)
        self.observation_structure = _observation_layout(n_action)
        n_obs = max(end for _, end in self.observation_structure.values())
        self.observation_space = spaces.Box(-np.inf, np.inf, (n_obs,), np.float32)
        self._obs = np.zeros(n_obs, np.float32)
        self._full_stiffness = np.ones(NUM_LOLA_JOINTS)
        self._renderer: mujoco.Renderer | None = None
        self._viewer = None
        self._render_camera = mujoco.MjvCamera()
        self.task: KickTask | None = None

    # ------------------------------------------------------------------ API
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        rng = self.np_random
        extra_delay = self.randomizer.apply(rng) if self.randomizer else 0
        self.sim.reset(extra_command_delay=extra_delay)
        x0, y0 = mjcf.KICK_SCENE_ROBOT_XY
        self.sim.place_robot(x0, y0, 0.0)
        self.task = self.scenario.sample(rng)
        if options and "task" in options:
            self.task = options["task"]
        torso = self.sim.torso_position()
        rot = self.sim.torso_rotation()
        yaw = float(np.arctan2(rot[1, 0], rot[0, 0]))
        c, s = np.cos(yaw), np.sin(yaw)
        self._robot_rot = np.array(((c, -s), (s, c)))  # world from robot, 2-D
        self._robot_origin = torso[:2].copy()
        self.sim.place_ball(self._robot_origin + self._robot_rot @ self.task.ball_xy)
        self._command = (math.cos(self.task.direction), math.sin(self.task.direction), self.task.distance)

        sensor_rng = np.random.default_rng(rng.integers(2**63))
        reading = self.sensors.reset(sensor_rng, self.sim)
        self.ball_observer.reset(self.sim, reading, RobotFrame(self._robot_origin, self._robot_rot),
                                 np.random.default_rng(rng.integers(2**63)))
        self._last_encoder = reading.position
        self._prev_action = np.zeros(self.action_space.shape, np.float64)
        self._step_count = 0
        self._fell = False
        ball_p, ball_v = self.sim.ball_xy_and_velocity()
        self.tracker = KickTracker(self.task, self._robot_rot, ball_p)
        self._toe_distance = self._nearest_toe_distance(ball_p)
        rest = rest_position(ball_p, ball_v)
        self._target_error = self.tracker.rest_to_target(rest)
        obs = self._observation(reading, self.ball_observer.observe(reading), np.zeros(NUM_LOLA_JOINTS))
        info = {"task": self.task, **self.tracker.metrics(rest, False)}
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        if self.task is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        if not (a.min() >= -1.0 and a.max() <= 1.0):  # also catches NaN; in range, it costs two reductions
            if not np.isfinite(a).all():
                raise ValueError(f"action contains NaN or inf at indices {np.flatnonzero(~np.isfinite(a)).tolist()}")
            a = np.minimum(np.maximum(a, -1.0), 1.0)
        n = NUM_LOLA_JOINTS
        stiffness = action_to_stiffness(a[n:]) if self.control_stiffness else self._full_stiffness
        # Contacts are watched at every physics step only while a toe can reach the ball within one cycle.
        watch_ball = self._toe_distance < _BALL_WATCH_DISTANCE
        result = self.sim.step(action_to_targets(a[:n]), stiffness, watch_ball)
        self._step_count += 1
        if result.physics_error is not None:
            info = {"physics_error": result.physics_error, "task": self.task}
            return self._obs.copy(), 0.0, True, False, info  # the last valid observation

        reading = self.sensors.read(self.sim)
        ball_p, ball_v = self.sim.ball_xy_and_velocity()
        new_touch = self.tracker.update(self.sim.time, result.ball_touched, ball_v)
        fell_now = not self._fell and self._has_fallen()
        self._fell = self._fell or fell_now

        w = self.reward_weights
        terms = {"alive": w["alive"]}
        toe_distance = self._nearest_toe_distance(ball_p)
        before_touch = self.tracker.contacts == 0 or (new_touch and self.tracker.contacts == 1)
        terms["approach"] = w["approach"] * (self._toe_distance - toe_distance) if before_touch else 0.0
        self._toe_distance = toe_distance
        rest = rest_position(ball_p, ball_v)
        target_error = self.tracker.rest_to_target(rest)
        terms["progress"] = w["progress"] * (self._target_error - target_error) / self.task.distance
        self._target_error = target_error
        da = a - self._prev_action
        terms["action_rate"] = -w["action_rate"] * float(da @ da) / da.size
        terms["fall"] = -w["fall"] if fell_now else 0.0
        terms["extra_touch"] = -w["extra_touch"] if new_touch and self.tracker.contacts > 1 else 0.0

        terminated = self._fell
        truncated = not terminated and self._step_count >= self.max_steps
        metrics = self.tracker.metrics(rest, self._fell)
        terms["success"] = w["success"] if (terminated or truncated) and metrics["is_success"] else 0.0
        reward = float(sum(terms.values()))

        velocity = (reading.position - self._last_encoder) / self.dt
        self._last_encoder = reading.position
        self._prev_action = a
        obs = self._observation(reading, self.ball_observer.observe(reading), velocity)
        info = dict(zip(self._reward_keys, terms.values(), strict=True))
        info.update(metrics)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if self.task is None:
            raise RuntimeError("call reset() before render()")
        if self.render_mode == "human":
            return self._render_human()
        if self._renderer is None:
            from nao_kick_env.rendering import make_renderer

            self._renderer = make_renderer(self.sim.model, *self.render_size)
        cam = self._render_camera
        cam.lookat[:] = (*(self._robot_origin + self._robot_rot @ np.array((0.25, 0.0))), 0.2)
        cam.distance, cam.azimuth, cam.elevation = 1.6, 150.0, -20.0
        self._renderer.update_scene(self.sim.data, camera=cam)
        return self._renderer.render()

    def _render_human(self) -> None:
        if self._viewer is None:
            import mujoco.viewer

            self._viewer = mujoco.viewer.launch_passive(self.sim.model, self.sim.data)
        self._viewer.sync()

    def close(self) -> None:
        self.ball_observer.close()
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    # ------------------------------------------------------------- helpers
    def _nearest_toe_distance(self, ball_xy: np.ndarray) -> float:
        """Horizontal distance [m] from the ball centre to the nearer toe (front of a sole)."""
        pos, mat = self.sim.data.site_xpos, self.sim.data.site_xmat
        bx, by = ball_xy[0], ball_xy[1]
        best = math.inf
        for site in self.sim.sole_sites:
            toe_x = pos[site, 0] + _TOE_DISTANCE * mat[site, 0]
            toe_y = pos[site, 1] + _TOE_DISTANCE * mat[site, 3]
            best = min(best, math.hypot(toe_x - bx, toe_y - by))
        return best

    def _has_fallen(self) -> bool:
        data = self.sim.data
        return bool(data.qpos[2] < self.fall_height or data.xmat[self.sim.torso_body, 8] < self.fall_cos_tilt)

    def _observation(self, reading: SensorReading, ball: BallEstimate, velocity: np.ndarray) -> np.ndarray:
        """Concatenate in the order of ``observation_structure`` (a test checks the two agree)."""
        tail = np.array((float(ball.visible), *self._command, self._step_count * self.dt))
        obs = np.concatenate((reading.position, velocity, reading.gyroscope, reading.accelerometer,
                              reading.angles, reading.fsr, self._prev_action, ball.position, ball.velocity,
                              tail)).astype(np.float32)
        self._obs = obs
        return obs
