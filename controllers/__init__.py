"""Base policies for ``NaoKick-v0``, found by name: ``make_controller("stand", env)``."""

from controllers.registry import CONTROLLERS, Controller, make_controller, register_controller

__all__ = ["CONTROLLERS", "Controller", "make_controller", "register_controller"]
