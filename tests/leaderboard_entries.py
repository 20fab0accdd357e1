"""A leaderboard entry for tests/test_leaderboard.py (``package.module:factory``): the stand controller, which —
once, after as many episodes as the marker file says — kills its worker process mid-episode (``"N kill"``) or
raises KeyboardInterrupt (``"N ctrl-c"``). Without the marker file it is the stand controller."""

from __future__ import annotations

import os
from pathlib import Path

from nao_kick.controllers import make_controller

MARKER_ENV = "NAO_KICK_TEST_INTERRUPT"  # the marker file's path


class _Interrupting:
    def __init__(self, spec) -> None:
        self.inner = make_controller("stand", spec)

    def reset(self, obs):
        self.inner.reset(obs)
        self._steps, self._trigger = 0, None
        marker = Path(os.environ.get(MARKER_ENV, "/nonexistent"))
        try:
            left, how = marker.read_text().split()
        except (FileNotFoundError, ValueError):
            return
        if int(left) > 0:
            marker.write_text(f"{int(left) - 1} {how}")
        else:
            marker.unlink(missing_ok=True)
            self._trigger = how

    def act(self, obs):
        self._steps += 1
        if self._trigger and self._steps == 5:
            if self._trigger == "kill":
                os._exit(1)  # the worker dies mid-episode
            raise KeyboardInterrupt
        return self.inner.act(obs)


def stand_with_interrupts(spec):
    return _Interrupting(spec)
