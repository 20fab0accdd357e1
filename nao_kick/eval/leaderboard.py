"""``nao-kick leaderboard``: every entry × a protocol's runs, each finished run appended at once to
``results.jsonl`` — an interrupted run resumes where it stopped and loses nothing — on local processes or on Ray;
then the reports (``nao_kick.eval.leaderboard_report``).

An entry is a registered controller name (``nao-kick eval --controller``) or ``package.module:factory``, a
callable ``factory(robot_spec) -> controller`` (``reset(obs)``, ``act(obs)``). A run is identified by its key
(entry, condition, seed): the same protocol, entry and commit give the same numbers on either executor.
"""

from __future__ import annotations

import importlib
import json
import math
import multiprocessing
import os
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict, dataclass
from pathlib import Path

from tqdm import tqdm

from nao_kick.controllers.registry import Controller, ControllerFactory, controller_names, make_controller
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.randomization import DomainRandomization
from nao_kick.env.scenario import KickScenario, KickTask
from nao_kick.eval.protocols import Condition, Protocol, Target, protocol
from nao_kick.eval.provenance import provenance
from nao_kick.eval.runner import play
from nao_kick.jsonio import strict_json, write_json_atomic

RESULTS_FILE = "results.jsonl"
HEADER_FILE = "run.json"
EXECUTORS = ("local", "ray")


@dataclass(frozen=True)
class Job:
    """One run: an entry under one of the protocol's conditions, from one seed (and at one target)."""

    entry: str
    condition: int  # index into the protocol's conditions
    seed: int
    target: int | None = None  # index into the protocol's targets
    attempt: int | None = None

    @property
    def key(self) -> str:
        return f"{self.entry}|{self.condition}|{self.seed}"


def jobs(proto: Protocol, entries: list[str]) -> list[Job]:
    """Every run of ``proto`` for ``entries``: the same seeds under every condition and for every entry."""
    out = []
    for entry in entries:
        for c in range(len(proto.conditions)):
            if proto.targets:
                out += [Job(entry, c, proto.seed + t * proto.attempts + a, t, a)
                        for t in range(len(proto.targets)) for a in range(proto.attempts)]
            else:
                out += [Job(entry, c, proto.seed + i) for i in range(proto.episodes)]
    return out


def entry_factory(entry: str) -> ControllerFactory:
    """The factory of a registered controller name or of ``package.module:factory``; ``ValueError`` otherwise."""
    if ":" in entry:
        module, _, name = entry.partition(":")
        try:
            factory = getattr(importlib.import_module(module), name)
        except (ImportError, AttributeError) as error:
            raise ValueError(f"entry {entry!r}: cannot load {name!r} from {module!r} ({error})") from error
        if not callable(factory):
            raise ValueError(f"entry {entry!r} is not callable")
        return factory
    if entry not in controller_names():
        raise ValueError(f"unknown entry {entry!r}; registered: {controller_names()} (or package.module:factory)")
    return lambda spec: make_controller(entry, spec)


def make_env(condition: Condition) -> NaoKickEnv:
    """The env of a condition (its randomization: v1's ranges scaled by ``condition.randomize``)."""
    return NaoKickEnv(timing=condition.timing, noise=condition.noise, ball_obs=condition.ball_obs,
                      randomize=DomainRandomization().scaled(condition.randomize))


def target_task(proto: Protocol, target: int) -> KickTask:
    """A fixed target's task: the ball at the nominal kick spot of the foot on the target's side (left for
    straight ahead), the command its direction and distance."""
    t = proto.targets[target]
    foot = "right" if t.direction_deg < 0 else "left"
    return KickTask(foot, KickScenario().nominal_spot(foot), math.radians(t.direction_deg), t.distance_m)


_ENVS: dict[tuple[str, int], NaoKickEnv] = {}  # per process: one env per (protocol digest, condition)


def run_job(proto: Protocol, job: Job) -> dict:
    """Run one job (in whatever process); its row: the job's fields and the episode's (``runner.EPISODE_KEYS``)."""
    env_key = (proto.digest, job.condition)
    env = _ENVS.get(env_key)
    if env is None:
        env = _ENVS[env_key] = make_env(proto.conditions[job.condition])
    controller: Controller = entry_factory(job.entry)(env.robot_spec)
    options = None
    if job.target is not None:
        options = {"task": target_task(proto, job.target), "ball_world_xy": proto.ball_world_xy}
    row = play(env, controller, job.seed, options)
    extra = {"target": proto.targets[job.target].label} if job.target is not None else {}
    return {"key": job.key, **asdict(job), "condition_label": proto.conditions[job.condition].label, **extra, **row}


def load_rows(out_dir: Path) -> list[dict]:
    """The finished rows of a run folder. A last line cut short (the process was killed while writing) is
    dropped and the file rewritten without it, so that appending continues on a clean line."""
    path = Path(out_dir) / RESULTS_FILE
    if not path.exists():
        return []
    rows, clean = [], True
    for line in path.read_text().splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            clean = False
    if not clean or (path.stat().st_size and not path.read_bytes().endswith(b"\n")):
        tmp = path.with_suffix(".tmp")
        tmp.write_text("".join(json.dumps(r) + "\n" for r in rows))
        tmp.replace(path)
    return rows


def protocol_from_header(header: dict) -> Protocol:
    """The protocol a run folder's header records."""
    d = dict(header["protocol"]["definition"])
    d["conditions"] = tuple(Condition(**c) for c in d["conditions"])
    d["targets"] = tuple(Target(**t) for t in d["targets"])
    if d["ball_world_xy"] is not None:
        d["ball_world_xy"] = tuple(d["ball_world_xy"])
    return Protocol(**d)


def _check_header(out_dir: Path, proto: Protocol, entries: list[str]) -> None:
    """Write the run's header, or check that the folder holds this very protocol (entries may be added)."""
    path = out_dir / HEADER_FILE
    stands_on = {k: v for k, v in proto.definition().items() if k != "protocol"}
    definition = {"name": proto.name, "version": proto.version, "digest": proto.digest, "definition": asdict(proto),
                  "stands_on": stands_on}
    if path.exists():
        header = json.loads(path.read_text())
        if header["protocol"]["digest"] != proto.digest:
            raise ValueError(f"{out_dir} holds a run of protocol {header['protocol']['name']!r} version "
                             f"{header['protocol']['version']} with another definition; use another --out")
        header["entries"] = list(dict.fromkeys([*header["entries"], *entries]))
    else:
        header = {"protocol": definition, "entries": entries, "provenance": provenance()}
    write_json_atomic(path, header)


def _local(proto: Protocol, todo: list[Job], workers: int) -> Iterator[dict]:
    if workers == 1:
        for job in todo:
            yield run_job(proto, job)
        return
    # spawn, not fork: a forked OpenGL (EGL) context deadlocks in the child
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        pending = {pool.submit(run_job, proto, job) for job in todo}
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    yield future.result()
        finally:
            for future in pending:
                future.cancel()


def _ray(proto: Protocol, todo: list[Job], workers: int) -> Iterator[dict]:
    try:
        import ray
    except ImportError as error:
        raise RuntimeError("--executor ray needs Ray: pip install 'nao-kick[ray]'") from error
    if not ray.is_initialized():
        ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    remote = ray.remote(run_job)
    pending = [remote.remote(proto, job) for job in todo]
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])
    finally:
        for ref in pending:
            ray.cancel(ref)


def run(proto: Protocol | str, entries: list[str], out_dir: Path, workers: int = 1, executor: str = "local",
        progress: bool = True) -> list[dict]:
    """Run what ``out_dir`` does not hold yet of ``proto`` (a ``Protocol`` or the name of a published one);
    returns every row of the folder. Ctrl-C (or a killed worker) keeps every finished run on disk; the same
    command resumes."""
    proto = protocol(proto) if isinstance(proto, str) else proto
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {EXECUTORS}, got {executor!r}")
    if workers < 1:
        raise ValueError(f"workers must be ≥ 1, got {workers}")
    if not entries:
        raise ValueError("no entries")
    for entry in entries:
        entry_factory(entry)  # a bad name fails before anything runs
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    _check_header(out_dir, proto, entries)
    done = {r["key"] for r in load_rows(out_dir)}
    todo = [j for j in jobs(proto, entries) if j.key not in done]
    execute = _local if executor == "local" else _ray
    with open(out_dir / RESULTS_FILE, "a") as log, \
            tqdm(total=len(todo), desc=f"{proto.name} ({len(done)} done before)", unit="run",
                 disable=not progress) as bar:
        try:
            for row in execute(proto, todo, workers):
                log.write(json.dumps(strict_json(row)) + "\n")
                log.flush()
                os.fsync(log.fileno())
                bar.update(1)
        except BrokenProcessPool as error:
            raise RuntimeError(f"a worker process died ({error}); the finished runs are kept in {out_dir}: "
                               "run the same command again to resume") from error
    return load_rows(out_dir)
