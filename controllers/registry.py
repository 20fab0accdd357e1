"""The controller registry: names → factories. ``nao-kick eval --controller NAME`` looks names up here.

A controller sees only what the robot sees: the observation (``env.observation_structure`` says where
each signal is) and the env's constants (control period, action mapping). It returns an action for
``env.action_space``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from nao_kick_env.kick_env import NaoKickEnv


class Controller(Protocol):
    """A policy driving ``NaoKick-v0``."""

    def reset(self, obs: np.ndarray, info: dict) -> None:
        """Start of an episode."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The action for this control cycle."""


ControllerFactory = Callable[[NaoKickEnv], Controller]
CONTROLLERS: dict[str, tuple[ControllerFactory, str]] = {}


def register_controller(name: str, description: str) -> Callable[[ControllerFactory], ControllerFactory]:
    """Decorator registering a factory ``f(env) -> Controller`` under ``name``."""

    def decorate(factory: ControllerFactory) -> ControllerFactory:
        if name in CONTROLLERS:
            raise ValueError(f"controller {name!r} is already registered")
        CONTROLLERS[name] = (factory, description)
        return factory

    return decorate


def make_controller(name: str, env: NaoKickEnv) -> Controller:
    """Build the controller ``name`` for ``env``; ``ValueError`` listing the known names otherwise."""
    _load_builtin()
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; known: {sorted(CONTROLLERS)}")
    return CONTROLLERS[name][0](env)


def _load_builtin() -> None:
    # these modules register their controllers on import
    import controllers.keyframe
    import controllers.stand
    import controllers.wbosc_kick  # noqa: F401
