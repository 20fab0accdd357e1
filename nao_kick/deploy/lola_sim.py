"""``nao-kick lola-sim``: LoLA served from the MuJoCo simulation, so that the runtime runs exactly as on the robot.

A Unix stream socket (``/tmp/robocup`` by default) serves one client. Each control cycle of the bundle's timing
(V6: 12 ms) it sends a sensor packet as LoLA writes it — Position, Gyroscope, Accelerometer, Angles, FSR from
NaoKick-v1's sensor model (noise, delays), plus the extension keys ``Ball`` (the env's ball estimate: the robot's
own cameras), ``KickCommand`` and ``Episode`` — and applies the client's command (Position, Stiffness) to the
servos with the timing's delays. Lock-step by default (the simulation waits for each command: deterministic);
``realtime`` paces the cycles at the control rate and applies the newest command that arrived within the cycle,
or, like LoLA, keeps the last one when none did.
Episodes run seed after seed; their rows (``nao_kick.eval.runner.EPISODE_KEYS``) are returned and written as JSON.
"""

from __future__ import annotations

import math
import os
import socket
import time
from pathlib import Path

import msgpack
import numpy as np

from nao_kick.deploy.lola import RECEIVE_BYTES, SOCKET_PATH, pack_sensors
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.kick_metrics import METRIC_KEYS
from nao_kick.jsonio import strict_json, write_json_atomic
from nao_kick.robot.action import targets_to_action
from nao_kick.robot.lola import NUM_LOLA_JOINTS


def sensor_packet(env: NaoKickEnv, obs: np.ndarray, episode: int) -> bytes:
    """The LoLA sensor packet of an env observation (its sensor part is the packet, float32)."""
    layout = env.observation_structure
    take = [slice(*layout[k]) for k in ("joint_position", "gyroscope", "accelerometer", "torso_angles", "fsr")]
    packet = np.concatenate([obs[s] for s in take])
    ball = np.concatenate([obs[slice(*layout[k])] for k in ("ball_position", "ball_velocity", "ball_visible")])
    return pack_sensors(packet, env._full_stiffness, ball=ball, command=obs[slice(*layout["command"])],
                        episode=episode)


def _command(message: object, last: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Position and Stiffness of a command packet; the last command when it is unusable."""
    try:
        q = np.array(message["Position"], dtype=np.float64)
        s = np.array(message["Stiffness"], dtype=np.float64)
        if q.shape == s.shape == (NUM_LOLA_JOINTS,) and np.isfinite(q).all() and np.isfinite(s).all():
            return q, s
    except (TypeError, KeyError, ValueError):
        pass
    return last


def serve(episodes: int, seed: int = 0, timing: str = "v6", noise: str = "nominal", ball_obs: str = "vision",
          randomize: bool = True, socket_path: str = SOCKET_PATH, realtime: bool = False,
          json_path: Path | None = None, accept_timeout_s: float = 30.0) -> list[dict]:
    """Serve ``episodes`` kicks (seeds ``seed``…) to one client; the episodes' rows."""
    env = NaoKickEnv(timing=timing, noise=noise, ball_obs=ball_obs, randomize=randomize)
    if os.path.exists(socket_path):
        os.unlink(socket_path)
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(socket_path)
    server.listen(1)
    server.settimeout(accept_timeout_s)
    rows = []
    try:
        client, _ = server.accept()
        unpacker = msgpack.Unpacker(raw=False, strict_map_key=False)
        with client:
            for i in range(episodes):
                rows.append(_episode(env, client, unpacker, seed + i, i, realtime))
    finally:
        server.close()
        if os.path.exists(socket_path):
            os.unlink(socket_path)
        env.close()
    if json_path is not None:
        write_json_atomic(json_path, {"episodes": strict_json(rows), "timing": timing, "noise": noise,
                                      "ball_obs": ball_obs, "randomize": randomize, "seed": seed})
    return rows


def _episode(env: NaoKickEnv, client: socket.socket, unpacker, seed: int, episode: int, realtime: bool) -> dict:
    obs, info = env.reset(seed=seed)
    task = env.task
    last = (obs[slice(*env.observation_structure["joint_position"])].astype(np.float64), np.ones(NUM_LOLA_JOINTS))
    steps, total, tick = 0, 0.0, time.monotonic()
    while True:
        client.sendall(sensor_packet(env, obs, episode))
        tick += env.dt
        message = _receive(client, unpacker, tick if realtime else None)  # realtime: the cycle's rest
        last = _command(message, last) if message is not None else last
        env.set_stiffness(last[1])
        obs, reward, terminated, truncated, info = env.step(targets_to_action(last[0]))
        total += reward
        steps += 1
        if terminated or truncated:
            break
    row = {"seed": seed, "foot": task.foot, "ball_x_m": float(task.ball_xy[0]), "ball_y_m": float(task.ball_xy[1]),
           "target_direction_deg": math.degrees(task.direction), "target_distance_m": task.distance,
           "steps": steps, "duration_s": steps * env.dt, "return": total, "physics_error": info["physics_error"]}
    row.update({k: info.get(k, math.nan) for k in METRIC_KEYS})
    return row


def _receive(client: socket.socket, unpacker, deadline: float | None) -> object | None:
    """The next command. Lock-step (``deadline`` None): wait for it. Realtime: the newest command that arrives
    before ``deadline`` (``time.monotonic``; older ones are dropped, as LoLA applies the latest), None if none."""
    newest = None
    while True:
        for message in unpacker:
            if deadline is None:
                return message
            newest = message
        remaining = None if deadline is None else deadline - time.monotonic()
        if remaining is not None and remaining <= 0:
            return newest
        client.settimeout(remaining)
        try:
            data = client.recv(RECEIVE_BYTES)
        except TimeoutError:
            return newest
        if not data:
            raise ConnectionError("the client closed the connection")
        unpacker.feed(data)
