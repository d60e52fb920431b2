"""The kid-size humanoid of paper 000: its model, instances, driver, walk gait and tasks.

:mod:`.joints` (its 23 servo joints), :mod:`.robot` (MJCF and named accessors),
:mod:`.instances` (mechanism error over its joints, shipped configs in ``robots/``),
:mod:`.walker` (the plant-side driver and open-loop walks, ``walk_gait.toml``),
:mod:`.drift` (untrained walks from the start cell) and :mod:`.env` (paper 000's task on the
training platform, ``gaitcore/StraightWalk-v0``); ``policies/`` holds its learned Q-table.
"""
