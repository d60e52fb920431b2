"""Paper 003's navigation experiment (Sect. 4.3 and 5, Tables 9 and 12-19):
``gaitcore hexapod navigate``.

One **run** is one algorithm, one of its five parameter sets (Tables 12-13) and one seed,
as the paper's "Simulation Method": fresh leg agents (:class:`LegLearners`, bit-true by
default) with the set's alpha, gamma and lambda first learn to walk from standing
(``pretrain_iterations`` epsilon-greedy iterations with the straight gait's strokes: the
paper's "first phase, the hexapod robot learns to walk"), then start from Table 9's poses
1 to 8 in turn, the learning going on from pose to pose (``nav_epsilon`` exploration).
At every iteration of a pose the navigation level (bit-true by default,
:mod:`gaitcore.golden.hexapod.navigation_bittrue`) reads the centre of gravity's y and
heading and sets the feet's strokes; the agents choose which legs swing.  A pose ends when
the centre of gravity reaches the target's x (success if ``|E_y|`` and ``|E_theta|`` are in
the band there) or after ``max_iterations`` (failure).  Its **iterations** are the leg
level's iterations from the start pose to that end, falls included.

The plant is the kinematic body (:class:`KinematicLegPlant`, for the sweep) or MuJoCo
(:class:`SteeredLegPlant`).
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace

import numpy as np

from gaitcore.cosim.experiments.hexapod_nav.paper import EXPERIMENTS, PAPER
from gaitcore.golden.hexapod.gait import DEFAULT_GAIT, TripodGait
from gaitcore.golden.hexapod.learning import LEG_PARAMS, LegLearners
from gaitcore.golden.hexapod.navigation import (DEFAULT_NAVIGATION, START_POSES,
                                                NavigationParams, check_pose, in_band,
                                                nav_command, nav_errors)
from gaitcore.golden.hexapod.navigation_bittrue import (NAV_STEP, NavConstants,
                                                        foot_strokes_bittrue,
                                                        nav_command_bittrue, pose_codes)
from gaitcore.golden.hexapod.steering import foot_strokes
from gaitcore.golden.learner import Algorithm, LearnerParams
from gaitcore.sim.hexapod.legs import run_iterations
from gaitcore.sim.hexapod.steered import KinematicLegPlant, SteeredLegPlant

__all__ = ["ALGORITHMS", "PLANTS", "NavSettings", "Navigator", "navigate_pose",
           "prepare_agents", "run_one",
           "summarise", "best_experiment", "compare_algorithms", "permutation_p", "sweep"]

ALGORITHMS = {"watkins": Algorithm.WATKINS, "sarsa-lambda": Algorithm.SARSA_LAMBDA}
PLANTS = ("kinematic", "mujoco")


@dataclass(frozen=True)
class NavSettings:
    """What every run of a sweep shares.

    Parameters
    ----------
    pretrain_iterations : int
        Iterations of learning to walk before pose 1, 0..100000.
    epsilon : float
        Exploration while learning to walk, [0, 1].
    nav_epsilon : float
        Exploration during the poses, [0, 1] (learning goes on either way).
    bit_true : bool
        Bit-true leg agents and navigation level (else float).
    plant : str
        ``kinematic`` or ``mujoco``.
    nav : NavigationParams
    gait : TripodGait
    """

    pretrain_iterations: int = 2000
    epsilon: float = LEG_PARAMS.epsilon
    nav_epsilon: float = 0.0
    bit_true: bool = True
    plant: str = "kinematic"
    nav: NavigationParams = field(default_factory=lambda: DEFAULT_NAVIGATION)
    gait: TripodGait = DEFAULT_GAIT

    def __post_init__(self):
        n = self.pretrain_iterations
        if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= 100_000:
            raise ValueError(f"pretrain_iterations must be an integer in [0, 100000], got {n!r}")
        for name in ("epsilon", "nav_epsilon"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v <= 1:
                raise ValueError(f"{name} must be in [0, 1], got {v!r}")
        if self.plant not in PLANTS:
            raise ValueError(f"plant must be one of {PLANTS}, got {self.plant!r}")
        if not isinstance(self.nav, NavigationParams):
            raise ValueError(f"nav must be a NavigationParams, got {self.nav!r}")

    def make_plant(self):
        if self.plant == "mujoco":
            return SteeredLegPlant(gait=self.gait)
        return KinematicLegPlant(gait=self.gait)


class Navigator:
    """The navigation level: a pose to the feet's strokes (6, 2) (m), bit-true or float."""

    def __init__(self, gait: TripodGait, params: NavigationParams, bit_true: bool = True):
        self.gait, self.params, self.bit_true = gait, params, bool(bit_true)
        self.const = NavConstants.of(gait, params)

    def strokes(self, y: float, theta: float) -> np.ndarray:
        if not self.bit_true:
            return foot_strokes(nav_command(y, theta, self.gait, self.params))
        cmd = nav_command_bittrue(*pose_codes(y, theta), self.const)
        return NAV_STEP.to_float(foot_strokes_bittrue(*cmd, self.const))


def navigate_pose(plant, agents, pose: int, navigator: Navigator,
                  params: NavigationParams, *, learn: bool = True, policy=None) -> dict:
    """One pose of Table 9 from its start to the target's x or ``max_iterations``.

    ``agents`` (LegLearners, learning if ``learn``, else greedy) or ``policy(k, state)``
    choose the legs' actions.  Returns the pose's figures and its CoG track (x, y, theta
    per iteration end, the start first).
    """
    theta0, y0 = START_POSES[check_pose(pose)]
    plant.reset(0.0, y0, theta0)
    track = [plant.xy_yaw()]
    falls = 0
    a = agents.begin(plant.state) if (agents is not None and learn) else None
    k = 0
    for k in range(1, params.max_iterations + 1):
        if agents is None:
            a = policy(k - 1, plant.state)
        elif not learn:
            a = agents.greedy(plant.state)
        _, y, th = plant.xy_yaw()
        it = plant.step(a, navigator.strokes(y, th))
        falls += it.fell
        if agents is not None and learn:
            a = agents.observe(it.rewards, it.state, it.fell)
        track.append(plant.xy_yaw())
        if track[-1][0] >= params.target_distance:
            break
    x, y, th = track[-1]
    ey, eth = nav_errors(y, th)
    reached = x >= params.target_distance
    return {"pose": pose, "iterations": k, "reached": bool(reached),
            "success": bool(reached and in_band(ey, eth, params)), "ey": ey, "etheta": eth,
            "falls": int(falls), "track": np.array(track)}


def prepare_agents(algorithm: str, experiment: int, seed: int, settings: NavSettings):
    """Fresh leg agents of ``algorithm``'s parameter set ``experiment`` (Tables 12-13) and
    ``seed``, after learning to walk on ``settings``' plant (``pretrain_iterations``), set
    to explore at ``nav_epsilon`` for the poses: ``(agents, plant, mean reward of the last
    tenth of the learning, or None)``."""
    alpha, gamma, lam = EXPERIMENTS[algorithm][experiment]
    params = LearnerParams(alpha=alpha, gamma=gamma, lam=lam, epsilon=settings.epsilon,
                           algorithm=ALGORITHMS[algorithm], trace_mode=LEG_PARAMS.trace_mode)
    agents = LegLearners(params, seed=seed, bit_true=settings.bit_true)
    plant = settings.make_plant()
    train_reward = None
    if settings.pretrain_iterations:
        rec = run_iterations(plant, settings.pretrain_iterations, agents)
        tail = rec.rewards[-max(1, settings.pretrain_iterations // 10):]
        train_reward = float(tail.mean())
    for ag in agents.agents:
        ag.set_params(replace(params, epsilon=settings.nav_epsilon))
    return agents, plant, train_reward


def run_one(task: tuple) -> dict:
    """One run: ``(algorithm, experiment, seed, settings)``; picklable for a process pool."""
    algorithm, experiment, seed, settings = task
    t0 = time.perf_counter()
    alpha, gamma, lam = EXPERIMENTS[algorithm][experiment]
    agents, plant, train_reward = prepare_agents(algorithm, experiment, seed, settings)
    navigator = Navigator(settings.gait, settings.nav, settings.bit_true)
    poses = [navigate_pose(plant, agents, p, navigator, settings.nav) for p in START_POSES]
    return {"algorithm": algorithm, "experiment": experiment, "seed": seed,
            "alpha": alpha, "gamma": gamma, "lambda": lam,
            "pretrain_reward_last_tenth": train_reward, "poses": poses,
            "seconds": round(time.perf_counter() - t0, 2)}


def _stats(v) -> dict:
    a = np.asarray(v, dtype=np.float64)
    return {"mean": float(a.mean()), "sd": float(a.std()), "median": float(np.median(a))}


def summarise(runs: list[dict]) -> dict:
    """Per algorithm and experiment: the JSON keys of the brief and per-pose statistics
    over seeds, beside the paper's numbers."""
    out: dict = {}
    for r in runs:
        out.setdefault(r["algorithm"], {}).setdefault(str(r["experiment"]), []).append(r)
    summary = {}
    for alg, exps in out.items():
        summary[alg] = {}
        for exp, rs in sorted(exps.items(), key=lambda kv: int(kv[0])):
            rows = [p for r in rs for p in r["poses"]]
            per_pose = {}
            for pose in START_POSES:
                ps = [p for p in rows if p["pose"] == pose]
                paper = PAPER[alg]
                per_pose[str(pose)] = {
                    "runs": len(ps), "success_rate": float(np.mean([p["success"] for p in ps])),
                    "ey": _stats([p["ey"] for p in ps]),
                    "etheta": _stats([p["etheta"] for p in ps]),
                    "iterations": _stats([p["iterations"] for p in ps]),
                    "falls": _stats([p["falls"] for p in ps]),
                    "paper": {"ey": paper["ey"][int(exp)][pose - 1],
                              "etheta": paper["etheta"][int(exp)][pose - 1],
                              "iterations": paper["iterations"][int(exp)][pose - 1]}}
            a, g, l = EXPERIMENTS[alg][int(exp)]
            summary[alg][exp] = {
                "alpha": a, "gamma": g, "lambda": l, "seeds": sorted(r["seed"] for r in rs),
                "success_rate": float(np.mean([p["success"] for p in rows])),
                "ey_abs_mean_m": float(np.mean([abs(p["ey"]) for p in rows])),
                "etheta_abs_mean_rad": float(np.mean([abs(p["etheta"]) for p in rows])),
                "iterations_median": float(np.median([p["iterations"] for p in rows])),
                "poses": per_pose}
    return summary


def best_experiment(summary_alg: dict) -> str:
    """An algorithm's best parameter set: the highest success rate, then the fewest
    median iterations, then the smallest mean |E_y| + |E_theta|."""
    return min(summary_alg, key=lambda e: (-summary_alg[e]["success_rate"],
                                           summary_alg[e]["iterations_median"],
                                           summary_alg[e]["ey_abs_mean_m"]
                                           + summary_alg[e]["etheta_abs_mean_rad"]))


def permutation_p(a, b, n: int = 10_000, seed: int = 0) -> float:
    """Two-sided permutation test of the difference in means of ``a`` and ``b``: the
    share of ``n`` random relabellings (numpy, seeded) whose difference is at least as
    large as the observed one."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    obs = abs(a.mean() - b.mean())
    pool = np.concatenate([a, b])
    rng = np.random.default_rng(seed)
    hits = 0
    for _ in range(n):
        rng.shuffle(pool)
        hits += abs(pool[:len(a)].mean() - pool[len(a):].mean()) >= obs - 1e-12
    return (hits + 1) / (n + 1)


def compare_algorithms(runs: list[dict], summary: dict) -> dict:
    """The paper's claim (Q-learning converges faster and more accurately than SARSA)
    across seeds: each algorithm's best set, and all five sets pooled.  The unit is a run
    (one seed: its eight poses share the agents' tables, so they are not independent):
    per run the mean over its poses of the iterations, |E_y| and |E_theta|; compared are
    the runs' means, with permutation p-values, and the (pose, seed) success rates."""
    if set(summary) != {"watkins", "sarsa-lambda"}:
        return {}
    best = {alg: best_experiment(summary[alg]) for alg in summary}
    out = {"best_experiment": best}
    for name, pick in (("best", lambda alg, e: str(e) == best[alg]),
                       ("pooled", lambda alg, e: True)):
        chosen = {alg: [r for r in runs if r["algorithm"] == alg and pick(alg, r["experiment"])]
                  for alg in summary}
        res = {}
        for key, f in (("iterations", lambda p: p["iterations"]),
                       ("ey_abs", lambda p: abs(p["ey"])),
                       ("etheta_abs", lambda p: abs(p["etheta"]))):
            per_run = {alg: [float(np.mean([f(p) for p in r["poses"]])) for r in rs]
                       for alg, rs in chosen.items()}
            q, sa = per_run["watkins"], per_run["sarsa-lambda"]
            res[key] = {"watkins_mean": float(np.mean(q)), "watkins_sd": float(np.std(q)),
                        "sarsa_mean": float(np.mean(sa)), "sarsa_sd": float(np.std(sa)),
                        "p_value": permutation_p(q, sa)}
        res["success_rate"] = {alg: float(np.mean([p["success"] for r in rs
                                                   for p in r["poses"]]))
                               for alg, rs in chosen.items()}
        res["runs"] = {alg: len(rs) for alg, rs in chosen.items()}
        out[name] = res
    return out


def sweep(settings: NavSettings, algorithms, experiments, seeds, jobs: int = 1,
          progress=None) -> list[dict]:
    """Every (algorithm, experiment, seed); ``jobs`` worker processes."""
    tasks = [(a, e, s, settings) for a in algorithms for e in experiments for s in seeds]
    if not tasks:
        raise ValueError("the sweep is empty: give at least one algorithm, experiment, seed")
    for a in algorithms:
        if a not in ALGORITHMS:
            raise ValueError(f"algorithm must be one of {tuple(ALGORITHMS)}, got {a!r}")
    for e in experiments:
        if e not in (1, 2, 3, 4, 5):
            raise ValueError(f"experiment must be in 1..5 (Tables 12-13), got {e!r}")
    runs = []
    if jobs == 1:
        for t in tasks:
            runs.append(run_one(t))
            if progress is not None:
                progress(runs[-1])
    else:
        with ProcessPoolExecutor(jobs) as ex:
            for r in ex.map(run_one, tasks):
                runs.append(r)
                if progress is not None:
                    progress(r)
    return runs
