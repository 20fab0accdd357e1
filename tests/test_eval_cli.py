"""The evaluation runner and the ``nao-kick`` command line, end to end."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from nao_kick.cli import main
from nao_kick.controllers import make_controller
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.eval.metrics import AGGREGATE_KEYS
from nao_kick.eval.runner import EvalConfig, evaluate


def test_cli_eval_writes_rows_and_aggregate(tmp_path, capsys):
    out = tmp_path / "out.json"
    assert main(["eval", "--controller", "stand", "--episodes", "3", "--ball-obs", "oracle", "--json", str(out),
                 "--quiet"]) == 0
    data = json.loads(out.read_text())
    assert set(data["aggregate"]) == set(AGGREGATE_KEYS)
    assert data["aggregate"]["episodes"] == 3 and len(data["episodes"]) == 3
    assert [r["seed"] for r in data["episodes"]] == [0, 1, 2]
    assert data["aggregate"]["fall_rate"] == 0.0 and data["aggregate"]["success_rate"] == 0.0  # stand never kicks
    low, high = data["aggregate"]["success_rate_ci95"]
    assert low == pytest.approx(0.0, abs=1e-12) and 0.5 < high < 0.6  # Wilson 95 % for 0 of 3
    assert data["aggregate"]["direction_error_deg_median"] is None  # NaN (no ball moved) is written as null
    # the record says what ran: v1's default conditions, the env's whole configuration, the code and data
    assert data["config"]["noise"] == "nominal" and data["config"]["randomize"] is True
    assert data["env"]["id"] == "NaoKick-v1" and data["env"]["randomize"]["link_mass_scale"] == [0.9, 1.1]
    assert data["env"]["ball_obs"] == "oracle" and data["env"]["max_episode_s"] == 8.0
    prov = data["provenance"]
    assert prov["versions"]["mujoco"] and prov["versions"]["nao-kick"]
    assert len(prov["data_sha256"]["robot_model_urdf"]) == 64
    assert "wbosc/kick_calibration_cmm.json" in prov["data_sha256"]
    assert "commit" in prov and "dirty" in prov
    out_text = capsys.readouterr().out
    assert "success_rate_ci95" in out_text and "randomize=True" in out_text
    assert main(["report", str(out)]) == 0 and "| stand | nominal noise, oracle" in capsys.readouterr().out
    bench = tmp_path / "bench.json"
    bench.write_text(json.dumps({"benchmark": "env", "ratio": 0.5}))
    assert main(["report", str(out), str(bench)]) == 2  # not an evaluation record: one clear line
    assert "not an evaluation record" in capsys.readouterr().err


def test_parallel_and_serial_runs_agree():
    config = EvalConfig(controller="wbosc-cmm", episodes=2, seed=4, ball_obs="vision_model")
    serial = evaluate(config, progress=False)
    parallel = evaluate(replace(config, workers=2), progress=False)
    assert serial.episodes == parallel.episodes


def test_cli_rejects_bad_arguments(capsys):
    assert main(["eval", "--controller", "nope", "--episodes", "1", "--quiet"]) == 2
    assert "unknown entry 'nope'" in capsys.readouterr().err
    assert main(["eval", "--noise", "loud", "--episodes", "1", "--quiet"]) == 2
    assert "noise must be one of" in capsys.readouterr().err
    with pytest.raises(ValueError, match="episodes"):
        EvalConfig(episodes=0)


def test_stand_controller_holds_home_with_stiffness_and_returns_a_fresh_action():
    env = NaoKickEnv(ball_obs="oracle", randomize=False, control_stiffness=True)
    controller = make_controller("stand", env.robot_spec)
    action = controller.act(None)
    assert action.shape == (50,) and (action[:25] == 0).all() and (action[25:] == 1).all()
    action[:] = 0.5  # a caller adding a residual in place
    assert (controller.act(None)[:25] == 0).all()


def test_cli_bench_env_writes_both_figures(tmp_path):
    out = tmp_path / "b.json"
    assert main(["bench", "env", "--steps", "50", "--repeats", "1", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["env_steps_per_s"] > 0 and data["physics_only_steps_per_s"] > data["env_steps_per_s"] * 0.5


def test_parallel_evaluation_with_rendered_vision_does_not_hang():
    """Workers are spawned, not forked: a forked EGL context deadlocks."""
    result = evaluate(EvalConfig(episodes=2, workers=2, ball_obs="vision", randomize=True), progress=False)
    assert result.complete and len(result.episodes) == 2
