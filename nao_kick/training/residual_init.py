"""The start of residual learning: an untrained residual policy must command what the WBOSC commands.

SB3's ``ortho_init`` scales the action layer by 0.01, not 0: its first residuals would already move the joints.
``zero_residual`` zeroes the policy's output layer by hand (the mean action is then exactly 0 for every
observation: ``ResidualKick`` commands the WBOSC bit for bit) and sets a small exploration noise (``log_std`` −2,
as rl-baselines3-zoo's MuJoCo configs), so the first updates explore near a working base.
"""

from __future__ import annotations

from typing import Any

import torch

INITIAL_LOG_STD = -2.0


def zero_residual(model: Any, log_std: float = INITIAL_LOG_STD) -> Any:
    """Zero ``model``'s action output (PPO's ``action_net``, SAC's actor ``mu``) and set its log std; returns it."""
    with torch.no_grad():
        name = type(model).__name__
        if name == "PPO":
            layer = model.policy.action_net
            model.policy.log_std.fill_(log_std)
        elif name == "SAC":
            layer = model.actor.mu
            model.actor.log_std.weight.zero_()
            model.actor.log_std.bias.fill_(log_std)
        else:
            raise ValueError(f"zero_residual knows PPO and SAC, got {name}")
        layer.weight.zero_()
        layer.bias.zero_()
    return model
