"""The field walk with the balance learner on (issue 15's third goal): a robot walks paper
000's field under the platform, episode after episode, with paper 002's balance learner
(and the lateral reflex) choosing each step's stride and paper 000's turning learner
choosing each gait cycle's phi (:mod:`gaitcore.golden.push_field`).

An episode is the straight walk's (:func:`gaitcore.cosim.experiments.straight_walk.episode.
run_episode`: the platform sets the robot down on the start cell; the episode ends at the
target line, in a danger cell, in a fall, or after ``max_seconds``), the controller fed the
torso IMU's words and the feet's lead at every tick as in the push loop.  The Q-table and
the balance map carry over from episode to episode; the Q-table starts from paper 000's
learnt table (the demo's, learnt on the default robot: ``qtable = "shipped"``) or from
zero.  A run folder holds the settings, a checkpoint after every episode (the Q-table, the
learner's LFSR and timer, the balance map, the rows), ``episodes.csv``/``.json``,
``field.json`` (the summary), ``paths.png``, ``distance.png`` and ``report.md``.  A stopped
run resumes after its last finished episode and equals an unbroken one: an episode is a
function of the checkpoint and its own seed.

The models (float, fixed) run here; on ``amaranth``, ``icarus`` and ``verilator`` the field
core (:class:`gaitcore.hdl.push.field.FieldController`: the turning learner over the push
controller) walks the same episodes, checked word for word against the bit-true model
(:mod:`.field_hw`).
"""

from __future__ import annotations

import dataclasses
import pickle
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from gaitcore.cosim.experiments import runfolder
from gaitcore.cosim.experiments.push_recovery import jobs
from gaitcore.cosim.experiments.push_recovery.loop import LoopConfig, feet_lead, push_settings
from gaitcore.cosim.experiments.straight_walk.demo import shipped_qtable, shipped_settings
from gaitcore.cosim.experiments.straight_walk.episode import run_episode
from gaitcore.cosim.experiments.straight_walk.plant import Plant
from gaitcore.cosim.experiments.straight_walk.settings import (
    LEGACY_SETTINGS, PRESETS, check_settings, controller_config, episode_seed, epsilon_at,
    field_of, read_qtable, robot_instance)
from gaitcore.cosim.experiments.straight_walk.walk import plot_walks
from gaitcore.cosim.loop.backends import run_backend
from gaitcore.cosim.loop.ports import HARDWARE_BACKENDS, load_table, run_sync
from gaitcore.files import atomic_write_json, atomic_write_text
from gaitcore.plots import pyplot, save_png
from gaitcore.golden.checks import check_int, check_range
from gaitcore.golden.push_field import FIELD_CONTROLLERS
from gaitcore.golden.shared.actions import ACTION_PHI, check_actions
from gaitcore.sim.humanoid.walker import WALK_GAIT
from gaitcore.sim.imu import Imu, ImuNoise

__all__ = ["DEFAULTS", "FIELD_KEYS", "field_settings", "field_run", "summarise",
           "GOAL_CM", "FieldPort", "plant_readings", "episode_row", "hardware_job"]

#: The goal's walking distance (issue 15: at least 150 cm of the field).
GOAL_CM = 150.0
#: Columns of ``episodes.csv``.
FIELD_KEYS = ("episode", "outcome", "walking_distance_m", "lateral_offset_m",
              "mean_path_deviation_m", "reward", "decisions", "duration_s", "ticks",
              "epsilon", "steps", "stride_mean_m", "stride_min_m", "stride_max_m",
              "step_size_mean_m", "step_size_sd_m",
              "map_fields", "start_x_m", "start_y_m", "end_x_m", "end_y_m", "wall_s")
#: The run's settings by default (``gaitcore push-field``'s options).
DEFAULTS = {
    "backend": "float", "robot": "knee_error/left_knee_m0045", "seed": 1,
    "qtable": "shipped", "epsilon": 0.05, "epsilon_final": 0.0, "epsilon_decay": 20,
    "max_seconds": 60.0, "eta": 0.05, "lateral_gain": 0.05,
    "s_cmd": float(WALK_GAIT.stride), "learn": True, "init_d": LoopConfig.init_d,
    "actions_deg": list(ACTION_PHI), "turning": True,
}


def field_settings(**given) -> dict:
    """The run's settings: :data:`DEFAULTS` with ``given`` (None values ignored), checked;
    an error names the option (``--eta``) and its range."""
    unknown = set(given) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"unknown settings: {', '.join(sorted(unknown))}")
    s = {**DEFAULTS, **{k: v for k, v in given.items() if v is not None}}
    s["turning"] = bool(s["turning"])
    if s["backend"] not in (*FIELD_CONTROLLERS, *HARDWARE_BACKENDS):
        raise ValueError(f"--backend must be one of "
                         f"{', '.join((*FIELD_CONTROLLERS, *HARDWARE_BACKENDS))}, got "
                         f"{s['backend']!r}")
    robot_instance(s["robot"])
    s["seed"] = check_int("--seed", s["seed"], 0, 2**31 - 1)
    for k in ("epsilon", "epsilon_final"):
        check_range("--" + k.replace("_", "-"), s[k], 0.0, 1.0)
    s["epsilon_decay"] = check_int("--epsilon-decay", s["epsilon_decay"], 1, 100_000)
    check_range("--max-seconds", s["max_seconds"], 1.0, 600.0, unit="s")
    check_range("--s-cmd", s["s_cmd"], -0.1, 0.1, unit="m")
    s["learn"] = bool(s["learn"])
    s["actions_deg"] = list(check_actions(s["actions_deg"], "--actions"))
    if s["qtable"] not in ("shipped", "zero") and not Path(s["qtable"]).is_file():
        raise ValueError(f"--qtable must be 'shipped', 'zero' or a Q-table CSV file, got "
                         f"{s['qtable']!r}")
    loop_config(s)       # eta, lateral_gain, init_d: LoopConfig's checks
    walk_settings(s)
    return s


def loop_config(s: dict) -> LoopConfig:
    """The balance controller's settings as the push loop's configuration."""
    try:
        return LoopConfig(eta=s["eta"], lateral_gain=s["lateral_gain"], init_d=s["init_d"],
                          learn=s["learn"], backend=s["backend"] if s["backend"] in
                          FIELD_CONTROLLERS else "fixed")
    except ValueError as exc:
        name, _, rest = str(exc).partition(" ")
        raise ValueError(f"--{name.replace('_', '-')} {rest}") from None


def walk_settings(s: dict) -> dict:
    """The turning learner's settings, the straight walk's: the shipped table's training
    settings (paper 000's results preset) with this run's robot, seed and exploration."""
    base = {**PRESETS["results"], **LEGACY_SETTINGS, **shipped_settings(shipped_qtable())}
    base.update(backend=s["backend"], robot=s["robot"], seed=s["seed"],
                epsilon=s["epsilon"], epsilon_final=s["epsilon_final"],
                epsilon_decay=s["epsilon_decay"], max_seconds=s["max_seconds"],
                actions_deg=list(s["actions_deg"]))
    return check_settings(base)


def make_controller(s: dict):
    """The run's field controller, its Q-table the run's start (``qtable``)."""
    walk = walk_settings(s)
    push = push_settings(loop_config(s))
    # The gait's phi_max widened to the actions' widest phi, as the straight walk's is.
    push = dataclasses.replace(push, s_cmd=float(s["s_cmd"]), gait=push.gait.replace(
        phi_max=max(push.gait.phi_max, *(abs(p) for p in walk["actions_deg"]))))
    ctl = FIELD_CONTROLLERS[s["backend"]](controller_config(walk, s["epsilon"]), push,
                                          turning=s["turning"])
    n = ctl.config.learner_config.n_states
    if s["qtable"] == "shipped":
        # Paper 000's table by action index: with --actions, its nine values of phi are
        # the run's (a trimmed table, docs/push-recovery.md).
        if len(walk["actions_deg"]) != len(ACTION_PHI):
            raise ValueError(f"--actions: the shipped Q-table has {len(ACTION_PHI)} actions, "
                             f"got {len(walk['actions_deg'])} (give --qtable zero or a table)")
        _load_q(ctl, read_qtable(shipped_qtable(), n, ACTION_PHI))
    elif s["qtable"] != "zero":
        _load_q(ctl, read_qtable(Path(s["qtable"]), n, walk["actions_deg"]))
    return ctl


def _load_q(ctl, codes) -> None:
    load_table(ctl.learner, ctl.kind, codes)


def _balance(ctl):
    """The balance learner object the checkpoint keeps (the map and its settings)."""
    return ctl.push.balance_learner


def _set_balance(ctl, obj) -> None:
    ctl.push.balance_learner = obj


class FieldPort:
    """The field controller behind the straight walk's port interface; at every tick it
    reads the plant's torso IMU (noise seeded per episode: :attr:`seed`), the feet's lead
    and whether the plant saw a fall."""

    def __init__(self, controller, plant: Plant):
        self.controller, self.plant = controller, plant
        self.kind = controller.kind
        self.seed = 0
        self.imu = None

    @property
    def learner(self):
        return self.controller.learner

    async def begin_episode(self) -> None:
        self.imu = Imu(ImuNoise(), seed=self.seed)
        self.controller.begin_episode()

    async def tick(self, state, event):
        self.controller.sense(*plant_readings(self.controller, self.imu, self.plant))
        return self.controller.tick(state, event)


def plant_readings(reader, imu, plant: Plant):
    """This tick's readings for a push controller (its ``imu_reading`` and
    ``lead_reading`` give them in its units): the torso IMU's, the feet's lead, and whether
    the platform ended the episode in a fall."""
    view = plant.walker.view
    words = reader.imu_reading(imu, view.sensor(plant.data, "imu_gyro"),
                               view.sensor(plant.data, "imu_acc"))
    lead = reader.lead_reading(feet_lead(plant.model, plant.data, plant.walker))
    fell = (not plant.world.operating) and plant.platform.end_reason == "fall"
    return words, lead, fell


def _save(out: Path, ctl, done: int, rows: list, paths: list) -> None:
    buf = pickle.dumps(_balance(ctl), protocol=pickle.HIGHEST_PROTOCOL)
    runfolder.save_checkpoint(out, {
        "episodes_done": done, "timer": int(ctl.learner.timer),
        "lfsr": int(ctl.learner.lfsr), "rows": rows}, {
        "q": np.asarray(ctl.learner.q), "balance": np.frombuffer(buf, dtype=np.uint8),
        "paths": np.array(paths, dtype=object) if paths else np.zeros(0)})


def _restore(out: Path, ctl):
    meta, z = runfolder.load_checkpoint(out)
    ctl.learner.q = z["q"].astype(np.asarray(ctl.learner.q).dtype).copy()
    ctl.learner.lfsr = int(meta["lfsr"])
    _set_balance(ctl, pickle.loads(z["balance"].tobytes()))
    paths = list(z["paths"]) if z["paths"].size else []
    return meta["episodes_done"], meta["rows"], paths


def field_run(settings: dict, episodes: int, out: Path, *, resume: bool = False,
              progress: bool = True, log=print) -> tuple[list[dict], dict]:
    """Run (or resume) ``episodes`` field episodes into the run folder ``out``; return the
    rows and the summary (also written: module docstring)."""
    s = field_settings(**settings)
    episodes = check_int("--episodes", episodes, 1, 2000)
    out = Path(out)
    if s["backend"] in HARDWARE_BACKENDS:
        return _hardware_run(s, episodes, out, resume)
    resuming = runfolder.prepare(out, s, resume)
    ctl = make_controller(s)
    done, rows, paths = 0, [], []
    if resuming:
        done, rows, paths = _restore(out, ctl)
        log(f"resuming {out} after episode {done}")
    walk = walk_settings(s)
    plant = Plant(robot_instance(s["robot"]), WALK_GAIT, tracking=walk["tracking"],
                  field=field_of(walk))
    port = FieldPort(ctl, plant)
    bar = tqdm(total=episodes, initial=done, unit="episode", disable=not progress,
               desc=out.name)
    try:
        for ep in range(done, episodes):
            eps = epsilon_at(walk, ep)
            ctl.learner.set_params(dataclasses.replace(ctl.learner.params, epsilon=eps))
            port.seed = episode_seed(walk, ep)
            t0 = time.perf_counter()
            res = run_sync(run_episode(plant, port, ep, port.seed,
                                       max_ticks=int(s["max_seconds"] * WALK_GAIT.tick_rate),
                                       carry_back=walk["carry_back"]))
            rows.append(episode_row(res, eps, ctl.strides, [st.size for st in ctl.steps],
                                    len(ctl.map.fields), time.perf_counter() - t0))
            row = rows[-1]
            paths.append(res.path[::5].astype(np.float32))
            _save(out, ctl, ep + 1, rows, paths)
            runfolder.write_rows(out, rows, FIELD_KEYS)
            bar.update(1)
            bar.set_postfix(outcome=row["outcome"],
                            cm=f"{100 * row['walking_distance_m']:.0f}")
    finally:
        bar.close()
        plant.close()
    return rows, _finish(out, rows, paths, s)


def _finish(out: Path, rows, paths, s: dict, extra: dict | None = None) -> dict:
    summary = {**summarise(rows, s), **(extra or {})}
    atomic_write_json(out / "field.json", {"summary": summary, "settings": s})
    plot_walks(rows, paths, out / "paths.png", s["backend"], field_of(walk_settings(s)))
    _plot_distance(rows, out / "distance.png", s)
    _report(out, rows, summary, s)
    return summary


#: The job module of a run on the field core.
HARDWARE_JOBS = "gaitcore.cosim.experiments.push_recovery.field_hw"


def hardware_job(s: dict, episodes: int) -> dict:
    """The job of ``episodes`` episodes of settings ``s`` on the field core
    (:mod:`.field_hw`): plain data."""
    job = jobs.job_of(loop_config(s), s["seed"])
    job.update(module=HARDWARE_JOBS, settings=dict(s), episodes=int(episodes),
               progress_total=int(episodes), progress_unit="episode")
    return job


def _hardware_run(s: dict, episodes: int, out: Path, resume: bool):
    """The run on the core (:mod:`.field_hw`): its episodes in one job; every cmd word, the
    Q-table and the map read back checked against the bit-true model (``equal_bittrue``)."""
    if resume:
        raise ValueError("--resume: a run on the core does not resume (the core's map cannot "
                         "be written back): run it again")
    runfolder.prepare(out, s, False)
    res = run_backend(s["backend"], hardware_job(s, episodes))
    rows = res["rows"]
    paths = [np.asarray(p, np.float32) for p in res["paths"]]
    runfolder.write_rows(out, rows, FIELD_KEYS)
    extra = {k: res[k] for k in ("equal_bittrue", "mismatches", "first_mismatch", "q_equal",
                                 "map_equal", "map_mismatch", "ticks", "mean_tick_cycles")}
    return rows, _finish(out, rows, paths, s, extra)


def episode_row(res, epsilon: float, strides, sizes, map_fields: int, wall_s: float) -> dict:
    """An episode's row (:data:`FIELD_KEYS`): the straight walk's, with the exploration
    rate, the strides latched and the step sizes measured (m), the map's fields."""
    steps = len(sizes)
    strides, sizes = list(strides) or [0.0], list(sizes) or [0.0]
    row = res.row()
    row.update(epsilon=float(epsilon), steps=steps,
               stride_mean_m=float(np.mean(strides)), stride_min_m=float(np.min(strides)),
               stride_max_m=float(np.max(strides)), step_size_mean_m=float(np.mean(sizes)),
               step_size_sd_m=float(np.std(sizes)), map_fields=int(map_fields),
               wall_s=round(float(wall_s), 3))
    return row


def summarise(rows: list[dict], s: dict | None = None) -> dict:
    """The run's figures: falls, target reached, walks of at least :data:`GOAL_CM`, the best
    and the mean walking distance (cm), overall and over the last half of the episodes."""
    dist = np.array([100 * r["walking_distance_m"] for r in rows])
    outcomes = [r["outcome"] for r in rows]
    half = rows[len(rows) // 2:]
    hd = np.array([100 * r["walking_distance_m"] for r in half])
    return {
        "robot": None if s is None else s["robot"],
        "backend": None if s is None else s["backend"],
        "episodes": len(rows),
        "falls": outcomes.count("fall"),
        "reached_target": outcomes.count("target"),
        "walks_at_least_150cm": int(np.sum(dist >= GOAL_CM)),
        "share_at_least_150cm": float(np.mean(dist >= GOAL_CM)) if len(rows) else 0.0,
        "best_walking_distance_cm": float(dist.max()) if len(rows) else 0.0,
        "mean_walking_distance_cm": float(dist.mean()) if len(rows) else 0.0,
        "last_half_falls": [r["outcome"] for r in half].count("fall"),
        "last_half_mean_walking_distance_cm": float(hd.mean()) if len(half) else 0.0,
        "last_half_share_at_least_150cm": float(np.mean(hd >= GOAL_CM)) if len(half) else 0.0,
        "goal_met": bool(len(rows) and np.any(dist >= GOAL_CM)),
    }


def _plot_distance(rows: list[dict], path: Path, s: dict) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ep = [r["episode"] for r in rows]
    colours = {"target": "tab:green", "fall": "tab:red", "danger": "tab:orange",
               "timeout": "tab:gray"}
    for outcome, c in colours.items():
        sel = [(e, 100 * r["walking_distance_m"]) for e, r in zip(ep, rows)
               if r["outcome"] == outcome]
        if sel:
            ax.scatter(*zip(*sel), color=c, s=18, label=outcome)
    ax.axhline(GOAL_CM, color="k", lw=0.8, ls="--", label=f"goal {GOAL_CM:.0f} cm")
    ax.set_xlabel("episode")
    ax.set_ylabel("walking distance (cm)")
    ax.set_title(f"{s['robot']}, {s['backend']}: eta {s['eta']}, reflex "
                 f"{s['lateral_gain']} m/rad", fontsize=9)
    ax.legend(fontsize=7, ncol=5, loc="lower right")
    fig.tight_layout()
    save_png(fig, path)


def _report(out: Path, rows: list[dict], summary: dict, s: dict) -> None:
    lines = [f"# Field walk with the balance learner on: {s['robot']}", "",
             f"Backend `{s['backend']}`; {summary['episodes']} episodes; the balance "
             f"learner {'on' if s['learn'] else 'off'} (eta {s['eta']} m/rad, S_cmd "
             f"{s['s_cmd']} m), the lateral reflex at {s['lateral_gain']} m/rad, the "
             f"turning learner from the {s['qtable']} Q-table (epsilon {s['epsilon']} to "
             f"{s['epsilon_final']} over {s['epsilon_decay']} episodes).", "",
             "| figure | value |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in summary.items()]
    lines += ["", "| episode | outcome | distance (cm) | offset (cm) | steps | stride A_p "
              "mean, min, max (cm) | map fields |", "|---|---|---|---|---|---|---|"]
    lines += [f"| {r['episode']} | {r['outcome']} | {100 * r['walking_distance_m']:.1f} | "
              f"{100 * r['lateral_offset_m']:.1f} | {r['steps']} | "
              f"{100 * r['stride_mean_m']:.1f}, {100 * r['stride_min_m']:.1f}, "
              f"{100 * r['stride_max_m']:.1f} | {r['map_fields']} |" for r in rows]
    lines += ["", "Figures: `paths.png` (the torso's paths on the field), `distance.png` "
              "(walking distance per episode)."]
    atomic_write_text(out / "report.md", "\n".join(lines) + "\n")
