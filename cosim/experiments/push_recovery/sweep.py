"""Beyond the paper: the largest push absorbed, untrained (B_p = 0) against trained (at most
five pushes of learning), over push sizes (the pendulum's mass) and push phases within the
step.

For each size and phase: an untrained run pushed once; a learning run pushed five times,
4 s apart, each at the same phase of a step of the undisturbed walk (``T`` = 0.44 s; a
fall's reset shifts the step clock, so the phase is nominal after one).  A size is absorbed
trained if a push of the learning run is; ``pushes_to_learn`` counts the pushes before the
first absorbed one (0: the first push).  Impulses are those measured from the contact
forces; :func:`summarise` turns the rows into the issue's figures.
"""

from __future__ import annotations

import dataclasses

from tqdm import tqdm

from .loop import IN_PLACE_GAIT, LoopConfig
from .runner import run_config

__all__ = ["sweep", "summarise", "PHASE_SHARE"]

STEP_S = IN_PLACE_GAIT.ticks_gait * IN_PLACE_GAIT.dt
#: The issue's bar: a push size is survived when it is at this share of the phases or more.
PHASE_SHARE = 0.9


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
    return {"rows": rows, **summarise(rows), "sizes": list(sizes), "phases": list(phases),
            "seed": seed}


def summarise(rows: list[dict], share: float = PHASE_SHARE) -> dict:
    """The issue's figures from the sweep's rows.  A size is survived untrained when its
    one-push runs stand at no fewer than ``share`` of the phases, survived trained when
    its learning runs absorb a push (of at most five) at no fewer than ``share`` of them;
    a size's push is the mean impulse its untrained runs measured (the walking-in-place
    robot's; a learning robot steps into the sphere and meets it harder), so the ratio
    compares pushes, not the learner's own footwork.  ``pushes_to_learn`` and
    ``return_to_zero_s`` are the worst over the absorbed rows."""
    if not 0 < share <= 1:
        raise ValueError(f"share must be in (0, 1], got {share!r}")
    by_size: dict[float, list[dict]] = {}
    for r in rows:
        by_size.setdefault(r["mass_scale"], []).append(r)
    sizes = {}
    for m, rs in sorted(by_size.items()):
        sizes[str(m)] = {
            "impulse_ns": sum(r["untrained_impulse_ns"] for r in rs) / len(rs),
            "phases": len(rs),
            "untrained_share": sum(not r["untrained_fell"] for r in rs) / len(rs),
            "trained_share": sum(r["pushes_to_learn"] is not None for r in rs) / len(rs)}
    ok_u = [v["impulse_ns"] for v in sizes.values() if v["untrained_share"] >= share - 1e-12]
    ok_t = [v["impulse_ns"] for v in sizes.values() if v["trained_share"] >= share - 1e-12]
    mu, mt = max(ok_u, default=0.0), max(ok_t, default=0.0)
    learnt = [r["pushes_to_learn"] for r in rows if r["pushes_to_learn"] is not None]
    rz = [r["return_to_zero_s"] for r in rows if r["return_to_zero_s"] is not None]
    return {"per_size": sizes, "phase_share": share,
            "max_impulse_untrained_ns": mu, "max_impulse_trained_ns": mt,
            "impulse_ratio": mt / mu if mu > 0 else None,
            "pushes_to_learn": max(learnt) if learnt else None,
            "return_to_zero_s": max(rz) if rz else None}
