"""The Gymnasium environment of the NAO kicking the SPL ball in MuJoCo (``NaoKickEnv``).

Importing the package registers ``NaoKick-v1`` (``gym.make("NaoKick-v1", **kwargs)``; the constructor's
arguments are the env's documented knobs) and ``NaoKickResidual-v1`` (the WBOSC inside, actions its residual:
``nao_kick.training.residual_env``; a string entry point, so this package never imports the controllers).
``NaoKick-v0`` is gone: Gymnasium then answers ``gym.make("NaoKick-v0")`` with a ``DeprecatedEnv`` error naming v1.
"""

import os
import sys

# Headless rendering by default. MuJoCo picks its GL backend when it is first imported, so this only takes
# effect if nao_kick.env is imported first (or MUJOCO_GL is set in the environment).
MUJOCO_IMPORTED_BEFORE_GL_SETUP = "mujoco" in sys.modules and "MUJOCO_GL" not in os.environ
os.environ.setdefault("MUJOCO_GL", "egl")

from gymnasium.envs.registration import register  # noqa: E402

from nao_kick.env.kick_env import EPISODE_CAP_S  # noqa: E402
from nao_kick.robot.timing import TIMING_PRESETS  # noqa: E402

# The cap in steps at the fastest timing preset (100 Hz); the env itself truncates at its cap in time.
register(id="NaoKick-v1", entry_point="nao_kick.env.kick_env:NaoKickEnv",
         max_episode_steps=round(EPISODE_CAP_S / min(t.control_dt for t in TIMING_PRESETS.values())))
register(id="NaoKickResidual-v1", entry_point="nao_kick.training.residual_env:NaoKickResidualEnv",
         max_episode_steps=round(EPISODE_CAP_S / min(t.control_dt for t in TIMING_PRESETS.values())))
