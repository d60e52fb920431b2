"""Paper 003's leg level learning to walk on the MuJoCo hexapod (issue 16): ``learn.py``
(training runs over seeds, greedy evaluations, baselines; ``gaitcore hexapod learn``).
The learner is :mod:`gaitcore.golden.hexapod.learning`, the robot and its iterations
:mod:`gaitcore.sim.hexapod.legs`.
"""
