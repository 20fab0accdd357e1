"""The controller registry: names → factories. ``nao-kick eval --controller NAME`` looks names up here.

A controller is built from a ``RobotSpec`` (observation layout, control period, delays, action map, joint
order, model identity) and then sees observations only: ``reset(obs)`` with the first observation of an
episode (the kick command is in it), ``act(obs)`` every control cycle. It never sees the env, ``info`` or the
simulator, so the same controller runs on the robot.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from nao_kick.robot.spec import RobotSpec


class Controller(Protocol):
    """A policy driving the NAO from its observations."""

    def reset(self, obs: np.ndarray) -> None:
        """Start of an episode: its first observation."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The action for this control cycle (a new array, the caller may keep or change it)."""


ControllerFactory = Callable[[RobotSpec], Controller]
CONTROLLERS: dict[str, tuple[ControllerFactory, str]] = {}


def register_controller(name: str, description: str) -> Callable[[ControllerFactory], ControllerFactory]:
    """Decorator registering a factory ``f(spec) -> Controller`` under ``name``."""

    def decorate(factory: ControllerFactory) -> ControllerFactory:
        if name in CONTROLLERS:
            raise ValueError(f"controller {name!r} is already registered")
        CONTROLLERS[name] = (factory, description)
        return factory

    return decorate


def make_controller(name: str, spec: RobotSpec) -> Controller:
    """Build the controller ``name`` for the robot ``spec`` (``env.unwrapped.robot_spec`` in simulation);
    ``ValueError`` listing the known names otherwise."""
    if not isinstance(spec, RobotSpec):
        raise TypeError(f"make_controller needs a RobotSpec (env.unwrapped.robot_spec), got {type(spec).__name__}")
    _load_builtin()
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; known: {sorted(CONTROLLERS)}")
    return CONTROLLERS[name][0](spec)


def controller_names() -> list[str]:
    """The registered names, sorted."""
    _load_builtin()
    return sorted(CONTROLLERS)


def _load_builtin() -> None:
    # these modules register their controllers on import
    import nao_kick.controllers.keyframe
    import nao_kick.controllers.stand
    import nao_kick.controllers.wbosc_kick  # noqa: F401
