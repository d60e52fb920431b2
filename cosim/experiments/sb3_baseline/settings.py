"""The settings of a deep-RL baseline run and the environment they make.

The environment is the documented protocol's task (docs/results.md): the default robot, the
paper's one-cell target (51 <= y < 68 cm), the robot placed on the start cell, at most 60 s
a walk (68 strides of 0.88 s), a fall counted as danger (-1), as the learner counts it.
"""

from __future__ import annotations

import math

import gymnasium as gym

from gaitcore.cosim.experiments.straight_walk.settings import field_of, robot_instance
from gaitcore.sim import ENV_ID  # importing gaitcore.sim registers the id
from gaitcore.sim.humanoid.env import REWARDS
from gaitcore.sim.humanoid.walker import WALK_GAIT

__all__ = ["ALGOS", "PROTOCOL_BAND_CM", "check_strides", "make_settings", "make_env",
           "max_strides_of"]

#: ``--algo`` choices: the Stable-Baselines3 algorithms for a discrete action space.
ALGOS = ("ppo", "dqn")
#: The documented protocol's target band (the paper's one cell), cm.
PROTOCOL_BAND_CM = [51.0, 68.0]


def check_strides(strides: int) -> int:
    """A training budget (``--strides``), checked."""
    if isinstance(strides, bool) or not isinstance(strides, int) \
            or not 1 <= strides <= 10_000_000:
        raise ValueError(f"--strides must be an integer in [1, 10000000], got {strides!r}")
    return strides


def make_settings(*, algo: str, seed: int, reward: str, eval_every: int, eval_episodes: int,
                  robot: str = "default", max_seconds: float = 60.0,
                  tabular: str = "docs/results/default/episodes.csv") -> dict:
    """A run's settings, checked; each error names its option and valid range.  The budget
    is not one of them: a run resumed with a larger one goes on, with a smaller one it
    reports where it stands."""
    if algo not in ALGOS:
        raise ValueError(f"--algo must be one of {', '.join(ALGOS)}, got {algo!r}")
    if reward not in REWARDS:
        raise ValueError(f"--reward must be one of {', '.join(REWARDS)}, got {reward!r}")
    for name, value, lo, hi in (("--eval-every", eval_every, 1, 10_000_000),
                                ("--eval-episodes", eval_episodes, 1, 1000),
                                ("--seed", seed, 0, 2**31 - 1)):
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {value!r}")
    if not (isinstance(max_seconds, (int, float)) and 1 <= max_seconds <= 600):
        raise ValueError(f"--max-seconds must be in [1, 600], got {max_seconds!r}")
    robot_instance(robot)
    return {"algo": algo, "seed": seed, "reward": reward,
            "eval_every": eval_every, "eval_episodes": eval_episodes, "robot": robot,
            "max_seconds": float(max_seconds), "target_band_cm": list(PROTOCOL_BAND_CM),
            "fall_reward": -1.0, "tabular": str(tabular)}


def max_strides_of(settings: dict) -> int:
    """The longest walk in strides: whole gait cycles within ``max_seconds``."""
    stride_s = 2 * WALK_GAIT.ticks_gait * WALK_GAIT.dt  # one step: a gait cycle, 0.88 s
    return max(1, math.floor(settings["max_seconds"] / stride_s + 1e-9))


def make_env(settings: dict, reward: str | None = None) -> gym.Env:
    """The run's environment (``reward`` overrides the settings': evaluation is on eq. 21)."""
    return gym.make(ENV_ID, instance=robot_instance(settings["robot"]),
                    field=field_of({"target_band_cm": settings["target_band_cm"]}),
                    reset_mode="place", max_strides=max_strides_of(settings),
                    fall_reward=settings["fall_reward"],
                    reward=settings["reward"] if reward is None else reward)
