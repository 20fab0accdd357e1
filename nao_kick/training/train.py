"""``nao-kick train``: SB3 training from a zoo-format YAML config, one folder per run, resumable.

The config (``hyperparams/<name>.yml``, or any path) is rl-baselines3-zoo's format keyed by env id: ``n_envs``,
``n_timesteps``, ``policy``, ``normalize``, ``policy_kwargs`` (a Python expression over ``dict`` and ``nn``),
``callback``, ``env_kwargs``; every other key is the algorithm's. A run folder ``OUT/<algo>-<env>-s<seed>-<time>/``
holds:

- ``config.yml``: the exact section trained, with the overrides (seed, timesteps, n_envs) applied;
- ``run.json``: algorithm, env, seed, the provenance (commit, versions, model and calibration hashes), the machine
  and its cores, the command, a residual run's base WBOSC fingerprint (recorded at its start: a resume with code
  that builds another base is refused, and the policy card carries the recorded one); at the end the wall time
  and the env steps/s including updates;
- ``tb/`` (TensorBoard), ``eval/evaluations.npz`` (``EvalCallback``: mean return and success rate on a separate
  env, seeds ``EVAL_SEED + seed``; a resumed segment's in ``eval/from-<steps>/``), ``checkpoints/`` (model and
  VecNormalize statistics every ``checkpoint_freq`` steps: ``--resume RUN [--timesteps N]`` continues from the
  newest, its envs seeded ``seed + steps done``); Ctrl-C saves a checkpoint at the step it stopped and the policy,
  and marks the segment ``interrupted`` (the command exits 130);
- ``policy/``: the final policy folder (``policy_dir``), which ``nao-kick eval --policy`` runs.

Training episodes are not drawn from the evaluation seeds: each training env is seeded once with ``seed + i``
and its episodes follow from its own generator; the evaluation callback's env starts at ``EVAL_SEED + seed``.
"""

from __future__ import annotations

import functools
import json
import os
import platform
import re
import shutil
import time
from datetime import UTC, datetime
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from nao_kick.eval.provenance import provenance
from nao_kick.jsonio import write_json_atomic

if TYPE_CHECKING:
    from nao_kick.controllers.residual import ResidualConfig

ALGOS = ("ppo", "sac")
EVAL_SEED = 50_000_000  # the evaluation callback's env: far from every seed range the README names
ZOO_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "policy_kwargs", "callback", "env_kwargs")
UNSUPPORTED_ZOO_KEYS = ("env_wrapper", "frame_stack", "vec_env_wrapper", "normalize_kwargs")


def config_path(config: str | Path) -> Path:
    """A config by path, or by name among the shipped ``hyperparams/`` (``ppo``, ``sac``, ``ppo_scratch``)."""
    path = Path(config)
    if path.is_file():
        return path
    shipped = Path(str(resources.files("nao_kick.training") / "hyperparams")) / f"{config}.yml"
    if shipped.is_file():
        return shipped
    names = sorted(p.stem for p in shipped.parent.glob("*.yml"))
    raise ValueError(f"no config {config!r}: not a file, nor one of the shipped {names}")


def load_config(config: str | Path, env_id: str | None = None) -> tuple[str, str, dict]:
    """(algo, env id, hyperparameters) of a zoo-format YAML file (the algorithm from the file's name)."""
    path = config_path(config)
    sections = yaml.safe_load(path.read_text())
    if not isinstance(sections, dict) or not sections:
        raise ValueError(f"{path}: a zoo config maps env ids to hyperparameters")
    env_id = env_id or (next(iter(sections)) if len(sections) == 1 else None)
    if env_id not in sections:
        raise ValueError(f"{path}: pick an env with --env among {list(sections)}")
    algo = path.stem.split("_")[0].lower()
    if algo not in ALGOS:
        raise ValueError(f"{path}: the file name names the algorithm ({ALGOS}), got {path.stem!r}")
    hyper = dict(sections[env_id])
    bad = [k for k in UNSUPPORTED_ZOO_KEYS if k in hyper]
    if bad:
        raise ValueError(f"{path}: nao-kick train does not support {bad}")
    return algo, env_id, hyper


def make_registered(env_id: str, **kwargs: Any) -> Any:
    """``gym.make`` after importing the package that registers the envs (for spawned worker processes)."""
    import gymnasium as gym

    import nao_kick.env  # noqa: F401

    return gym.make(env_id, **kwargs)


def _policy_kwargs(value: Any) -> dict:
    if value is None or isinstance(value, dict):
        return dict(value or {})
    from torch import nn

    return eval(value, {"__builtins__": {}}, {"dict": dict, "nn": nn})  # the zoo's convention: a trusted file


def _callbacks(value: Any) -> list:
    from rl_zoo3.utils import get_callback_list

    return get_callback_list({"callback": value}) if value else []


def _normalize_kwargs(value: Any) -> dict | None:
    if not value:
        return None
    if value is True:
        return {}
    return eval(value, {"__builtins__": {}}, {"True": True, "False": False}) if isinstance(value, str) else dict(value)


def _machine() -> dict:
    return {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count()}


def _latest_checkpoint(run_dir: Path) -> tuple[Path, Path | None, int]:
    found = []
    for path in (run_dir / "checkpoints").glob("model_*_steps.zip"):
        match = re.fullmatch(r"model_(\d+)_steps\.zip", path.name)
        if match:
            found.append((int(match[1]), path))
    if not found:
        raise ValueError(f"{run_dir} has no checkpoint to resume from (checkpoints/model_<steps>_steps.zip)")
    steps, path = max(found)
    stats = run_dir / "checkpoints" / f"model_vecnormalize_{steps}_steps.pkl"
    return path, stats if stats.exists() else None, steps



def _residual_base(env_id: str, hyper: dict) -> tuple[ResidualConfig | None, dict | None]:
    """A residual run's ``ResidualConfig`` and its base WBOSC's fingerprint (``base_fingerprint``) from its
    hyperparameters; (None, None) for a run that trains no residual."""
    from nao_kick.controllers.residual import ResidualConfig
    from nao_kick.controllers.wbosc_kick import base_fingerprint

    env_kwargs = hyper.get("env_kwargs") or {}
    residual = ResidualConfig(**env_kwargs["residual"]) if isinstance(env_kwargs.get("residual"), dict) else None
    if residual is None and env_id != "NaoKickResidual-v1":
        return None, None
    residual = residual or ResidualConfig()
    return residual, base_fingerprint(residual.wbosc_config(), env_kwargs.get("timing", "v5"))

def train(config: str | Path = "ppo", seed: int = 0, timesteps: int | None = None, out: Path | str = "out/runs",
          resume: Path | str | None = None, n_envs: int | None = None, env_id: str | None = None,
          eval_freq: int = 20_000, eval_episodes: int = 10, checkpoint_freq: int = 50_000, progress: bool = True,
          command: str = "", vec_env: str | None = None, num_threads: int | None = 1) -> Path:
    """Train (or resume) one run; returns its folder. ``vec_env``: "subproc" (one process per env) or "dummy" (all in
    this process); None: subproc for more than one env. ``num_threads``: PyTorch's threads (``torch.set_num_threads``;
    None: PyTorch's default, one per core) — 1 by default: the networks are small, and more threads take the cores
    from the envs (``nao-kick bench training``: 538 against 373 steps/s on 2 cores). rl_zoo3's ``--vec-env`` and
    ``--num-threads``; both are recorded in ``run.json``."""
    if vec_env not in (None, "subproc", "dummy"):
        raise ValueError(f"vec_env must be 'subproc' or 'dummy', got {vec_env!r}")
    if num_threads is not None and num_threads < 1:
        raise ValueError(f"num_threads must be ≥ 1, got {num_threads}")
    import stable_baselines3
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    from nao_kick.controllers.wbosc_kick import check_base
    from nao_kick.training.policy_dir import save_policy

    if resume is not None:
        run_dir = Path(resume)
        if not (run_dir / "run.json").exists():
            raise ValueError(f"{run_dir} is not a training run (no run.json)")
        record = json.loads((run_dir / "run.json").read_text())
        algo, env_id = record["algo"], record["env_id"]
        hyper = yaml.safe_load((run_dir / "config.yml").read_text())[env_id]
        seed = record["seed"]
        residual, base = _residual_base(env_id, hyper)
        if base is not None and "base" in record:  # before anything is written
            check_base(record["base"], base, f"training run {run_dir}",
                       "resume it with the code it was started with, or start a new run")
        if timesteps is not None:  # a longer (or shorter) run than configured
            hyper["n_timesteps"] = int(timesteps)
            (run_dir / "config.yml").write_text(yaml.safe_dump({env_id: hyper}, sort_keys=False))
    else:
        algo, env_id, hyper = load_config(config, env_id)
        if timesteps is not None:
            hyper["n_timesteps"] = int(timesteps)
        if n_envs is not None:
            hyper["n_envs"] = int(n_envs)
        stamp = datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
        run_dir = Path(out) / f"{algo}-{env_id}-s{seed}-{stamp}"
        run_dir.mkdir(parents=True, exist_ok=False)
        (run_dir / "config.yml").write_text(yaml.safe_dump({env_id: hyper}, sort_keys=False))
        record = {"algo": algo, "env_id": env_id, "seed": seed, "config_source": str(config_path(config)),
                  "command": command, "machine": _machine(), "provenance": provenance(),
                  "started": datetime.now(UTC).isoformat(), "segments": []}
        write_json_atomic(run_dir / "run.json", record)

    total = int(float(hyper["n_timesteps"]))
    n = int(hyper.get("n_envs", 1))
    env_kwargs = dict(hyper.get("env_kwargs") or {})
    algo_kwargs = {k: v for k, v in hyper.items() if k not in ZOO_KEYS}
    algo_kwargs["policy_kwargs"] = _policy_kwargs(hyper.get("policy_kwargs"))
    normalize = _normalize_kwargs(hyper.get("normalize"))
    vec_env = vec_env or ("subproc" if n > 1 else "dummy")
    vec_cls, vec_kwargs = (SubprocVecEnv, {"start_method": "spawn"}) if vec_env == "subproc" else (DummyVecEnv, None)
    if num_threads is not None:
        import torch

        torch.set_num_threads(num_threads)
    record = json.loads((run_dir / "run.json").read_text())
    record.update(vec_env=vec_env, num_threads=num_threads)
    residual, base = _residual_base(env_id, hyper)
    trains_residual = base is not None
    if trains_residual:
        record.setdefault("base", base)  # the base the residual learns on, fixed when the run starts
    write_json_atomic(run_dir / "run.json", record)
    make = functools.partial(make_registered, env_id)
    done_before = _latest_checkpoint(run_dir)[2] if resume is not None else 0
    # a resumed segment's envs start from other seeds (seed + steps done): it does not replay the first episodes
    venv = make_vec_env(make, n_envs=n, seed=seed + done_before, env_kwargs=env_kwargs, vec_env_cls=vec_cls,
                        vec_env_kwargs=vec_kwargs)
    eval_env = make_vec_env(make, n_envs=1, seed=EVAL_SEED + seed, env_kwargs=env_kwargs)
    cls = getattr(stable_baselines3, algo.upper())
    if resume is not None:
        model_path, stats, _ = _latest_checkpoint(run_dir)
        if normalize is not None:
            if stats is None:
                raise ValueError(f"{run_dir}: the checkpoint at {done_before} steps has no VecNormalize statistics")
            venv = VecNormalize.load(str(stats), venv)
        model = cls.load(model_path, env=venv, device="cpu")
    else:
        if normalize is not None:
            venv = VecNormalize(venv, gamma=hyper.get("gamma", 0.99), **normalize)
        model = cls(hyper.get("policy", "MlpPolicy"), venv, seed=seed, device="cpu",
                    tensorboard_log=str(run_dir / "tb"), **algo_kwargs)
    if normalize is not None:
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
    callbacks = [*_callbacks(hyper.get("callback")),
                 CheckpointCallback(max(checkpoint_freq // n, 1), str(run_dir / "checkpoints"), name_prefix="model",
                                    save_vecnormalize=normalize is not None),
                 EvalCallback(eval_env, n_eval_episodes=eval_episodes, eval_freq=max(eval_freq // n, 1),
                              log_path=str(run_dir / "eval" / (f"from-{done_before}" if done_before else "")),
                              best_model_save_path=None, deterministic=True, verbose=0)]
    start = time.perf_counter()
    interrupted = False
    try:
        model.learn(total_timesteps=max(total - done_before, 0), callback=callbacks, progress_bar=progress,
                    reset_num_timesteps=resume is None, tb_log_name=algo)
    except KeyboardInterrupt:  # Ctrl-C: what was learnt is kept, as a checkpoint --resume continues from
        interrupted = True
        model.save(run_dir / "checkpoints" / f"model_{model.num_timesteps}_steps.zip")
        if normalize is not None:
            venv.save(str(run_dir / "checkpoints" / f"model_vecnormalize_{model.num_timesteps}_steps.pkl"))
    wall = time.perf_counter() - start
    steps = model.num_timesteps - done_before
    policy_out = run_dir / "policy"
    if policy_out.exists():
        shutil.rmtree(policy_out)
    if trains_residual:
        save_policy(policy_out, model, run_dir.name, residual, env_kwargs.get("timing", "v5"),
                    venv if normalize is not None else None,
                    info={"timesteps": model.num_timesteps, "seed": seed, "config": str(run_dir / "config.yml")},
                    base=record["base"])
    else:
        model.save(run_dir / "model.zip")
        if normalize is not None:
            venv.save(str(run_dir / "vecnormalize.pkl"))
    record = json.loads((run_dir / "run.json").read_text())
    record["segments"].append({"from_steps": done_before, "to_steps": model.num_timesteps, "wall_time_s": wall,
                               "env_steps_per_s": steps / wall if wall > 0 else None, "interrupted": interrupted,
                               "finished": datetime.now(UTC).isoformat()})
    record["timesteps"] = model.num_timesteps
    record["wall_time_s"] = sum(s["wall_time_s"] for s in record["segments"])
    write_json_atomic(run_dir / "run.json", record)
    for env in (venv, eval_env):
        try:
            env.close()
        except (EOFError, BrokenPipeError, ConnectionResetError):  # workers that Ctrl-C stopped already
            if not interrupted:
                raise
    return run_dir
