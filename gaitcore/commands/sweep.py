"""``gaitcore sweep``: a grid of runs of one experiment on a Dask cluster (docs/sweeps.md).

The spec, the points and their seeds: :mod:`gaitcore.cosim.experiments.sweep.spec`; the
cluster, the markers and resuming: :mod:`gaitcore.cosim.experiments.sweep.engine`; the
table, summary and plots: :mod:`gaitcore.cosim.experiments.sweep.results`.
"""

from __future__ import annotations

from pathlib import Path

from gaitcore.cosim.experiments.sweep.engine import default_workers, run_sweep
from gaitcore.files import atomic_write_json

__all__ = ["configure", "run"]


def configure(parser) -> None:
    parser.add_argument("spec", metavar="SPEC.toml",
                        help="the sweep: experiment, sweep seed, [fixed] settings and [grid] "
                             "lists, docs/sweeps.md (default none; required)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="sweep folder: one run folder per point, results.csv, "
                             "results.json, summary.json, plots/ (default none; required)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="a running Dask scheduler, e.g. tcp://host:8786, whose workers "
                             "see DIR at the same path (default: a local cluster)")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes of the local cluster, >= 1 (default one per "
                             f"core: {default_workers()} here)")
    parser.add_argument("--resume", action="store_true",
                        help="go on with the sweep in DIR: skip finished points, resume "
                             "unfinished ones from their checkpoints, run failed ones again "
                             "(default off)")
    parser.add_argument("--json", metavar="FILE",
                        help="also write the summary to FILE (default none; it is always "
                             "DIR/summary.json)")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (default: a bar)")


def run(args) -> int:
    summary = run_sweep(args.spec, Path(args.out), scheduler=args.scheduler,
                        workers=args.workers, resume=args.resume,
                        progress=not args.no_progress)
    if args.json:
        atomic_write_json(args.json, summary)
    worst = summary["worst_point"]
    print(f"{summary['done']} of {summary['points']} points done, {summary['failed']} failed; "
          f"share meeting the goals {summary['share_meeting_goals']:.2f}; worst point "
          f"{worst['name'] if worst else '-'}; results: {Path(args.out) / 'results.csv'}")
    return 1 if summary["failed"] else 0
