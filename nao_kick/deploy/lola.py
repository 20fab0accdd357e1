"""LoLA's packets (``shared/reference/LOLA.md``): one msgpack map each way per cycle, float32 arrays in LoLA's
joint order. Robot side: numpy and msgpack only.

``parse_sensors`` checks every key the runtime uses (present, the right length, numbers, finite) and raises
``MalformedPacketError`` naming the problem; ``pack_command`` writes ``Position``, ``Stiffness`` and the LEDs.

Keys beyond LoLA's (``EXTENSION_KEYS``) carry what the robot's own perception and behaviour give the kick: the
ball estimate (``Ball``: x, y [m], vx, vy [m/s] in the robot frame, visible 0/1), the kick command
(``KickCommand``: cos, sin of the direction, distance [m]) and an episode number (``Episode``, a new kick when it
changes). ``nao-kick lola-sim`` sends them; on a robot a perception process must (or the runtime's command-line
command and no ball are used).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import msgpack
import numpy as np

from nao_kick.robot.lola import NUM_LOLA_JOINTS
from nao_kick.robot.observation import PACKET_SIZE

SOCKET_PATH = "/tmp/robocup"
RECEIVE_BYTES = 4096  # per recv; packets are framed by the msgpack stream, not by recv
# the sensor keys the runtime reads, in the packet's flat order (robot.observation.PACKET_SIZE), and their lengths
SENSOR_KEYS = (("Position", NUM_LOLA_JOINTS), ("Gyroscope", 3), ("Accelerometer", 3), ("Angles", 2), ("FSR", 8))
TOUCH_KEY, TOUCH_LENGTH, CHEST_BUTTON = "Touch", 14, 0  # ChestBoard_Button is Touch[0]; ≥ 0.5 is pressed
BALL_KEY, COMMAND_KEY, EPISODE_KEY = "Ball", "KickCommand", "Episode"
EXTENSION_KEYS = ((BALL_KEY, 5), (COMMAND_KEY, 3), (EPISODE_KEY, 1))
# the optional float keys parse_sensors' fast path converts with the sensors (after them, in this order)
_OPTIONAL_FLOAT_KEYS = ((TOUCH_KEY, TOUCH_LENGTH), (BALL_KEY, 5), (COMMAND_KEY, 3))
_EXACT_INT = 2**53  # |Episode| up to this converts to float64 and back exactly (the checked path's route)
LED_LENGTHS = {"Chest": 3, "LEar": 10, "REar": 10, "LEye": 24, "REye": 24, "LFoot": 3, "RFoot": 3, "Skull": 12}
# a command packet's keys after Position and Stiffness, in order: the LEDs off (the chest's set per cycle), Sonar on
_COMMAND_TAIL = {**{key: (0.0,) * length for key, length in LED_LENGTHS.items()}, "Sonar": (True, True)}
_PACKER = msgpack.Packer(use_single_float=True)
# pack_command's map packed in pieces: its header and the Position key, the Stiffness key, the Chest key (the chest
# LED is the first of the tail), the rest of the tail
_COMMAND_HEAD = _PACKER.pack_map_header(2 + len(_COMMAND_TAIL)) + _PACKER.pack("Position")
_STIFFNESS_KEY, _CHEST_KEY = _PACKER.pack("Stiffness"), _PACKER.pack("Chest")
_COMMAND_LEDS = b"".join(_PACKER.pack(key) + _PACKER.pack(value) for key, value in _COMMAND_TAIL.items()
                         if key != "Chest")


class MalformedPacketError(ValueError):
    """A sensor packet the runtime cannot use."""


@dataclass(frozen=True)
class SensorFrame:
    """One parsed sensor packet."""

    packet: np.ndarray  # (PACKET_SIZE,) position, gyroscope, accelerometer, angles, FSR (robot.observation)
    chest_button: bool
    ball: np.ndarray | None  # (5,) x, y, vx, vy, visible — None when the packet has none
    command: np.ndarray | None  # (3,) cos, sin, distance
    episode: int | None


def parse_floats(value: object, length: int, key: str) -> np.ndarray:
    """``value`` as ``length`` finite float64s; ``MalformedPacketError`` naming ``key`` otherwise."""
    if not isinstance(value, list | tuple) or len(value) != length:
        raise MalformedPacketError(f"{key}: expected {length} numbers, got {type(value).__name__} "
                                   f"of length {len(value) if isinstance(value, list | tuple) else '-'}")
    try:
        array = np.asarray(value)
    except (ValueError, TypeError, OverflowError) as error:
        raise MalformedPacketError(f"{key}: not numbers ({error})") from error
    if array.dtype.kind not in "iuf":  # bools, strings, None and nested lists are not numbers
        raise MalformedPacketError(f"{key}: not all numbers")
    array = array.astype(np.float64)
    if not np.isfinite(array).all():
        raise MalformedPacketError(f"{key}: NaN or infinite values")
    return array


def parse_sensors(data: object) -> SensorFrame:
    """A decoded sensor packet (the msgpack map) checked and flattened; ``MalformedPacketError`` otherwise."""
    if not isinstance(data, dict):
        raise MalformedPacketError(f"a sensor packet is a map, got {type(data).__name__}")
    frame = _parse_plain(data)
    return frame if frame is not None else _parse_checked(data)


def _parse_plain(data: dict) -> SensorFrame | None:
    """The common packet, fast: every key the runtime reads a list of Python floats (what msgpack decodes LoLA's
    float32 arrays to) of its length, ``Episode`` one int (|n| ≤ 2**53), all finite — one array conversion for them
    all; None for anything else (``_parse_checked`` then names what is wrong). Such a packet passes
    ``_parse_checked``, and both give the same frame (``tests/test_runtime.py``)."""
    values: list[float] = []
    for key, length in SENSOR_KEYS:
        value = data.get(key)
        if type(value) is not list or len(value) != length:
            return None
        values += value
    optional: dict[str, slice] = {}
    for key, length in _OPTIONAL_FLOAT_KEYS:
        if key in data:
            value = data[key]
            if type(value) is not list or len(value) != length:
                return None
            optional[key] = slice(len(values), len(values) + length)
            values += value
    episode = data.get(EPISODE_KEY)
    if EPISODE_KEY in data and not (type(episode) is list and len(episode) == 1 and type(episode[0]) is int
                                    and abs(episode[0]) <= _EXACT_INT):
        return None
    if set(map(type, values)) != {float} or not math.isfinite(sum(values)):  # a NaN or ±inf makes the sum one
        return None  # (so does an overflow of finite values: the checked path takes those)
    array = np.fromiter(values, np.float64, len(values))
    ball, command = (array[optional[key]] if key in optional else None for key in (BALL_KEY, COMMAND_KEY))
    chest = TOUCH_KEY in optional and values[optional[TOUCH_KEY].start + CHEST_BUTTON] >= 0.5
    return SensorFrame(array[:PACKET_SIZE], chest, ball, command, None if episode is None else episode[0])


def _parse_checked(data: dict) -> SensorFrame:
    """Every key checked on its own, with an error naming the first that is wrong."""
    packet = np.empty(PACKET_SIZE)
    i = 0
    for key, length in SENSOR_KEYS:
        if key not in data:
            raise MalformedPacketError(f"{key} is missing")
        packet[i:i + length] = parse_floats(data[key], length, key)
        i += length
    touch = data.get(TOUCH_KEY)
    chest = False
    if touch is not None:
        chest = bool(parse_floats(touch, TOUCH_LENGTH, TOUCH_KEY)[CHEST_BUTTON] >= 0.5)
    extras = {}
    for key, length in EXTENSION_KEYS:
        extras[key] = parse_floats(data[key], length, key) if key in data else None
    episode = None if extras[EPISODE_KEY] is None else int(extras[EPISODE_KEY][0])
    return SensorFrame(packet, chest, extras[BALL_KEY], extras[COMMAND_KEY], episode)


def decode(raw: bytes) -> object:
    """One msgpack object from bytes (``MalformedPacketError`` when they are not one)."""
    try:
        return msgpack.unpackb(raw, raw=False, strict_map_key=False)
    except (ValueError, TypeError) as error:  # msgpack's unpack errors are ValueErrors
        raise MalformedPacketError(f"not a msgpack packet ({error})") from error


def pack_command(position: np.ndarray, stiffness: np.ndarray, chest_rgb: tuple[float, float, float]) -> bytes:
    """The command packet: ``Position`` [rad] and ``Stiffness`` [0, 1] (25, LoLA order) as float32, the chest LED
    showing the runtime's state, the other LEDs off, ``Sonar`` on — the bytes of ``msgpack.packb`` of that map
    (``use_single_float``), its constant keys and values packed once."""
    f32, pack = np.float32, _PACKER.pack
    return b"".join((_COMMAND_HEAD, pack(np.asarray(position, f32).tolist()), _STIFFNESS_KEY,
                     pack(np.asarray(stiffness, f32).tolist()), _CHEST_KEY, pack([float(c) for c in chest_rgb]),
                     _COMMAND_LEDS))


def pack_sensors(packet: np.ndarray, stiffness: np.ndarray, chest_button: bool = False,
                 ball: np.ndarray | None = None, command: np.ndarray | None = None,
                 episode: int | None = None) -> bytes:
    """A sensor packet as LoLA writes it (``nao-kick lola-sim``), with the extension keys where given."""
    out: dict[str, object] = {}
    i = 0
    for key, length in SENSOR_KEYS:
        out[key] = [float(v) for v in np.asarray(packet[i:i + length], np.float32)]
        i += length
    out["Stiffness"] = np.asarray(stiffness, np.float32).tolist()
    for key in ("Current", "Temperature"):
        out[key] = [0.0] * NUM_LOLA_JOINTS
    out["Status"] = [0] * NUM_LOLA_JOINTS
    out[TOUCH_KEY] = [1.0 if chest_button else 0.0] + [0.0] * (TOUCH_LENGTH - 1)
    out["Sonar"] = [math.inf, math.inf]
    out["Battery"] = [1.0, 0.0, 0.0, 30.0]
    out["RobotConfig"] = ["lola-sim", "6.0.0", "lola-sim", "6.0.0"]
    if ball is not None:
        out["Ball"] = np.asarray(ball, np.float32).tolist()
    if command is not None:
        out["KickCommand"] = np.asarray(command, np.float32).tolist()
    if episode is not None:
        out["Episode"] = [int(episode)]
    return msgpack.packb(out, use_single_float=True)
