"""The onboard runtime (``nao-kick run --bundle B``): the WBOSC and the bundle's residual on LoLA packets.

Robot side: numpy, msgpack, the compiled WBOSC core (or its Python twin) and ONNX Runtime (or the bundle's numpy
network); no torch, MuJoCo, Gymnasium or OpenCV (``tests/test_runtime.py`` checks the imports). Each cycle
(``KickRuntime.cycle``, one sensor packet in, one command packet out):

1. parse and check the packet (``lola.parse_sensors``); a malformed one holds the last measured positions;
2. the state: ``RAMP`` (stiffness from 0 to 1 over ``ramp_s`` on the measured posture), ``KICK`` (the observation
   built exactly as the env builds it — ``robot.observation.ObservationBuilder`` —, the WBOSC and the residual),
   ``FALLEN`` (the torso tilted beyond ``FALL_ANGLE``: the protective pose at low stiffness), ``STOP`` (the chest
   button: stiffness down to 0 over ``ramp_s`` on the measured posture, then off);
3. safety on every command: targets clipped to the joint limits and to ``MAX_TARGET_RATE`` from the last command;
4. the cycle's time against ``budget_s``; overruns are counted.

The kick's plan search (at the ball's first sight, and when its estimate moves before the foot lifts; 7–45 ms on
the development machine) never runs in the cycle: a ``ProcessPlanner`` runs it in a process of its own, and its plan
takes effect ``plan_latency_cycles`` after it was asked for (``planning.py``; the cycle goes on with the previous
plan meanwhile). ``plan_wait=True`` makes a late plan wait for its due cycle, so the commands are exactly those of
the in-process controller with an ``InlinePlanner`` of the same latency (the parity tests); on the robot a late plan
takes effect when it arrives (``planner.stats.late``). The first cycle of a kick builds one plan without a search
and without pushing its path clear of the support foot, nor measuring how close it comes (the waiting kick,
``KickSearch.waiting_plan``: it never starts): ≈ 1.4 ms on the development machine (``nao-kick bench runtime``).
"""

from __future__ import annotations

import math
import socket
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import msgpack
import numpy as np

from nao_kick.controllers.planning import ProcessPlanner
from nao_kick.controllers.residual import ResidualConfig, ResidualKick, frame_size
from nao_kick.controllers.wbosc_kick import PLAN_FEATURES, base_fingerprint, check_base
from nao_kick.deploy.bundle import Bundle, load_bundle
from nao_kick.deploy.lola import RECEIVE_BYTES, SOCKET_PATH, MalformedPacketError, decode, pack_command, parse_sensors
from nao_kick.deploy.perception import PerceptionInput
from nao_kick.robot import nao_v5 as nao
from nao_kick.robot.action import LOWER, UPPER, action_to_targets, clamp
from nao_kick.robot.lola import LOLA_JOINTS, NUM_LOLA_JOINTS
from nao_kick.robot.observation import ObservationBuilder
from nao_kick.robot.spec import RobotSpec

FALL_ANGLE = 0.8  # [rad] torso roll or pitch (LoLA's Angles) beyond which the robot is falling
PLAN_LATENCY_CYCLES = 10  # a plan takes effect this many cycles after it was asked for (120 ms at v6: the search's
# 7–45 ms here, several times that on the robot's Atom)
MAX_TARGET_RATE = 60.0  # [rad/s] the most a joint target may move per second: a guard against wild commands
# above the WBOSC's own (its fastest target, the kick ankle's in the strike, moved 9 rad/s in a v6 kick)
PROTECTIVE_STIFFNESS = 0.25
# The protective pose: head tucked, arms in front of the chest, hips and knees bent (a fall onto them is softer).
PROTECTIVE_POSE = {**nao.HOME_POSE, "HeadPitch": 0.4, "LShoulderPitch": 0.3, "RShoulderPitch": 0.3,
                   "LElbowRoll": -1.2, "RElbowRoll": 1.2, "LHipPitch": -0.9, "RHipPitch": -0.9,
                   "LKneePitch": 1.6, "RKneePitch": 1.6, "LAnklePitch": -0.7, "RAnklePitch": -0.7}
_ENCODED = (bytes, bytearray)  # what cycle decodes (else it takes a decoded map)
LED = {"RAMP": (0.0, 0.0, 1.0), "KICK": (0.0, 1.0, 0.0), "FALLEN": (1.0, 0.0, 0.0), "STOP": (1.0, 1.0, 0.0),
       "OFF": (0.0, 0.0, 0.0)}
# the constant stiffness commands (read-only: returned every cycle, never written)
_FULL_STIFFNESS, _PROTECTIVE_STIFFNESS = np.ones(NUM_LOLA_JOINTS), np.full(NUM_LOLA_JOINTS, PROTECTIVE_STIFFNESS)
_FULL_STIFFNESS.flags.writeable = _PROTECTIVE_STIFFNESS.flags.writeable = False


def _all_finite(values: np.ndarray) -> bool:
    """``np.isfinite(values).all()`` at half its cost on short arrays (``all``'s wrapper dominates)."""
    return bool(np.count_nonzero(np.isfinite(values)) == values.size)


@dataclass
class RuntimeStats:
    cycles: int = 0
    malformed: int = 0
    errors: int = 0  # cycles whose computation raised (the last command was held)
    overruns: int = 0
    rate_clamped: int = 0  # commands changed by the target-rate clamp
    cycle_s: deque = field(default_factory=lambda: deque(maxlen=100_000))  # the latest cycles' times [s]


class KickRuntime:
    """The per-cycle logic, without I/O (``serve`` adds the socket). It owns a planner process: ``close()`` it (or
    use the runtime as a context manager)."""

    def __init__(self, bundle: Bundle | Path | str, backend: str = "onnx", ramp_s: float = 1.0,
                 command: tuple[float, float] = (0.0, 2.0), budget_s: float | None = None,
                 timing: str | None = None, plan_latency_cycles: int = PLAN_LATENCY_CYCLES,
                 plan_wait: bool = False, perception: PerceptionInput | None = None) -> None:
        self.bundle = bundle if isinstance(bundle, Bundle) else load_bundle(bundle)
        contract = self.bundle.contract
        if timing is not None and contract["timing"]["name"] != timing:
            raise ValueError(f"bundle {self.bundle.path} was made for the {contract['timing']['name']!r} timing, the "
                             f"robot runs {timing!r} (LoLA is v6: export a policy trained at v6)")
        if contract["observation"]["plan_features"] != list(PLAN_FEATURES) or contract["observation"][
                "env_layout"] != {k: list(v) for k, v in contract["robot_spec"]["observation_layout"].items()}:
            raise ValueError(f"bundle {self.bundle.path}: its observation (plan features, layout) is not this code's")
        spec_fields = dict(contract["robot_spec"])
        spec_fields["observation_layout"] = {k: tuple(v) for k, v in spec_fields["observation_layout"].items()}
        spec_fields["joints"] = tuple(spec_fields["joints"])
        try:
            self.spec = RobotSpec(**spec_fields)
        except ValueError as error:
            raise ValueError(f"bundle {self.bundle.path}: {error}") from error
        if contract["lola_joints"] != list(LOLA_JOINTS):
            raise ValueError(f"bundle {self.bundle.path}: its joint order is not LoLA's")
        residual, policy = ResidualConfig(**contract["residual"]), self.bundle.residual(backend)
        size = frame_size(self.spec) * residual.history
        if size != contract["observation"]["size"]:
            raise ValueError(f"bundle {self.bundle.path}: the policy takes {contract['observation']['size']} "
                             f"observations, this code builds {size}")
        probe = np.asarray(policy(np.zeros(size, np.float32)))
        if probe.shape != (NUM_LOLA_JOINTS,):
            raise ValueError(f"bundle {self.bundle.path}: the network answers shape {probe.shape}, not "
                             f"({NUM_LOLA_JOINTS},)")
        check_base(contract["base"], base_fingerprint(residual.wbosc_config(), self.spec.timing),
                   f"bundle {self.bundle.path}", "export it again from a policy trained with this code")
        self.perception = perception  # the ball and command where the packets carry none (a robot's LoLA)
        self.planner = ProcessPlanner(plan_latency_cycles, block=plan_wait)  # its process starts with the kick
        try:
            self.kick = ResidualKick(self.spec, residual, policy, self.planner)
        except BaseException:
            self.planner.close()
            raise
        self.dt = self.spec.control_dt
        self.ramp_s = float(ramp_s)
        self.budget_s = budget_s if budget_s is not None else 0.5 * self.dt
        direction, distance = math.radians(command[0]), float(command[1])
        self.default_command = np.array((math.cos(direction), math.sin(direction), distance))
        self.builder = ObservationBuilder(NUM_LOLA_JOINTS, self.dt)
        self.protective = np.array([PROTECTIVE_POSE[n] for n in LOLA_JOINTS])
        self.stats = RuntimeStats()
        self.mode = "RAMP"
        self._mode_since = 0  # cycles
        self._hold = None  # the measured posture the ramps hold
        self._measured = None
        self._last_target: np.ndarray | None = None
        self._stiffness = np.zeros(NUM_LOLA_JOINTS)
        self._episode: int | None = None
        self._kick_cycles = 0
        self._prev_action = np.zeros(NUM_LOLA_JOINTS, np.float32)

    def close(self) -> None:
        """Stop the planner process (and close the perception input)."""
        self.planner.close()
        if self.perception is not None:
            self.perception.close()

    def __enter__(self) -> KickRuntime:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ the cycle
    def cycle(self, raw: bytes | object) -> bytes:
        """One packet in (bytes or an already decoded map), one command packet out; never raises on bad input."""
        start = time.perf_counter()
        try:
            frame = parse_sensors(decode(raw) if isinstance(raw, _ENCODED) else raw)
        except MalformedPacketError:
            frame = None
            self.stats.malformed += 1
        try:
            target, stiffness = self._decide(frame)
        except Exception:  # never let a cycle die: hold the last command
            self.stats.errors += 1
            target = self._last_target if self._last_target is not None else self._measured_or_home()
            stiffness = self._stiffness
        out = pack_command(*self._safe(target, stiffness), LED[self.mode])
        elapsed = time.perf_counter() - start
        self.stats.cycles += 1
        self.stats.cycle_s.append(elapsed)
        self.stats.overruns += elapsed > self.budget_s
        return out

    def _measured_or_home(self) -> np.ndarray:
        return self._measured if self._measured is not None else np.array([nao.HOME_POSE[n] for n in LOLA_JOINTS])

    def _decide(self, frame) -> tuple[np.ndarray, np.ndarray]:
        if frame is None:  # kicking: hold the last command (the measured posture lags it); else the measured one
            if self.mode == "KICK" and self._last_target is not None:
                return self._last_target, self._stiffness
            hold = self._measured_or_home()
            return hold, self._stiffness if self._measured is not None else np.zeros(NUM_LOLA_JOINTS)
        packet = frame.packet
        self._measured = packet[:NUM_LOLA_JOINTS].copy()
        roll, pitch = packet[NUM_LOLA_JOINTS + 6:NUM_LOLA_JOINTS + 8].tolist()  # Python floats: cheaper to compare
        if frame.chest_button and self.mode != "STOP":
            self._enter("STOP")
        elif self.mode in ("RAMP", "KICK") and max(abs(roll), abs(pitch)) > FALL_ANGLE:
            self._enter("FALLEN")
        if frame.episode is not None and frame.episode != self._episode and self._episode is not None:
            # a new kick (the simulator's next episode: the robot stands again); after a fall through the ramp
            self._last_target = None  # the rate guard starts afresh
            if self.mode == "KICK":
                self._enter("KICK")
            elif self.mode == "FALLEN":
                self._hold = None
                self._enter("RAMP")
        self._episode = frame.episode if frame.episode is not None else self._episode
        self._mode_since += 1
        if self.mode == "RAMP":
            if self._hold is None:
                self._hold = self._measured.copy()
            share = min(1.0, self._mode_since * self.dt / self.ramp_s) if self.ramp_s > 0 else 1.0
            if share >= 1.0:
                self._enter("KICK")
            else:
                return self._hold, np.full(NUM_LOLA_JOINTS, share)
        if self.mode == "KICK":
            return self._kick(frame), _FULL_STIFFNESS
        if self.mode == "FALLEN":
            return self.protective, _PROTECTIVE_STIFFNESS
        # STOP: from the stiffness at the press down to 0 on the measured posture
        share = max(0.0, 1.0 - self._mode_since * self.dt / self.ramp_s) if self.ramp_s > 0 else 0.0
        return self._measured, self._stop_from * share

    def _kick(self, frame) -> np.ndarray:
        if self._kick_cycles == 0:
            self.builder.reset(frame.packet)
            self._prev_action[:] = 0.0
        ball, command = frame.ball, frame.command
        if self.perception is not None and (ball is None or command is None):
            seen, commanded = self.perception.poll()
            ball = ball if ball is not None else seen
            command = command if command is not None else commanded
        # as Python floats: the builder converts those faster than numpy's scalars
        ball = ball.tolist() if ball is not None else [0.0] * 5
        command = (command if command is not None else self.default_command).tolist()
        obs = self.builder.build(frame.packet, self._prev_action, ball[:2], ball[2:4], ball[4] > 0.5, command,
                                 self._kick_cycles * self.dt)
        if self._kick_cycles == 0:
            self.kick.reset(obs)
        action = self.kick.act(obs)
        if not _all_finite(action):  # a broken residual: the observation keeps the WBOSC's command
            action = self.kick.command(np.zeros(NUM_LOLA_JOINTS))
        self._prev_action = action
        self._kick_cycles += 1
        return action_to_targets(action.astype(np.float64))

    def _enter(self, mode: str) -> None:
        if mode == "STOP":
            self._stop_from = self._stiffness.copy()
        self.mode, self._mode_since = mode, 0
        if mode == "KICK":
            self._kick_cycles = 0

    def _safe(self, target: np.ndarray, stiffness: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Targets within the joint limits and the rate limit, stiffness within [0, 1]."""
        if not _all_finite(target):  # a broken command: hold the last one (or home)
            target = np.where(np.isfinite(target), target, self._last_target if self._last_target is not None
                              else np.array([nao.HOME_POSE[n] for n in LOLA_JOINTS]))
        q = clamp(target, LOWER, UPPER)
        if self._last_target is not None:
            step = MAX_TARGET_RATE * self.dt
            limited = clamp(q, self._last_target - step, self._last_target + step)
            self.stats.rate_clamped += bool(np.count_nonzero(limited != q))  # both finite
            q = limited
        self._last_target = q
        if not _all_finite(stiffness):
            stiffness = np.where(np.isfinite(stiffness), stiffness, 0.0)
        self._stiffness = clamp(stiffness, 0.0, 1.0)
        return q, self._stiffness


def serve(runtime: KickRuntime, socket_path: str = SOCKET_PATH, connect_timeout_s: float = 10.0) -> RuntimeStats:
    """Connect to LoLA (or ``nao-kick lola-sim``) and answer every sensor packet until the socket closes."""
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    deadline = time.monotonic() + connect_timeout_s
    while True:
        try:
            sock.connect(socket_path)
            break
        except (FileNotFoundError, ConnectionRefusedError):
            if time.monotonic() > deadline:
                sock.close()
                raise
            time.sleep(0.05)
    unpacker = msgpack.Unpacker(raw=False, strict_map_key=False)
    with sock:
        while True:
            data = sock.recv(RECEIVE_BYTES)
            if not data:
                return runtime.stats
            unpacker.feed(data)
            while True:
                try:
                    packet = next(unpacker)
                except StopIteration:
                    break
                except (ValueError, TypeError):  # a broken stream: start afresh with the next bytes
                    unpacker = msgpack.Unpacker(raw=False, strict_map_key=False)
                    packet = None
                sock.sendall(runtime.cycle(packet))
                if packet is None:
                    break
