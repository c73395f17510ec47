"""The report's campaign section, in quick mode: tables, figures, the breakdown curve, and
the faults it cannot run listed as missing inputs with their reasons; the Wilson interval
against known values; a failed seed's command re-runs its row."""

import math
import shlex
from types import SimpleNamespace

import pytest

from analysis.campaign import FAULTS, Task, campaign_base, one_run, results_csv, summarize
from analysis.campaign.io import Z95, wilson_interval
from analysis.cli import main
from analysis.report import campaigns
from analysis.report.base import Context
from encircle_core.sim.scenario import load_scenario


def test_quick_section(tmp_path):
    res = campaigns.build(Context(root=tmp_path, quick=True))
    md = res.markdown
    assert md.startswith(f"## {campaigns.TITLE}")
    assert "quick mode" in md and "1 seed(s) per fault" in md
    assert "| kidnap | 1 count |" in md and "| short-radio | 1.6 ratio |" in md
    assert "Wilson 95% interval" in md and "| 0.207-1.000 |" in md  # 1 of 1
    assert "### Failed seeds" in md
    # 0.1 x holds, 1.5 x breaks down (ideal loop, 60 s)
    assert "breaks down (success below 50%) from 1.5 x" in md and "held up to 0.1 x" in md
    for fig in res.figures:
        assert (tmp_path / fig).read_bytes()[:4] == b"\x89PNG"
    assert res.missing == [] and res.errors == []  # quick mode runs supported faults only


def test_modes():
    assert campaigns.mode(SimpleNamespace(quick=True, full=True)) == "quick"
    assert campaigns.mode(SimpleNamespace(quick=False, full=False)) == "default"
    assert campaigns.mode(SimpleNamespace(quick=False, full=True)) == "full"
    assert campaigns.SIZES["full"].seeds >= 100 and campaigns.SIZES["full"].executor == "dask"


@pytest.mark.parametrize("k,n,lo,hi", [
    (8, 10, 0.4902, 0.9433),   # the textbook example (Wilson 1927; Newcombe 1998)
    (0, 10, 0.0, 0.2775),
    (10, 10, 0.7225, 1.0),
    (100, 100, 0.9630, 1.0),
    (95, 100, 0.8882, 0.9785),
])
def test_wilson_interval_matches_known_values(k, n, lo, hi):
    got = wilson_interval(k, n)
    assert got == pytest.approx((lo, hi), abs=5e-5)
    # and it is the set of rates p whose score test |k - n p| <= z sqrt(n p (1 - p)) passes
    for p in got:
        assert abs(k - n * p) == pytest.approx(Z95 * math.sqrt(n * p * (1 - p)), abs=1e-6)


def test_wilson_interval_refuses_impossible_counts():
    with pytest.raises(ValueError):
        wilson_interval(3, 2)


def test_a_failed_seeds_command_reruns_its_row(tmp_path, monkeypatch):
    size = campaigns.SIZES["quick"]
    base = campaign_base(load_scenario("paper-fig4"), size.duration)
    row, _ = one_run(Task(base, "kidnap", 1.0, 123, size.localization))
    text = campaigns.failed_seeds({"kidnap": [{**row, "success": False}],
                                   "join": []}, size)
    assert text.count("\n") == 0 and text.startswith("- `kidnap` seed 123 (final errors: ")
    cmd = text.split(": `")[-1].rstrip("`")
    assert cmd == campaigns.rerun_command("kidnap", 123, size)
    monkeypatch.chdir(tmp_path)
    assert main(shlex.split(cmd)[1:]) == 0
    got = (tmp_path / "runs" / "kidnap-seed123" / "results.csv").read_text()
    assert got == results_csv([row], FAULTS["kidnap"])


def test_summary_gives_the_interval_and_the_failed_seeds():
    rows = [{"seed": s, "level": 1.0, "sweep_value": None, "success": s != 2,
             "recovery_time": 10.0 * s if s != 2 else None, "radius_err": 0.01,
             "spacing_err": 0.01, "phase_err": 0.03 if s == 2 else 0.01} for s in range(5)]
    g = summarize(rows, FAULTS["kidnap"], {})["levels"][0]
    assert g["success_rate"] == 0.8 and g["failed_seeds"] == [2]
    assert g["success_rate_wilson95"] == [round(x, 6) for x in wilson_interval(4, 5)]
    assert g["recovery_time_quantiles_s"]["q50"] == 20.0


def test_the_sections_campaigns_run_each_distinct_task_once(monkeypatch):
    """The curve's level 0.1 repeats seeds of the target-speed campaign: run once, and
    both get the same row."""
    import analysis.campaign as campaign

    size = campaigns.SIZES["quick"]
    base = campaign_base(load_scenario("paper-fig4"), size.duration)
    fault = campaign.plan(base, "target-speed", range(5, 8), localization="ideal")
    curve = campaign.plan(base, "target-speed", range(5, 7), levels=[0.1, 0.5],
                          localization="ideal")
    seen = []
    real = campaign.run_campaign

    def counting(tasks, **kw):
        seen.extend((t.level, t.seed) for t in tasks)
        return real(tasks, **kw)

    monkeypatch.setattr(campaign, "run_campaign", counting)
    (fault_rows, curve_rows), seconds = campaigns._run_all([fault, curve], "processes")
    assert sorted(seen) == [(0.1, 5), (0.1, 6), (0.1, 7), (0.5, 5), (0.5, 6)]
    assert [len(s) for s in seconds] == [3, 2]  # the shared runs timed in the first
    assert curve_rows[:2] == fault_rows[:2]
    assert [(r["level"], r["seed"]) for r in curve_rows] == [
        (0.1, 5), (0.1, 6), (0.5, 5), (0.5, 6)]
