"""The baseline's summary (JSON), its plot (success rate against strides, beside the tabular
learner) and ``report.md``."""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

from gaitcore.cosim.experiments.sb3_baseline import tabular
from gaitcore.files import atomic_write_text
from gaitcore.plots import pyplot, save_png

__all__ = ["summary", "plot", "write_report"]


def _version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "unknown"


def summary(settings: dict, budget: int, state: dict, curve_tab: dict, hyper: dict) -> dict:
    curve = state["curve"]
    final = curve[-1]
    best = max(curve, key=lambda r: r["success_rate"])  # the first evaluation at the best
    trained = final["strides"]
    own = _training_curve(state, curve_tab["window"])

    def reach(level):
        return tabular.strides_to_reach(curve_tab, level) if level > 0 else None

    return {
        "settings": settings, "budget_strides": budget, "hyperparameters": hyper,
        "versions": {k: _version(k) for k in ("stable-baselines3", "torch", "gymnasium",
                                              "mujoco")},
        "strides_trained": trained, "train_episodes": final["train_episodes"],
        "wall_s": final["wall_s"], "evaluations": len(curve),
        "final": final, "best": best, "curve": curve,
        "training_episodes": {
            "window": own["window"],
            "success_last_window": own["success_rate"][-1] if own["episodes"] else None,
            "strides_to_50pct": tabular.strides_to_reach(own, 0.5),
            "strides_to_90pct": tabular.strides_to_reach(own, 0.9),
            "success_since_last_evaluation": _since_each_evaluation(state),
        },
        "tabular": {
            "source": curve_tab["source"], "window": curve_tab["window"],
            "episodes": curve_tab["episodes"], "strides": curve_tab["strides"][-1],
            "final_stage": tabular.final_stage(curve_tab["source"]),
            "strides_to_final_success": reach(final["success_rate"]),
            "strides_to_best_success": reach(best["success_rate"]),
            "strides_to_50pct": tabular.strides_to_reach(curve_tab, 0.5),
            "strides_to_90pct": tabular.strides_to_reach(curve_tab, 0.9),
            "success_at_baseline_strides": tabular.success_at(curve_tab, trained),
        },
    }


def _training_curve(state: dict, window: int) -> dict:
    """The agent's own training episodes (its exploring policy), as the tabular curve."""
    eps = state["train_episodes"]
    return tabular.trailing_curve([e["strides_total"] for e in eps],
                                  [e["outcome"] for e in eps], window)


def _since_each_evaluation(state: dict) -> list:
    """The share of training episodes that reached the target between each evaluation and
    the one before (None where none ended)."""
    out, lo = [], -1
    for row in state["curve"]:
        ends = [e["outcome"] for e in state["train_episodes"]
                if lo < e["strides_total"] <= row["strides"]]
        out.append(sum(o == "target" for o in ends) / len(ends) if ends else None)
        lo = row["strides"]
    return out


def plot(path: Path, state: dict, curve_tab: dict, settings: dict) -> None:
    curve = state["curve"]
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    xs = [s for s, r in zip(curve_tab["strides"], curve_tab["success_rate"]) if r is not None]
    ys = [100 * r for r in curve_tab["success_rate"] if r is not None]
    ax.plot(xs, ys, color="tab:blue", lw=1.4,
            label=f"tabular Watkins Q(λ) (gaitcore train), last {curve_tab['window']} "
                  f"training episodes")
    ax.plot([r["strides"] for r in curve], [100 * r["success_rate"] for r in curve],
            "o-", color="tab:red", lw=1.4, ms=4,
            label=f"SB3 {settings['algo'].upper()} ({settings['reward']} reward), greedy, "
                  f"{settings['eval_episodes']} evaluation episodes")
    own = _training_curve(state, curve_tab["window"])
    ax.plot([s for s, r in zip(own["strides"], own["success_rate"]) if r is not None],
            [100 * r for r in own["success_rate"] if r is not None], "--", color="tab:red",
            lw=0.9, alpha=0.7,
            label=f"SB3 {settings['algo'].upper()}, its last {own['window']} training "
                  f"episodes (sampling its policy)")
    ax.set_xlabel("strides (environment steps) of training")
    ax.set_ylabel("reached the target (%)")
    ax.set_ylim(-3, 103)
    ax.set_xlim(0, max(curve[-1]["strides"], xs[-1] if xs else 0))
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title("Walk straight to the one-cell target: success against strides", fontsize=10)
    fig.tight_layout()
    save_png(fig, path)


def _pct(v) -> str:
    return "n/a" if v is None else f"{100 * v:.0f} %"


def _n(v) -> str:
    return "never" if v is None else f"{v:,}"


def _reach(which: str, evaluation: dict, strides) -> str:
    if evaluation["success_rate"] == 0:
        return f"the baseline's {which} evaluation reached the target in no episode"
    return (f"{_n(strides)} strides to the baseline's {which} success "
            f"({_pct(evaluation['success_rate'])})")


def write_report(out: Path, s: dict) -> None:
    st, f, b, t = s["settings"], s["final"], s["best"], s["tabular"]
    fs = t["final_stage"]
    lines = [
        f"# Deep-RL baseline: SB3 {st['algo'].upper()}, {st['reward']} reward",
        "",
        f"Budget {s['budget_strides']:,} strides (trained {s['strides_trained']:,}, "
        f"{s['train_episodes']} training episodes, {s['wall_s']:.0f} s wall), seed "
        f"{st['seed']}, robot {st['robot']}, target band {st['target_band_cm'][0]:g}-"
        f"{st['target_band_cm'][1]:g} cm, at most {st['max_seconds']:g} s a walk; greedy "
        f"evaluation every {st['eval_every']:,} strides on {st['eval_episodes']} episodes "
        f"(eq. 21, fixed seeds). Versions: "
        + ", ".join(f"{k} {v}" for k, v in s["versions"].items()) + ".",
        "",
        f"Hyperparameters: {', '.join(f'{k}={v}' for k, v in s['hyperparameters'].items())}.",
        "",
        "| learner | strides | reached target | walking distance | lateral offset "
        "| mean path deviation |",
        "|---|---|---|---|---|---|",
        f"| SB3 {st['algo'].upper()}, final evaluation | {f['strides']:,} | "
        f"{_pct(f['success_rate'])} | {f['walking_distance_cm']:.1f} cm | "
        f"{f['lateral_offset_cm']:.1f} cm | {f['mean_path_deviation_cm']:.1f} cm |",
        f"| SB3 {st['algo'].upper()}, best evaluation | {b['strides']:,} | "
        f"{_pct(b['success_rate'])} | {b['walking_distance_cm']:.1f} cm | "
        f"{b['lateral_offset_cm']:.1f} cm | {b['mean_path_deviation_cm']:.1f} cm |",
        f"| tabular, final stage (episodes {fs['episodes']}) | {t['strides']:,} in all | "
        f"{_pct(fs['success_rate'])} | {fs['walking_distance_cm']:.1f} cm | "
        f"{fs['lateral_offset_cm']:.1f} cm | {fs['mean_path_deviation_cm']:.1f} cm |",
        "",
        f"Tabular learner (`{t['source']}`, success over its last {t['window']} training "
        f"episodes): " + _reach("final", f, t["strides_to_final_success"]) + ", "
        + _reach("best", b, t["strides_to_best_success"])
        + f"; 50 % after {_n(t['strides_to_50pct'])} strides, 90 % "
        f"after {_n(t['strides_to_90pct'])}; "
        + (f"{_pct(t['success_at_baseline_strides'])} after the baseline's "
           f"{s['strides_trained']:,} strides." if t["success_at_baseline_strides"] is not None
           else f"its run ended at {t['strides']:,} strides, before the baseline's "
                f"{s['strides_trained']:,}.") + f" The baseline's own training "
        f"episodes (its policy sampled, as PPO explores): "
        f"{_pct(s['training_episodes']['success_last_window'])} of the last "
        f"{s['training_episodes']['window']} at the target; 50 % first after "
        f"{_n(s['training_episodes']['strides_to_50pct'])} strides, 90 % after "
        f"{_n(s['training_episodes']['strides_to_90pct'])}.",
        "",
        "![success against strides](learning_curve.png)",
        "",
        "Each evaluation (greedy policy), and the training episodes since the one before "
        "that reached the target:",
        "",
        "| strides | training episodes | training episodes at the target since | "
        "reached target | danger | fall | timeout | walking distance | lateral offset |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    since = s["training_episodes"]["success_since_last_evaluation"]
    for r, own in zip(s["curve"], since):
        lines.append(f"| {r['strides']:,} | {r['train_episodes']} | {_pct(own)} "
                     f"| {_pct(r['success_rate'])} "
                     f"| {_pct(r['danger_rate'])} | {_pct(r['fall_rate'])} "
                     f"| {_pct(r['timeout_rate'])} | {r['walking_distance_cm']:.1f} cm "
                     f"| {r['lateral_offset_cm']:.1f} cm |")
    atomic_write_text(Path(out) / "report.md", "\n".join(lines) + "\n")
