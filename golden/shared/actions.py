"""The action table of paper 000: nine turning directions phi (Table 5), and the check of
any other table (issue 19's wider action sets, ``gaitcore train --actions``)."""

from __future__ import annotations

__all__ = ["PHI_UNIT", "ACTION_PHI", "MAX_ACTIONS", "MAX_ACTION_PHI", "check_actions"]

#: Unit of the turning command phi: degrees of hip yaw (a gait cycle commanded with phi
#: turns the robot by about phi degrees).
PHI_UNIT = "deg"

#: Turning direction phi (in :data:`PHI_UNIT`) of each action index, in the order of paper
#: 000, Table 5: urgent, major, middle, minor right; straight; minor ... urgent left.
ACTION_PHI = (-7, -4, -2, -1, 0, +1, +2, +4, +7)

#: The most actions a table may have: the learner's table holds 16 words a state
#: (``Cat(a, s)``, a 4-bit action).
MAX_ACTIONS = 16
#: The largest |phi| of an action, degrees: the gait's own limit on phi (``GaitParams.phi_max``
#: may be set up to 30).
MAX_ACTION_PHI = 30


def check_actions(actions, name: str = "actions") -> tuple[int, ...]:
    """An action table: 2..16 whole degrees, strictly increasing, each in [-30, 30];
    returned as a tuple of ints, or a ``ValueError`` naming ``name``."""
    try:
        values = [float(v) for v in actions]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a list of whole degrees, got {actions!r}") from None
    if not 2 <= len(values) <= MAX_ACTIONS:
        raise ValueError(f"{name} must hold 2..{MAX_ACTIONS} values of phi, got "
                         f"{len(values)}")
    if any(v != int(v) for v in values):
        raise ValueError(f"{name} must be whole degrees, got {actions!r}")
    ints = tuple(int(v) for v in values)
    if any(abs(v) > MAX_ACTION_PHI for v in ints):
        raise ValueError(f"{name} must each be in [-{MAX_ACTION_PHI}, {MAX_ACTION_PHI}] "
                         f"degrees, got {list(ints)}")
    if any(b <= a for a, b in zip(ints, ints[1:])):
        raise ValueError(f"{name} must be strictly increasing, got {list(ints)}")
    return ints
