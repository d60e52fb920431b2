"""A deep-RL baseline beside the tabular learner: Stable-Baselines3 PPO or DQN on the
Gymnasium environment ``gaitcore/StraightWalk-v0`` (:mod:`gaitcore.sim.humanoid.env`).

``settings.py`` (the run's settings and the environment they make), ``evaluate.py`` (greedy
evaluation episodes and their figures), ``tabular.py`` (the tabular learner's strides to a
success rate, read from a ``gaitcore train`` run's ``episodes.csv``), ``train.py`` (the run
folder: training, periodic evaluation, checkpoints), ``report.py`` (plot and report.md).
Stable-Baselines3 and PyTorch are an optional extra: only this package imports them.
"""
