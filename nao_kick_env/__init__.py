"""nao-kick: a Gymnasium environment of the NAO humanoid kicking the SPL ball in MuJoCo.

Importing the package registers ``NaoKick-v0``.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering by default; must precede `import mujoco`

from gymnasium.envs.registration import register

__version__ = "0.1.0"

register(id="NaoKick-v0", entry_point="nao_kick_env.kick_env:NaoKickEnv", max_episode_steps=None)
