"""Where the kick's plan search runs, and when its result takes effect.

A plan asked for in control cycle n takes effect in cycle n + ``latency_cycles`` — a fixed latency, so the kick
is the same wherever the search runs:

- ``InlinePlanner`` searches in the calling thread, at once (the simulation's default; latency 0: the plan
  takes effect in the cycle that asked for it).
- ``ProcessPlanner`` searches in a process of its own (the robot's runtime: the search never runs in the control
  cycle, and a second process is not held up by Python's GIL). The process is ``python -m
  nao_kick.controllers.planning`` on one end of a socket pair (``multiprocessing.connection``): it imports the
  controllers' modules (numpy, Pinocchio: unpickling the search's ``WboscConfig``), never the caller's main script
  nor the simulator. ``block=True`` waits at the due cycle for a late
  result (the same commands as ``InlinePlanner`` of that latency: the parity tests); ``block=False`` (the robot)
  never waits: a late result takes effect in the first cycle after it arrived, counted in ``late``.

One search is in flight at a time; a request while one is pending is the controller's to hold back.
"""

from __future__ import annotations

import contextlib
import subprocess
import sys
import time
import traceback
from collections import deque
from dataclasses import dataclass, field
from multiprocessing import Pipe
from multiprocessing.connection import Connection
from typing import Protocol

from nao_kick.controllers.kick_planner import KickPlan
from nao_kick.controllers.kick_search import KickSearch, PlanRequest, StandingPose
from nao_kick.controllers.support_step import SupportStep

PlanResult = tuple[SupportStep | None, KickPlan]


@dataclass
class PlannerStats:
    searches: int = 0  # results taken
    late: int = 0  # results taken after their due cycle (ProcessPlanner, block=False)
    waited_s: float = 0.0  # [s] time the control thread waited for results (ProcessPlanner, block=True)
    search_s: deque = field(default_factory=lambda: deque(maxlen=10_000))  # [s] the latest searches' own times


class Planner(Protocol):
    latency_cycles: int
    stats: PlannerStats

    def start(self, search: KickSearch) -> None:
        """The search to run (once, before the first episode)."""

    def reset(self, pose: StandingPose) -> None:
        """A new episode standing at ``pose``: a pending search is dropped."""

    @property
    def pending(self) -> bool:
        """A search is in flight (its result not taken yet)."""

    def submit(self, request: PlanRequest, cycle: int) -> None:
        """Ask for a plan in control cycle ``cycle`` (due at ``cycle + latency_cycles``)."""

    def take(self, cycle: int) -> tuple[PlanRequest, PlanResult] | None:
        """The request and its result if it takes effect in ``cycle``, else None."""

    def close(self) -> None:
        """Release the planner's resources."""


class InlinePlanner:
    """The search in the calling thread, at submission; the result held until it is due."""

    def __init__(self, latency_cycles: int = 0) -> None:
        if latency_cycles < 0:
            raise ValueError(f"latency_cycles must be ≥ 0, got {latency_cycles}")
        self.latency_cycles, self.stats = int(latency_cycles), PlannerStats()
        self._search: KickSearch | None = None
        self._pose: StandingPose | None = None
        self._pending: tuple[int, PlanRequest, PlanResult] | None = None

    def start(self, search: KickSearch) -> None:
        self._search = search

    def reset(self, pose: StandingPose) -> None:
        self._pose, self._pending = pose, None

    @property
    def pending(self) -> bool:
        return self._pending is not None

    def submit(self, request: PlanRequest, cycle: int) -> None:
        if self._search is None or self._pose is None:
            raise RuntimeError("the planner has no search or pose yet (start and reset it first)")
        start = time.perf_counter()
        result = self._search.plan(request, self._pose)
        self.stats.search_s.append(time.perf_counter() - start)
        self._pending = (cycle + self.latency_cycles, request, result)

    def take(self, cycle: int) -> tuple[PlanRequest, PlanResult] | None:
        if self._pending is None or cycle < self._pending[0]:
            return None
        _, request, result = self._pending
        self._pending = None
        self.stats.searches += 1
        return request, result

    def close(self) -> None:
        self._pending = None


class PlannerError(RuntimeError):
    """The planner process failed (its traceback in the message)."""


def _serve(connection: Connection) -> None:
    """The planner process: the search in, "ready" out, then poses and requests in, (request id, result, search
    time) out, until None."""
    search: KickSearch = connection.recv()
    connection.send("ready")
    pose = None
    while True:
        try:
            message = connection.recv()
        except EOFError:  # the control side has gone
            return
        if message is None:
            return
        kind, number, payload = message
        if kind == "pose":
            pose = payload
            continue
        start = time.perf_counter()
        try:
            result = search.plan(payload, pose)
        except Exception:  # reported to the control side (PlannerError), whose controller keeps its plan
            connection.send((number, None, traceback.format_exc()))
            continue
        connection.send((number, result, time.perf_counter() - start))


class ProcessPlanner:
    """The search in a process of its own (no state shared with the caller but what it is sent). The process runs
    in its own session (a Ctrl-C at the terminal reaches the caller only, which closes it) and exits when the
    caller's end of the socket closes."""

    def __init__(self, latency_cycles: int, block: bool = False, start_timeout_s: float = 60.0,
                 give_up_cycles: int = 100) -> None:
        """``start_timeout_s`` [s]: how long ``start`` waits for the process to be ready (and a blocking ``take``
        for an answer); ``give_up_cycles``: without ``block``, how many cycles past its due cycle a search may be
        late before ``take`` gives it up (``PlannerError``; the caller may ask again)."""
        if latency_cycles < 1:
            raise ValueError(f"a planner process needs a latency of ≥ 1 cycle, got {latency_cycles}")
        self.latency_cycles, self.block, self.stats = int(latency_cycles), block, PlannerStats()
        self._start_timeout_s, self._give_up_cycles = start_timeout_s, give_up_cycles
        self._process: subprocess.Popen | None = None
        self._connection: Connection | None = None
        self._number = 0  # the id of the last request sent (replies to older ones are dropped)
        self._pending: tuple[int, int, PlanRequest] | None = None  # (due cycle, id, request)

    def start(self, search: KickSearch) -> None:
        self._connection, child = Pipe()
        self._process = subprocess.Popen([sys.executable, "-m", __name__, str(child.fileno())],
                                         pass_fds=[child.fileno()], start_new_session=True)
        child.close()
        try:
            self._connection.send(search)
            ready = self._connection.poll(self._start_timeout_s) and self._connection.recv() == "ready"
        except (EOFError, OSError):
            ready = False
        if not ready:
            code = self._process.poll()
            self.close()
            raise PlannerError("the planner process did not start: " + (
                f"it exited with code {code}" if code is not None else f"no answer in {self._start_timeout_s} s"))

    def reset(self, pose: StandingPose) -> None:
        self._pending = None
        self._send(("pose", 0, pose))

    @property
    def pending(self) -> bool:
        return self._pending is not None

    def submit(self, request: PlanRequest, cycle: int) -> None:
        self._number += 1
        self._send(("plan", self._number, request))
        self._pending = (cycle + self.latency_cycles, self._number, request)

    def take(self, cycle: int) -> tuple[PlanRequest, PlanResult] | None:
        if self._pending is None or cycle < self._pending[0]:
            return None
        due, number, request = self._pending
        start = time.perf_counter()
        try:
            while True:
                if not (self.block or self._connection.poll()):
                    if cycle - due > self._give_up_cycles:
                        self._pending = None
                        raise PlannerError(f"the plan search is {cycle - due} cycles late: given up")
                    return None  # not there yet: the current plan goes on
                if not self._connection.poll(self._start_timeout_s):
                    self._pending = None
                    raise PlannerError(f"the planner process has not answered in {self._start_timeout_s} s")
                answer, result, extra = self._connection.recv()
                if answer == number:
                    break  # (older answers belong to a dropped request)
        except (EOFError, OSError) as error:  # the process has gone
            self._pending = None
            raise PlannerError(f"the planner process has died ({self._exit_code()})") from error
        self.stats.waited_s += time.perf_counter() - start
        self._pending = None
        if result is None:
            raise PlannerError(f"the plan search failed in the planner process:\n{extra}")
        self.stats.searches += 1
        self.stats.late += cycle > due
        self.stats.search_s.append(extra)
        return request, result

    def _exit_code(self) -> str:
        code = None if self._process is None else self._process.poll()
        return "still running" if code is None else f"exit code {code}"

    def _send(self, message: object) -> None:
        if self._process is None:
            raise RuntimeError("the planner process is not started (start it first)")
        if self._process.poll() is not None:
            raise PlannerError(f"the planner process has died ({self._exit_code()})")
        try:
            self._connection.send(message)
        except OSError as error:
            raise PlannerError(f"the planner process has died ({self._exit_code()})") from error

    def close(self) -> None:
        if self._process is not None:
            with contextlib.suppress(OSError):  # it has gone already
                self._connection.send(None)
            try:
                self._process.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
            self._connection.close()
            self._process = None


if __name__ == "__main__":  # the planner process (ProcessPlanner.start)
    _serve(Connection(int(sys.argv[1])))
