"""The installed layout: one namespace no working directory can shadow, and a robot side that imports without
the simulator or the learning stack."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

SIMULATION_AND_LEARNING = ("mujoco", "gymnasium", "cv2", "torch", "stable_baselines3")


def _python(code: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300)


def test_the_controllers_import_without_the_simulator_or_the_learning_stack(tmp_path):
    result = _python(f"""
        import sys
        import nao_kick.controllers, nao_kick.controllers.wbosc_kick, nao_kick.controllers.keyframe
        import nao_kick.controllers.stand, nao_kick.controllers.compiled, nao_kick.robot.spec
        from nao_kick.controllers import controller_names
        assert {{"stand", "keyframe", "wbosc-cmm", "wbosc-cp"}} <= set(controller_names())
        print(sorted(m for m in {SIMULATION_AND_LEARNING!r} if m in sys.modules))
        """, tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]", result.stdout


def test_a_working_directory_with_models_and_controllers_does_not_shadow_the_package(tmp_path):
    (tmp_path / "models" / "nao").mkdir(parents=True)  # an empty models/ folder (a user's own project)
    (tmp_path / "controllers.py").write_text("raise ImportError('the user\\'s controllers.py was imported')\n")
    (tmp_path / "eval.py").write_text("raise ImportError('the user\\'s eval.py was imported')\n")
    result = _python("""
        import gymnasium as gym
        import nao_kick.env
        from nao_kick.controllers import make_controller
        from nao_kick.eval.runner import EvalConfig
        env = gym.make("NaoKick-v1", ball_obs="oracle", randomize=False)
        obs, info = env.reset(seed=0)
        controller = make_controller("wbosc-cmm", env.unwrapped.robot_spec)
        controller.reset(obs)
        env.step(controller.act(obs))
        print("ok")
        """, tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().endswith("ok")


def test_controllers_are_built_from_a_spec_not_an_env():
    from nao_kick.controllers import make_controller
    from nao_kick.env.kick_env import NaoKickEnv

    env = NaoKickEnv(ball_obs="oracle", randomize=False)
    with pytest.raises(TypeError, match="RobotSpec"):
        make_controller("stand", env)
