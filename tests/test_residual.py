"""The residual on the WBOSC: the untrained residual is the base bit for bit, corrections act in joint space, the
residual env's observation and reward, and policy folders (save, load, run as an entry, refuse a mismatch)."""

from __future__ import annotations

import dataclasses
import itertools
import json
import shutil

import gymnasium as gym
import numpy as np
import pytest

import nao_kick.env  # noqa: F401  (registers the envs)
from nao_kick.controllers import make_controller
from nao_kick.controllers.residual import ResidualConfig, ResidualKick, frame_size
from nao_kick.controllers.wbosc_kick import KICK_PHASES, PLAN_FEATURES, base_fingerprint
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.eval import leaderboard
from nao_kick.eval.entries import entry_factory, policy_entry
from nao_kick.eval.protocols import Condition, Protocol
from nao_kick.eval.runner import play
from nao_kick.robot.action import LOWER, UPPER, action_to_targets

sb3 = pytest.importorskip("stable_baselines3")
CONDITIONS = {"ball_obs": "oracle", "randomize": False, "noise": "none"}


@pytest.fixture(scope="module")
def untrained(tmp_path_factory):
    """A policy folder holding an untrained, zero-initialised PPO residual (with VecNormalize statistics)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from nao_kick.training.policy_dir import save_policy
    from nao_kick.training.residual_init import zero_residual

    residual = ResidualConfig(history=2)
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("NaoKickResidual-v1", residual=residual, **CONDITIONS)]))
    model = zero_residual(sb3.PPO("MlpPolicy", venv, n_steps=64, batch_size=32, seed=0, device="cpu"))
    venv.reset()
    for _ in range(20):  # statistics that are not the identity
        venv.step(np.zeros((1, 25), np.float32))
    out = save_policy(tmp_path_factory.mktemp("policy") / "untrained", model, "untrained", residual, "v5", venv)
    venv.close()
    return out


def test_an_untrained_residual_policy_commands_the_wbosc_bit_for_bit(untrained):
    env = NaoKickEnv(**CONDITIONS)
    base = play(env, make_controller("wbosc-cmm", env.robot_spec), seed=4)
    controller = entry_factory(policy_entry(untrained))(env.robot_spec)
    actions, base_actions = [], []
    original = controller.command
    controller.command = lambda a: actions.append(original(a)) or actions[-1]
    with_residual = play(env, controller, seed=4)
    assert with_residual == base and base["ball_touched"]  # the same episode, through the kick
    ref = make_controller("wbosc-cmm", env.robot_spec)
    obs, _ = env.reset(seed=4)
    ref.reset(obs)
    for a in actions[:50]:
        base_actions.append(ref.act(obs))
        obs = env.step(a)[0]
    assert all(np.array_equal(a, b) for a, b in zip(actions, base_actions, strict=False))


def test_a_correction_moves_only_its_joint_by_its_scale_in_radians_within_the_limits():
    env = NaoKickEnv(**CONDITIONS)
    kick = ResidualKick(env.robot_spec, ResidualConfig(scale_rad=0.05, history=1))
    obs, _ = env.reset(seed=0)
    kick.reset(obs)
    kick.observe(obs)
    base = kick.command(np.zeros(25))
    residual = np.zeros(25)
    residual[3] = 1.0
    residual[7] = -0.4
    moved = kick.command(residual)
    q_base, q = action_to_targets(base.astype(float)), action_to_targets(moved.astype(float))
    untouched = np.ones(25, bool)
    untouched[[3, 7]] = False
    assert np.array_equal(moved[untouched], base[untouched])
    assert q[3] - q_base[3] == pytest.approx(min(0.05, UPPER[3] - q_base[3]), abs=1e-6)
    assert q[7] - q_base[7] == pytest.approx(max(-0.02, LOWER[7] - q_base[7]), abs=1e-6)
    far = kick.command(np.full(25, 50.0))  # clipped to ±1, then to the joint limits
    assert np.all(action_to_targets(far.astype(float)) <= UPPER + 1e-9)
    with pytest.raises(ValueError, match="25 joint entries"):
        kick.command(np.zeros(24))


def test_the_history_moves_one_frame_a_cycle_and_starts_again_at_a_reset():
    env = NaoKickEnv(**CONDITIONS)
    kick = ResidualKick(env.robot_spec, ResidualConfig(history=3))
    frame = frame_size(env.robot_spec)
    obs, _ = env.reset(seed=0)
    kick.reset(obs)
    with pytest.raises(RuntimeError, match="observe"):
        kick.residual_observation()
    frames = [kick.observe(obs).reshape(3, frame)]
    for _ in range(3):
        obs = env.step(kick.command(np.zeros(25)))[0]
        frames.append(kick.observe(obs).reshape(3, frame))
    for before, after in itertools.pairwise(frames):
        assert np.array_equal(after[:-1], before[1:]) and not np.array_equal(after[-1], before[-1])
    obs, _ = env.reset(seed=1)
    kick.reset(obs)
    with pytest.raises(RuntimeError, match="observe"):  # not the last episode's frames
        kick.residual_observation()
    fresh = kick.observe(obs).reshape(3, frame)
    assert np.array_equal(fresh[0], fresh[2]) and np.array_equal(fresh[1], fresh[2])
    assert not np.array_equal(fresh[2], frames[-1][2])


def test_the_residual_env_observes_the_wbosc_and_charges_the_residual():
    env = gym.make("NaoKickResidual-v1", residual=ResidualConfig(history=3), residual_penalty=0.5, **CONDITIONS)
    inner = env.unwrapped.env
    frame = frame_size(inner.robot_spec)
    assert env.observation_space.shape == (3 * frame,) and env.action_space.shape == (25,)
    z, _ = env.reset(seed=1)
    assert np.array_equal(z[:frame], z[2 * frame:])  # the history starts filled with the first frame
    a = np.full(25, 0.2, np.float32)
    z, reward, _, _, info = env.step(a)
    assert info["reward_residual"] == pytest.approx(-0.5 * 0.04)
    terms = sum(v for k, v in info.items() if k.startswith("reward_") and k != "reward_residual")
    assert reward == pytest.approx(terms + info["reward_residual"])
    plan = z[-len(PLAN_FEATURES):]
    assert plan[:len(KICK_PHASES)].sum() == 1.0 and plan[KICK_PHASES.index("shift")] == 1.0  # the kick begins
    assert plan[PLAN_FEATURES.index("kick_foot")] in (-1.0, 1.0)
    q_base = z[-len(PLAN_FEATURES) - 25:-len(PLAN_FEATURES)]
    assert np.all((q_base >= LOWER - 1e-6) & (q_base <= UPPER + 1e-6))


def test_a_policy_folder_is_checked_and_run_as_a_leaderboard_entry(untrained, tmp_path):
    from nao_kick.training.policy_dir import POLICY_FILE, read_card

    with pytest.raises(ValueError, match="not a policy folder"):
        entry_factory(policy_entry(tmp_path))
    card = read_card(untrained)
    other = tmp_path / "other"
    other.mkdir()
    for name in ("model.zip", "normalization.npz"):
        (other / name).write_bytes((untrained / name).read_bytes())
    (other / POLICY_FILE).write_text(json.dumps({**card, "format_version": 99}))
    with pytest.raises(ValueError, match="version 99"):
        entry_factory(policy_entry(other))
    (other / POLICY_FILE).write_text(json.dumps({key: value for key, value in card.items() if key != "base"}))
    with pytest.raises(ValueError, match="no base WBOSC fingerprint"):
        entry_factory(policy_entry(other))
    v6_base = base_fingerprint(ResidualConfig(history=2).wbosc_config(), "v6")  # a card as saved at v6
    (other / POLICY_FILE).write_text(json.dumps({**card, "timing": "v6", "base": v6_base}))
    with pytest.raises(ValueError, match="trained at timing 'v6'"):  # the cause, not the base it implies
        entry_factory(policy_entry(other))(NaoKickEnv(**CONDITIONS).robot_spec)
    changed = shutil.copytree(other, tmp_path / "changed")  # another folder: load_policy caches per folder
    base = json.loads(json.dumps(card["base"]))
    base["config"]["damping_compensation"] = 0.5  # trained on a base whose defaults have changed since
    (changed / POLICY_FILE).write_text(json.dumps({**card, "base": base}))
    with pytest.raises(ValueError, match=r"another base WBOSC.*config.damping_compensation: 0.5 → 0.7"):
        entry_factory(policy_entry(changed))(NaoKickEnv(**CONDITIONS).robot_spec)

    untrained = shutil.copytree(untrained, tmp_path / "copy")  # the fixture's folder stays as it is
    proto = Protocol("one", 1, (Condition("oracle, nominal robot", ball_obs="oracle", noise="none", randomize=0.0),),
                     episodes=1, seed=4)
    entry = policy_entry(untrained)
    rows = leaderboard.run(proto, [entry, "wbosc-cmm"], tmp_path / "run", progress=False)
    by_entry = {r["entry"]: r for r in rows}
    strip = ("key", "entry")
    assert ({k: v for k, v in by_entry[entry].items() if k not in strip}
            == {k: v for k, v in by_entry["wbosc-cmm"].items() if k not in strip})
    header = json.loads((tmp_path / "run" / leaderboard.HEADER_FILE).read_text())
    assert set(header["policies"]) == {entry}
    card_path = untrained / POLICY_FILE
    card_path.write_text(card_path.read_text().replace('"untrained"', '"renamed"'))
    with pytest.raises(ValueError, match="policy folder of"):
        leaderboard.run(dataclasses.replace(proto), [entry], tmp_path / "run", progress=False)


def test_wbosc_residual_runs_the_released_policy_of_the_timing_and_says_when_none_is(untrained, tmp_path,
                                                                                     monkeypatch, capsys):
    from nao_kick import cli
    from nao_kick.eval.entries import RESIDUAL_ENTRY, resolve_entry
    from nao_kick.training import policy_dir

    monkeypatch.setattr(policy_dir, "POLICIES_DIR", tmp_path)
    with pytest.raises(ValueError, match="timing 'v5' is not released"):
        resolve_entry(RESIDUAL_ENTRY, "v5")
    with pytest.raises(ValueError, match="no released policy for timing 'v7'"):
        resolve_entry(RESIDUAL_ENTRY, "v7")
    assert cli.main(["leaderboard", "--protocol", "v6", "--entries", f"wbosc-cmm,{RESIDUAL_ENTRY}",
                     "--out", str(tmp_path / "lb"), "--quiet"]) == 2  # resolved at the protocol's timing, first
    assert "timing 'v6' is not released" in capsys.readouterr().err and not (tmp_path / "lb").exists()
    shutil.copytree(untrained, tmp_path / policy_dir.RELEASED_POLICIES["v5"])
    assert resolve_entry(RESIDUAL_ENTRY, "v5") == policy_entry(tmp_path / policy_dir.RELEASED_POLICIES["v5"])
    assert resolve_entry("wbosc-cmm", "v5") == "wbosc-cmm"
    env = NaoKickEnv(**CONDITIONS)
    assert play(env, entry_factory(RESIDUAL_ENTRY)(env.robot_spec), seed=4) == \
        play(env, make_controller("wbosc-cmm", env.robot_spec), seed=4)  # the untrained residual: the base
    assert cli.main(["eval", "--controller", RESIDUAL_ENTRY, "--episodes", "1", "--seed", "4", "--noise", "none",
                     "--ball-obs", "oracle", "--no-randomize", "--quiet"]) == 0
    assert f"controller=policy:{tmp_path}" in capsys.readouterr().out
    assert cli.main(["eval", "--controller", RESIDUAL_ENTRY, "--policy", str(untrained), "--episodes", "1", "--seed",
                     "4", "--noise", "none", "--ball-obs", "oracle", "--no-randomize", "--quiet"]) == 0
    assert f"controller=policy:{untrained}" in capsys.readouterr().out
    assert cli.main(["eval", "--controller", "wbosc-cp", "--policy", str(untrained)]) == 2
    assert "not with --controller wbosc-cp" in capsys.readouterr().err
