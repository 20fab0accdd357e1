"""The runtime's second input: the ball and the kick command from the robot's own perception and behaviour.

LoLA's packets carry the robot's sensors only. On a NAO the ball estimate (from the robot's camera pipeline) and
the kick command (from its behaviour) come from other processes: each sends datagrams to a Unix datagram socket
the runtime binds (``nao-kick run --perception-socket PATH``; ``PerceptionInput``). A datagram is one msgpack map
with ``Ball`` (x, y [m], vx, vy [m/s] in the robot frame — x forward, y left, origin between the feet on the
ground —, visible 0/1) and/or ``KickCommand`` (cos, sin of the direction, distance [m]), the same keys and units as
``lola.EXTENSION_KEYS``; ``send_perception`` writes one. Every cycle the runtime drains the socket and keeps the
newest of each; a ball older than ``max_age_s`` counts as not visible. The packet's own extension keys (``nao-kick
lola-sim``'s) take precedence. Robot side: numpy and msgpack only.
"""

from __future__ import annotations

import contextlib
import os
import socket
import time

import msgpack
import numpy as np

from nao_kick.deploy.lola import EXTENSION_KEYS, MalformedPacketError, decode, parse_floats

PERCEPTION_SOCKET = "/tmp/nao-kick-perception"
MAX_AGE_S = 0.2  # [s] a ball estimate older than this is not seen (the camera pipeline runs at ≈ 30 Hz)
_LENGTHS = dict(EXTENSION_KEYS)


class PerceptionInput:
    """The bound datagram socket and the newest ball and command received (``poll`` once per cycle)."""

    def __init__(self, path: str = PERCEPTION_SOCKET, max_age_s: float = MAX_AGE_S) -> None:
        self.path, self.max_age_s = path, float(max_age_s)
        with contextlib.suppress(FileNotFoundError):  # a socket file left by an earlier run
            os.unlink(path)
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self._sock.bind(path)
        self._sock.setblocking(False)
        self.ball: np.ndarray | None = None  # (5,) the newest ball message
        self.command: np.ndarray | None = None  # (3,) the newest command
        self.ball_time = -np.inf  # [s] (time.monotonic) when the newest ball arrived
        self.received = 0
        self.malformed = 0

    def poll(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Drain the socket; the newest ball (visible 0 once older than ``max_age_s``; None before any) and the
        newest command (None before any)."""
        while True:
            try:
                data = self._sock.recv(65536)
            except BlockingIOError:
                break
            self._take(data)
        ball = self.ball
        if ball is not None and time.monotonic() - self.ball_time > self.max_age_s:
            ball = np.concatenate((ball[:4], (0.0,)))
        return ball, self.command

    def _take(self, data: bytes) -> None:
        try:
            message = decode(data)
            if not isinstance(message, dict) or not ({"Ball", "KickCommand"} & set(message)):
                raise MalformedPacketError("a perception message is a map with Ball and/or KickCommand")
            ball = parse_floats(message["Ball"], _LENGTHS["Ball"], "Ball") if "Ball" in message else None
            command = (parse_floats(message["KickCommand"], _LENGTHS["KickCommand"], "KickCommand")
                       if "KickCommand" in message else None)
        except MalformedPacketError:
            self.malformed += 1
            return
        self.received += 1
        if ball is not None:
            self.ball, self.ball_time = ball, time.monotonic()
        if command is not None:
            self.command = command

    def close(self) -> None:
        self._sock.close()
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.path)


def send_perception(path: str = PERCEPTION_SOCKET, ball: np.ndarray | None = None,
                    command: np.ndarray | None = None) -> None:
    """Send one perception message (what a robot's ball detector or behaviour calls)."""
    message = {}
    if ball is not None:
        message["Ball"] = np.asarray(ball, np.float32).tolist()
    if command is not None:
        message["KickCommand"] = np.asarray(command, np.float32).tolist()
    with socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM) as sock:
        sock.sendto(msgpack.packb(message, use_single_float=True), path)
