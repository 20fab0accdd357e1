"""``nao-kick train``: a smoke run that starts from the base and keeps it while the critic warms up, writes its
run folder, resumes from a checkpoint; config errors; the zoo runs the same config (slow)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("rl_zoo3")  # the zoo's callback parser (nao-kick train reads the zoo's format)

from nao_kick.training.train import config_path, load_config, train


def test_a_smoke_run_keeps_the_base_while_the_critic_warms_up_and_resumes(tmp_path):
    hyper = load_config("ppo")[2]
    rollout = hyper["n_steps"] * hyper["n_envs"]  # SB3 learns in whole rollouts: a run stops at the first rollout
    assert 4096 % rollout == 0  # end at or past its target, so this smoke run is whole rollouts inside the warm-up
    run = train("ppo", seed=3, timesteps=4096, out=tmp_path, eval_freq=2048, eval_episodes=1, checkpoint_freq=2048,
                progress=False, command="test")
    record = json.loads((run / "run.json").read_text())
    assert record["timesteps"] == 4096 and record["seed"] == 3 and record["provenance"]["commit"]
    assert record["machine"]["cpus"] >= 1 and record["segments"][0]["env_steps_per_s"] > 0
    assert record["vec_env"] == "subproc" and record["num_threads"] == 1  # the config's 2 envs, one torch thread
    assert "NaoKickResidual-v1" in (run / "config.yml").read_text()
    evaluations = np.load(run / "eval" / "evaluations.npz")
    assert evaluations["timesteps"].tolist() == [2048, 4096] and "successes" in evaluations
    assert any((run / "tb").rglob("events.out.tfevents.*"))

    from nao_kick.training.policy_dir import load_policy

    policy = load_policy(str(run / "policy"))
    # rollouts inside the 5-rollout warm-up: the actor never moved, the residual is still exactly zero
    net = policy.model.policy.action_net
    assert not net.weight.detach().abs().max() and not net.bias.detach().abs().max()
    z = np.random.default_rng(0).normal(size=policy.card["observation_size"]).astype(np.float32)
    assert not np.any(policy(z))

    (run / "checkpoints" / "model_4096_steps.zip").unlink()  # as if stopped after the first checkpoint
    train(resume=run, progress=False, eval_freq=2048, eval_episodes=1, checkpoint_freq=2048)
    record = json.loads((run / "run.json").read_text())
    assert [(s["from_steps"], s["to_steps"]) for s in record["segments"]] == [(0, 4096), (2048, 2048 + rollout)]
    assert record["base"] == policy.card["base"]  # the base recorded at the start is the card's
    record["base"]["config"]["posture_gains"] = [1.0, 1.0]  # as if started with code of other defaults
    (run / "run.json").write_text(json.dumps(record))
    with pytest.raises(ValueError, match=r"another base WBOSC.*config.posture_gains: \[1.0, 1.0\] → \[60.0, 12.0\]"):
        train(resume=run, progress=False, eval_freq=2048, eval_episodes=1, checkpoint_freq=2048)


def test_an_interrupted_run_keeps_what_it_learnt_and_resumes_from_there(tmp_path):
    text = config_path("ppo").read_text()
    assert "  callback:\n" in text
    config = tmp_path / "ppo_interrupted.yml"
    config.write_text(text.replace("  callback:\n", "  callback:\n    - training_interrupt.InterruptAt:\n"
                                                    "        steps: 1500\n", 1))
    run = train(config, seed=4, timesteps=4096, out=tmp_path, eval_freq=10**6, eval_episodes=1,
                checkpoint_freq=10**6, progress=False)
    segment = json.loads((run / "run.json").read_text())["segments"][-1]
    assert segment["interrupted"] and 1500 <= segment["to_steps"] < 4096
    steps = segment["to_steps"]
    assert (run / "checkpoints" / f"model_{steps}_steps.zip").exists()
    assert (run / "checkpoints" / f"model_vecnormalize_{steps}_steps.pkl").exists() and (run / "policy").exists()
    saved = (run / "config.yml").read_text()
    assert "training_interrupt.InterruptAt" in saved
    (run / "config.yml").write_text("\n".join(line for line in saved.splitlines()
                                              if "InterruptAt" not in line and "steps: 1500" not in line) + "\n")
    train(resume=run, timesteps=steps + 512, progress=False, eval_freq=10**6, eval_episodes=1, checkpoint_freq=10**6)
    segments = json.loads((run / "run.json").read_text())["segments"]
    assert segments[-1]["from_steps"] == steps and segments[-1]["to_steps"] > steps
    assert not segments[-1]["interrupted"]


def test_configs_are_found_by_name_and_bad_ones_refused(tmp_path):
    assert load_config("ppo")[:2] == ("ppo", "NaoKickResidual-v1")
    assert load_config("sac")[:2] == ("sac", "NaoKickResidual-v1")
    assert load_config("ppo_scratch")[:2] == ("ppo", "NaoKick-v1")
    with pytest.raises(ValueError, match="shipped"):
        config_path("nope")
    bad = tmp_path / "ppo.yml"
    bad.write_text("A-v1: {frame_stack: 3}\n")
    with pytest.raises(ValueError, match="frame_stack"):
        load_config(bad)
    (tmp_path / "dqn.yml").write_text("A-v1: {}\n")
    with pytest.raises(ValueError, match="names the algorithm"):
        load_config(tmp_path / "dqn.yml")
    two = tmp_path / "sac.yml"
    two.write_text("A-v1: {}\nB-v1: {}\n")
    with pytest.raises(ValueError, match="--env"):
        load_config(two)
    with pytest.raises(ValueError, match="not a training run"):
        train(resume=tmp_path, progress=False)
    with pytest.raises(ValueError, match="vec_env"):
        train("ppo", out=tmp_path, vec_env="ray", progress=False)
    with pytest.raises(ValueError, match="num_threads"):
        train("ppo", out=tmp_path, num_threads=0, progress=False)


@pytest.mark.slow
def test_the_zoo_trains_the_same_config_unchanged(tmp_path):
    """``python -m rl_zoo3.train … --conf-file nao_kick/training/hyperparams/ppo.yml`` (the README's command)."""
    out = subprocess.run(
        [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "NaoKickResidual-v1", "--gym-packages",
         "nao_kick.env", "--conf-file", str(config_path("ppo")), "-n", "2048", "--eval-freq", "-1", "-f",
         str(tmp_path)], capture_output=True, text=True, timeout=600, env={**os.environ, "MUJOCO_GL": "egl"})
    assert out.returncode == 0, out.stderr[-2000:]
    assert "actor_frozen" in out.stdout and any(tmp_path.rglob("NaoKickResidual-v1.zip"))


def test_the_actor_is_frozen_during_the_warm_up_and_learns_after_it():
    """``ResidualStart(warmup_rollouts=1)`` on a small PPO (Pendulum): zero after the first update, moved after the
    second."""
    import gymnasium as gym
    from stable_baselines3 import PPO

    from nao_kick.training.callbacks import ResidualStart

    model = PPO("MlpPolicy", gym.make("Pendulum-v1"), n_steps=64, batch_size=32, n_epochs=2, seed=0, device="cpu")
    model.learn(64, callback=ResidualStart(warmup_rollouts=1))
    net = model.policy.action_net
    assert not net.weight.abs().max().item() and model.policy.log_std.detach().max().item() == -2.0
    model.learn(64, callback=ResidualStart(warmup_rollouts=1), reset_num_timesteps=False)
    assert net.weight.abs().max().item() > 0  # the second update trained the actor
