"""The field walks of ``scripts/push_field_probe.py`` in one figure: a panel per robot, the
torso's paths on paper 000's field for two cases (default: ``open``, the balance learner
and the reflex off, against ``both``, on), falls marked::

    .venv/bin/python scripts/push_field_figure.py PROBE_DIR OUT.png [--cases open both]

PROBE_DIR is the probe's folder (its run folders, ``ROBOT/CASE``, with their checkpoints:
the paths are the checkpoint's, every fifth tick).
"""

import argparse
import json
from pathlib import Path

import numpy as np

from gaitcore.cosim.experiments import runfolder
from gaitcore.plots import pyplot, save_png
from gaitcore.sim.platform.field import FIELD_LENGTH, FIELD_WIDTH, TARGET_LINE_X

ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("probe")
ap.add_argument("out")
ap.add_argument("--cases", nargs=2, default=["open", "both"])
args = ap.parse_args()

probe = Path(args.probe)
robots = sorted(p.name for p in probe.iterdir() if p.is_dir())
settings = json.loads((probe / robots[0] / args.cases[1] / "settings.json").read_text())
plt = pyplot()
cols = 3
rows = -(-len(robots) // cols)
fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.5 * rows), squeeze=False)
colours = dict(zip(args.cases, ("tab:red", "tab:blue")))
for ax, robot in zip(axes.flat, robots):
    ax.add_patch(plt.Rectangle((0, 0), FIELD_LENGTH, FIELD_WIDTH, fill=False, lw=0.8))
    ax.axvline(TARGET_LINE_X, color="k", lw=0.6, ls=":")
    ax.axhspan(0.51, 0.68, xmin=TARGET_LINE_X / FIELD_LENGTH, color="tab:green", alpha=0.25)
    for case in args.cases:
        folder = probe / robot / case
        meta, z = runfolder.load_checkpoint(folder)
        for path, row in zip(z["paths"], meta["rows"]):
            p = np.asarray(path, float)
            ax.plot(p[:, 0], p[:, 1], color=colours[case], lw=0.7, alpha=0.7)
            if row["outcome"] == "fall":
                ax.plot(*p[-1], "x", color=colours[case], ms=4)
        s = json.loads((folder / "field.json").read_text())["summary"]
        ax.plot([], [], color=colours[case],
                label=f"{case}: {s['falls']} falls, {s['walks_at_least_150cm']} >= 150 cm")
    ax.set_title(robot, fontsize=9)
    ax.set_xlim(-0.05, FIELD_LENGTH + 0.05)
    ax.set_ylim(-0.05, FIELD_WIDTH + 0.05)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=6, loc="lower right")
for ax in list(axes.flat)[len(robots):]:
    ax.axis("off")
fig.suptitle(f"The field walk, {settings['backend']} models: {args.cases[0]} (red) against "
             f"{args.cases[1]} (blue); x: a fall", fontsize=10)
fig.tight_layout()
save_png(fig, args.out)
print(f"wrote {args.out}")
