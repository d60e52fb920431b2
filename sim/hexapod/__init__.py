"""Paper 003's hexapod: its joints, MJCF, instances, open-loop tripod walk and leg level.

:mod:`.joints` (its 18 servo joints and servo type), :mod:`.robot` (the procedural MJCF and
named accessors), :mod:`.instances` (mechanism error over its joints, shipped configs in
``robots/``), :mod:`.walker` (the open-loop tripod walk on the float gait and IK of
:mod:`gaitcore.golden.hexapod`), :mod:`.figures` (the gait and walk figures), :mod:`.legs`
(the leg level: six leg decisions an iteration, falls, resets, Algorithms 1-2's loop),
:mod:`.env` (its PettingZoo and Gymnasium environments), :mod:`.steered` (the leg level
with the navigation level's strokes, on MuJoCo and on a kinematic body).
Our reading of the paper: docs/hexapod.md.
"""
