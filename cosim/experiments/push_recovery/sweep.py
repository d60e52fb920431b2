"""Beyond the paper: the largest push absorbed, untrained (B_p = 0) against trained (at most
five pushes of learning), over push sizes (the pendulum's mass) and push phases within the
step.

For each size and phase: an untrained run pushed once; a learning run pushed five times,
4 s apart, each at the same phase of a step of the undisturbed walk (``T`` = 0.44 s; a
fall's reset shifts the step clock, so the phase is nominal after one).  A size is absorbed
trained if a push of the learning run is; ``pushes_to_learn`` counts the pushes before the
first absorbed one.  Impulses are those measured from the contact forces.
"""

from __future__ import annotations

import dataclasses

from tqdm import tqdm

from .loop import IN_PLACE_GAIT, LoopConfig
from .runner import run_config

__all__ = ["sweep"]

STEP_S = IN_PLACE_GAIT.ticks_gait * IN_PLACE_GAIT.dt


def _hit(t: float, phase: float) -> float:
    return (int(t / STEP_S) + phase) * STEP_S


def sweep(config: LoopConfig, sizes, phases, seed: int = 0, progress: bool = True) -> dict:
    rows = []
    bar = tqdm(total=len(sizes) * len(phases) * 2, desc="push sweep", unit="run",
               disable=not progress)
    for m in sizes:
        for ph in phases:
            one = dataclasses.replace(config, mass_scale=m, learn=False, duration=9.0,
                                      push_times=(_hit(6.0, ph),))
            r0 = run_config(one, seed, keep_maps=False)
            bar.update(1)
            hits = tuple(_hit(6.0 + 4.0 * k, ph) for k in range(5))
            five = dataclasses.replace(config, mass_scale=m, learn=True,
                                       duration=hits[-1] + 3.0, push_times=hits)
            r1 = run_config(five, seed, keep_maps=False)
            bar.update(1)
            fell = [r1.push_fell(k) for k in range(5)]
            absorbed = [k for k, f in enumerate(fell) if not f and r1.impulses[k][0] > 0]
            rows.append({"mass_scale": m, "phase": ph,
                         "untrained_fell": r0.push_fell(0),
                         "untrained_impulse_ns": round(r0.impulses[0][0], 4),
                         "trained_fell": fell,
                         "trained_impulses_ns": [round(i[0], 4) for i in r1.impulses],
                         "pushes_to_learn": absorbed[0] if absorbed else None,
                         "return_to_zero_s": (r1.return_to_zero(absorbed[0]) if absorbed
                                              else None)})
    bar.close()
    ok_u = [r["untrained_impulse_ns"] for r in rows if not r["untrained_fell"]]
    ok_t = [r["trained_impulses_ns"][k] for r in rows
            for k, f in enumerate(r["trained_fell"]) if not f and r["trained_impulses_ns"][k] > 0]
    mu, mt = max(ok_u, default=0.0), max(ok_t, default=0.0)
    learnt = [r["pushes_to_learn"] for r in rows if r["pushes_to_learn"]]
    rz = [r["return_to_zero_s"] for r in rows if r["return_to_zero_s"] is not None]
    return {"rows": rows, "max_impulse_untrained_ns": mu, "max_impulse_trained_ns": mt,
            "impulse_ratio": mt / mu if mu > 0 else None,
            "pushes_to_learn": max(learnt) if learnt else None,
            "return_to_zero_s": max(rz) if rz else None,
            "sizes": list(sizes), "phases": list(phases), "seed": seed}
