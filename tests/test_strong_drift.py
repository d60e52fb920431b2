"""Issue 19's strong-drift family: the committed configs are the script's draw, within the
issue's bounds, and a re-run untrained walk gives the recorded figures."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from episodes import assert_same_episodes, episode_rows

from gaitcore.golden.shared.actions import ACTION_PHI
from gaitcore.sim.humanoid.instances import ROBOTS_DIR, load_config

ROOT = Path(__file__).resolve().parents[1]
FAMILY_DIR = ROBOTS_DIR / "strong_drift"
RECORD = ROOT / "docs" / "results" / "strong_drift" / "untrained.json"


def _script():
    spec = importlib.util.spec_from_file_location(
        "strong_drift_family", ROOT / "scripts" / "strong_drift_family.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def record():
    return json.loads(RECORD.read_text())


def test_family_is_the_first_ten_qualifying_candidates(record):
    fam = _script()
    files = sorted(FAMILY_DIR.glob("*.toml"))
    assert len(files) == 10
    kept = [c for c in record["candidates"] if c["rejected"] is None]
    assert [c["name"] for c in kept] == record["family"]
    assert sorted(f"s{c['seed']}.toml" for c in kept) == sorted(f.name for f in files)
    # Every candidate before the last kept one was tried, in order, and judged by the rule.
    assert [c["seed"] for c in record["candidates"]] == list(range(len(record["candidates"])))
    for c in record["candidates"]:
        assert fam.verdict(c["walks"]) == c["rejected"]
        assert fam.candidate(c["seed"]) == {k: c[k] for k in ("name", "seed", "offsets",
                                                              "weak", "factor")}


@pytest.mark.parametrize("path", sorted(FAMILY_DIR.glob("*.toml")), ids=lambda p: p.stem)
def test_config_is_the_draw_within_the_issues_bounds(path):
    fam = _script()
    d = tomllib.loads(path.read_text())
    c = fam.candidate(d["seed"])
    assert path.read_text() == fam.to_toml(c)
    offs = d["calibration"]["offsets"]
    assert set(offs) == {f"{s}_{k}" for s in ("left", "right")
                         for k in ("hip_yaw", "hip_pitch", "knee", "ankle_roll")}
    assert all(abs(v) <= 0.05 for v in offs.values())
    gains = d["asymmetry"]
    assert len(gains) == 1 and 0.85 <= next(iter(gains.values())) <= 1.0
    # Loadable by name, as `gaitcore train --robot strong_drift/sK` does.
    cfg = load_config(f"strong_drift/{path.stem}")
    assert cfg.offsets == offs


def test_rerun_walk_gives_the_recorded_figures(record):
    """The untrained walk is deterministic: one robot's first walk, run again, equals the
    record, and it is strong drift by the rule (no fall; turn or offset over the bound)."""
    fam = _script()
    c = next(c for c in record["candidates"] if c["name"] == record["family"][-1])
    walks = fam.untrained_walks(fam.candidate(c["seed"]))
    assert walks == c["walks"]
    assert fam.verdict(walks) is None
    assert all(abs(w["turn_deg"]) > 45 or w["max_lateral_m"] > 0.8 for w in walks)


PAPER_STATE = ROOT / "docs" / "results" / "strong_drift" / "paper_state"


HEADING_STATE = ROOT / "docs" / "results" / "strong_drift" / "heading"
TRIMMED = ROOT / "docs" / "results" / "strong_drift" / "trim"
CONSTANT_PHI = ROOT / "docs" / "results" / "strong_drift" / "constant_phi.json"


@pytest.mark.parametrize("folder,state,key", [
    (PAPER_STATE, "cell", "strong_drift_share_meeting_goals_paper_state"),
    (HEADING_STATE, "cell-heading", "strong_drift_share_meeting_goals"),
    (TRIMMED, "cell", "strong_drift_share_meeting_goals_paper_state_trimmed_actions")])
def test_state_summary_is_its_runs(folder, state, key):
    """The committed summary is what its run folders say: each robot ran the documented
    protocol (docs/results.md) with the summary's state to its end, and the share meeting
    the goals is recomputed from each run's final stage."""
    summary = json.loads((folder / "summary.json").read_text())
    spec = importlib.util.spec_from_file_location(
        "strong_drift_summary", ROOT / "scripts" / "strong_drift_summary.py")
    summ = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(summ)
    family = {f"s{n.removeprefix('strong')}" for n in json.loads(RECORD.read_text())["family"]}
    assert summary["robots_run"] == len(summary["robots"]) >= 1
    met = 0
    for row in summary["robots"]:
        assert row["robot"] in family
        settings = json.loads((folder / row["robot"] / "settings.json").read_text())
        assert settings["robot"] == f"strong_drift/{row['robot']}"
        assert settings.get("state", "cell") == state
        assert (settings["algorithm"], settings["lam"], settings["gamma"], settings["alpha"],
                settings["target_band_cm"], settings["seed"]) == (
            "watkins", 0.8, 0.95, 0.3, [51.0, 68.0], 1)
        final = next(s for s in json.loads((folder / row["robot"] / "stages.json")
                                           .read_text()) if s["stage"] == "final")
        assert final["count"] == 100 and row["episodes"] == 300
        assert row["meets_goals"] == summ.meets_goals(final)
        met += row["meets_goals"]
    assert summary[key] == met / len(summary["robots"])


def test_the_trimmed_runs_tables_are_the_trims_of_the_constant_phi_walks():
    """Each trimmed run learnt with trim + ACTION_PHI, the trim the least-squares line
    through the committed constant-phi walks at -7, 0, +7 (as ``gaitcore trim`` fits it)."""
    walks = {r["robot"]: {b["phi"]: b for b in r["by_phi"]}
             for r in json.loads(CONSTANT_PHI.read_text())["robots"]}
    summary = json.loads((TRIMMED / "summary.json").read_text())
    for row in summary["robots"]:
        pts = [(p, walks[row["robot"]][p]["turn_deg_per_cycle"]) for p in (-7, 0, 7)
               if not walks[row["robot"]][p]["fell"]]
        x, y = np.array(pts, dtype=float).T
        slope = ((x - x.mean()) * (y - y.mean())).sum() / ((x - x.mean()) ** 2).sum()
        trim = round(x.mean() - y.mean() / slope)
        table = [trim + p for p in ACTION_PHI]
        settings = json.loads((TRIMMED / row["robot"] / "settings.json").read_text())
        assert row["actions_deg"] == settings["actions_deg"] == table, row["robot"]


def test_constant_phi_record_reruns_and_judges_by_its_rule():
    """``constant_phi.json`` (which robots the paper's action set can hold at all): one
    robot's nine walks re-run to the recorded turn rates and falls, and every robot's
    ``bracketed`` recomputed from its rows by the script's rule."""
    spec = importlib.util.spec_from_file_location(
        "strong_drift_constant_phi", ROOT / "scripts" / "strong_drift_constant_phi.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    rec = json.loads((RECORD.parent / "constant_phi.json").read_text())
    tol = rec["tol_deg_per_cycle"]
    by_name = {r["robot"]: r for r in rec["robots"]}
    assert sorted(by_name) == sorted(mod.ROBOTS)
    assert mod.measure("s0", rec["cycles"], rec["seed"], tol) == by_name["s0"]
    for r in rec["robots"]:
        rates = [x["turn_deg_per_cycle"] for x in r["by_phi"] if not x["fell"]]
        assert r["bracketed"] == (min(rates) <= tol and max(rates) >= -tol)
    assert not by_name["s0"]["bracketed"] and not by_name["s16"]["bracketed"]
    assert rec["bracketed"] == 8


def test_heading_trial_record_reruns_and_its_figures_follow_from_its_episodes(tmp_path):
    """The heading-state trial on s13 (docs/results.md): its first two episodes re-run
    (the same episodes, ``tests/episodes.py``), and the committed stage figures are those of the committed episodes."""
    trial = RECORD.parent / "heading_trial"
    out = tmp_path / "s13"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "strong_drift_heading_trial.py"),
                    "--robot", "strong_drift/s13", "--out", str(out), "--episodes", "2",
                    "--stage-from", "0", "--json", str(tmp_path / "s13.json")],
                   check=True, capture_output=True)
    kept = episode_rows(trial / "s13_cell_heading_episodes.csv")
    assert_same_episodes(episode_rows(out / "episodes.csv"), kept[:2])
    rec = json.loads((trial / "s13_cell_heading.json").read_text())
    stage = kept[rec["stage"][0]:rec["stage"][1]]
    assert rec["figures"]["target_fraction"] == \
        sum(r["outcome"] == "target" for r in stage) / len(stage)
    assert rec["figures"]["lateral_offset_cm"] == pytest.approx(
        100 * sum(float(r["lateral_offset_m"]) for r in stage) / len(stage), rel=1e-12)
    paper = json.loads((trial / "s13_paper_state.json").read_text())["stages"]["300-449"]
    prows = episode_rows(trial / "s13_paper_state_episodes.csv")[300:450]
    assert paper["target_fraction"] == sum(r["outcome"] == "target" for r in prows) / 150
