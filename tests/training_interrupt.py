"""A training callback that stops a run as Ctrl-C would (``tests/test_training.py``)."""

from __future__ import annotations

from stable_baselines3.common.callbacks import BaseCallback


class InterruptAt(BaseCallback):
    """Raises KeyboardInterrupt once the run has done ``steps`` env steps."""

    def __init__(self, steps: int) -> None:
        super().__init__()
        self.steps = steps

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.steps:
            raise KeyboardInterrupt
        return True
