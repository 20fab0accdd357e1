"""Learning curves from run folders (``nao-kick curves``): resumed segments merged, methods grouped, the step at
which a method reaches the base, the plot written."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from nao_kick.training.curves import load_curve, summarize


def _run(tmp_path, name: str, env_id: str, seed: int, segments: list[tuple[int, list[int], list[float]]]):
    """A run folder whose evaluation segments are (first step, steps, success rates)."""
    run = tmp_path / name
    (run / "eval").mkdir(parents=True)
    (run / "run.json").write_text(json.dumps({"algo": "ppo", "env_id": env_id, "seed": seed}))
    for first, steps, rates in segments:
        folder = run / "eval" / (f"from-{first}" if first else "")
        folder.mkdir(exist_ok=True)
        successes = np.array([[k < round(r * 10) for k in range(10)] for r in rates])
        np.savez(folder / "evaluations.npz", timesteps=np.array(steps), successes=successes,
                 results=np.zeros((len(steps), 10)), ep_lengths=np.ones((len(steps), 10)))
    return run


def test_a_resumed_run_replaces_the_evaluations_after_its_checkpoint(tmp_path):
    run = _run(tmp_path, "a", "NaoKickResidual-v1", 0,
               [(0, [100, 200, 300], [0.1, 0.2, 0.9]), (200, [300, 400], [0.3, 0.5])])
    curve = load_curve(run)
    assert curve.steps.tolist() == [100, 200, 300, 400] and curve.success.tolist() == [0.1, 0.2, 0.3, 0.5]
    assert curve.method == "WBOSC + residual (PPO)" and curve.episodes == 10


def test_methods_are_grouped_and_reach_the_base_where_their_mean_does(tmp_path):
    curves = [load_curve(_run(tmp_path, "r0", "NaoKickResidual-v1", 0, [(0, [100, 200], [0.2, 0.4])])),
              load_curve(_run(tmp_path, "r1", "NaoKickResidual-v1", 1, [(0, [100, 200], [0.4, 0.6])])),
              load_curve(_run(tmp_path, "s0", "NaoKick-v1", 0, [(0, [100, 200], [0.0, 0.1])])),
              load_curve(_run(tmp_path, "d0", "NaoKickResidual-v1", 2, [(0, [100, 200, 300], [0.4, 0.2, 0.5])]))]
    dipping = summarize(curves[3:], base=0.3)["WBOSC + residual (PPO)"]
    assert dipping["steps_to_base"] == 300  # above at 100, below at 200: it arrives at 300
    curves = curves[:3]
    summary = summarize(curves, base=0.3)
    residual, scratch = summary["WBOSC + residual (PPO)"], summary["from scratch (PPO)"]
    assert residual["seeds"] == [0, 1] and residual["mean_success"] == [0.3, 0.5]
    assert residual["steps_to_base"] == 100 and residual["final_mean_success"] == pytest.approx(0.5)
    assert scratch["steps_to_base"] is None and scratch["final_mean_success"] == pytest.approx(0.1)


def test_the_command_plots_against_an_evaluation_record(tmp_path):
    pytest.importorskip("matplotlib")
    run = _run(tmp_path, "r", "NaoKickResidual-v1", 0, [(0, [100, 200], [0.2, 0.4])])
    record = tmp_path / "base.json"
    record.write_text(json.dumps({"aggregate": {"success_rate": 0.25}}))
    out, summary = tmp_path / "curves.png", tmp_path / "curves.json"
    done = subprocess.run([sys.executable, "-m", "nao_kick.cli", "curves", str(run), "--base", str(record), "--out",
                           str(out), "--json", str(summary)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert out.stat().st_size > 10_000 and "at or above the base from 200" in done.stdout
    assert json.loads(summary.read_text())["base_success"] == 0.25
    bad = subprocess.run([sys.executable, "-m", "nao_kick.cli", "curves", str(tmp_path)], capture_output=True,
                         text=True, timeout=120)
    assert bad.returncode != 0 and "not a training run folder" in bad.stderr
