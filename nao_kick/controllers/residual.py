"""The WBOSC kick with a learned residual on its joint targets (Residual Policy Learning, Silver et al. 2018).

Each control cycle the WBOSC computes its joint targets q_base [rad] from the observation; a residual policy
sees ``residual_observation`` — the robot's observation, q_base, and the kick plan's ``PLAN_FEATURES``, the last
``history`` of them oldest first — and returns a ∈ [−1, 1]²⁵; the command is q_base + ``scale_rad`` · a, clipped to
the joint limits. The correction lives in joint space [rad], not in the env's normalized action space (whose map
has a kink at ``home``). With a zero residual the command is the WBOSC's, exactly.

Robot side: numpy only; the policy is any callable (``nao_kick.training.policy_dir`` loads trained ones).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from nao_kick.controllers.planning import Planner
from nao_kick.controllers.wbosc_kick import PLAN_FEATURES, WboscConfig, WboscKickController
from nao_kick.robot.action import action_to_targets, clamp, targets_to_action
from nao_kick.robot.latency import LatencyProbe
from nao_kick.robot.lola import NUM_LOLA_JOINTS
from nao_kick.robot.spec import RobotSpec

ResidualPolicy = Callable[[np.ndarray], np.ndarray]  # residual observation → a ∈ [−1, 1]^25


@dataclass(frozen=True)
class ResidualConfig:
    """How a residual acts on the WBOSC (a released policy's ``policy.json`` holds it)."""

    base: str = "cmm"  # the WBOSC's balance controller ("cmm" | "cp")
    scale_rad: float = 0.05  # [rad] a residual of ±1 moves a joint target this far
    history: int = 3  # residual observations stacked (oldest first): the body differs per episode, the
    # residual infers it from how the robot answered the last commands

    def __post_init__(self) -> None:
        if self.base not in ("cmm", "cp"):
            raise ValueError(f"base must be 'cmm' or 'cp', got {self.base!r}")
        if not self.scale_rad > 0 or self.history < 1:
            raise ValueError(f"scale_rad must be > 0 and history ≥ 1, got {self.scale_rad!r}, {self.history!r}")

    def wbosc_config(self) -> WboscConfig:
        """The configuration of the WBOSC the residual acts on."""
        return WboscConfig(balance=self.base)


def frame_size(spec: RobotSpec) -> int:
    """The size of one residual observation frame: the robot's observation, q_base (25) and the plan features."""
    return max(end for _, end in spec.observation_layout.values()) + NUM_LOLA_JOINTS + len(PLAN_FEATURES)


class ResidualKick:
    """The WBOSC plus a residual policy (``policy=None``: a zero residual, the WBOSC alone); ``planner`` runs the
    WBOSC's plan search (``WboscKickController``). The residual acts on all 25 targets, the WBOSC's held position
    joints (``WboscConfig.position_joints``) included."""

    def __init__(self, spec: RobotSpec, config: ResidualConfig | None = None,
                 policy: ResidualPolicy | None = None, planner: Planner | None = None) -> None:
        if spec.control_stiffness:
            raise ValueError("the residual acts on joint targets only: build the env without control_stiffness")
        self.spec, self.config, self.policy = spec, config or ResidualConfig(), policy
        self.base = WboscKickController(spec, self.config.wbosc_config(), planner)
        size = frame_size(spec)
        self.observation_size = size * self.config.history
        self._time_index = spec.observation_layout["time"][0]
        self._obs_size = size - NUM_LOLA_JOINTS - len(PLAN_FEATURES)
        # the residual observation's frames, oldest first (float32: the frames as the policy sees them)
        self._history = np.zeros((self.config.history, size), np.float32)
        self._filled = False  # whether the history holds this episode's frames
        self._q_base = np.zeros(NUM_LOLA_JOINTS)
        self._base_action = np.zeros(NUM_LOLA_JOINTS, np.float32)
        self._probing = False

    @property
    def backend(self) -> str:
        """The WBOSC's backend ("compiled" | "python")."""
        return self.base.backend

    @property
    def base_targets(self) -> np.ndarray:
        """The WBOSC's joint targets of the last cycle (LoLA order) [rad], before the residual (a copy)."""
        return self._q_base.copy()

    def use_planner(self, planner: Planner) -> None:
        """Run the WBOSC's plan search on ``planner`` (``WboscKickController.use_planner``)."""
        self.base.use_planner(planner)

    def reset(self, obs: np.ndarray) -> None:
        """A new episode from its first observation (then ``observe`` or ``act`` it, as every later one)."""
        self.base.reset(obs)
        self._filled = False

    def observe(self, obs: np.ndarray) -> np.ndarray:
        """Run the WBOSC on ``obs`` (once per control cycle) and return the residual observation (after a reset
        the history is filled with the first frame)."""
        self._probing = self.base.probing  # this cycle's command steps the latency probe's joint
        self._base_action = self.base.act(obs)
        self._q_base = action_to_targets(np.asarray(self._base_action[:NUM_LOLA_JOINTS], dtype=np.float64))
        plan = self.base.plan_features(float(obs[self._time_index]))
        history, n = self._history, self._obs_size
        if self._filled:
            history[:-1] = history[1:]  # one frame older
        history[-1, :n] = obs
        history[-1, n:n + NUM_LOLA_JOINTS] = self._q_base
        history[-1, n + NUM_LOLA_JOINTS:] = plan
        if not self._filled:
            history[:-1] = history[-1]
            self._filled = True
        return self.residual_observation()

    def residual_observation(self) -> np.ndarray:
        """The last ``observe``'s residual observation (float32, a copy); ``RuntimeError`` before this episode's first
        ``observe``."""
        if not self._filled:
            raise RuntimeError("no residual observation yet: observe this episode's first observation first")
        return self._history.flatten()

    def command(self, residual: np.ndarray) -> np.ndarray:
        """The env action for this cycle: q_base + scale · residual (clipped to [−1, 1] and the joint limits)."""
        a = clamp(np.asarray(residual, dtype=np.float64), -1.0, 1.0)
        if a.shape != (NUM_LOLA_JOINTS,):
            raise ValueError(f"a residual has {NUM_LOLA_JOINTS} joint entries, got shape {a.shape}")
        if self._probing:  # the latency probe's step is the WBOSC's alone: a residual would blur what it measures
            a[LatencyProbe.joint] = 0.0
        # targets_to_action clips to the joint limits; a joint without a correction keeps the WBOSC's command bit
        # for bit
        action = targets_to_action(self._q_base + self.config.scale_rad * a).astype(np.float32)
        np.copyto(action, self._base_action[:NUM_LOLA_JOINTS], where=a == 0.0)
        return action

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The Controller interface: observe, ask the policy, command."""
        z = self.observe(obs)
        return self.command(np.zeros(NUM_LOLA_JOINTS) if self.policy is None else self.policy(z))
