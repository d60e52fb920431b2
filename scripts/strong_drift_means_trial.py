"""Issue 19's trials of other means on the strongly drifting robots, patched in this process.

Two means, each switched on only inside this script's own process (the library's defaults,
the paper-000 formulation, are untouched), on the documented protocol (``gaitcore train``'s
``results`` preset, 300 episodes, ``--seed 1``, the fixed bit-true backend), in an ordinary
run folder (``--episodes`` more than the folder holds goes on from its checkpoint):

* ``--shape W_ROW,W_HEAD``: potential-based reward shaping (Ng, Harada and Russell 1999),
  ``F = gamma * Phi(s') - Phi(s)`` with ``Phi(terminal) = 0``, which leaves the optimal
  policy unchanged.  ``Phi(s) = -W_ROW * |dy - 2| - W_HEAD * |bin - centre bin|`` of the
  state ``s = cell + 60 * bin`` (``cell = 12 * dy + dx``, start row 2; the heading term is 0
  for the paper's state).  The bit-true learner forms a decision's reward in
  ``LearnerBitTrue.reward`` (0 for ``NORMAL``, -1 for ``DANGER``, 60/t for ``TARGET``); the
  patch adds ``F``, rounded to a ``learner_reward`` code with the learner's own gamma code,
  to that code, saturated as the format saturates.
* ``--actions PHI,...``: a wider action set in place of ``ACTION_PHI`` (-7..+7 degrees,
  nine values; the Q-table's ``Cat(a, s)`` layout has room for 16).  Now ``gaitcore train
  --actions``'s setting (the controller's phi ROM, the learner's ``n_actions``, the gait's
  ``phi_max`` widened); the committed trial runs patched ``ACTION_PHI`` in every module
  that read it before the setting existed, to the same controller.  The middle value must
  be 0 here (the tie rule's first action, so an empty row walks straight).

Subcommands::

    # constant-phi walks with a wider set (as scripts/strong_drift_constant_phi.py)
    .venv/bin/python scripts/strong_drift_means_trial.py walks \\
        --actions=-14,-12,-10,-7,0,7,10,12,14 --robots s0,s10,s11,s16 --json runs/means/walks.json
    # a learning run with one or both means
    .venv/bin/python scripts/strong_drift_means_trial.py train --robot strong_drift/s13 \\
        --state cell-heading --shape 0.1,0.1 --out runs/means/s13_shape
    # collect finished runs (small files) beside the committed paper-state and heading runs
    .venv/bin/python scripts/strong_drift_means_trial.py summary runs/means \\
        --out docs/results/strong_drift/means_trial

Each run folder gets ``trial.json`` (the means, so a resume cannot mix them) and, at the
end, the final-stage figures of episodes ``[--stage-from, --episodes)`` in it.
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import json
import shutil
import tomllib
from pathlib import Path

from gaitcore.cosim.experiments.straight_walk import settings as settings_module
from gaitcore.cosim.experiments.straight_walk import train as train_module
from gaitcore.cosim.experiments.straight_walk.report import stage_figures
from gaitcore.files import atomic_write_json, atomic_write_text
from gaitcore.golden import learner_bittrue
from gaitcore.golden.learner import REWARD_FMT
from gaitcore.golden.shared.actions import check_actions as golden_check_actions
from gaitcore.sim.humanoid.walker import WALK_GAIT

CELLS = 60          # the paper's field: 12 x 5 state cells
CELLS_X = 12
START_ROW = 2       # the start cell (25.5, 59.5) cm lies in the middle row
GOALS = {"walking_distance_cm": 195.0, "lateral_offset_cm": 5.0, "target_fraction": 0.90}
COPY = ("report.md", "stages.json", "episodes.csv", "paths_by_stage.png", "settings.json",
        "trial.json")
HERE = Path(__file__).resolve().parent
RESULTS = HERE.parent / "docs" / "results" / "strong_drift"


# --- (a) potential-based shaping --------------------------------------------------------
def potential(s: int, w_row: float, w_head: float, n_bins: int) -> float:
    """Phi(s) of state ``s = cell + 60 * bin``: minus the weighted rows off the start row
    and bins off the centre bin (``n_bins // 2``; the heading term vanishes for one bin)."""
    cell, b = int(s) % CELLS, int(s) // CELLS
    return -w_row * abs(cell // CELLS_X - START_ROW) - w_head * abs(b - n_bins // 2)


def shaping_code(s: int, s_next: int, terminal: bool, gamma: float, w_row: float,
                 w_head: float, n_bins: int) -> int:
    """F = gamma * Phi(s') - Phi(s) (Phi(terminal) = 0) as a ``learner_reward`` code."""
    nxt = 0.0 if terminal else gamma * potential(s_next, w_row, w_head, n_bins)
    return int(REWARD_FMT.to_int(nxt - potential(s, w_row, w_head, n_bins)))


def patch_shaping(w_row: float, w_head: float, n_bins: int) -> None:
    """This process's bit-true learner sees r + F for every update (NORMAL and terminal)."""
    base_reward = learner_bittrue.LearnerBitTrue.reward

    def reward(self, x):
        gamma = self.gamma / 2 ** learner_bittrue.PARAM_FMT.frac_bits
        f = shaping_code(x.s, x.s_next, x.is_terminal(), gamma, w_row, w_head, n_bins)
        return int(REWARD_FMT.saturate(base_reward(self, x) + f))
    learner_bittrue.LearnerBitTrue.reward = reward


# --- (b) a wider action set --------------------------------------------------------------
def check_actions(phis) -> tuple[int, ...]:
    """gaitcore's check of an action table, and this trial's own rule: the middle value 0."""
    phis = golden_check_actions(phis, "--actions")
    if phis[len(phis) // 2] != 0:
        raise ValueError(f"--actions: the middle value (index {len(phis) // 2}, the tie "
                         f"rule's first) must be 0, got {phis}")
    return phis


def parse_floats(text: str, n: int, what: str) -> list[float]:
    vals = [float(v) for v in text.split(",")]
    if len(vals) != n:
        raise SystemExit(f"{what}: {n} comma-separated numbers, got {text!r}")
    return vals


# --- subcommands -------------------------------------------------------------------------
def cmd_walks(args) -> int:
    spec = importlib.util.spec_from_file_location("constant_phi",
                                                  HERE / "strong_drift_constant_phi.py")
    constant_phi = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(constant_phi)
    phis = [int(v) for v in args.actions.split(",")]
    if any(b <= a for a, b in zip(phis, phis[1:])):
        raise SystemExit("--actions must be strictly increasing")
    top = float(max(abs(p) for p in phis))
    if top > WALK_GAIT.phi_max:
        object.__setattr__(WALK_GAIT, "phi_max", top)
    constant_phi.ACTION_PHI = tuple(phis)
    out = []
    for r in args.robots.split(","):
        m = constant_phi.measure(r, args.cycles, args.seed, args.tol)
        out.append(m)
        lo, hi = m["turn_range_deg_per_cycle"] or (float("nan"), float("nan"))
        by = ", ".join(f"{x['phi']:+d}: {x['turn_deg_per_cycle']:+.2f}"
                       f"{' FELL' if x['fell'] else ''}" for x in m["by_phi"])
        print(f"{r:>4}: {lo:+.2f} .. {hi:+.2f}, {'bracketed' if m['bracketed'] else 'NOT'}; "
              f"{by}", flush=True)
    atomic_write_json(args.json, {"action_phi_deg": phis, "cycles": args.cycles,
                                  "seed": args.seed, "tol_deg_per_cycle": args.tol,
                                  "phi_max_deg": WALK_GAIT.phi_max, "robots": out})
    return 0


def cmd_train(args) -> int:
    if not 0 <= args.stage_from < args.episodes:
        raise SystemExit("--stage-from must be in [0, --episodes)")
    settings = dict(settings_module.PRESETS["results"], robot=args.robot, seed=args.seed)
    if args.state == "cell-heading":
        settings.update(state="cell-heading")
    settings_module.check_settings(settings)
    n_bins = settings_module.n_states_of(settings) // CELLS
    trial = {"robot": args.robot, "state": args.state, "seed": args.seed,
             "shape": None, "actions_deg": None}
    if args.shape:
        w_row, w_head = parse_floats(args.shape, 2, "--shape")
        if not (0 <= w_row <= 1 and 0 <= w_head <= 1):
            raise SystemExit("--shape: weights in [0, 1]")
        patch_shaping(w_row, w_head, n_bins)
        trial["shape"] = {"w_row": w_row, "w_head": w_head, "n_bins": n_bins,
                          "start_row": START_ROW, "centre_bin": n_bins // 2}
    if args.actions:
        try:
            phis = check_actions(args.actions.split(","))
        except ValueError as exc:
            raise SystemExit(str(exc)) from None
        # The action table is a setting now (gaitcore train --actions); the trial runs
        # committed before it patched ACTION_PHI here, to the same controller.
        settings["actions_deg"] = list(phis)
        trial["actions_deg"] = list(phis)
        trial["phi_max_deg"] = settings_module.gait_for(phis).phi_max
    args.out.mkdir(parents=True, exist_ok=True)
    tfile = args.out / "trial.json"
    resume = (args.out / "checkpoint.npz").is_file()
    if resume and tfile.is_file():
        old = {k: v for k, v in json.loads(tfile.read_text()).items() if k in trial}
        if old != trial:
            raise SystemExit(f"{tfile}: the folder's means {old} are not these {trial}")
    atomic_write_json(tfile, trial)
    rows = train_module.train(settings, args.episodes, args.out, resume=resume, progress=True)
    trial.update(episodes=len(rows), stage=[args.stage_from, args.episodes],
                 figures=stage_figures(rows[args.stage_from:args.episodes]))
    atomic_write_json(tfile, trial)
    return 0


def meets_goals(f: dict) -> bool:
    return (f["walking_distance_cm"] >= GOALS["walking_distance_cm"]
            and f["lateral_offset_cm"] <= GOALS["lateral_offset_cm"]
            and f["target_fraction"] >= GOALS["target_fraction"])


def means_label(t: dict) -> str:
    parts = []
    if t.get("shape"):
        parts.append(f"shaping {t['shape']['w_row']:g}/{t['shape']['w_head']:g}")
    if t.get("actions_deg"):
        parts.append(f"{len(t['actions_deg'])} actions (+-{max(t['actions_deg'])})")
    return " + ".join(parts) + f", {'heading' if t['state'] == 'cell-heading' else 'paper'} state"


def committed(kind: str, robot: str) -> dict | None:
    path = RESULTS / kind / "summary.json"
    if not path.is_file():
        return None
    row = next((r for r in json.loads(path.read_text())["robots"] if r["robot"] == robot),
               None)
    return row and {**row, "first_target": first_target(read_episodes(RESULTS / kind / robot))}


FIG = ("walking_distance_cm", "lateral_offset_cm", "mean_path_deviation_cm",
       "target_fraction", "fall_fraction")


def read_episodes(run: Path) -> list[dict]:
    """A run folder's episodes.csv as rows stage_figures reads."""
    path = run / "episodes.csv"
    if not path.is_file():
        return []
    with path.open(newline="") as f:
        return [{**r, **{k: float(r[k]) for k in ("walking_distance_m", "lateral_offset_m",
                                                 "mean_path_deviation_m", "reward")}}
                for r in csv.DictReader(f)]


def first_target(rows: list[dict]) -> int | None:
    """The first episode that reached the target (None: none did)."""
    return next((int(r["episode"]) for r in rows if r["outcome"] == "target"), None)


def cmd_summary(args) -> int:
    rows, unfinished = [], []
    for run in sorted(p for p in args.runs.iterdir() if (p / "trial.json").is_file()):
        trial = json.loads((run / "trial.json").read_text())
        want = tomllib.loads((run / "run.toml").read_text()).get("episodes") \
            if (run / "run.toml").is_file() else None
        done = len((run / "episodes.csv").read_text().splitlines()) - 1 \
            if (run / "episodes.csv").is_file() else 0
        if "figures" not in trial or not (run / "stages.json").is_file():
            eps = read_episodes(run)
            part = eps[200:]
            unfinished.append({"run": run.name, "robot": trial["robot"].split("/")[-1],
                               "means": means_label(trial), "episodes_done": done,
                               "episodes": want, "first_target": first_target(eps),
                               "from_200_so_far": ({"count": len(part),
                                                    **stage_figures(part)} if part else None)})
            continue
        dest = args.out / run.name
        dest.mkdir(parents=True, exist_ok=True)
        for name in COPY:
            shutil.copyfile(run / name, dest / name)
        final = next(s for s in json.loads((run / "stages.json").read_text())
                     if s["stage"] == "final")
        robot = trial["robot"].split("/")[-1]
        rows.append({"run": run.name, "robot": robot, "means": means_label(trial),
                     "trial": {k: trial[k] for k in ("state", "seed", "shape", "actions_deg")},
                     "episodes": trial["episodes"],
                     "first_target": first_target(read_episodes(run)),
                     **{k: round(final[k], 4) for k in FIG},
                     "meets_goals": meets_goals(final),
                     "paper_state": committed("paper_state", robot),
                     "heading_state": committed("heading", robot)})
    atomic_write_json(args.out / "summary.json", {
        "what": "trials, patched in scripts/strong_drift_means_trial.py's own process; one "
                "run seed each; final stage of the documented protocol",
        "goals": GOALS, "runs": rows, "unfinished": unfinished})
    lines = ["# Trials of other means (issue 19)", "",
             "Patched in `scripts/strong_drift_means_trial.py`'s process, one run seed each; "
             "final stage (episodes 200-299).", "",
             "| robot | run | walking distance (cm) | lateral offset (cm) | mean path "
             "deviation (cm) | reached target | fell | meets the goals | first target "
             "(episode) |",
             "|---|---|---|---|---|---|---|---|---|"]

    def line(robot, what, f, meets, first):
        return (f"| {robot} | {what} | {f['walking_distance_cm']:.1f} | "
                f"{f['lateral_offset_cm']:.1f} | {f['mean_path_deviation_cm']:.1f} | "
                f"{100 * f['target_fraction']:.0f} % | {100 * f['fall_fraction']:.0f} % | "
                f"{'yes' if meets else 'no'} | {'none' if first is None else first} |")
    for r in rows:
        for name, key in (("paper state (committed)", "paper_state"),
                          ("heading state (committed)", "heading_state")):
            if r[key]:
                lines.append(line(r["robot"], name, r[key], r[key]["meets_goals"],
                                  r[key]["first_target"]))
        lines.append(line(r["robot"], f"**{r['means']}**", r, r["meets_goals"],
                          r["first_target"]))
    for u in unfinished:
        f = u["from_200_so_far"]
        if f:
            lines.append(line(u["robot"], f"{u['means']}: unfinished, episodes 200-"
                              f"{199 + f['count']} of {u['episodes_done']} done", f, False,
                              u["first_target"]))
        else:
            lines.append(f"| {u['robot']} | {u['means']}: unfinished, {u['episodes_done']} "
                         f"of {u['episodes']} episodes | | | | | | | |")
    atomic_write_text(args.out / "table.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("walks", help="constant-phi walks with a given action set")
    w.add_argument("--actions", required=True, help="phi values, degrees, comma-separated")
    w.add_argument("--robots", default="s0,s10,s11,s16")
    w.add_argument("--cycles", type=int, default=20)
    w.add_argument("--seed", type=int, default=0)
    w.add_argument("--tol", type=float, default=0.1)
    w.add_argument("--json", type=Path, required=True)
    t = sub.add_parser("train", help="a learning run with the means switched on")
    t.add_argument("--robot", required=True, help="robot config, e.g. strong_drift/s13")
    t.add_argument("--out", type=Path, required=True, help="the run folder")
    t.add_argument("--episodes", type=int, default=300)
    t.add_argument("--seed", type=int, default=1)
    t.add_argument("--state", choices=settings_module.STATES, default="cell")
    t.add_argument("--shape", help="W_ROW,W_HEAD: potential-based shaping weights")
    t.add_argument("--actions", help="phi values, degrees, comma-separated (middle one 0)")
    t.add_argument("--stage-from", type=int, default=200)
    s = sub.add_parser("summary", help="collect finished runs into --out")
    s.add_argument("runs", type=Path)
    s.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    return {"walks": cmd_walks, "train": cmd_train, "summary": cmd_summary}[args.cmd](args)


if __name__ == "__main__":
    raise SystemExit(main())
