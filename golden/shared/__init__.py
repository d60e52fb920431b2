"""Facts about the robot that the hardware, the models and the plant share, one definition each.

:mod:`.actions` (the nine turning directions), :mod:`.geometry` (leg lengths, joint names,
axes and sides) and :mod:`.servo` (joint angle to servo goal position).  Plain numbers and
float functions: no fixed-point format lives here, so the float models read these facts
without depending on the bit-true formats (those stay in :mod:`gaitcore.golden.fixedpoint`).
"""
