"""MuJoCo robots, their servos and mechanism error, and paper 000's training platform.

Robot-generic parts sit here (:mod:`.servo`, :mod:`.mechanism`, :mod:`.offscreen`) and in
:mod:`.platform`; each robot has its own folder (:mod:`.humanoid`).  The Gymnasium
environment ``gaitcore/StraightWalk-v0``
(:class:`gaitcore.sim.humanoid.env.StraightWalkEnv`) is registered by ``import gaitcore``; :data:`ENV_ID` here is
:data:`gaitcore.ENV_ID`.
"""

from gaitcore import ENV_ID

__all__ = ["ENV_ID"]
