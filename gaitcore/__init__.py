"""gaitcore: a learning gait controller for a small humanoid robot, as fixed-point hardware.

Subpackages: :mod:`gaitcore.hdl` (Amaranth cores), :mod:`gaitcore.golden` (float and
bit-true models), :mod:`gaitcore.cosim` (verification harness, closed-loop bridge),
:mod:`gaitcore.sim` (MuJoCo robot, field, platform).

Importing this package registers every Gymnasium environment of gaitcore (:data:`ENV_IDS`),
as Gymnasium's plugin packages do, so ``import gymnasium as gym, gaitcore;
gym.register_envs(gaitcore); gym.make("gaitcore/StraightWalk-v0")`` works, and so does the
``"gaitcore:gaitcore/StraightWalk-v0"`` form (Gymnasium imports ``gaitcore`` first), which a
worker process that never imported gaitcore needs; likewise ``gaitcore/HexapodLegs-v0``,
paper 003's six hexapod legs as one agent.  Registration is by entry point string: MuJoCo
and the robot load only when an environment is made.
"""

import gymnasium

__version__ = "0.1.0"

ENV_ID = "gaitcore/StraightWalk-v0"
#: Paper 003's leg level, the six legs as one agent (the PettingZoo view of six agents is
#: :class:`gaitcore.sim.hexapod.env.HexapodLegsParallelEnv`).
HEXAPOD_LEGS_ENV_ID = "gaitcore/HexapodLegs-v0"
ENV_IDS = (ENV_ID, HEXAPOD_LEGS_ENV_ID)

_ENTRY_POINTS = {ENV_ID: "gaitcore.sim.humanoid.env:StraightWalkEnv",
                 HEXAPOD_LEGS_ENV_ID: "gaitcore.sim.hexapod.env:HexapodLegsEnv"}
for _id, _entry in _ENTRY_POINTS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry)
del _id, _entry
