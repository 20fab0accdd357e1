"""The kick evaluation: run a controller over seeded episodes and aggregate the kick metrics."""

from nao_kick.eval.runner import EvalConfig, EvalResult, evaluate

__all__ = ["EvalConfig", "EvalResult", "evaluate"]
