"""``gaitcore plot gait``: the equivalent of paper 000, Fig. 14.

For each requested phi, one walk (start, ``--cycles`` gait cycles at that phi, end) of the
float or bit-true model, placed on the floor by :func:`gaitcore.golden.gait.world_frame`
(feet that never slip).  Writes, into ``--out``:

* ``gait_fig14.png``: (a) CoM, (b) left-ankle and (c) right-ankle paths on the floor, and
  (d) the footprints, one colour per phi;
* ``gait_timeseries.png``: every coordinate of the oscillators over time for one walk, the
  six phases shaded (the body-frame view of Table 3);
* ``gait_walks.json``: per walk the heading and position reached and per-cycle headings;
* ``gait_phi<phi>.csv``: the samples of each walk (body frame and floor).
"""

from __future__ import annotations

import math

import numpy as np
from tqdm import tqdm

from gaitcore.files import atomic_write_json, atomic_write_text, ensure_out_dir
from gaitcore.golden.gait import DEFAULT_TOML, GaitParams, trajectory, world_frame
from gaitcore.golden.gait_bittrue import bittrue_trajectory
from gaitcore.golden.shared.actions import PHI_UNIT
from gaitcore.golden.shared.geometry import DEFAULT_LEG
from gaitcore.plots import pyplot, save_png

MODELS = ("float", "bittrue")
MAX_CYCLES = 200
PHASE_COLOURS = {1: "#dddddd", 2: "#f3e0c0", 3: "#d8e8f8", 4: "#d8f0d8", 5: "#f3e0c0",
                 6: "#dddddd"}


def configure(parser):
    parser.add_argument("--phi", type=float, nargs="+", default=[0.0, 4.0, -4.0],
                        metavar="PHI",
                        help=f"turning direction of each walk ({PHI_UNIT} of hip yaw); "
                             "one walk per value (default: 0 4 -4)")
    parser.add_argument("--cycles", type=int, default=8,
                        help=f"gait cycles per walk, 0..{MAX_CYCLES} (default 8)")
    parser.add_argument("--params", metavar="TOML", default=None,
                        help="gait parameters (default: the packaged gait_default.toml)")
    parser.add_argument("--model", choices=MODELS, default="float",
                        help="float golden model or bit-true model (default float)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")


def walk(params: GaitParams, phi: float, cycles: int, model: str) -> dict:
    phis = [phi] * cycles
    if model == "bittrue":
        traj = bittrue_trajectory(params, phis)
    else:
        traj = trajectory(params, phis)
    return {"phi": phi, "traj": traj, "world": world_frame(traj)}


def _footprint(ax, x, y, yaw, side, colour, length, width):
    from matplotlib.patches import Polygon  # matplotlib: the optional plots extra
    c, s = math.cos(yaw), math.sin(yaw)
    corners = [(-length / 2, -width / 2), (length / 2, -width / 2), (length / 2, width / 2),
               (-length / 2, width / 2)]
    pts = [(x + c * u - s * v, y + s * u + c * v) for u, v in corners]
    ax.add_patch(Polygon(pts, closed=True, fill=side > 0, alpha=0.35 if side > 0 else 0.9,
                         facecolor=colour, edgecolor=colour, linewidth=0.8))


def fig14(walks: list[dict], params: GaitParams, path):
    plt = pyplot()

    fig, axes = plt.subplots(2, 2, figsize=(11, 9))
    colours = plt.cm.viridis(np.linspace(0.0, 0.85, len(walks)))
    panels = [("(a) CoM", "com"), ("(b) left ankle", "left"), ("(c) right ankle", "right")]
    for ax, (title, key) in zip(axes.flat, panels):
        for w, col in zip(walks, colours):
            xy = w["world"][key][:, :2]
            ax.plot(xy[:, 0] * 100, xy[:, 1] * 100, color=col, lw=1.2,
                    label=f"phi = {w['phi']:+g} {PHI_UNIT}")
        ax.set_title(f"{title} on the floor")
    ax = axes.flat[3]
    for w, col in zip(walks, colours):
        for x, y, yaw, side in w["world"]["footprints"]:
            _footprint(ax, x * 100, y * 100, yaw, side, col, DEFAULT_LEG.sole_length * 100,
                       DEFAULT_LEG.sole_width * 100)
        ax.plot([], [], color=col, label=f"phi = {w['phi']:+g}")
    ax.set_title("(d) footprints (filled: left, outlined: right)")
    ax.autoscale_view()
    for ax in axes.flat:
        ax.set_xlabel("x (cm, forward at the start)")
        ax.set_ylabel("y (cm, left)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, lw=0.3)
    axes.flat[0].legend(loc="best", fontsize=8)
    fig.suptitle(f"Oscillator gait, T = {params.period:g} s, S^G = {params.stride * 100:g} cm,"
                 f" S_Wy = {params.sway_y * 100:g} cm, H^G = {params.lift_gait * 100:g} cm: "
                 f"{len(walks[0]['traj']['t'])} ticks at {params.tick_rate:g} Hz per walk")
    fig.tight_layout()
    save_png(fig, path)


def timeseries(w: dict, params: GaitParams, path):
    plt = pyplot()

    tr = w["traj"]
    t = tr["t"]
    fig, axes = plt.subplots(4, 1, figsize=(11, 10), sharex=True)
    rows = [
        ("x (cm)", [("waist", 0, "P_W"), ("left", 0, "P_LA"), ("right", 0, "P_RA")], 100),
        ("y (cm)", [("waist", 1, "P_W"), ("left", 1, "P_LA"), ("right", 1, "P_RA")], 100),
        ("z (cm)", [("waist", 2, "P_W"), ("left", 2, "P_LA"), ("right", 2, "P_RA")], 100),
        ("hip yaw (deg)", [("left", 3, "left"), ("right", 3, "right")], 180 / math.pi),
    ]
    for ax, (label, series, scale) in zip(axes, rows):
        start = 0
        for k in range(1, len(t) + 1):
            if k == len(t) or tr["phase"][k] != tr["phase"][start]:
                ax.axvspan(t[start], t[k - 1] + params.dt, color=PHASE_COLOURS[tr["phase"][start]],
                           lw=0)
                if ax is axes[0]:
                    ax.text((t[start] + t[k - 1]) / 2, 1.02, f"p{tr['phase'][start]}",
                            transform=ax.get_xaxis_transform(), ha="center", fontsize=7)
                start = k
        for key, col, name in series:
            ax.plot(t, tr[key][:, col] * scale, lw=1.2, label=name)
        ax.set_ylabel(label)
        ax.legend(loc="upper right", fontsize=8, ncol=3)
        ax.grid(True, lw=0.3)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"Body-frame oscillators, phi = {w['phi']:+g} {PHI_UNIT} "
                 "(ankles relative to the waist's rest point)", y=0.995)
    fig.tight_layout()
    save_png(fig, path)


def summary(w: dict, params: GaitParams) -> dict:
    tr, wf = w["traj"], w["world"]
    starts = np.flatnonzero(tr["boundary"] & (tr["mode"] == "gait"))
    return {
        "phi": w["phi"], "phi_unit": PHI_UNIT, "ticks": int(len(tr["t"])),
        "duration_s": float(len(tr["t"]) * params.dt),
        "final_heading_deg": float(np.degrees(wf["heading"][-1])),
        "heading_at_cycle_starts_deg": np.degrees(wf["heading"][starts]).round(6).tolist(),
        "final_body_xy_m": wf["body"][-1].round(6).tolist(),
        "footprints": int(len(wf["footprints"])),
    }


def csv_text(w: dict) -> str:
    tr, wf = w["traj"], w["world"]
    cols = ["t", "phase", "stride", "waist_x", "waist_y", "waist_z", "left_x", "left_y",
            "left_z", "left_yaw", "right_x", "right_y", "right_z", "right_yaw", "heading",
            "com_floor_x", "com_floor_y"]
    data = np.column_stack([tr["t"], tr["phase"], tr["stride"], tr["waist"], tr["left"],
                            tr["right"], wf["heading"], wf["com"]])
    lines = [",".join(cols)]
    lines += [",".join(f"{v:.9g}" for v in row) for row in data]
    return "\n".join(lines) + "\n"


def run(args) -> int:
    if not 0 <= args.cycles <= MAX_CYCLES:
        raise ValueError(f"--cycles must be in [0, {MAX_CYCLES}], got {args.cycles}")
    params = GaitParams.from_toml(args.params or DEFAULT_TOML)
    for phi in args.phi:
        try:
            params.check_phi(phi)
        except ValueError as exc:
            raise ValueError(f"--phi: {exc}") from None
    out = ensure_out_dir(args.out, "--out")
    walks = [walk(params, phi, args.cycles, args.model)
             for phi in tqdm(args.phi, desc="walks", unit="walk")]
    fig14(walks, params, out / "gait_fig14.png")
    turning = next((w for w in walks if w["phi"] != 0), walks[0])
    timeseries(turning, params, out / "gait_timeseries.png")
    atomic_write_json(out / "gait_walks.json", {
        "model": args.model, "cycles": args.cycles,
        "params": {k: getattr(params, k) for k in params.__dataclass_fields__},
        "walks": [summary(w, params) for w in walks]})
    for w in walks:
        atomic_write_text(out / f"gait_phi{w['phi']:+g}.csv", csv_text(w))
    print(f"wrote {out / 'gait_fig14.png'}, {out / 'gait_timeseries.png'}, "
          f"{out / 'gait_walks.json'} and {len(walks)} CSV files")
    return 0
