"""Cores of paper 003's hexapod: :mod:`.leg_ik` (coxa-femur-tibia leg IK on the project's
CORDIC and square root), :mod:`.multiplier` (the unsigned tiled multiplier it uses)."""
