"""Paper 000's automatic training platform, for any robot with a ``torso`` and a ``head_marker``.

:mod:`.field` (field, states, regions, infrared sensors), :mod:`.scene` (the scene MJCF
around a robot: floor markings, gantry, camera, rope), :mod:`.tracking` (marker detection),
:mod:`.gantry` (the platform controller: start, operation, end, return) and :mod:`.world`
(a robot in that scene under the platform, shared by an environment and the closed loop).
"""
