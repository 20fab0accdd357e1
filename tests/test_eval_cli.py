"""The evaluation runner and the ``nao-kick`` command line, end to end."""

from __future__ import annotations

import json

import pytest

from controllers import make_controller
from eval.metrics import AGGREGATE_KEYS
from eval.runner import EvalConfig, evaluate
from nao_kick.cli import main
from nao_kick_env.kick_env import NaoKickEnv


def test_cli_eval_writes_rows_and_aggregate(tmp_path, capsys):
    out = tmp_path / "out.json"
    assert main(["eval", "--controller", "stand", "--episodes", "3", "--json", str(out), "--quiet"]) == 0
    data = json.loads(out.read_text())
    for key in ("success_rate", "fall_rate", "direction_error_deg_median", "ball_speed_mps_median",
                "time_to_contact_s_median", "episodes"):
        assert key in data["aggregate"]
    assert set(data["aggregate"]) == set(AGGREGATE_KEYS)
    assert data["aggregate"]["episodes"] == 3 and len(data["episodes"]) == 3
    assert [r["seed"] for r in data["episodes"]] == [0, 1, 2]
    assert data["aggregate"]["fall_rate"] == 0.0 and data["aggregate"]["success_rate"] == 0.0  # stand never kicks
    assert "success_rate" in capsys.readouterr().out


def test_parallel_and_serial_runs_agree():
    serial = evaluate(EvalConfig(episodes=2, seed=4), progress=False)
    parallel = evaluate(EvalConfig(episodes=2, seed=4, workers=2), progress=False)
    assert serial.episodes == parallel.episodes


def test_cli_rejects_bad_arguments(capsys):
    assert main(["eval", "--controller", "nope", "--episodes", "1", "--quiet"]) == 2
    assert "unknown controller 'nope'" in capsys.readouterr().err
    assert main(["eval", "--noise", "loud", "--episodes", "1", "--quiet"]) == 2
    assert "noise must be one of" in capsys.readouterr().err
    with pytest.raises(ValueError, match="episodes"):
        EvalConfig(episodes=0)


def test_stand_controller_holds_home_with_stiffness():
    env = NaoKickEnv(control_stiffness=True)
    action = make_controller("stand", env).act(None)
    assert action.shape == (50,) and (action[:25] == 0).all() and (action[25:] == 1).all()


def test_cli_bench_env_writes_both_figures(tmp_path):
    out = tmp_path / "b.json"
    assert main(["bench", "env", "--steps", "50", "--repeats", "1", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["env_steps_per_s"] > 0 and data["physics_only_steps_per_s"] > data["env_steps_per_s"] * 0.5


def test_parallel_evaluation_with_rendered_vision_does_not_hang():
    """Workers are spawned, not forked: a forked EGL context deadlocks."""
    result = evaluate(EvalConfig(episodes=2, workers=2, ball_obs="vision"), progress=False)
    assert result.complete and len(result.episodes) == 2
