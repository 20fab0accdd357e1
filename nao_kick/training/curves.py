"""Learning curves from training runs' logs (``nao-kick curves RUN [RUN ...] --out PNG``).

Each run folder's ``eval/evaluations.npz`` (``EvalCallback``; a resumed segment's in ``eval/from-<steps>/``, which
replaces the earlier segment's evaluations from its first step on) gives the success rate over the evaluation
episodes at each evaluation step. Runs are grouped by method: the env they trained on (``NaoKickResidual-v1``: the
WBOSC + a residual; ``NaoKick-v1``: PPO from scratch) and the algorithm. The plot shows every seed thin and the mean
over seeds bold, per method, with the WBOSC alone as a line (``base``: an evaluation record's success rate). The
summary states, per method, the first evaluation step from which the mean success stays at or above the base's, and
the final mean success.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

METHOD_NAMES = {"NaoKickResidual-v1": "WBOSC + residual", "NaoKick-v1": "from scratch"}


@dataclass(frozen=True, eq=False)
class Curve:
    """One run's evaluations: steps and the success rate [0, 1] at each (over ``episodes`` episodes)."""

    run: Path
    method: str
    seed: int
    steps: np.ndarray
    success: np.ndarray
    episodes: int


def load_curve(run_dir: Path | str) -> Curve:
    """A run folder's evaluations, its resumed segments merged in (``ValueError`` if it has none)."""
    run_dir = Path(run_dir)
    record_path = run_dir / "run.json"
    if not record_path.exists():
        raise ValueError(f"{run_dir} is not a training run folder (no run.json)")
    record = json.loads(record_path.read_text())
    files = sorted((run_dir / "eval").glob("**/evaluations.npz"),
                   key=lambda p: int(p.parent.name.removeprefix("from-")) if p.parent.name.startswith("from-") else 0)
    by_step: dict[int, tuple[float, int]] = {}
    for path in files:
        data = np.load(path)
        if "successes" not in data:
            raise ValueError(f"{path} has no success rates (an env without is_success)")
        first = int(data["timesteps"][0]) if len(data["timesteps"]) else None
        if first is not None:
            by_step = {s: v for s, v in by_step.items() if s < first}  # the resumed segment's replace these
        for step, successes in zip(data["timesteps"], data["successes"], strict=True):
            by_step[int(step)] = (float(np.mean(successes)), len(successes))
    if not by_step:
        raise ValueError(f"{run_dir} has no evaluations yet (eval/evaluations.npz)")
    steps = np.array(sorted(by_step))
    method = f"{METHOD_NAMES.get(record['env_id'], record['env_id'])} ({record['algo'].upper()})"
    return Curve(run_dir, method, int(record["seed"]), steps, np.array([by_step[s][0] for s in steps]),
                 min(v[1] for v in by_step.values()))


def summarize(curves: list[Curve], base: float | None = None) -> dict:
    """Per method: the seeds, the evaluation steps they share, the mean success there, the first step from which
    the mean stays at or above ``base`` (None if it ends below) and the final mean."""
    out = {}
    for method in sorted({c.method for c in curves}):
        group = [c for c in curves if c.method == method]
        shared = sorted(set.intersection(*(set(c.steps.tolist()) for c in group)))
        mean = np.array([np.mean([c.success[c.steps.tolist().index(s)] for c in group]) for s in shared])
        # the first evaluation from which the mean stays at or above the base (one noisy evaluation is no arrival)
        above = [base is not None and m >= base for m in mean]
        reached = next((s for k, s in enumerate(shared) if all(above[k:])), None)
        out[method] = {"seeds": [c.seed for c in group], "runs": [str(c.run) for c in group],
                       "episodes_per_evaluation": min(c.episodes for c in group), "steps": shared,
                       "mean_success": mean.round(4).tolist(), "steps_to_base": reached,
                       "final_mean_success": float(mean[-1]) if len(mean) else None}
    return out


def plot(curves: list[Curve], out: Path | str, base: float | None = None, base_label: str = "WBOSC alone") -> None:
    """The learning curves as a PNG (matplotlib)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    summary = summarize(curves, base)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for k, (method, row) in enumerate(summary.items()):
        color = f"C{k}"
        for c in (c for c in curves if c.method == method):
            ax.plot(c.steps, c.success, color=color, alpha=0.3, linewidth=1)
        ax.plot(row["steps"], row["mean_success"], color=color, linewidth=2.5,
                label=f"{method}, {len(row['seeds'])} seed{'s' if len(row['seeds']) != 1 else ''}")
    if base is not None:
        ax.axhline(base, color="black", linestyle="--", linewidth=1.5, label=f"{base_label} ({base:.0%})")
    episodes = min(c.episodes for c in curves)
    ax.set(xlabel="env steps", ylabel=f"success rate ({episodes} evaluation episodes per point)", ylim=(0, 1))
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left")
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
