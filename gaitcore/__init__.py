"""gaitcore: a learning gait controller for a small humanoid robot, as fixed-point hardware.

Subpackages: :mod:`gaitcore.hdl` (Amaranth cores), :mod:`gaitcore.golden` (float and
bit-true models), :mod:`gaitcore.cosim` (verification harness, closed-loop bridge),
:mod:`gaitcore.sim` (MuJoCo robot, field, platform).

Importing this package registers every Gymnasium environment of gaitcore (:data:`ENV_IDS`),
as Gymnasium's plugin packages do, so ``import gymnasium as gym, gaitcore;
gym.register_envs(gaitcore); gym.make("gaitcore/StraightWalk-v0")`` works, and so does the
``"gaitcore:gaitcore/StraightWalk-v0"`` form (Gymnasium imports ``gaitcore`` first), which a
worker process that never imported gaitcore needs.  Registration is by entry point string:
MuJoCo and the robot load only when an environment is made.
"""

import gymnasium

__version__ = "0.1.0"

ENV_ID = "gaitcore/StraightWalk-v0"
ENV_IDS = (ENV_ID,)

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="gaitcore.sim.humanoid.env:StraightWalkEnv")
