"""nao-kick: dynamic, vision-guided kicks on the NAO humanoid — one namespace for the whole project.

``nao_kick.robot`` (the robot's model, joint order, action map, timing, state estimator, the controllers' spec;
numpy and Pinocchio only), ``nao_kick.controllers`` (base policies; the same), ``nao_kick.env`` (the MuJoCo
simulation and the Gymnasium env ``NaoKick-v1``), ``nao_kick.eval``, ``nao_kick.calibration``,
``nao_kick.bench``, ``nao_kick.training``, ``nao_kick.deploy``; data in ``nao_kick.models``. Importing this
package imports none of them.
"""

__version__ = "0.2.0"
