"""Cores of paper 003's hexapod: :mod:`.leg_ik` (coxa-femur-tibia leg IK on the project's
CORDIC and square root), :mod:`.multiplier` (the tiled multiplier the cores use),
:mod:`.learners` (the six leg learners), :mod:`.navigation` (the navigation level),
:mod:`.gait` (the steered tripod gait) and :mod:`.controller` (the four joined: the
hexapod's controller top)."""
