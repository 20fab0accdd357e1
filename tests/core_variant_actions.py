"""Run by tests/test_wbosc_core.py in a subprocess: the wbosc-cmm commands on recorded observations (an .npy
file), with the compiled core loaded from a given extension file (or the installed one); writes them as .npy.

usage: python core_variant_actions.py OBSERVATIONS.npy OUT.npy [CORE.so]
"""

import importlib.util
import sys

import numpy as np

if len(sys.argv) > 3:  # this build of the core instead of the installed one
    spec = importlib.util.spec_from_file_location("nao_kick.controllers._wbosc_core", sys.argv[3])
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    sys.modules["nao_kick.controllers._wbosc_core"] = module

from nao_kick.controllers import compiled, make_controller
from nao_kick.env.kick_env import NaoKickEnv

assert compiled.available(), compiled.IMPORT_ERROR
observations = np.load(sys.argv[1])
env = NaoKickEnv(timing="v6", noise="none", ball_obs="oracle", randomize=False)
controller = make_controller("wbosc-cmm", env.robot_spec)
assert controller.backend == "compiled"
controller.reset(observations[0])
np.save(sys.argv[2], np.array([controller.act(obs) for obs in observations]))
