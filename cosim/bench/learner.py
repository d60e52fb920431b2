"""``gaitcore bench learner``: cycles per update, trace cost, error bounds, a learning run.

Figures (stable keys):

* ``cycles_per_update``: per algorithm, mean clocks between accepted experiences offered
  back to back on the Amaranth simulator (the Verilog has the same cycle behaviour; the
  cocotb tests check it bit for bit), and ``cycles_per_update_max``;
* ``trace_cycles_by_length``: clocks per update of the trace algorithms against the trace
  list length ``n`` after the visit (the core needs ``9 + 5n``);
* ``sequential``: the same three figures for ``Learner(arch="sequential")`` (84 clocks
  for Q-learning and SARSA, ``131 + 50 (n - 1)`` with traces, for 9 actions), and its
  ``cycles_per_action`` (request accepted to answer taken, ``ready`` held high);
* ``error_bound``: the derived float/bit-true bounds (LSBs of ``learner_q``) and what the
  learning run measured;
* ``trace_truncation``: on the recorded SARSA(lambda) run, the largest
  ``|Q_list - Q_exact|`` of a trace list of length K against exact traces over all pairs;
* ``learning``: per algorithm and field-noise seed, success rate, walking distance and
  lateral offset per stage of a 600-episode run on the grid field (Table 6's stages).

``--plot DIR`` also draws ``learner_policy.png``, ``learner_learning.png`` and
``learner_trace_cost.png``.
"""

from __future__ import annotations

import numpy as np

from gaitcore.cosim.verify.learner import param_ops, run_amaranth
from gaitcore.files import ensure_out_dir
from gaitcore.golden.gridfield import (CELL_CM, FIELD_CELLS, START_CM, TARGET_Y_CM, GridField,
                                       cell_of_state, record_learning_run)
from gaitcore.golden.learner import (Q_FMT, Algorithm, Experience, Kind, LearnerConfig,
                                     LearnerFloat, LearnerParams, greedy_action,
                                     run_error_bound, step_error_bound)
from gaitcore.golden.learner_bittrue import LearnerBitTrue
from gaitcore.golden.shared.actions import ACTION_PHI
from gaitcore.hdl.learner import cycles_per_update
from gaitcore.plots import pyplot, save_png

STAGES = ((0, 200), (200, 400), (400, 600))
#: Field-noise seeds of the learning runs; the policy figure shows Q-learning at POLICY_SEED.
SEEDS = (1, 2, 3)
POLICY_SEED = 2
#: Parameters of the recorded runs (docs/learner.md quotes them).
RUN_PARAMS = {"alpha": 0.2, "gamma": 0.95, "lam": 0.8, "epsilon": 0.1}


def configure(parser) -> None:
    parser.add_argument("--states", type=int, default=60, help="table rows (1..4096)")
    parser.add_argument("--actions", type=int, default=9, help="table columns (2..16)")
    parser.add_argument("--traces", type=int, default=16, help="trace list length (1..64)")
    parser.add_argument("--episodes", type=int, default=600,
                        help="episodes of the grid-field learning run (>= 1)")
    parser.add_argument("--plot", metavar="DIR", help="write the figures to DIR")


def _config(args) -> LearnerConfig:
    try:
        return LearnerConfig(n_states=args.states, n_actions=args.actions,
                             max_traces=args.traces, tick_hz=2)
    except ValueError as exc:
        raise ValueError(f"--states/--actions/--traces: {exc} (n_states is --states, "
                         f"n_actions --actions, max_traces --traces)") from None


def measure_cycles(cfg: LearnerConfig, n: int, seed: int = 0,
                   arch: str = "pipelined") -> tuple[dict, dict]:
    """Back-to-back random experiences per algorithm on the Amaranth simulator."""
    rng = np.random.default_rng(seed)
    per_alg, by_len = {}, {}
    for alg in Algorithm:
        p = LearnerParams(alpha=0.3, gamma=0.9, lam=0.9, epsilon=0.0, algorithm=alg)
        # A few hot pairs so that the trace list fills, hits and evicts.
        xs = [Experience(int(rng.integers(min(cfg.n_states, 8))),
                         int(rng.integers(min(cfg.n_actions, 4))), Kind.NORMAL,
                         int(rng.integers(min(cfg.n_states, 8))),
                         int(rng.integers(min(cfg.n_actions, 4)))) for _ in range(n)]
        out = run_amaranth(cfg, param_ops(p) + [("exp", x) for x in xs], arch=arch)
        gaps = np.diff(out.exp_cycles)
        per_alg[alg.name] = {"mean": float(gaps.mean()), "max": int(gaps.max())}
        if alg.uses_traces:
            model = LearnerBitTrue(cfg, p)
            lengths = []
            for x in xs:
                hit = any(t[0] == x.s and t[1] == x.a for t in model.trace_list)
                lengths.append(min(len(model.trace_list) + (not hit), cfg.max_traces))
                model.update(x)
            table: dict[int, list] = {}
            for length, gap in zip(lengths, gaps):
                table.setdefault(length, []).append(int(gap))
            by_len[alg.name] = {k: float(np.mean(v)) for k, v in sorted(table.items())}
    return per_alg, by_len


def measure_action_cycles(cfg: LearnerConfig, n: int = 8, arch: str = "sequential") -> float:
    """Mean clocks per action request, from request offered to answer taken (the answers
    are taken at once; a run of requests and nothing else)."""
    base = run_amaranth(cfg, [], arch=arch).cycles
    out = run_amaranth(cfg, [("act", s % cfg.n_states) for s in range(n)], arch=arch)
    return (out.cycles - base) / n


def learning_runs(cfg: LearnerConfig, episodes: int, seed: int = 1,
                  progress: bool = True) -> dict:
    out = {}
    for alg in Algorithm:
        p = LearnerParams(**RUN_PARAMS, algorithm=alg)
        b = LearnerBitTrue(cfg, p)
        ops, eps = record_learning_run(b, GridField(), episodes, seed=seed,
                                       progress=progress)
        f = LearnerFloat(cfg, p)
        n = 0
        for op in ops:
            if op[0] == "exp":
                f.update(op[1])
                n += 1
        out[alg] = {"params": p, "bittrue": b, "float": f, "ops": ops, "episodes": eps,
                    "updates": n}
    return out


def stage_table(eps) -> list[dict]:
    rows = []
    for lo, hi in STAGES:
        part = eps[lo:hi]
        if not part:
            continue
        rows.append({
            "episodes": [lo, min(hi, len(eps)) - 1],
            "success": float(np.mean([e.outcome == Kind.TARGET for e in part])),
            "distance_cm": float(np.mean([e.distance_cm for e in part])),
            "lateral_cm": float(np.mean([e.lateral_cm for e in part])),
        })
    return rows


def trace_truncation(cfg: LearnerConfig, ops, params: LearnerParams,
                     lengths=(1, 2, 4, 8, 16, 32, 64)) -> dict:
    exact = LearnerFloat(cfg, params, traces="exact")
    xs = [op[1] for op in ops if op[0] == "exp"]
    for x in xs:
        exact.update(x)
    out = {}
    for k in lengths:
        c = LearnerConfig(n_states=cfg.n_states, n_actions=cfg.n_actions, max_traces=k,
                          tick_hz=cfg.tick_hz)
        m = LearnerFloat(c, params, traces="list")
        for x in xs:
            m.update(x)
        out[k] = float(np.abs(m.q - exact.q).max())
    return out


def run(args) -> dict:
    if args.episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {args.episodes}")
    cfg = _config(args)
    quick = getattr(args, "quick", False)
    episodes = min(args.episodes, 120) if quick else args.episodes
    per_alg, by_len = measure_cycles(cfg, 60 if quick else 400)
    seq_alg, seq_len = measure_cycles(cfg, 40 if quick else 150, arch="sequential")
    # The field has 60 states and 9 actions whatever size the cycle figures were taken at.
    field_cfg = LearnerConfig(max_traces=cfg.max_traces, tick_hz=cfg.tick_hz)
    runs = learning_runs(field_cfg, episodes, seed=1, progress=not quick)
    # One-step learners are sensitive to the field noise: report several seeds.
    more = {seed: learning_runs(field_cfg, episodes, seed=seed, progress=False)
            for seed in (SEEDS[1:] if not quick else ())}
    by_seed = {1: runs, **more}
    lam_run = runs[Algorithm.SARSA_LAMBDA]
    truncation = trace_truncation(field_cfg, lam_run["ops"], lam_run["params"])
    q_params = runs[Algorithm.Q]["params"]
    measured = {alg.name: float(np.abs(Q_FMT.to_float(r["bittrue"].q) - r["float"].q).max()
                                / Q_FMT.lsb) for alg, r in runs.items()}
    policy_agree = {alg.name: int(np.sum(r["bittrue"].greedy_policy()
                                         == r["float"].greedy_policy()))
                    for alg, r in runs.items()}
    figures = {
        "config": {"n_states": cfg.n_states, "n_actions": cfg.n_actions,
                   "max_traces": cfg.max_traces, "tick_hz": cfg.tick_hz},
        "cycles_per_update": {k: v["mean"] for k, v in per_alg.items()},
        "cycles_per_update_max": {k: v["max"] for k, v in per_alg.items()},
        "trace_cycles_by_length": by_len,
        "sequential": {
            "cycles_per_update": {k: v["mean"] for k, v in seq_alg.items()},
            "cycles_per_update_max": {k: v["max"] for k, v in seq_alg.items()},
            "trace_cycles_by_length": seq_len,
            "cycles_per_action": measure_action_cycles(cfg),
        },
        "error_bound": {
            "unit": "LSB of learner_q (2^-16)",
            "step_q_no_traces": step_error_bound(q_params)["q"] / Q_FMT.lsb,
            "step_q_per_trace_e_max": {
                str(e): step_error_bound(runs[Algorithm.SARSA_LAMBDA]["params"], e)["q"]
                / Q_FMT.lsb for e in (1.0, 5.0, 32.0)},
            "run_q_learning_limit": run_error_bound(q_params, 10**9) / Q_FMT.lsb,
            "run_q_learning_this_run": run_error_bound(
                q_params, runs[Algorithm.Q]["updates"]) / Q_FMT.lsb,
            "measured_max_diff": measured,
            "greedy_states_equal_of_60": policy_agree,
        },
        "trace_truncation": {"algorithm": "SARSA_LAMBDA", "max_abs_q_diff": truncation},
        "learning": {alg.name: {f"seed_{seed}": stage_table(rs[alg]["episodes"])
                                for seed, rs in by_seed.items()} for alg in Algorithm},
        "params": RUN_PARAMS,
        "episodes": episodes,
    }
    if args.plot:
        out_dir = ensure_out_dir(args.plot, "--plot")
        policy_run = by_seed.get(POLICY_SEED, runs)[Algorithm.Q]
        plot_policy(policy_run, out_dir / "learner_policy.png",
                    POLICY_SEED if POLICY_SEED in by_seed else 1)
        plot_learning(by_seed, out_dir / "learner_learning.png")
        plot_trace_cost(by_len, truncation, out_dir / "learner_trace_cost.png", seq_len,
                        cfg.n_actions)
    return figures


def _axes_field(ax):
    from matplotlib.patches import Rectangle  # matplotlib: the optional plots extra

    for cx in range(FIELD_CELLS[0]):
        for cy in range(FIELD_CELLS[1]):
            inner = 1 <= cx <= FIELD_CELLS[0] - 2 and 1 <= cy <= FIELD_CELLS[1] - 2
            target = cx == FIELD_CELLS[0] - 1 and TARGET_Y_CM[0] <= cy * CELL_CM < TARGET_Y_CM[1]
            color = "white" if inner else ("gold" if target else "mistyrose")
            ax.add_patch(Rectangle((cx * CELL_CM, cy * CELL_CM), CELL_CM, CELL_CM,
                                   facecolor=color, edgecolor="0.7", lw=0.5))
    ax.plot(*START_CM, "o", color="green", ms=8)
    ax.set_xlim(0, FIELD_CELLS[0] * CELL_CM)
    ax.set_ylim(0, FIELD_CELLS[1] * CELL_CM)
    ax.set_aspect("equal")
    ax.set_xlabel("x (cm)")
    ax.set_ylabel("y (cm)")


def plot_policy(run_: dict, path, seed: int) -> None:
    plt = pyplot()

    q = Q_FMT.to_float(run_["bittrue"].q)
    fig, ax = plt.subplots(figsize=(9, 5))
    _axes_field(ax)
    for e in run_["episodes"][-15:]:
        xs, ys = zip(*e.path)
        ax.plot(xs, ys, color="tab:blue", alpha=0.35, lw=1)
    for s in range(q.shape[0]):
        dx, dy = cell_of_state(s)
        cx, cy = (dx + 1.5) * CELL_CM, (dy + 1.5) * CELL_CM
        if not q[s].any():
            ax.text(cx, cy, "-", ha="center", va="center", color="0.6", fontsize=8)
            continue
        phi = ACTION_PHI[greedy_action(q[s])]
        ang = np.radians(phi * 6.0)
        ax.annotate("", xy=(cx + 6 * np.cos(ang), cy + 6 * np.sin(ang)),
                    xytext=(cx - 6 * np.cos(ang), cy - 6 * np.sin(ang)),
                    arrowprops={"arrowstyle": "->", "color": "tab:red", "lw": 1.2})
        ax.text(cx, cy - 5.5, f"{phi:+d}", ha="center", va="center", fontsize=7)
    ax.set_title(f"Greedy phi per state after {len(run_['episodes'])} episodes of "
                 f"Q-learning (seed {seed}; arrows at 6x the turn), last 15 paths",
                 fontsize=10)
    fig.tight_layout()
    save_png(fig, path)


def plot_learning(by_seed: dict, path) -> None:
    plt = pyplot()

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    for k, alg in enumerate(Algorithm):
        ok = np.mean([[e.outcome == Kind.TARGET for e in rs[alg]["episodes"]]
                      for rs in by_seed.values()], axis=0)
        dist = np.mean([[e.distance_cm for e in rs[alg]["episodes"]]
                        for rs in by_seed.values()], axis=0)
        w = min(50, len(ok))
        color = f"C{k}"
        a1.plot(np.convolve(ok, np.ones(w) / w, mode="valid"), color=color, label=alg.name)
        a2.plot(np.convolve(dist, np.ones(w) / w, mode="valid"), color=color, label=alg.name)
    a1.set_xlabel("episode")
    a1.set_ylabel(f"target reached (moving mean of {w})")
    a2.set_xlabel("episode")
    a2.set_ylabel("walking distance along x (cm)")
    a1.legend()
    a1.grid(alpha=0.3)
    a2.grid(alpha=0.3)
    fig.suptitle(f"Learning on the grid field, mean of {len(by_seed)} noise seeds (bit-true "
                 "learner, alpha 0.2, gamma 0.95, lambda 0.8, epsilon 0.1)", fontsize=10)
    fig.tight_layout()
    save_png(fig, path)


def plot_trace_cost(by_len: dict, truncation: dict, path, seq_len: dict | None = None,
                    n_actions: int = 9) -> None:
    plt = pyplot()

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    for name, table in by_len.items():
        ks = sorted(table)
        a1.plot(ks, [table[k] for k in ks], "o-", label=f"{name} (measured)")
    ks = sorted({k for t in by_len.values() for k in t})

    a1.plot(ks, [cycles_per_update(Algorithm.SARSA_LAMBDA, k) for k in ks], "k--",
            lw=0.8, label="9 + 5n")
    one_step = cycles_per_update(Algorithm.Q)
    a1.axhline(one_step, color="tab:green", lw=0.8, label=f"Q-learning, SARSA: {one_step}")
    if seq_len:
        for name, table in seq_len.items():
            sk = sorted(table)
            a1.plot(sk, [table[k] for k in sk], "s-", ms=4,
                    label=f"{name}, sequential (measured)")
        sk = sorted({k for t in seq_len.values() for k in t})
        a1.plot(sk, [cycles_per_update(Algorithm.SARSA_LAMBDA, k, "sequential", n_actions)
                     for k in sk], "k:", lw=0.8, label="sequential formula")
        seq_one = cycles_per_update(Algorithm.Q, arch="sequential", n_actions=n_actions)
        a1.axhline(seq_one, color="tab:olive", lw=0.8,
                   label=f"sequential Q-learning, SARSA: {seq_one}")
        a1.set_yscale("log")
        # Room above the curves for the legend.
        a1.set_ylim(1, 3e4)
    a1.set_xlabel("trace list length n after the visit")
    a1.set_ylabel("clocks per update")
    a1.legend(fontsize=7, ncol=2, loc="upper left")
    a1.grid(alpha=0.3)
    ks = sorted(truncation)
    a2.semilogy(ks, [max(truncation[k], 1e-12) for k in ks], "o-")
    a2.set_xscale("log", base=2)
    a2.set_xlabel("trace list length K")
    a2.set_ylabel("max |Q_list - Q_exact|")
    a2.set_title("Truncation error, SARSA(lambda) grid run")
    a2.grid(alpha=0.3, which="both")
    fig.tight_layout()
    save_png(fig, path)
