"""Collect the strong-drift family's training runs into the issue-19 summary.

Usage (after the runs, one per robot, made with the documented protocol)::

    for r in s0 s5 ...; do
      .venv/bin/gaitcore train --episodes 300 --robot strong_drift/$r --seed 1 --out runs/strong/$r
    done
    .venv/bin/python scripts/strong_drift_summary.py runs/strong \
        --out docs/results/strong_drift/paper_state

Copies each finished run's report, stages, per-episode CSV and path plot into ``--out/<robot>/``
and writes ``--out/summary.json``: per robot the final stage's figures and whether it meets
the three goals (walking distance >= 195 cm, lateral offset <= 5 cm, >= 90 % at the
target), and the share over the robots run: ``strong_drift_share_meeting_goals_paper_state``
for runs of the paper's state, ``strong_drift_share_meeting_goals`` for runs of the extended
state (``--state cell-heading``), ``strong_drift_share_meeting_goals_row_heading`` for runs
of the row and the heading (``--state row-heading``); runs with an action table of their own (``--actions``,
e.g. the trim's of ``gaitcore trim``) add ``_trimmed_actions`` to the key and list each
robot's table.  A run that has not finished its episodes is listed as unfinished and left
out of the share.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tomllib
from pathlib import Path

from gaitcore.files import atomic_write_json
from gaitcore.golden.shared.actions import ACTION_PHI

GOALS = {"walking_distance_cm": 195.0, "lateral_offset_cm": 5.0, "target_fraction": 0.90}
COPY = ("report.md", "stages.json", "episodes.csv", "paths_by_stage.png", "settings.json")


#: A run's ``state`` setting: how the summary names it and the key its share goes under
#: (issue 19's names).
STATES = {"cell": ("paper 000 (the robot's cell, 60 states)",
                   "strong_drift_share_meeting_goals_paper_state"),
          "cell-heading": ("extended (the cell and the camera's heading bin)",
                           "strong_drift_share_meeting_goals"),
          "row-heading": ("extended, rows (the cell's row and the camera's heading bin)",
                          "strong_drift_share_meeting_goals_row_heading")}


def meets_goals(final: dict) -> bool:
    return (final["walking_distance_cm"] >= GOALS["walking_distance_cm"]
            and final["lateral_offset_cm"] <= GOALS["lateral_offset_cm"]
            and final["target_fraction"] >= GOALS["target_fraction"])


def summarise(runs: Path, out: Path) -> dict:
    rows, unfinished = [], []
    for run in sorted(p for p in runs.iterdir() if (p / "run.toml").is_file()):
        episodes = tomllib.loads((run / "run.toml").read_text()).get("episodes")
        done = len((run / "episodes.csv").read_text().splitlines()) - 1 \
            if (run / "episodes.csv").is_file() else 0
        if not (run / "stages.json").is_file() or done < episodes:
            unfinished.append({"robot": run.name, "episodes_done": done})
            continue
        final = next(s for s in json.loads((run / "stages.json").read_text())
                     if s["stage"] == "final")
        dest = out / run.name
        dest.mkdir(parents=True, exist_ok=True)
        for name in COPY:
            shutil.copyfile(run / name, dest / name)
        rows.append({"robot": run.name, "episodes": episodes,
                     **{k: round(final[k], 4) for k in ("walking_distance_cm",
                                                         "lateral_offset_cm",
                                                         "mean_path_deviation_cm",
                                                         "target_fraction",
                                                         "fall_fraction")},
                     "meets_goals": meets_goals(final)})
        actions = json.loads((run / "settings.json").read_text()).get("actions_deg",
                                                                     list(ACTION_PHI))
        if list(actions) != list(ACTION_PHI):
            rows[-1]["actions_deg"] = list(actions)
    share = (sum(r["meets_goals"] for r in rows) / len(rows)) if rows else None
    own = {"actions_deg" in r for r in rows}
    if len(own) > 1:
        raise ValueError("runs: some runs have paper 000's actions and some their own; one "
                         "summary is of one kind")
    states = {json.loads((out / r["robot"] / "settings.json").read_text()).get("state", "cell")
              for r in rows}
    if len(states) > 1:
        raise ValueError(f"runs: the runs have different states {sorted(states)}; one "
                         f"summary is of one state")
    state = states.pop() if states else "cell"
    trimmed = own == {True}
    summary = {"state": STATES[state][0], "goals": GOALS,
               "actions": "each robot's own table (actions_deg)" if trimmed else
                          "paper 000's nine",
               "robots_run": len(rows), "robots": rows, "unfinished": unfinished,
               STATES[state][1] + ("_trimmed_actions" if trimmed else ""): share}
    atomic_write_json(out / "summary.json", summary)
    return summary


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", type=Path, help="folder of run folders, one per robot")
    ap.add_argument("--out", type=Path, required=True, help="results folder")
    args = ap.parse_args(argv)
    if not args.runs.is_dir():
        ap.error(f"runs: {args.runs} is not a folder")
    s = summarise(args.runs, args.out)
    for r in s["robots"]:
        print(f"| {r['robot']} | {r['walking_distance_cm']:.1f} | {r['lateral_offset_cm']:.1f} "
              f"| {r['mean_path_deviation_cm']:.1f} | {100 * r['target_fraction']:.0f} % "
              f"| {100 * r['fall_fraction']:.0f} % | {'yes' if r['meets_goals'] else 'no'} |")
    key = next(k for k in s if k.startswith("strong_drift_share"))
    print(f"share meeting goals ({key}): {s[key]} of "
          f"{s['robots_run']} run; unfinished: {s['unfinished']}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
