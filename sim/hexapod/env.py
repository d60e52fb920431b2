"""Environments of paper 003's leg level: six leg agents (PettingZoo) or one joint agent
(Gymnasium), on :class:`~gaitcore.sim.hexapod.legs.LegPlant`.

:class:`HexapodLegsParallelEnv` is a PettingZoo ``ParallelEnv`` with the agents ``leg1`` ..
``leg6`` (Fig. 1 numbering):

* **observation** ``Discrete(64)`` per agent, the same for all: the legs' air/ground
  configuration during the last iteration (bit ``j - 1`` set where leg ``j`` was on the
  ground; 63 after a reset), :mod:`gaitcore.golden.hexapod.learning`'s state;
* **action** ``Discrete(2)``: 0 protraction (swing), 1 retraction (stance), Table 5's codes;
* **one step = one iteration** (the transfer time, 0.25 s; :mod:`.legs`);
* **reward** per agent, Table 10 (:func:`~gaitcore.golden.hexapod.learning.leg_reward`);
* every agent **terminates** on a fall (the observation is then the configuration that
  fell), and all are **truncated** after ``max_iterations``.

:class:`HexapodLegsEnv` (``gaitcore/HexapodLegs-v0``, registered by ``import gaitcore``) is
the single-agent view: observation ``Discrete(64)``, action ``MultiDiscrete([2] * 6)`` (legs
1-6), reward the sum of the six legs' rewards (each leg's in ``info["leg_rewards"]``),
terminated on a fall, truncated after ``max_iterations``.

The plant is deterministic: the seed of ``reset`` seeds only the spaces' sampling.
"""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from gaitcore.golden.hexapod.gait import DEFAULT_GAIT, TripodGait
from gaitcore.golden.hexapod.geometry import LEGS
from gaitcore.golden.hexapod.learning import N_ACTIONS, N_STATES, RETRACTION, configuration
from gaitcore.sim.hexapod.legs import LegEpisodeConfig, LegPlant

__all__ = ["AGENTS", "HexapodLegsParallelEnv", "HexapodLegsEnv"]

#: Agent names, legs 1-6.
AGENTS = tuple(f"leg{leg}" for leg in LEGS)


def _check_max_iterations(v) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 1 <= v <= 100_000:
        raise ValueError(f"max_iterations must be an integer in [1, 100000], got {v!r}")
    return int(v)


class _Legs:
    """What both views share: the plant, the iteration count, the step's outcome."""

    def __init__(self, instance, gait: TripodGait, config: LegEpisodeConfig,
                 max_iterations: int):
        self.max_iterations = _check_max_iterations(max_iterations)
        self.plant = LegPlant(instance, gait, config)
        self.iteration = 0

    def reset(self) -> int:
        self.plant.reset()
        self.iteration = 0
        return self.plant.state

    def step(self, actions) -> tuple[int, tuple[float, ...], bool, bool, dict]:
        it = self.plant.step(actions)
        self.iteration += 1
        obs = configuration([a == RETRACTION for a in it.actions]) if it.fell else it.state
        info = {"iteration": self.iteration, "fell": it.fell, "cog_xy_yaw": it.xy_yaw}
        return obs, it.rewards, it.fell, self.iteration >= self.max_iterations, info


class HexapodLegsParallelEnv(ParallelEnv):
    """Six leg agents on the MuJoCo hexapod.

    Parameters
    ----------
    instance : RobotInstance, optional
        Mechanism error (default none).
    gait : TripodGait
    config : LegEpisodeConfig
    max_iterations : int
        Truncation limit, 1..100000 iterations (default 200).
    render_mode : None
        No rendering.
    """

    metadata = {"name": "gaitcore_hexapod_legs_v0", "render_modes": []}

    def __init__(self, instance=None, gait: TripodGait = DEFAULT_GAIT,
                 config: LegEpisodeConfig = LegEpisodeConfig(), max_iterations: int = 200,
                 render_mode: str | None = None):
        if render_mode is not None:
            raise ValueError(f"render_mode must be None (no rendering), got {render_mode!r}")
        self.render_mode = None
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self._legs = _Legs(instance, gait, config, max_iterations)

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent: str) -> spaces.Discrete:
        return spaces.Discrete(N_STATES)

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent: str) -> spaces.Discrete:
        return spaces.Discrete(N_ACTIONS)

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            for k, agent in enumerate(self.possible_agents):
                self.observation_space(agent).seed(seed + k)
                self.action_space(agent).seed(seed + len(AGENTS) + k)
        s = self._legs.reset()
        self.agents = list(self.possible_agents)
        return ({a: np.int64(s) for a in self.agents},
                {a: {"iteration": 0} for a in self.agents})

    def step(self, actions: dict):
        if not self.agents:
            raise RuntimeError("step() after the episode ended; call reset()")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions must hold one action per live agent; missing "
                             f"{missing}")
        obs, rewards, fell, trunc, info = self._legs.step(
            [int(actions[a]) for a in self.possible_agents])
        agents = self.agents
        out = ({a: np.int64(obs) for a in agents},
               {a: float(r) for a, r in zip(agents, rewards)},
               {a: fell for a in agents}, {a: trunc for a in agents},
               {a: dict(info) for a in agents})
        if fell or trunc:
            self.agents = []
        return out

    def render(self):
        return None

    def close(self):
        pass


class HexapodLegsEnv(gym.Env):
    """The six legs as one agent with a joint action (parameters as
    :class:`HexapodLegsParallelEnv`)."""

    metadata = {"render_modes": []}

    def __init__(self, instance=None, gait: TripodGait = DEFAULT_GAIT,
                 config: LegEpisodeConfig = LegEpisodeConfig(), max_iterations: int = 200,
                 render_mode: str | None = None):
        if render_mode is not None:
            raise ValueError(f"render_mode must be None (no rendering), got {render_mode!r}")
        self.render_mode = None
        self._legs = _Legs(instance, gait, config, max_iterations)
        self.observation_space = spaces.Discrete(N_STATES)
        self.action_space = spaces.MultiDiscrete([N_ACTIONS] * len(LEGS))

    @property
    def plant(self) -> LegPlant:
        return self._legs.plant

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return np.int64(self._legs.reset()), {"iteration": 0}

    def step(self, action):
        a = np.asarray(action)
        if a.shape != (len(LEGS),) or not self.action_space.contains(a.astype(np.int64)):
            raise ValueError(f"action must be {len(LEGS)} codes in {{0, 1}} (legs 1-6), "
                             f"got {action!r}")
        obs, rewards, fell, trunc, info = self._legs.step(a.tolist())
        info["leg_rewards"] = rewards
        return np.int64(obs), float(sum(rewards)), fell, trunc, info
