"""Run a controller on ``NaoKick-v1`` over seeded episodes, in parallel processes when asked.

Episode ``i`` uses seed ``seed + i``, so a run is reproducible and any episode can be replayed alone. The
default conditions are v1's: nominal sensor noise, the ball seen through the rendered cameras, a randomized
robot. A record holds every episode's row, the aggregate (rates with Wilson 95 % intervals), the whole env
configuration, the controller's backend and the provenance (commit, versions, model and calibration hashes).
"""

from __future__ import annotations

import math
import multiprocessing
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

from tqdm import tqdm

from nao_kick.controllers.planning import InlinePlanner
from nao_kick.controllers.registry import Controller
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.kick_metrics import METRIC_KEYS
from nao_kick.eval.entries import entry_factory, entry_hashes
from nao_kick.eval.metrics import aggregate
from nao_kick.eval.provenance import provenance
from nao_kick.jsonio import write_json_atomic
from nao_kick.robot.spec import RobotSpec

TASK_KEYS = ("seed", "foot", "ball_x_m", "ball_y_m", "target_direction_deg", "target_distance_m")
EPISODE_KEYS = (*TASK_KEYS, *METRIC_KEYS, "steps", "duration_s", "return", "physics_error")


@dataclass(frozen=True)
class EvalConfig:
    """What to evaluate and under which conditions (the defaults are v1's)."""

    controller: str = "stand"  # an entry (nao_kick.eval.entries): a registered name, module:factory or policy:DIR
    episodes: int = 10
    seed: int = 0
    noise: str = "nominal"
    ball_obs: str = "vision"
    timing: str = "v5"
    randomize: bool = True
    workers: int = 1
    plan_latency: int = 0  # [cycles] from asking for a kick plan to its taking effect (the robot runtime's: 10)

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ValueError(f"episodes must be ≥ 1, got {self.episodes}")
        if self.workers < 1:
            raise ValueError(f"workers must be ≥ 1, got {self.workers}")
        if self.plan_latency < 0:
            raise ValueError(f"plan_latency must be ≥ 0 cycles, got {self.plan_latency}")

    def make_env(self) -> NaoKickEnv:
        return NaoKickEnv(timing=self.timing, noise=self.noise, ball_obs=self.ball_obs, randomize=self.randomize)

    def make_controller(self, spec: RobotSpec) -> Controller:
        """The entry's controller, its plan search on an ``InlinePlanner`` of ``plan_latency`` (where not 0)."""
        controller = entry_factory(self.controller)(spec)
        if self.plan_latency:
            if not hasattr(controller, "use_planner"):
                raise ValueError(f"{self.controller!r} has no plan search: plan_latency does not apply to it")
            controller.use_planner(InlinePlanner(self.plan_latency))
        return controller


@dataclass
class EvalResult:
    config: EvalConfig
    episodes: list[dict]
    aggregate: dict
    wall_time_s: float
    complete: bool = True
    env_config: dict = field(default_factory=dict)
    backend: str | None = None  # the WBOSC's backend ("compiled" | "python"), None for other controllers
    provenance: dict = field(default_factory=provenance)
    policies: dict = field(default_factory=dict)  # entry → SHA-256 of its policy folder (policy:DIR entries)

    def to_json(self) -> dict:
        return {"config": asdict(self.config), "aggregate": self.aggregate, "episodes": self.episodes,
                "wall_time_s": self.wall_time_s, "complete": self.complete, "env": self.env_config,
                "backend": self.backend, "provenance": self.provenance, "policies": self.policies}

    def write_json(self, path: Path) -> None:
        """Write atomically (a partial file never replaces a good one)."""
        write_json_atomic(path, self.to_json())


def play(env: NaoKickEnv, controller: Controller, seed: int, options: dict | None = None,
         on_step: Callable[[int], None] | None = None) -> dict:
    """One seeded episode of ``controller`` on ``env`` (``options`` as ``env.reset`` takes them); its row
    (``EPISODE_KEYS``). ``on_step(steps)`` is called after the reset (0) and after every step (a video's frames)."""
    obs, info = env.reset(seed=seed, options=options)
    controller.reset(obs)
    task = env.task
    total, steps, last = 0.0, 0, info
    if on_step is not None:
        on_step(0)
    while True:
        obs, reward, terminated, truncated, last = env.step(controller.act(obs))
        total += reward
        steps += 1
        if on_step is not None:
            on_step(steps)
        if terminated or truncated:
            break
    row = {"seed": seed, "foot": task.foot, "ball_x_m": float(task.ball_xy[0]), "ball_y_m": float(task.ball_xy[1]),
           "target_direction_deg": math.degrees(task.direction), "target_distance_m": task.distance,
           "steps": steps, "duration_s": steps * env.dt, "return": total, "physics_error": last["physics_error"]}
    if last["physics_error"]:  # no metrics after a physics failure: the episode counts as failed
        row.update({k: math.nan for k in METRIC_KEYS})
        row.update({"is_success": False, "fell": False, "ball_contacts": 0, "ball_touched": False,
                    "ball_moved": False})
    else:
        row.update({k: last[k] for k in METRIC_KEYS})
    return {k: row[k] for k in EPISODE_KEYS}


def run_episode(config: EvalConfig, seed: int, env: NaoKickEnv | None = None) -> dict:
    """One seeded episode of ``config``'s controller; returns its row (``EPISODE_KEYS``)."""
    own_env = env is None
    env = env or config.make_env()
    try:
        return play(env, config.make_controller(env.robot_spec), seed)
    finally:
        if own_env:
            env.close()


_WORKER: tuple[EvalConfig, NaoKickEnv] | None = None


def _init_worker(config: EvalConfig) -> None:
    global _WORKER
    _WORKER = (config, config.make_env())


def _run_in_worker(seed: int) -> dict:
    assert _WORKER is not None
    config, env = _WORKER
    return run_episode(config, seed, env)


def describe(config: EvalConfig) -> tuple[dict, str | None]:
    """The env's whole configuration and the controller's backend, checking both build (before workers
    start: a bad argument fails at once)."""
    env = config.make_env()
    try:
        controller = config.make_controller(env.robot_spec)
        return env.config(), getattr(controller, "backend", None)
    finally:
        env.close()


def evaluate(config: EvalConfig, progress: bool = True) -> EvalResult:
    """Run ``config.episodes`` episodes; Ctrl-C keeps the finished ones (``complete`` is then False)."""
    start = time.perf_counter()
    env_config, backend = describe(config)
    seeds = [config.seed + i for i in range(config.episodes)]
    rows: list[dict] = []
    complete = True
    bar = tqdm(total=len(seeds), desc=f"eval {config.controller}", unit="ep", disable=not progress)
    try:
        if config.workers == 1:
            env = config.make_env()
            try:
                for s in seeds:
                    rows.append(run_episode(config, s, env))
                    bar.update(1)
            finally:
                env.close()
        else:
            # spawn, not fork: a forked OpenGL (EGL) context deadlocks in the child
            with ProcessPoolExecutor(max_workers=config.workers, initializer=_init_worker, initargs=(config,),
                                     mp_context=multiprocessing.get_context("spawn")) as pool:
                for row in pool.map(_run_in_worker, seeds):
                    rows.append(row)
                    bar.update(1)
    except KeyboardInterrupt:
        complete = False
    finally:
        bar.close()
    if not rows:
        raise RuntimeError("evaluation interrupted before any episode finished")
    rows.sort(key=lambda r: r["seed"])
    return EvalResult(config, rows, aggregate(rows), time.perf_counter() - start, complete, env_config, backend,
                      policies=entry_hashes([config.controller]))
