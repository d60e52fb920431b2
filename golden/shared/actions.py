"""The action table of paper 000: nine turning directions phi (Table 5)."""

from __future__ import annotations

__all__ = ["PHI_UNIT", "ACTION_PHI"]

#: Unit of the turning command phi: degrees of hip yaw (a gait cycle commanded with phi
#: turns the robot by about phi degrees).
PHI_UNIT = "deg"

#: Turning direction phi (in :data:`PHI_UNIT`) of each action index, in the order of paper
#: 000, Table 5: urgent, major, middle, minor right; straight; minor ... urgent left.
ACTION_PHI = (-7, -4, -2, -1, 0, +1, +2, +4, +7)
