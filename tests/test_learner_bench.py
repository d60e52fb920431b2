"""``gaitcore bench learner``: the figures the issue names, and bad input from the CLI."""

import json
import re

import pytest

from gaitcore.cli import main
from gaitcore.golden.learner import Algorithm
from gaitcore.hdl.learner import cycles_per_update


def test_bench_quick_figures(tmp_path):
    out = tmp_path / "learner.json"
    assert main(["bench", "learner", "--quick", "--json", str(out),
                 "--plot", str(tmp_path / "img")]) == 0
    fig = json.loads(out.read_text())
    cpu = fig["cycles_per_update"]
    assert cpu["Q"] <= 4 and cpu["SARSA"] <= 4
    assert fig["cycles_per_update_max"]["Q"] == 4
    assert fig["cycles_per_update_max"]["SARSA"] == 4
    for alg in ("WATKINS", "SARSA_LAMBDA"):
        by_len = fig["trace_cycles_by_length"][alg]
        assert all(v == 9 + 5 * int(n) for n, v in by_len.items())
    seq = fig["sequential"]
    for alg in Algorithm:
        if alg.uses_traces:
            by_len = seq["trace_cycles_by_length"][alg.name]
            assert len(by_len) >= 2
            assert all(v == cycles_per_update(alg, int(n), "sequential")
                       for n, v in by_len.items())
        else:
            assert seq["cycles_per_update"][alg.name] == seq["cycles_per_update_max"][
                alg.name] == cycles_per_update(alg, arch="sequential")
    assert 32 < seq["cycles_per_action"] < 40   # 32 LFSR steps, decision, handshakes
    bound = fig["error_bound"]
    assert all(0 < v <= bound["run_q_learning_this_run"]
               for k, v in bound["measured_max_diff"].items() if k in ("Q", "SARSA"))
    trunc = fig["trace_truncation"]["max_abs_q_diff"]
    assert trunc["1"] >= trunc["16"] >= trunc["64"]
    for name in ("learner_policy.png", "learner_learning.png", "learner_trace_cost.png"):
        assert (tmp_path / "img" / name).stat().st_size > 10_000


@pytest.mark.parametrize("argv,match", [
    (["--states", "0"], "--states.*n_states must be in \\[1, 4096\\]"),
    (["--actions", "40"], "n_actions must be in \\[2, 16\\]"),
    (["--traces", "0"], "max_traces must be in \\[1, 64\\]"),
    (["--episodes", "0"], "--episodes must be >= 1"),
])
def test_bench_bad_input(argv, match, capsys):
    assert main(["bench", "learner", "--quick", *argv]) == 2
    assert re.search(match, capsys.readouterr().err)
