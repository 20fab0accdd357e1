"""What a controller knows of the robot it drives: the robot boundary.

A controller is built from a ``RobotSpec`` and then sees observations only — never the env, its ``info`` or
the simulator — so the same controller runs on the robot, where the spec comes from the deployment bundle.
The env makes its spec with ``NaoKickEnv.robot_spec``.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from types import MappingProxyType

from nao_kick.robot.lola import LOLA_JOINTS, NUM_LOLA_JOINTS
from nao_kick.robot.nao_v5 import MODEL_VERSION
from nao_kick.robot.urdf import urdf_xml

# The action map of nao_kick.robot.action: 0 = home, ±1 = the joint limits; stiffness [−1, 1] → [0, 1].
ACTION_MAP = "home-limits"
# Observation entries every controller reads (a spec without them is rejected).
REQUIRED_OBSERVATIONS = ("joint_position", "gyroscope", "torso_angles", "fsr", "ball_position", "ball_visible",
                         "command", "time")


@cache
def model_hash() -> str:
    """SHA-256 of the robot model the controllers load (the URDF text generated from the parameter table)."""
    return hashlib.sha256(urdf_xml().encode()).hexdigest()


@dataclass(frozen=True)
class RobotSpec:
    """The observation layout, control timing, action map, joint order and model identity of a robot.

    ``observation_layout`` maps names to ``(start, end)`` slices of the observation vector (the env's
    ``observation_structure``). A command sent at the end of cycle k drives the servos from cycle
    k + 1 + ``command_delay_cycles``; readings are ``sensor_delay_cycles`` old when they arrive.
    """

    observation_layout: Mapping[str, tuple[int, int]]
    control_dt: float  # [s]
    command_delay_cycles: int
    sensor_delay_cycles: int
    timing: str  # the timing preset's name ("v5" | "v6"): calibrations are per preset
    control_stiffness: bool = False  # the action carries 25 stiffness entries after the 25 joint targets
    joints: tuple[str, ...] = LOLA_JOINTS  # the order of every per-joint array
    action_map: str = ACTION_MAP
    model_version: str = MODEL_VERSION
    model_sha256: str = field(default_factory=model_hash)

    def __post_init__(self) -> None:
        missing = [name for name in REQUIRED_OBSERVATIONS if name not in self.observation_layout]
        if missing:
            raise ValueError(f"RobotSpec: the observation layout lacks {missing}")
        if not self.control_dt > 0 or self.command_delay_cycles < 0 or self.sensor_delay_cycles < 0:
            raise ValueError(f"RobotSpec: control_dt must be > 0 and the delays ≥ 0, got {self.control_dt}, "
                             f"{self.command_delay_cycles}, {self.sensor_delay_cycles}")
        if tuple(self.joints) != LOLA_JOINTS:
            raise ValueError("RobotSpec: the joints must be in LoLA order (nao_kick.robot.lola.LOLA_JOINTS)")
        if self.action_map != ACTION_MAP:
            raise ValueError(f"RobotSpec: unknown action map {self.action_map!r} (this code has {ACTION_MAP!r})")
        if self.model_version != MODEL_VERSION or self.model_sha256 != model_hash():
            raise ValueError(f"RobotSpec: the robot model ({self.model_version}, {self.model_sha256[:12]}…) is not "
                             f"the one this code loads ({MODEL_VERSION}, {model_hash()[:12]}…)")
        object.__setattr__(self, "observation_layout", MappingProxyType(dict(self.observation_layout)))

    @property
    def action_size(self) -> int:
        return NUM_LOLA_JOINTS * (2 if self.control_stiffness else 1)

    @property
    def observation_size(self) -> int:
        return max(end for _, end in self.observation_layout.values())

    def index(self, name: str) -> slice:
        """The slice of the observation entry ``name``."""
        return slice(*self.observation_layout[name])

    def to_json(self) -> dict:
        """A plain dict (the deployment contract and evaluation records carry it)."""
        return {"observation_layout": {k: list(v) for k, v in self.observation_layout.items()},
                "control_dt": self.control_dt, "command_delay_cycles": self.command_delay_cycles,
                "sensor_delay_cycles": self.sensor_delay_cycles, "timing": self.timing,
                "control_stiffness": self.control_stiffness, "joints": list(self.joints),
                "action_map": self.action_map, "model_version": self.model_version,
                "model_sha256": self.model_sha256}
