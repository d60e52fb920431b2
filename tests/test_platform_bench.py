"""``gaitcore bench platform``: its figures under their stable names, and its plot."""

import json

from gaitcore.cli import main


def test_bench_platform_quick_writes_its_figures_and_plot(tmp_path):
    out, plot = tmp_path / "bench.json", tmp_path / "tracking.png"
    assert main(["bench", "platform", "--quick", "--json", str(out), "--plot", str(plot)]) == 0
    fig = json.loads(out.read_text())
    for mode in ("ideal", "camera"):
        assert 0 < fig[f"tracking_max_err_frac_x_{mode}"] <= 0.1
        assert 0 < fig[f"tracking_max_err_frac_y_{mode}"] <= 0.1
        assert fig[f"tracking_p95_err_frac_{mode}"] <= max(
            fig[f"tracking_max_err_frac_x_{mode}"], fig[f"tracking_max_err_frac_y_{mode}"])
        assert fig[f"platform_update_us_{mode}"] > 0
        assert fig[f"walked_m_{mode}"] > 0.05
    assert fig["rope_max_tension_walking_n"] == 0.0 and fig["rope_min_slack_m"] > 0.02
    assert fig["camera_minus_ideal_max_px"] < 1.5
    assert 0 < fig["platform_share_of_tick_ideal"] < 1
    lo, hi = fig["area_band_px"]
    assert 0 < lo < hi
    assert plot.stat().st_size > 10_000


def test_bench_platform_refuses_a_bad_length(capsys):
    assert main(["bench", "platform", "--seconds", "0.1"]) == 2
    assert "--seconds" in capsys.readouterr().err
