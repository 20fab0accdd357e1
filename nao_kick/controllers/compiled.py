"""The compiled WBOSC (``wbosc_core.hpp``, ``kick_cycle.hpp``): the same estimator, dynamics, task terms and
prioritized solve as the Python modules (``NaoCore``), and the WBOSC kick's whole control cycle on it
(``KickCycle``: references, gaze, balance law, tasks, solve, interface, action); the Python code stays the
reference. A cycle takes ≈ 1/4…1/9 of the Python backend's time (``nao-kick bench wbosc``).

The core is an optional extension (built by ``pip install``; see ``setup.py``). ``make_core`` hands it the
Pinocchio model that ``NaoDynamics`` built from the parameter table — joints, bodies and frames, so frame ids
agree; ``task_spec`` turns a ``Task`` into the tuple the core's ``solve`` evaluates; ``make_kick_cycle``,
``kick_spec`` and ``step_spec`` hand a kick controller's constants and plans to a ``KickCycle``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from nao_kick.controllers.kick_planner import HermiteSegment, KickPlan
from nao_kick.controllers.support_step import SupportStep
from nao_kick.controllers.tasks import ComTask, FrameTask, MomentumTask, OrientationTask, PostureTask, Task
from nao_kick.robot.dynamics import NaoDynamics
from nao_kick.robot.estimation import LIFTOFF_KG, SUPPORT_SHARE, TOUCHDOWN_KG, VELOCITY_FILTER

try:
    from nao_kick.controllers import _wbosc_core
except ImportError as error:  # not built (no compiler at install time)
    _wbosc_core, IMPORT_ERROR = None, error
else:
    IMPORT_ERROR = None

FRAME, COM, MOMENTUM, POSTURE = range(4)  # task kinds, as in wbosc_core.cpp
_ALL_FRAME_ROWS = (0, 1, 2, 3, 4, 5)
_NO_VECTOR, _NO_ROTATION = np.zeros(0), np.eye(3)


def available() -> bool:
    """Whether the compiled core was built and imports."""
    return _wbosc_core is not None


def make_core(dyn: NaoDynamics, control_dt: float) -> _wbosc_core.NaoCore:
    """A compiled core with ``dyn``'s model and index maps; the estimator runs at ``control_dt`` [s]."""
    if _wbosc_core is None:
        raise RuntimeError(f"the compiled WBOSC core is not built ({IMPORT_ERROR}); reinstall the project with "
                           "a C++ compiler (`make install`), or use WboscConfig(backend='python')")
    m = dyn.model
    joints = []
    for j in range(1, m.njoints):
        joint, inertia, placement = m.joints[j], m.inertias[j], m.jointPlacements[j]
        axis = np.asarray(joint.extract().axis, float) if joint.shortname() == "JointModelRevoluteUnaligned" \
            else np.zeros(3)
        joints.append((joint.shortname(), axis, int(m.parents[j]), placement.rotation, placement.translation,
                       float(inertia.mass), inertia.lever, inertia.inertia, m.names[j]))
    frames = [(f.name, int(f.parentJoint), int(f.parentFrame), f.placement.rotation, f.placement.translation,
               int(f.type)) for f in list(m.frames)[1:]]  # frame 0 ('universe') the core has already
    return _wbosc_core.NaoCore(joints, frames, [int(i) for i in dyn.lola_q], [int(i) for i in dyn.lola_v],
                               [tuple(int(i) for i in c) for c in dyn.coupled],
                               [dyn.frame_id("l_sole"), dyn.frame_id("r_sole")], float(control_dt),
                               VELOCITY_FILTER, (TOUCHDOWN_KG, LIFTOFF_KG, SUPPORT_SHARE))


class CompiledEstimator:
    """``estimation.StateEstimator``'s interface on the compiled core's estimator."""

    def __init__(self, core: _wbosc_core.NaoCore) -> None:
        self._core = core

    def reset(self, encoders: np.ndarray, angles: np.ndarray, fsr: np.ndarray) -> None:
        self._core.estimator_reset(encoders, angles, fsr)

    def set_support(self, foot: int) -> None:
        self._core.estimator_set_support(foot)

    def update(self, encoders: np.ndarray, gyro: np.ndarray, angles: np.ndarray, fsr: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
        return self._core.estimate(encoders, gyro, angles, fsr)

    def ground_pose(self, foot: int) -> pin.SE3:
        pose = self._core.ground_pose(foot)
        return pin.SE3(pose.rotation, pose.translation)

    @property
    def down(self) -> list[bool]:
        """Whether each foot (left, right) is down."""
        return list(self._core.estimator_down)

    @property
    def q(self) -> np.ndarray:
        return self._core.estimator_q

    @property
    def v(self) -> np.ndarray:
        return self._core.estimator_v

    @property
    def support(self) -> int:
        return self._core.support


def solve(core: _wbosc_core.NaoCore, contact_frames: list[int], tasks: list[Task],
          cop_box: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``wbosc.solve`` on the core (``core.update`` first; no contact accelerations): the torques (25, LoLA order)
    [N·m] and the constrained accelerations q̈ (nv) they produce."""
    box = _NO_VECTOR if cop_box is None else np.concatenate(cop_box)
    return core.solve(contact_frames, [task_spec(task) for task in tasks], _NO_VECTOR, box)


def task_spec(task: Task) -> tuple:
    """(kind, frame id, rows, kp, kd, target, target rotation, velocity_ref, acceleration_ref) of a task."""
    v_ref, a_ref = task.velocity_ref, task.acceleration_ref
    if isinstance(task, FrameTask):
        return (FRAME, task.frame_id, _ALL_FRAME_ROWS, task.kp, task.kd, task.target.translation,
                task.target.rotation, v_ref, a_ref)
    if isinstance(task, OrientationTask):
        return FRAME, task.frame_id, task.rows, task.kp, task.kd, _NO_VECTOR, task.target, v_ref, a_ref
    if isinstance(task, ComTask):
        return COM, 0, task.axes, task.kp, task.kd, task.target, _NO_ROTATION, v_ref, a_ref
    if isinstance(task, MomentumTask):
        return MOMENTUM, 0, task.rows, task.kp, task.kd, _NO_VECTOR, _NO_ROTATION, v_ref, a_ref
    if isinstance(task, PostureTask):
        return POSTURE, 0, (), task.kp, task.kd, task.target, _NO_ROTATION, v_ref, a_ref
    raise TypeError(f"the compiled core has no task of type {type(task).__name__}")


def make_kick_cycle(core: _wbosc_core.NaoCore, **settings) -> _wbosc_core.KickCycle:
    """A kick cycle on ``core`` whose ``CycleConfig`` has ``settings`` (field names as in kick_cycle.hpp)."""
    config = _wbosc_core.CycleConfig()
    for name, value in settings.items():
        if not hasattr(config, name):
            raise AttributeError(f"CycleConfig has no setting {name!r}")
        setattr(config, name, value)
    return _wbosc_core.KickCycle(core, config)


def _segments(segments: list[HermiteSegment] | tuple[HermiteSegment, ...]) -> list[tuple]:
    return [(seg.t0, seg.t1, seg.coefficients) for seg in segments]


def kick_spec(plan: KickPlan) -> tuple:
    """What a ``KickCycle`` needs of a kick plan (its ``set_plan``; layout in kick_cycle.hpp)."""
    return (0 if plan.foot == "left" else 1, plan.t_start, plan.t_lift, plan.t_retracted, plan.t_strike,
            plan.t_through, plan.t_wrapped, plan.t_recovered, plan.t_landed, plan.t_placed, plan.timing.shift,
            plan.timing.unshift, plan.direction, plan.support_com_x, plan.strike_com_shift,
            plan.sole_start, plan.ball_xy, _segments(plan.segments),
            [(seg.t0, seg.t1, seg.coefficients[:, 0]) for seg in plan.pitch_segments])


def step_spec(step: SupportStep | None) -> tuple | None:
    """What a ``KickCycle`` needs of a support step (None: no step)."""
    if step is None:
        return None
    return (0 if step.foot == "left" else 1, step.t_start, step.t_lift, step.t_apex, step.t_landed, step.t_done,
            step.timing.shift, step.start, step.end, _segments(step.segments))
