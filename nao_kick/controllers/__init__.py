"""Base policies, found by name: ``make_controller("wbosc-cmm", env.unwrapped.robot_spec)``.

Importing them needs numpy and Pinocchio only (no MuJoCo, Gymnasium, OpenCV or torch): they run on the robot.
"""

from nao_kick.controllers.registry import (
    CONTROLLERS,
    Controller,
    controller_names,
    make_controller,
    register_controller,
)

__all__ = ["CONTROLLERS", "Controller", "controller_names", "make_controller", "register_controller"]
