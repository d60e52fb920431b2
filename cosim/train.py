"""``gaitcore train``: Q-learning to walk straight, in closed loop with the MuJoCo humanoid.

A run folder holds everything a run is: ``settings.json`` (what was asked for; a resume
with other settings is refused), ``checkpoint.json`` + ``checkpoint.npz`` (written
atomically after every episode: the learner's table, traces, timer and LFSR, and the
episodes done), ``episodes.csv`` / ``episodes.json`` (per-episode metrics),
``paths.npz`` (every episode's torso path), the final ``qtable.csv``, the plots and
``report.md``.  An interrupted run (Ctrl-C or ``kill -9``) resumes with ``--resume`` and
loses at most the episode in flight: every episode is a function of the checkpoint and the
episode's own seed, so a resumed run equals an uninterrupted one.
"""

from __future__ import annotations

import csv
import io
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from gaitcore.files import atomic_write_bytes, atomic_write_json, atomic_write_text
from gaitcore.sim.platform.field import TARGET_Y_MAX, TARGET_Y_MIN

__all__ = ["TrainSettings", "train", "configure", "run", "BACKENDS"]

BACKENDS = ("fixed", "float", "amaranth", "icarus", "verilator")
TRAIN_BACKENDS = ("fixed", "float")
ALGORITHMS = {"q": 0, "sarsa": 1, "watkins": 2, "sarsa_lambda": 3}
SETTINGS_FILE = "settings.json"


def robot_instance(name: str):
    """A robot instance from a shipped config name (``default``, ``seed1``, ...) or a TOML
    path; the error names --robot."""
    from gaitcore.sim.humanoid.instances import load_instance

    try:
        return load_instance(name)
    except ValueError as exc:
        raise ValueError(f"--robot: {exc}") from None


def settings_from_args(args) -> dict:
    s = {
        "backend": args.backend, "robot": args.robot, "seed": int(args.seed),
        "alpha": float(args.alpha), "gamma": float(args.gamma),
        "epsilon": float(args.epsilon), "epsilon_final": float(args.epsilon_final),
        "epsilon_decay": int(args.epsilon_decay),
        "algorithm": args.algorithm, "lam": float(args.lam),
        "max_seconds": float(args.max_seconds), "carry_back": not args.no_carry_back,
        "tracking": args.tracking,
        "target_band_cm": [float(v) for v in args.target_band],
    }
    for k, lo, hi in (("alpha", 0, 1), ("gamma", 0, 1), ("epsilon", 0, 1),
                      ("epsilon_final", 0, 1), ("lam", 0, 1), ("max_seconds", 1, 600)):
        if not lo <= s[k] <= hi:
            raise ValueError(f"--{k.replace('_', '-')} must be in [{lo}, {hi}], got {s[k]}")
    if not 1 <= s["epsilon_decay"] <= 100_000:
        raise ValueError(f"--epsilon-decay must be in [1, 100000], got {s['epsilon_decay']}")
    if s["seed"] < 0:
        raise ValueError(f"--seed must be >= 0, got {s['seed']}")
    field_of(s)  # checks --target-band
    return s


#: The field's own target band in cm (the three boundary cells centred on the start row):
#: ``--target-band``'s default, and the band of runs whose settings predate the option.
LEGACY_TARGET_BAND_CM = [round(TARGET_Y_MIN * 100, 6), round(TARGET_Y_MAX * 100, 6)]


def field_of(settings: dict):
    """The training field of a run: the paper's, with the run's target band."""
    from gaitcore.sim.platform.field import DEFAULT_FIELD

    lo, hi = settings.get("target_band_cm", LEGACY_TARGET_BAND_CM)
    width = DEFAULT_FIELD.width * 100
    if not (0 <= lo < hi <= width):
        raise ValueError(f"--target-band must be LO HI in cm with 0 <= LO < HI <= "
                         f"{width:.0f}, got {lo} {hi}")
    return replace(DEFAULT_FIELD, target_y=(lo / 100, hi / 100))


def controller_config(settings: dict, epsilon: float):
    from gaitcore.golden.controller import ControllerConfig
    from gaitcore.golden.learner import LearnerParams
    from gaitcore.sim.humanoid.walker import WALK_GAIT

    lp = LearnerParams(alpha=settings["alpha"], gamma=settings["gamma"], lam=settings["lam"],
                       epsilon=epsilon, algorithm=ALGORITHMS[settings["algorithm"]])
    return ControllerConfig(gait=WALK_GAIT, learner=lp,
                            lfsr_seed=(settings["seed"] * 2654435761 + 1) % (2**32 - 1) + 1)


def epsilon_at(settings: dict, episode: int) -> float:
    """Linear decay from --epsilon to --epsilon-final over --epsilon-decay episodes (not
    tied to --episodes, so a run resumed with more episodes keeps its schedule)."""
    e0, e1 = settings["epsilon"], settings["epsilon_final"]
    span = max(1, settings["epsilon_decay"])
    return e1 if episode >= span else e0 + (e1 - e0) * episode / span


def episode_seed(settings: dict, episode: int) -> int:
    return (settings["seed"] * 1_000_003 + episode * 7919 + 17) % (2**31 - 1)


# --- checkpoints -------------------------------------------------------------------------

def save_checkpoint(out: Path, learner, episodes_done: int, rows: list[dict],
                    paths: list[np.ndarray]) -> None:
    buf = io.BytesIO()
    trace = np.array(getattr(learner, "trace_list", []), dtype=np.float64).reshape(-1, 3)
    np.savez(buf, q=np.asarray(learner.q), trace=trace,
             paths=np.array(paths, dtype=object) if paths else np.zeros(0), allow_pickle=True)
    atomic_write_bytes(out / "checkpoint.npz", buf.getvalue())
    atomic_write_json(out / "checkpoint.json", {
        "episodes_done": episodes_done, "timer": int(learner.timer),
        "lfsr": int(learner.lfsr), "rows": rows})


def load_checkpoint(out: Path, learner):
    meta = json.loads((out / "checkpoint.json").read_text())
    with np.load(out / "checkpoint.npz", allow_pickle=True) as z:
        q = z["q"]
        learner.q = q.astype(learner.q.dtype).copy()
        if hasattr(learner, "trace_list"):
            learner.trace_list = [[int(s), int(a), type(learner.q.flat[0].item())(e)]
                                  for s, a, e in z["trace"]]
        paths = list(z["paths"]) if z["paths"].size else []
    learner.timer = meta["timer"]
    learner.lfsr = meta["lfsr"]
    return meta["episodes_done"], meta["rows"], paths


# --- the run -------------------------------------------------------------------------------

def prepare_out(out: Path, settings: dict, resume: bool) -> bool:
    """Check the run folder; return True if a checkpoint is to be resumed."""
    from gaitcore.files import ensure_out_dir

    ensure_out_dir(out, "--out")
    sfile = out / SETTINGS_FILE
    if sfile.exists():
        old = json.loads(sfile.read_text())
        old.setdefault("target_band_cm", LEGACY_TARGET_BAND_CM)
        if old != settings:
            diff = {k: (old.get(k), settings.get(k)) for k in set(old) | set(settings)
                    if old.get(k) != settings.get(k)}
            raise ValueError(f"--out {out} holds a run with other settings "
                             f"(was, now: {diff}); choose another folder")
        if not resume:
            raise ValueError(f"--out {out} already holds this run; pass --resume to go on "
                             f"with it, or choose another folder")
        return (out / "checkpoint.json").exists()
    if resume:
        raise ValueError(f"--resume: {out} holds no run to resume")
    atomic_write_json(sfile, settings)
    return False


def train(settings: dict, episodes: int, out: Path, resume: bool = False,
          progress: bool = True, log=print) -> list[dict]:
    from gaitcore.cosim.loop import ModelPort, run_episode, run_sync
    from gaitcore.cosim.plant import Plant
    from gaitcore.sim.humanoid.walker import WALK_GAIT

    if settings["backend"] not in TRAIN_BACKENDS:
        raise ValueError(f"--backend: training runs on {', '.join(TRAIN_BACKENDS)} (the "
                         f"hardware backends are bit-identical to fixed and run with "
                         f"`gaitcore walk`); got {settings['backend']!r}")
    if not 1 <= episodes <= 100_000:
        raise ValueError(f"--episodes must be in [1, 100000], got {episodes}")
    out = Path(out)
    instance = robot_instance(settings["robot"])
    resuming = prepare_out(out, settings, resume)
    port = ModelPort(settings["backend"], controller_config(settings, settings["epsilon"]))
    rows: list[dict] = []
    paths: list[np.ndarray] = []
    done = 0
    if resuming:
        done, rows, paths = load_checkpoint(out, port.learner)
        log(f"resuming {out} after episode {done}")
    plant = Plant(instance, WALK_GAIT, tracking=settings["tracking"], field=field_of(settings))
    tick_hz = WALK_GAIT.tick_rate
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=episodes, initial=done, unit="episode", desc=f"train {out.name}")
    try:
        for ep in range(done, episodes):
            eps = epsilon_at(settings, ep)
            port.learner.set_params(replace(port.learner.params, epsilon=eps))
            t0 = time.perf_counter()
            res = run_sync(run_episode(plant, port, ep, episode_seed(settings, ep),
                                       max_ticks=int(settings["max_seconds"] * tick_hz),
                                       carry_back=settings["carry_back"]))
            row = res.row()
            row["epsilon"] = eps
            row["wall_s"] = round(time.perf_counter() - t0, 3)
            rows.append(row)
            paths.append(res.path[::5].astype(np.float32))
            save_checkpoint(out, port.learner, ep + 1, rows, paths)
            write_metrics(out, rows)
            if bar is not None:
                bar.set_postfix(outcome=row["outcome"], x=f"{row['walking_distance_m']:.2f}",
                                dy=f"{row['lateral_offset_m']:.3f}")
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        plant.close()
    write_qtable(out, port.q_codes())
    from gaitcore.cosim.report import write_report
    write_report(out, rows, paths, port.q_codes(), settings)
    return rows


METRIC_KEYS = ("episode", "outcome", "walking_distance_m", "lateral_offset_m",
               "mean_path_deviation_m", "reward", "decisions", "duration_s", "ticks",
               "epsilon", "start_x_m", "start_y_m", "end_x_m", "end_y_m", "wall_s")


def write_metrics(out: Path, rows: list[dict]) -> None:
    atomic_write_json(out / "episodes.json", rows)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=METRIC_KEYS, extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    atomic_write_text(out / "episodes.csv", buf.getvalue())


def write_qtable(out: Path, q_codes: np.ndarray) -> None:
    """The final Q-table as CSV: one row per state (0..59), values as numbers and codes."""
    from gaitcore.golden.learner import Q_FMT
    from gaitcore.golden.shared.actions import ACTION_PHI

    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["state"] + [f"phi{p:+d}" for p in ACTION_PHI]
               + [f"code_phi{p:+d}" for p in ACTION_PHI])
    for s, row in enumerate(q_codes):
        w.writerow([s] + [f"{Q_FMT.to_float(int(c)):.6f}" for c in row] + [int(c) for c in row])
    atomic_write_text(out / "qtable.csv", buf.getvalue())


def read_qtable(path) -> np.ndarray:
    """Q-table codes from a ``qtable.csv`` (refuses a file of the wrong shape or format)."""
    from gaitcore.golden.learner import Q_FMT, LearnerConfig
    from gaitcore.golden.shared.actions import ACTION_PHI

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"--qtable: no file {path}")
    n_s, n_a = LearnerConfig().n_states, len(ACTION_PHI)
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    want = ["state"] + [f"phi{p:+d}" for p in ACTION_PHI] + [f"code_phi{p:+d}"
                                                              for p in ACTION_PHI]
    if not rows or rows[0] != want:
        raise ValueError(f"--qtable: {path} is not a gaitcore Q-table (header must be "
                         f"{','.join(want)})")
    if len(rows) - 1 != n_s or any(len(r) != len(want) for r in rows[1:]):
        raise ValueError(f"--qtable: {path} must hold {n_s} rows of {len(want)} columns")
    try:
        codes = np.array([[int(v) for v in r[1 + n_a:]] for r in rows[1:]], dtype=np.int64)
    except ValueError:
        raise ValueError(f"--qtable: {path} has a non-integer code") from None
    Q_FMT.check_code(codes, "--qtable code")
    return codes


def configure(parser):
    parser.add_argument("--episodes", type=int, required=True, help="episodes to run in all")
    parser.add_argument("--backend", default="fixed", choices=BACKENDS,
                        help="controller model: fixed (bit-true, default) or float")
    parser.add_argument("--robot", default="default",
                        help="robot instance: a name in sim/humanoid/robots or a TOML path")
    parser.add_argument("--seed", type=int, default=1, help="run seed (default 1)")
    parser.add_argument("--out", required=True, help="run folder, e.g. runs/NAME")
    parser.add_argument("--resume", action="store_true", help="go on with an interrupted run")
    parser.add_argument("--alpha", type=float, default=0.3)
    parser.add_argument("--gamma", type=float, default=0.9)
    parser.add_argument("--epsilon", type=float, default=0.2,
                        help="initial exploration rate (decays to --epsilon-final)")
    parser.add_argument("--epsilon-final", type=float, default=0.0)
    parser.add_argument("--epsilon-decay", type=int, default=200,
                        help="episodes over which epsilon falls to --epsilon-final (200)")
    parser.add_argument("--algorithm", default="q", choices=sorted(ALGORITHMS))
    parser.add_argument("--lam", type=float, default=0.0, help="lambda of the trace variants")
    parser.add_argument("--max-seconds", type=float, default=60.0,
                        help="longest walk of an episode (s of simulated time)")
    parser.add_argument("--no-carry-back", action="store_true",
                        help="place the robot on the start cell instead of having the "
                             "platform carry it back")
    parser.add_argument("--tracking", default="ideal", choices=("ideal", "camera"))
    parser.add_argument("--target-band", type=float, nargs=2, metavar=("LO", "HI"),
                        default=LEGACY_TARGET_BAND_CM,
                        help="target region across the field past the target line, "
                             "LO <= y < HI in cm (default 34 85: three cells; 51 68 is "
                             "the one cell centred on the start row)")
    parser.add_argument("--no-progress", action="store_true")


def run(args) -> int:
    settings = settings_from_args(args)
    rows = train(settings, args.episodes, Path(args.out), resume=args.resume,
                 progress=not args.no_progress)
    print(f"{len(rows)} episodes; report: {Path(args.out) / 'report.md'}")
    return 0
