"""The feasibility search with the float gait's mid-swing re-plan (docs/push-recovery.md,
"Re-planning the stride mid-step") into a JSON file:

    python scripts/push_oracle_replan.py OUT.json [--scales 0.5 0.75 1.0] [--delay 1]
        [--mode both] [--phases-1 0.1 0.3 0.5 0.7 0.9] [--cut TICKS]

A sequence is (re-plan of the step the hit falls in, ``delay`` ticks after the hit; stride
of the first step after the hit; of the second), each over 0, 0.1, 0.2, 0.3 m, depth first
with the fall-time pruning of ``oracle.search``.  ``--cut N``: the re-planned step also ends
N ticks after the re-plan (``LoopConfig.replan_ticks``, the support exchange brought
forward) when that is sooner.  Its rows with a first entry 0 are the
runs without a re-plan (the same runs as ``scripts/push_oracle.py``'s depth-2 search).
Rows already in OUT.json (same scale, phase, delay, mode) are kept and not rerun, so the
command can be repeated with more scales.  ``--table`` prints OUT.json's rows as the
markdown table of docs/push-recovery.md and runs nothing.
"""

import argparse
import dataclasses
import json
import time
from pathlib import Path

from gaitcore.cosim.experiments.push_recovery import oracle as O
from gaitcore.cosim.experiments.push_recovery.loop import LoopConfig
from gaitcore.files import atomic_write_json

GRID = (0.0, 0.1, 0.2, 0.3)
COMMAND = "nice .venv/bin/python scripts/push_oracle_replan.py"


def summary(trials):
    plain = [t for t in trials if t.strides[0] == 0.0]
    in_place = next(t for t in trials if not any(t.strides))
    return {
        "falls_in_place_after_s": in_place.fall_after_s,
        "impulse_in_place_ns": in_place.impulse_ns,
        "survivors_without_replan": [list(t.strides[1:]) for t in plain if t.survived],
        "survivors_with_replan": [list(t.strides) for t in trials
                                  if t.survived and t.strides[0] != 0.0],
        "impulse_range_ns": [min(t.impulse_ns for t in trials),
                             max(t.impulse_ns for t in trials)],
        "impulse_survived_ns": [t.impulse_ns for t in trials if t.survived],
        "runs": len(trials),
    }


def _seqs(seqs):
    return ", ".join("(" + ", ".join(f"{v:g}" for v in q) + ")" for q in seqs) or "none"


def table(rows):
    """The rows as docs/push-recovery.md's table, sorted by mode, cut, scale, phase."""
    out = ["| re-plan | mass scale | hit phase | impulse in place (x, N s) | falls walking in "
           "place (s after hit) | runs | survivors without re-plan (next, second step) | "
           "survivors with re-plan (re-plan, next, second) | largest impulse in a surviving run "
           "(x, N s) |", "|---|---|---|---|---|---|---|---|---|"]
    key = lambda r: (r["mode"], r.get("cut") or 0, r["delay"], r["mass_scale"], r["phase"])
    for r in sorted(rows, key=key):
        how = f"{r['mode']}, {r['delay']} tick" + ("" if r.get("cut") is None
                                                   else f", cut {r['cut']}")
        best = max(r["impulse_survived_ns"], default=None)
        out.append(f"| {how} | {r['mass_scale']:g} | {r['phase']:g} | "
                   f"{r['impulse_in_place_ns']:.2f} | {r['falls_in_place_after_s']:.2f} | "
                   f"{r['runs']} | {_seqs(r['survivors_without_replan'])} | "
                   f"{_seqs(r['survivors_with_replan'])} | "
                   f"{'-' if best is None else f'{best:.2f}'} |")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--scales", type=float, nargs="+", default=[0.5, 0.75, 1.0])
    ap.add_argument("--phases", type=float, nargs="+", default=[0.3, 0.7],
                    help="hit phases for scales below 1")
    ap.add_argument("--phases-1", type=float, nargs="+", default=[0.1, 0.3, 0.5, 0.7, 0.9],
                    help="hit phases for scale 1 and above")
    ap.add_argument("--delay", type=int, default=1, help="ticks from the hit to the re-plan")
    ap.add_argument("--mode", default="both", choices=["both", "swing"])
    ap.add_argument("--cut", type=int, default=None,
                    help="the re-planned step ends this many ticks after the re-plan")
    ap.add_argument("--hold", type=float, default=2.5)
    ap.add_argument("--table", action="store_true", help="print OUT.json as a table")
    a = ap.parse_args()
    doc = json.loads(a.out.read_text()) if a.out.exists() else {"rows": []}
    if a.table:
        print(table(doc["rows"]))
        return
    doc["command"] = COMMAND + " " + str(a.out) + " [options per row]"
    doc["grid"] = list(GRID)
    done = {(r["mass_scale"], r["phase"], r["delay"], r["mode"], r.get("cut"))
            for r in doc["rows"]}
    for ms in a.scales:
        for ph in (a.phases_1 if ms >= 1.0 else a.phases):
            key = (ms, ph, a.delay, a.mode, a.cut)
            if key in done:
                continue
            c = LoopConfig(mass_scale=ms, replan=a.mode, replan_ticks=a.cut)
            hit = O.hit_time(c, ph)
            t0 = time.process_time()
            trials = O.search(c, hit, GRID, depth=3, hold_s=a.hold, replan_delay=a.delay)
            row = {"mass_scale": ms, "phase": ph, "delay": a.delay, "mode": a.mode,
                   "cut": a.cut,
                   "hit_s": hit, "cpu_s": round(time.process_time() - t0, 1),
                   **summary(trials),
                   "command": (f"{COMMAND} {a.out} --scales {ms} --phases {ph} "
                               f"--phases-1 {ph} --delay {a.delay} --mode {a.mode}"
                               + ("" if a.cut is None else f" --cut {a.cut}")),
                   "trials": [dataclasses.asdict(t) for t in trials]}
            doc["rows"].append(row)
            atomic_write_json(a.out, doc)
            print(ms, ph, a.delay, a.mode, a.cut, "in place falls", row["falls_in_place_after_s"],
                  "| without:", row["survivors_without_replan"], "| with:",
                  row["survivors_with_replan"], "| impulse %.2f-%.2f" %
                  tuple(row["impulse_range_ns"]), "| runs", row["runs"], flush=True)


if __name__ == "__main__":
    main()
