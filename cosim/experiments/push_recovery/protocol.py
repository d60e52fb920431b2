"""Paper 002's protocol over seeds: one 30 s run each, walking in place, pushed at 14 and
24 s, learning from zero.  Per run: whether each push felled the robot, the impulse it
delivered (N s, from the contact forces), the step size's return to zero.  A checkpoint
after every run: a stopped protocol resumes at the next seed."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from tqdm import tqdm

from gaitcore.cosim.experiments.runfolder import (has_checkpoint, load_checkpoint, prepare,
                                                  save_checkpoint, write_rows)

from .loop import OPTIONAL_KEYS, BalanceRun, LoopConfig
from .runner import run_config

__all__ = ["run_row", "summarise", "protocol", "ROW_KEYS"]

ROW_KEYS = ("seed", "first_push_fell", "second_push_fell", "impulse_first_ns",
            "impulse_second_ns", "return_to_zero_s", "falls", "fields", "steps_learnt")


def run_row(run: BalanceRun) -> dict:
    """The figures of one run (JSON-able)."""
    imp = [round(float(i[0]), 4) for i in run.impulses]
    rz = [run.return_to_zero(k) for k in range(len(run.config.push_times))]
    return {"seed": run.seed,
            "first_push_fell": run.push_fell(0),
            "second_push_fell": run.push_fell(1) if len(imp) > 1 else None,
            "impulse_first_ns": imp[0], "impulse_second_ns": imp[1] if len(imp) > 1 else None,
            "return_to_zero_s": rz[-1], "return_to_zero_each_s": rz,
            "impulses_xyz_ns": [list(map(float, i)) for i in run.impulses],
            "falls": len(run.falls), "fall_times_s": [round(f, 2) for f in run.falls],
            "fields": run.n_fields,
            "steps_learnt": sum(1 for s in run.steps if s.learnt),
            "equal_bittrue": run.equal_bittrue}


def summarise(rows: list[dict], first_push: float) -> dict:
    """The protocol's figures: how often the second push was absorbed where the first one
    felled the robot (the paper's outcome), and the pushes' impulses."""
    # A fall inside the first push's window whose push never touched the robot (it fell
    # unpushed as the sphere swung in) is not a push that felled it.
    felled = [r for r in rows if r["first_push_fell"] and (r["impulse_first_ns"] or 0) > 0]
    # A push that never arrived (the robot had fallen and been set back; the swing is
    # ended then) is not absorbed.
    absorbed = [r for r in felled if r["second_push_fell"] is False
                and (r["impulse_second_ns"] or 0) > 0]
    imps = [r[k] for r in rows for k in ("impulse_first_ns", "impulse_second_ns")
            if r[k] is not None and r[k] > 0]
    rz = [r["return_to_zero_s"] for r in rows if r["return_to_zero_s"] is not None]
    return {"runs": len(rows),
            "first_push_fell": len(felled),
            "first_push_window_falls_unpushed": sum(
                1 for r in rows if r["first_push_fell"] and not (r["impulse_first_ns"] or 0) > 0),
            "second_push_fell": sum(1 for r in rows if r["second_push_fell"]),
            "pushes_missed": sum(1 for r in rows for k in ("impulse_first_ns",
                                 "impulse_second_ns") if r[k] is not None and r[k] <= 0),
            "second_absorbed_after_first_fell": len(absorbed),
            "falls_before_first_push": sum(
                1 for r in rows for f in r["fall_times_s"] if f < first_push),
            "impulse_ns": {"min": min(imps, default=None), "max": max(imps, default=None),
                           "mean": sum(imps) / len(imps) if imps else None},
            "return_to_zero_s": {"n": len(rz), "mean": sum(rz) / len(rz) if rz else None},
            # Hardware backends: every tick's cmd equal to the bit-true model's, in every
            # run (None on the models).
            "equal_bittrue": (None if any(r.get("equal_bittrue") is None for r in rows)
                              else all(r["equal_bittrue"] for r in rows))}


def protocol(out: Path, seeds: int, config: LoopConfig, *, resume: bool = False,
             progress: bool = True, keep_first: bool = True):
    """Run the protocol on seeds ``0..seeds-1`` into the run folder ``out``; returns
    ``(rows, summary, first_run)`` (``first_run``: seed 0's :class:`BalanceRun`, rerun on a
    resume, for the figures; None unless ``keep_first``)."""
    settings = {"seeds": seeds, **{k: (list(v) if isinstance(v, tuple) else v)
                                   for k, v in dataclasses.asdict(config).items()
                                   # the re-plan experiment's key only when set: run
                                   # folders from before it stay resumable
                                   if not (k in OPTIONAL_KEYS and not v)}}
    prepare(out, settings, resume)
    rows: list[dict] = []
    if resume and has_checkpoint(out):
        rows = load_checkpoint(out)[0]["rows"]
    first = None
    bar = tqdm(total=seeds, initial=len(rows), desc="push protocol", unit="run",
               disable=not progress)
    for seed in range(len(rows), seeds):
        run = run_config(config, seed, keep_maps=seed == 0 and keep_first)
        if seed == 0:
            first = run
        rows.append(run_row(run))
        save_checkpoint(out, {"rows": rows}, {})
        write_rows(out, rows, ROW_KEYS, stem="runs")
        bar.update(1)
    bar.close()
    if first is None and keep_first:
        first = run_config(config, 0)
    return rows, summarise(rows, config.push_times[0]), first
