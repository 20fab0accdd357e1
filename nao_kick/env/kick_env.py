"""``NaoKick-v1``: a NAO standing in front of the SPL ball, commanded to kick it a given direction and distance."""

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

from nao_kick.env import mjcf
from nao_kick.env.ball import REST_SPEED, BallRollout, rest_position
from nao_kick.env.disturbances import BallMove, Disturbance, Push, Throw, disturbance_preset, draw
from nao_kick.env.disturbances import definition as disturbance_definition
from nao_kick.env.kick_metrics import KickTracker, tilt_deg
from nao_kick.env.randomization import DomainRandomization, Randomizer
from nao_kick.env.scenario import KickScenario, KickTask
from nao_kick.env.sensors.noise import noise_level
from nao_kick.env.sensors.sensors import GRAVITY, SensorModel, SensorReading
from nao_kick.env.sim.simulator import NaoSim
from nao_kick.env.vision.observers import BALL_OBS_MODES, RobotFrame, VisionConfig, make_ball_observer
from nao_kick.env.vision.tracker import BallEstimate
from nao_kick.robot.action import action_to_stiffness, action_to_targets
from nao_kick.robot.lola import NUM_LOLA_JOINTS
from nao_kick.robot.observation import ObservationBuilder, observation_size
from nao_kick.robot.spec import RobotSpec
from nao_kick.robot.timing import timing_preset

# In the order the terms are computed in ``step`` (their info keys are derived from it). ``fall`` outweighs
# everything a kick can earn (progress ≤ its weight, approach ≤ its weight × the toe's first distance to the
# ball, ≈ 0.1–0.3 m), so a kick that ends in a fall returns less than standing still (0); ``alive`` is 0: a
# positive one would pay for never finishing the kick (a finished kick ends the episode).
DEFAULT_REWARD_WEIGHTS: Mapping[str, float] = {
    "alive": 0.0, "approach": 2.0, "progress": 10.0, "action_rate": 0.05, "fall": 20.0, "extra_touch": 2.0,
    "success": 10.0,
}
EPISODE_CAP_S = 8.0  # [s] the longest episode (a kick with a support step is over by ≈ 3.7 s)
STILL_S = 1.0  # [s] an episode ends after the kick once the robot has stood still this long
STILL_LINEAR_SPEED = 0.1  # [m/s] "still": the torso slower than this …
STILL_ANGULAR_SPEED = 0.5  # [rad/s] … turning slower than this, and both feet loaded
FOOT_LOADED_KG = 0.5  # [kg] a sole carrying more than this (true load, not the FSR reading) is down …
FOOT_UNLOADED_KG = 0.2  # [kg] … and one carrying less is up (hysteresis between the two)
_HAS_DISPLAY = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
# The toe: the front edge of the sole, this far ahead of the sole frame along its x axis [m].
_TOE_DISTANCE = 0.11
# Closer than this [m], a toe could touch the ball within one control cycle (feet move < 5 m/s; the
# nearest robot geom to the ball is always within this of a toe or the ball is out of reach).
_BALL_WATCH_DISTANCE = 0.5
# Secant-like corrections of a rolling disturbance's start speed (each simulates the roll alone, ≈ 1 ms).
_ROLL_SPEED_ITERATIONS = 3
# The independent random streams an episode's seed is split into (numpy SeedSequence.spawn, in this order):
# the same seed gives the same task whatever noise, randomization or vision are switched on.
SEED_STREAMS = ("task", "randomization", "sensors", "vision", "disturbance")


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
    that 0 is the ``home`` posture and ±1 the joint limits (``nao_kick.robot.action``). With
    ``control_stiffness=True`` the action has 50 entries; entries 25–49 are stiffness, [−1, 1] → [0, 1].
    The action is copied on entry; out-of-range values are clipped to [−1, 1]; NaN/inf or a wrong shape raise
    ``ValueError``.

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

    The robot frame is fixed per episode: the torso's ground projection and heading at reset. A controller
    is built from ``robot_spec`` (the layout, control period, delays, action map, joint order and model
    identity) and needs nothing else.

    ## Rewards
    Each term is in ``info`` as ``reward_<name>``; weights ``w`` are the ``reward_weights`` argument:

    - ``alive`` = w·1 each step (w = 0 by default);
    - ``approach`` = w·(d_{t−1} − d_t) until the first touch, d = distance [m] from the nearer toe to the ball;
    - ``progress`` = w·(e_{t−1} − e_t)/D, e = distance [m] from the ball's rest point to the target, D the
      target distance: the rolling model's prediction during the episode, the simulated rest point at its last
      step, so the terms add up to w·(1 − e_end/D) ≤ w;
    - ``action_rate`` = −w·mean((a_t − a_{t−1})²);
    - ``fall`` = −w once when the robot falls; ``extra_touch`` = −w for every touch after the first;
    - ``success`` = +w at the last step of an episode whose kick succeeded (``info["is_success"]``).

    With the default weights standing still returns 0, a successful kick ≥ 17 less its action-rate cost, and
    a kick that ends in a fall less than 0 however far the ball went.

    ## Starting State
    The ``home`` keyframe (standing, knees bent) at the field position (−2, 0) facing +x, the ball at the
    nominal kick spot of a random foot plus a uniform offset, target direction and distance uniform
    (``KickScenario``: x −100…+40 mm, y ±40 mm, ±30°, 1–4 m). The robot is randomized (``randomize``) first.

    ## Episode End
    Terminates when the robot falls (torso below ``fall_height`` or tilted beyond ``fall_tilt_deg``), when the
    physics fails (``info["physics_error"]``: the episode fails and costs the fall penalty), or when the kick is
    over: the ball has been touched and the robot has since stood still for ``still_s`` (torso slower than
    0.1 m/s and 0.5 rad/s, both feet loaded, no foot put down) after its last foot placement. Truncates at
    ``max_episode_s`` (through ``gym.make`` also at ``spec.max_episode_steps`` = 800: pass ``max_episode_steps``
    with a longer ``max_episode_s``). At the last step the
    ball's roll is simulated to its end (the ball alone, ``BallRollout``) and the metrics use that rest point.
    Kick metrics are in ``info`` at every step (``nao_kick.env.kick_metrics``: ``is_success``,
    ``direction_error_deg``, ``direction_offset_deg`` (+ = left of the target), ``ball_speed_mps``,
    ``ball_travel_m``, ``rest_distance_to_target_m``, ``fell``, ``time_to_contact_s``, ``ball_contacts``,
    ``ball_touched``, ``ball_moved``, ``peak_tilt_deg``, ``final_tilt_deg``), always numbers (NaN where
    undefined); ``rest_simulated`` says whether the rest point is the simulated one.

    ## Arguments
    - ``timing``: ``"v5"`` (100 Hz, a command shows in the measurements after 2 cycles = 20 ms) or ``"v6"``
      (83.3 Hz, 3 cycles ≈ 36 ms) or a ``Timing``.
    - ``noise``: ``"none"``, ``"nominal"``, ``"harsh"`` (``nao_kick.env.sensors.noise``) or a ``NoiseLevel``.
    - ``randomize``: ``True`` (the default ranges of ``DomainRandomization``), ``False`` (the nominal robot,
      which is the controllers' model) or a ``DomainRandomization``.
    - ``ball_obs``: ``"vision"`` (rendered cameras → OpenCV → projection → tracker), ``"vision_model"`` (the
      fitted error model of ``vision``, fast, for training) or ``"oracle"`` (ground truth, for debugging and
      upper bounds); ``vision``: a ``VisionConfig`` (resolutions, frame rate, latency).
    - ``control_stiffness``: add 25 stiffness entries to the action.
    - ``max_episode_s`` [s]: the cap; ``still_s`` [s]: the standing time that ends a kick. ``scenario``: a
      ``KickScenario``.
    - ``reward_weights``: overrides of ``DEFAULT_REWARD_WEIGHTS`` by name.
    - ``fall_height`` [m], ``fall_tilt_deg`` [deg]: fall detection.
    - ``disturbance``: None, ``"moving-ball"`` (the ball is displaced or set rolling after the command),
      ``"push"`` (a ball is thrown at the torso during the first single support) or a ``MovingBall``/``Push``
      (``nao_kick.env.disturbances``); ``info["disturbed"]`` says whether it has happened.
    - ``render_mode``: ``"rgb_array"`` or ``"human"`` (a viewer window; only where a display exists);
      ``render_width``/``render_height`` [px].

    ``reset(seed=s)`` splits the seed into independent streams (``SEED_STREAMS``): task, randomization,
    sensor noise, vision and the disturbance; ``options={"task": KickTask(...)}`` sets the task instead of drawing
    it, and ``options={"ball_world_xy": (x, y)}`` places the robot (facing +x, the opposite goal) so that the ball
    lies at that point of the field [m] (the centre is the origin; by default the robot stands at (−2, 0)).

    ## Version History
    - v1: episodes last until the robot has stood still 1 s after the kick (cap 8 s) and the ball's rest
      point is simulated; the success rule adds the torso's peak (≤ 25°) and final (≤ 10°) tilt; the robot is
      randomized and the ball seen through the cameras by default; seeds split into independent streams;
      rewards: alive 0, fall 20; metrics are NaN (not None) where undefined; the controllers' ``robot_spec``.
    - v0: first version (3 s episodes, the rest point extrapolated, the nominal robot and the true ball by
      default). Removed: its figures counted kicks whose robot fell after the episode.
    """

    # "human" opens MuJoCo's viewer window, so it is offered only where a display exists.
    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array", *(["human"] if _HAS_DISPLAY else [])], "render_fps": 100}

    def __init__(
        self,
        timing: Any = "v5",
        noise: Any = "nominal",
        randomize: bool | DomainRandomization = True,
        ball_obs: str = "vision",
        control_stiffness: bool = False,
        max_episode_s: float = EPISODE_CAP_S,
        still_s: float = STILL_S,
        scenario: KickScenario | None = None,
        reward_weights: Mapping[str, float] | None = None,
        fall_height: float = 0.2,
        fall_tilt_deg: float = 50.0,
        render_mode: str | None = None,
        render_width: int = 320,
        render_height: int = 240,
        vision: VisionConfig | None = None,
        disturbance: str | Disturbance | None = None,
    ) -> None:
        EzPickle.__init__(self, timing, noise, randomize, ball_obs, control_stiffness, max_episode_s, still_s,
                          scenario, reward_weights, fall_height, fall_tilt_deg, render_mode, render_width,
                          render_height, vision, disturbance)
        self.timing = timing_preset(timing)
        self.noise = noise_level(noise)
        if ball_obs not in BALL_OBS_MODES:
            raise ValueError(f"ball_obs must be one of {BALL_OBS_MODES}, got {ball_obs!r}")
        if not max_episode_s > 0 or not still_s >= 0:
            raise ValueError(f"max_episode_s must be positive and still_s ≥ 0, got {max_episode_s!r}, {still_s!r}")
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

        self.disturbance = disturbance_preset(disturbance)
        self.ball_obs = ball_obs
        self.control_stiffness = bool(control_stiffness)
        self.scenario = scenario or KickScenario()
        self.randomization = randomize or None
        self.reward_weights = weights
        self._reward_keys = tuple(f"reward_{k}" for k in DEFAULT_REWARD_WEIGHTS)
        self.fall_height = float(fall_height)
        self.fall_cos_tilt = float(np.cos(np.deg2rad(fall_tilt_deg)))
        self.render_mode = render_mode
        self.render_size = (int(render_height), int(render_width))
        self.metadata = {**self.metadata, "render_fps": round(self.timing.control_hz)}

        self.sim = NaoSim(self.timing, scene="scene_kick_push" if isinstance(self.disturbance, Push) else "scene_kick")
        self._infer_touches = not self.sim.has_projectile  # a thrown ball may move the ball too
        self.sensors = SensorModel(self.noise, self.timing.sensor_delay)
        self.randomizer = Randomizer(self.sim, randomize) if randomize else None
        self.ball_observer = make_ball_observer(ball_obs, self.sim.model, vision)
        self.ball_rollout = BallRollout(self.sim.model)
        self.dt = self.timing.control_dt
        self.max_episode_s, self.still_s = float(max_episode_s), float(still_s)
        self.max_steps = round(max_episode_s / self.dt)

        n_action = NUM_LOLA_JOINTS * (2 if self.control_stiffness else 1)
        self.action_space = spaces.Box(-1.0, 1.0, (n_action,), np.float32)
        self.observation_structure = _observation_layout(n_action)
        n_obs = max(end for _, end in self.observation_structure.values())
        if n_obs != observation_size(n_action):
            raise AssertionError("the observation layout and ObservationBuilder disagree")
        self.observation_space = spaces.Box(-np.inf, np.inf, (n_obs,), np.float32)
        self._observer = ObservationBuilder(n_action, self.dt)
        self._obs = np.zeros(n_obs, np.float32)
        self._full_stiffness = np.ones(NUM_LOLA_JOINTS)
        self._renderer: mujoco.Renderer | None = None
        self._viewer = None
        self._render_camera = mujoco.MjvCamera()
        self.task: KickTask | None = None
        self._disturbance: BallMove | Throw | None = None  # this episode's draw, until it happens
        self._disturbance_time = math.inf  # [s] when it happens

    @property
    def robot_spec(self) -> RobotSpec:
        """What a controller is built from (``nao_kick.controllers.make_controller(name, env.robot_spec)``)."""
        return RobotSpec(self.observation_structure, self.dt, self.timing.command_delay, self.timing.sensor_delay,
                         self.timing.name, self.control_stiffness)

    def config(self) -> dict[str, Any]:
        """The env's whole configuration as plain values (evaluation records carry it)."""
        import dataclasses

        return {"id": "NaoKick-v1", "timing": dataclasses.asdict(self.timing), "noise": dataclasses.asdict(self.noise),
                "randomize": dataclasses.asdict(self.randomization) if self.randomization else None,
                "ball_obs": self.ball_obs, "control_stiffness": self.control_stiffness,
                "max_episode_s": self.max_episode_s, "still_s": self.still_s,
                "scenario": dataclasses.asdict(self.scenario), "reward_weights": dict(self.reward_weights),
                "fall_height": self.fall_height, "fall_tilt_deg": math.degrees(math.acos(self.fall_cos_tilt)),
                "disturbance": disturbance_definition(self.disturbance) if self.disturbance else None}

    # ------------------------------------------------------------------ API
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        streams = dict(zip(SEED_STREAMS, np.random.SeedSequence(int(self.np_random.integers(2**63))).spawn(
            len(SEED_STREAMS)), strict=True))
        rng = {name: np.random.default_rng(stream) for name, stream in streams.items()}
        extra_delay = self.randomizer.apply(rng["randomization"]) if self.randomizer else 0
        self.sim.reset(extra_command_delay=extra_delay)
        options = options or {}
        self.task = options["task"] if "task" in options else self.scenario.sample(rng["task"])
        if "ball_world_xy" in options:  # the robot stands so that the ball lies there (field coordinates [m])
            ball_world = np.asarray(options["ball_world_xy"], dtype=float)
            if ball_world.shape != (2,) or not np.isfinite(ball_world).all():
                raise ValueError(f"options['ball_world_xy'] must be two finite numbers [m], got {ball_world}")
            x0, y0 = ball_world - self.task.ball_xy
        else:
            x0, y0 = mjcf.KICK_SCENE_ROBOT_XY
        self.sim.place_robot(float(x0), float(y0), 0.0)
        torso = self.sim.torso_position()
        rot = self.sim.torso_rotation()
        yaw = float(np.arctan2(rot[1, 0], rot[0, 0]))
        c, s = np.cos(yaw), np.sin(yaw)
        self._robot_rot = np.array(((c, -s), (s, c)))  # world from robot, 2-D
        self._robot_origin = torso[:2].copy()
        self.sim.place_ball(self._robot_origin + self._robot_rot @ self.task.ball_xy)
        self._command = (math.cos(self.task.direction), math.sin(self.task.direction), self.task.distance)

        reading = self.sensors.reset(rng["sensors"], self.sim)
        self.ball_observer.reset(self.sim, reading, RobotFrame(self._robot_origin, self._robot_rot), rng["vision"])
        self._observer.reset(reading.packet)
        self._prev_action = np.zeros(self.action_space.shape, np.float64)
        self._full_stiffness = np.ones(NUM_LOLA_JOINTS)
        self._step_count = 0
        self._fell = False
        self._feet_down = [True, True]
        self._still_since = 0.0  # [s] since when the robot stands still with both feet down
        self._disturbed = False
        ball_p, ball_v = self.sim.ball_xy_and_velocity()
        self.tracker = KickTracker(self.task, self._robot_rot, ball_p)
        self.tracker.update(0.0, False, ball_v, tilt_deg(float(rot[2, 2])))
        self._toe_distance = self._nearest_toe_distance(*ball_p.tolist())
        self._target_error = self.tracker.rest_to_target(rest_position(ball_p, ball_v))
        self._disturbance = (draw(self.disturbance, self.task, self.scenario, rng["disturbance"])
                             if self.disturbance else None)
        self._disturbance_time = self._disturbance.time_s if isinstance(self._disturbance, BallMove) else math.inf
        obs = self._observation(reading, self.ball_observer.observe(reading))
        info = {"task": self.task, **self.tracker.metrics(ball_p, False), "rest_simulated": False,
                "physics_error": False, "disturbed": False, "disturbance": self._disturbance}
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        if self.task is None:
            raise RuntimeError("call reset() before step()")
        a = np.array(action, dtype=np.float64)  # a copy: the caller may change or reuse its array
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        if not all(-1.0 <= x <= 1.0 for x in a.tolist()):  # also catches NaN; cheaper than numpy on a few dozen floats
            if not np.isfinite(a).all():
                raise ValueError(f"action contains NaN or inf at indices {np.flatnonzero(~np.isfinite(a)).tolist()}")
            np.clip(a, -1.0, 1.0, out=a)
        if self._disturbance is not None and self.sim.time >= self._disturbance_time - 1e-9:
            self._disturb()
        n = NUM_LOLA_JOINTS
        stiffness = action_to_stiffness(a[n:]) if self.control_stiffness else self._full_stiffness
        # Contacts are watched at every physics step only while the ball moves and a toe can reach it within one
        # cycle. Where only the robot can move it (no projectile in the scene), a ball at rest stays at rest unless
        # touched: if it moves after the cycle, it was touched.
        ball_resting = self._infer_touches and self.sim.ball_resting(REST_SPEED)
        watch_ball = not ball_resting and self._toe_distance < _BALL_WATCH_DISTANCE
        result = self.sim.step(action_to_targets(a[:n], clip=False), stiffness, watch_ball)
        self._step_count += 1
        if result.physics_error is not None:  # the state is lost: the episode ends, failed, costing a fall
            metrics = {**self.tracker.metrics(np.full(2, math.nan), self._fell), "is_success": False}
            terms = dict.fromkeys(self._reward_keys, 0.0)
            terms["reward_fall"] = -self.reward_weights["fall"]
            info = {**terms, **metrics, "rest_simulated": False, "physics_error": True,
                    "physics_error_message": result.physics_error, "disturbed": self._disturbed}
            return self._obs.copy(), terms["reward_fall"], True, False, info  # the last valid observation

        reading = self.sensors.read(self.sim)
        px, py, vx, vy = self.sim.ball_state_xy()
        t = self.sim.time
        up_z = self._torso_up_z()
        touched = result.ball_touched or (ball_resting and not self.sim.ball_resting(REST_SPEED))
        new_touch = self.tracker.update(t, touched, (vx, vy), tilt_deg(up_z))
        fell_now = not self._fell and self._has_fallen(up_z)
        self._fell = self._fell or fell_now
        still = self._track_stillness(t)  # every step, before and after the touch
        if (isinstance(self._disturbance, Throw) and self._disturbance_time == math.inf
                and not (self._feet_down[0] and self._feet_down[1])):  # the first single support: the throw's clock
            self._disturbance_time = t + self._disturbance.delay_s
        tracker = self.tracker
        kick_over = (tracker.contacts > 0 and still
                     and t - max(self._still_since, tracker.first_contact_time) >= self.still_s - 1e-9)

        w = self.reward_weights
        toe_distance = self._nearest_toe_distance(px, py)
        before_touch = tracker.contacts == 0 or (new_touch and tracker.contacts == 1)
        approach = w["approach"] * (self._toe_distance - toe_distance) if before_touch else 0.0
        self._toe_distance = toe_distance

        terminated = self._fell or kick_over
        truncated = not terminated and self._step_count >= self.max_steps
        end = terminated or truncated
        rest = self.ball_rollout.rest_point(self.sim.model, self.sim.data) if end else rest_position((px, py), (vx, vy))
        target_error = tracker.rest_to_target(rest)
        progress = w["progress"] * (self._target_error - target_error) / self.task.distance
        self._target_error = target_error
        da = a - self._prev_action
        metrics = tracker.metrics(rest, self._fell)
        terms = (w["alive"], approach, progress, -w["action_rate"] * float(np.dot(da, da)) / da.size,
                 -w["fall"] if fell_now else 0.0,
                 -w["extra_touch"] if new_touch and tracker.contacts > 1 else 0.0,
                 w["success"] if end and metrics["is_success"] else 0.0)
        reward = float(sum(terms))

        self._prev_action = a
        obs = self._observation(reading, self.ball_observer.observe(reading))
        info = dict(zip(self._reward_keys, terms, strict=True))
        info.update(metrics)
        info["rest_simulated"] = end
        info["physics_error"] = False
        info["disturbed"] = self._disturbed
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    def set_stiffness(self, stiffness: np.ndarray) -> None:
        """The servos' stiffness [0, 1] (25, LoLA order) that every step applies from now on when the action
        carries none (``control_stiffness`` False); 1 again after every reset. ``nao-kick lola-sim`` sets what its
        client commands."""
        s = np.asarray(stiffness, dtype=np.float64)
        if s.shape != (NUM_LOLA_JOINTS,) or not np.isfinite(s).all():
            raise ValueError(f"stiffness must be {NUM_LOLA_JOINTS} finite numbers, got shape {s.shape}")
        self._full_stiffness = np.clip(s, 0.0, 1.0)

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if self.task is None:
            raise RuntimeError("call reset() before render()")
        if self.render_mode == "human":
            return self._render_human()
        if self._renderer is None:
            from nao_kick.env.rendering import make_renderer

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
    def _disturb(self) -> None:
        """Apply this episode's disturbance now (a ball already touched is not moved)."""
        event, self._disturbance, self._disturbance_time = self._disturbance, None, math.inf
        if isinstance(event, Throw):
            self.sim.throw_projectile(*event.release(self.sim.torso_position(), self._robot_rot))
        elif self.tracker.contacts == 0:
            rest_world = self._robot_origin + self._robot_rot @ event.rest_xy
            if event.mode == "displaced":
                self.sim.place_ball(rest_world)
            else:  # the start speed that stops the simulated ball there (the carpet's deceleration is not constant)
                p_world, _ = self.sim.ball_xy_and_velocity()
                velocity = self._robot_rot @ event.velocity(self._robot_rot.T @ (p_world - self._robot_origin))
                wanted = float(np.hypot(*(rest_world - p_world)))
                for _ in range(_ROLL_SPEED_ITERATIONS):
                    self.sim.place_ball(p_world, velocity)
                    rest_world = self.ball_rollout.rest_point(self.sim.model, self.sim.data)
                    velocity = velocity * math.sqrt(wanted / max(float(np.hypot(*(rest_world - p_world))), 1e-6))
            self.tracker.move_ball(rest_world)  # the command is relative to the ball: the target moves with it
            self._target_error = self.tracker.rest_to_target(rest_world)
            self._toe_distance = self._nearest_toe_distance(*self.sim.ball_xy_and_velocity()[0].tolist())
        else:
            return
        self._disturbed = True

    def _nearest_toe_distance(self, ball_x: float, ball_y: float) -> float:
        """Horizontal distance [m] from the ball centre (world x, y [m]) to the nearer toe (front of a sole)."""
        pos, mat = self.sim.data.site_xpos, self.sim.data.site_xmat
        best = math.inf
        for site in self.sim.sole_sites:
            px, py, c, s = pos.item(site, 0), pos.item(site, 1), mat.item(site, 0), mat.item(site, 3)
            best = min(best, math.hypot(px + _TOE_DISTANCE * c - ball_x, py + _TOE_DISTANCE * s - ball_y))
        return best

    def _track_stillness(self, t: float) -> bool:
        """Whether the robot stands still now (both feet down, none just put down, the torso still); ``_still_since``
        is when it last did not."""
        still = True
        for k, force in enumerate(self.sim.sole_loads()):
            foot_load = force / GRAVITY  # [kg] the sole's true load
            if self._feet_down[k] and foot_load < FOOT_UNLOADED_KG:
                self._feet_down[k] = False
            elif not self._feet_down[k] and foot_load > FOOT_LOADED_KG:
                self._feet_down[k] = True  # a foot placement
                still = False
        if still and self._feet_down[0] and self._feet_down[1]:
            vx, vy, vz, wx, wy, wz = self.sim.data.qvel[:6].tolist()
            still = math.hypot(vx, vy, vz) < STILL_LINEAR_SPEED and math.hypot(wx, wy, wz) < STILL_ANGULAR_SPEED
        else:
            still = False
        if not still:
            self._still_since = t
        return still

    def _torso_up_z(self) -> float:
        """The vertical component of the torso's z axis (1 upright) [-]."""
        return self.sim.data.xmat.item(self.sim.torso_body, 8)

    def _has_fallen(self, up_z: float) -> bool:
        return bool(self.sim.data.qpos[2] < self.fall_height or up_z < self.fall_cos_tilt)

    def _observation(self, reading: SensorReading, ball: BallEstimate) -> np.ndarray:
        """Fill a new observation in the order of ``observation_structure`` (``ObservationBuilder``; a test checks
        the two agree)."""
        self._obs = self._observer.build(reading.packet, self._prev_action, ball.position, ball.velocity,
                                         ball.visible, self._command, self._step_count * self.dt)
        return self._obs
