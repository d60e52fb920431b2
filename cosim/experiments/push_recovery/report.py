"""report.md of a push-recovery run folder."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from gaitcore.files import atomic_write_text

from .loop import OPTIONAL_KEYS, LoopConfig

__all__ = ["write_report"]


def write_report(out: Path, config: LoopConfig, rows: list[dict], summary: dict,
                 sweep: dict | None, command: str) -> Path:
    s = summary
    lines = [
        "# Push recovery (paper 002), closed loop", "",
        f"Reproduce: `{command}`", "",
        "Walking in place (S_x = 0), torso IMU -> pitch estimator -> LWPR balance function "
        "-> per-step stride -> gait -> IK -> servos; pushed from behind at "
        f"{', '.join(f'{t:g}' for t in config.push_times)} s; learning from B_p = 0.", "",
        "## Protocol", "",
        f"- runs: {s['runs']}",
        f"- first push felled the robot: {s['first_push_fell']} of {s['runs']}",
        f"- second push absorbed where the first felled it: "
        f"{s['second_absorbed_after_first_fell']} of {s['first_push_fell']}",
        f"- second push felled it: {s['second_push_fell']} of {s['runs']}",
        f"- falls before the first push (unpushed, learning): {s['falls_before_first_push']}",
        f"- impulse delivered (x, N s): {s['impulse_ns']}", "",
        "| seed | first fell | second fell | impulse 1 (N s) | impulse 2 (N s) | "
        "return to zero (s) | falls | fields |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r['seed']} | {r['first_push_fell']} | {r['second_push_fell']} | "
                     f"{r['impulse_first_ns']} | {r['impulse_second_ns']} | "
                     f"{r['return_to_zero_s']} | {r['falls']} | {r['fields']} |")
    lines += ["", "An impulse of 0 means the robot had fallen before that push arrived "
              "(the swing is cancelled when the robot is set back).", "",
              "Figures (seed 0): `fig7.png` (numbers: `fig7_ticks.csv`, `fig7_steps.csv`), "
              "`fig8.png` (`fig8.json`), the film `push.mp4` if made.", ""]
    if sweep:
        lines += ["## Sweep (beyond the paper)", "",
                  f"- max_impulse_untrained_ns: {sweep['max_impulse_untrained_ns']}",
                  f"- max_impulse_trained_ns: {sweep['max_impulse_trained_ns']}",
                  f"- impulse_ratio: {sweep['impulse_ratio']}",
                  f"- pushes_to_learn: {sweep['pushes_to_learn']}", "",
                  "| mass scale | phase | untrained fell | impulse | trained fell (5 pushes) "
                  "| pushes to learn |", "|---|---|---|---|---|---|"]
        for r in sweep["rows"]:
            lines.append(f"| {r['mass_scale']} | {r['phase']} | {r['untrained_fell']} | "
                         f"{r['untrained_impulse_ns']} | {r['trained_fell']} | "
                         f"{r['pushes_to_learn']} |")
        lines.append("")
    lines += ["## Settings", "", "```",
              *(f"{k} = {v}" for k, v in dataclasses.asdict(config).items()
                if not (k in OPTIONAL_KEYS and not v)), "```", ""]
    return atomic_write_text(Path(out) / "report.md", "\n".join(lines))
