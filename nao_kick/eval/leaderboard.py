"""``nao-kick leaderboard``: every entry × a protocol's runs, each finished run appended at once to
``results.jsonl`` — an interrupted run resumes where it stopped and loses nothing — on local processes or on Ray;
then the reports (``nao_kick.eval.leaderboard_report``).

An entry is a registered controller name (``nao-kick eval --controller``) or ``package.module:factory``, a
callable ``factory(robot_spec) -> controller`` (``reset(obs)``, ``act(obs)``). A run is identified by its key
(entry, condition, seed): the same protocol, entry and commit give the same numbers on either executor.
"""

from __future__ import annotations

import atexit
import fcntl
import json
import math
import multiprocessing
import os
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import IO, Any

from tqdm import tqdm

from nao_kick.controllers.registry import Controller
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.randomization import DomainRandomization
from nao_kick.env.scenario import KickScenario, KickTask
from nao_kick.eval.entries import entry_factory, entry_hashes
from nao_kick.eval.protocols import Condition, Protocol, Target, protocol
from nao_kick.eval.provenance import provenance
from nao_kick.eval.runner import play
from nao_kick.jsonio import strict_json, write_json_atomic

RESULTS_FILE = "results.jsonl"
HEADER_FILE = "run.json"
LOCK_FILE = ".lock"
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


def make_env(condition: Condition, **render: Any) -> NaoKickEnv:
    """The env of a condition (its randomization: v1's ranges scaled by ``condition.randomize``); ``render``:
    ``render_mode`` and its size (which change nothing of the episode)."""
    return NaoKickEnv(timing=condition.timing, noise=condition.noise, ball_obs=condition.ball_obs,
                      randomize=DomainRandomization().scaled(condition.randomize), disturbance=condition.disturbance,
                      **render)


def target_task(proto: Protocol, target: int) -> KickTask:
    """A fixed target's task: the ball at the nominal kick spot of the foot on the target's side (left for
    straight ahead), the command its direction and distance."""
    t = proto.targets[target]
    foot = "right" if t.direction_deg < 0 else "left"
    return KickTask(foot, KickScenario().nominal_spot(foot), math.radians(t.direction_deg), t.distance_m)


_ENVS: dict[tuple[str, int], NaoKickEnv] = {}  # per process: one env per (protocol digest, condition)


@atexit.register
def _close_envs() -> None:
    for env in _ENVS.values():
        env.close()


def run_job(proto: Protocol, job: Job) -> dict:
    """Run one job (in whatever process); its row: the job's fields and the episode's (``runner.EPISODE_KEYS``)."""
    env_key = (proto.digest, job.condition)
    env = _ENVS.get(env_key)
    if env is None:
        env = _ENVS[env_key] = make_env(proto.conditions[job.condition])
    return play_job(proto, job, env)


def play_job(proto: Protocol, job: Job, env: NaoKickEnv, on_step: Callable[[int], None] | None = None) -> dict:
    """Play one job on an env of its condition; its row (``run_job``)."""
    controller: Controller = entry_factory(job.entry)(env.robot_spec)
    options = None
    if job.target is not None:
        options = {"task": target_task(proto, job.target), "ball_world_xy": proto.ball_world_xy}
    row = play(env, controller, job.seed, options, on_step)
    extra = {"target": proto.targets[job.target].label} if job.target is not None else {}
    return {"key": job.key, **asdict(job), "condition_label": proto.conditions[job.condition].label, **extra, **row}


def _read(path: Path) -> tuple[list[dict], bool]:
    """The rows of a results file (the first of each key) and whether every line was whole."""
    rows, seen, whole = [], set(), True
    if not path.exists():
        return rows, whole
    data = path.read_bytes()
    for line in data.decode().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            whole = False
            continue
        if row["key"] not in seen:
            seen.add(row["key"])
            rows.append(row)
    return rows, whole and (not data or data.endswith(b"\n"))


def load_rows(out_dir: Path) -> list[dict]:
    """The finished rows of a run folder, one per key (read only: a line cut short by a killed process is
    skipped; the runner repairs the file before it appends)."""
    return _read(Path(out_dir) / RESULTS_FILE)[0]


def _repair(path: Path) -> list[dict]:
    """Rewrite a results file without a line cut short (synced before the rename); returns its rows."""
    rows, whole = _read(path)
    if not whole:
        tmp = path.with_suffix(".tmp")
        with open(tmp, "w") as f:
            f.write("".join(json.dumps(r) + "\n" for r in rows))
            f.flush()
            os.fsync(f.fileno())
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


_SAME_CODE_KEYS = ("commit", "changes_sha256", "data_sha256")  # what a resumed run must share with the folder's


def _check_header(out_dir: Path, proto: Protocol, entries: list[str]) -> None:
    """Write the run's header, or check that the folder holds this very protocol, run by the same code and data
    (entries may be added)."""
    path = out_dir / HEADER_FILE
    stands_on = {k: v for k, v in proto.definition().items() if k != "protocol"}
    definition = {"name": proto.name, "version": proto.version, "digest": proto.digest, "definition": asdict(proto),
                  "stands_on": stands_on}
    now = provenance()
    if path.exists():
        header = json.loads(path.read_text())
        if header["protocol"]["digest"] != proto.digest:
            raise ValueError(f"{out_dir} holds a run of protocol {header['protocol']['name']!r} version "
                             f"{header['protocol']['version']} with another definition; use another --out")
        then = header["provenance"]
        changed = [k for k in _SAME_CODE_KEYS if then.get(k) != now.get(k)]
        if changed:
            raise ValueError(f"{out_dir} was run by other code or data ({', '.join(changed)} differ): resuming would "
                             "mix results; use another --out")
        policies = entry_hashes(entries)
        changed = [e for e, h in policies.items() if header.get("policies", {}).get(e, h) != h]
        if changed:
            raise ValueError(f"{out_dir}: the policy folder of {', '.join(changed)} changed since its runs; use "
                             "another --out")
        header["entries"] = list(dict.fromkeys([*header["entries"], *entries]))
        header["policies"] = {**header.get("policies", {}), **policies}
    else:
        header = {"protocol": definition, "entries": entries, "provenance": now, "policies": entry_hashes(entries)}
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
                failed = [f for f in done if f.exception() is not None]
                for future in done:
                    if future.exception() is None:
                        yield future.result()  # every finished run is kept before a failure is raised
                if failed:
                    raise failed[0].exception()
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
    entries = list(dict.fromkeys(e.strip() for e in entries if e.strip()))
    if not entries:
        raise ValueError("no entries")
    for entry in entries:
        entry_factory(entry)  # a bad name fails before anything runs
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with open(out_dir / LOCK_FILE, "w") as lock:
        try:  # one runner per folder: a second would append the same runs
            fcntl.flock(lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError as error:
            raise ValueError(f"another leaderboard run is writing to {out_dir}") from error
        _check_header(out_dir, proto, entries)
        done = {r["key"] for r in _repair(out_dir / RESULTS_FILE)}  # before the file is opened for appending
        todo = [j for j in jobs(proto, entries) if j.key not in done]
        with open(out_dir / RESULTS_FILE, "a") as log:
            _append(log, proto, todo, len(done), workers, executor, progress, out_dir)
    return load_rows(out_dir)


def _append(log: IO[str], proto: Protocol, todo: list[Job], done_before: int, workers: int, executor: str,
            progress: bool, out_dir: Path) -> None:
    """Run ``todo`` and append each finished row to ``log`` at once (flushed and synced)."""
    execute = _local if executor == "local" else _ray
    with tqdm(total=len(todo), desc=f"{proto.name} ({done_before} done before)", unit="run",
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
