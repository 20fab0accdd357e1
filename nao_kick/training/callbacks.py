"""Callbacks that make residual learning start from the base (usable from a zoo YAML's ``callback`` key, so
``rl_zoo3.train`` and ``nao-kick train`` start alike).

``ResidualStart``: at the start of training it zeroes the policy's output layer and sets a small log std
(``residual_init.zero_residual``: the untrained policy commands the WBOSC exactly), and — PPO — freezes the actor
for the first ``warmup_rollouts`` rollouts, so the critic learns the base's values before the actor's first
update (a critic that starts at random would push the actor anywhere). SAC is not frozen: during its
``learning_starts`` SB3 explores with uniformly random actions (residuals of ±``scale_rad``), not the zero
residual; its actor starts at zero from the first update.
"""

from __future__ import annotations

from stable_baselines3.common.callbacks import BaseCallback

from nao_kick.training.residual_init import INITIAL_LOG_STD, zero_residual


class ResidualStart(BaseCallback):
    def __init__(self, warmup_rollouts: int = 5, log_std: float = INITIAL_LOG_STD, verbose: int = 0) -> None:
        super().__init__(verbose)
        if warmup_rollouts < 0:
            raise ValueError(f"warmup_rollouts must be ≥ 0, got {warmup_rollouts}")
        self.warmup_rollouts, self.log_std = warmup_rollouts, log_std
        self.rollouts = 0

    def actor_parameters(self) -> list:
        policy = self.model.policy
        return [*policy.mlp_extractor.policy_net.parameters(), *policy.action_net.parameters(), policy.log_std]

    def _on_training_start(self) -> None:
        if self.model.num_timesteps == 0:  # a fresh run (a resumed one keeps what it learned)
            zero_residual(self.model, self.log_std)
        self._freeze(type(self.model).__name__ == "PPO" and self._warming_up())

    def _warming_up(self) -> bool:
        """Whether the next update is one of the first ``warmup_rollouts`` (update k follows rollout k)."""
        rollouts_done = self.model.num_timesteps // max(self.model.n_steps * self.model.n_envs, 1)
        return self.warmup_rollouts > 0 and rollouts_done <= self.warmup_rollouts

    def _freeze(self, frozen: bool) -> None:
        if type(self.model).__name__ != "PPO":
            return
        for p in self.actor_parameters():
            p.requires_grad_(not frozen)
        self.logger.record("train/actor_frozen", float(frozen))

    def _on_rollout_end(self) -> None:
        self._freeze(self._warming_up())

    def _on_step(self) -> bool:
        return True
