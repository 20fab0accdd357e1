"""nao-kick: a Gymnasium environment of the NAO humanoid kicking the SPL ball in MuJoCo.

Importing the package registers ``NaoKick-v0``.
"""

import os
import sys

# Headless rendering by default. MuJoCo picks its GL backend when it is first imported, so this only takes
# effect if nao_kick_env is imported first (or MUJOCO_GL is set in the environment).
MUJOCO_IMPORTED_BEFORE_GL_SETUP = "mujoco" in sys.modules and "MUJOCO_GL" not in os.environ
os.environ.setdefault("MUJOCO_GL", "egl")

from gymnasium.envs.registration import register  # noqa: E402

__version__ = "0.1.0"

register(id="NaoKick-v0", entry_point="nao_kick_env.kick_env:NaoKickEnv", max_episode_steps=None)
