"""MuJoCo robots, their servos and mechanism error, and paper 000's training platform.

Robot-generic parts sit here (:mod:`.servo`, :mod:`.mechanism`) and in :mod:`.platform`;
each robot has its own folder (:mod:`.humanoid`).  Importing this package registers the
Gymnasium environment ``gaitcore/StraightWalk-v0``
(:class:`gaitcore.sim.humanoid.env.StraightWalkEnv`); MuJoCo and the robot load only when it
is made.
"""

import os

# Every picture this package makes is rendered offscreen; without a display MuJoCo's default
# (GLFW) fails, so unless the user chose a backend, take OSMesa.  It must be set before
# mujoco is first imported.
os.environ.setdefault("MUJOCO_GL", "osmesa")

import gymnasium  # noqa: E402

ENV_ID = "gaitcore/StraightWalk-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="gaitcore.sim.humanoid.env:StraightWalkEnv")
