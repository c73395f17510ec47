"""The join diagnosis of the campaigns: who saw whom when a robot joined, against the run."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.campaign import campaign_base, plan
from analysis.campaign.runner import injected
from analysis.campaign.visibility import CASES, case_of, join_view, view_table
from analysis.report.campaigns import join_views
from encircle_core.sim.scenario import load_scenario
from encircle_core.sim.simulate import simulate


@pytest.fixture(scope="module")
def join_tasks():
    base = campaign_base(load_scenario("paper-fig4"), 40.0)
    return plan(base, "join", range(60), localization="laser")


def _first(tasks, case):
    return next(t for t in tasks if case_of(join_view(t)) == case)


@pytest.mark.parametrize("case, localizes", [(CASES[0], True), (CASES[3], False)])
def test_the_view_at_the_join_says_whether_the_joiner_localizes(join_tasks, case, localizes):
    task = _first(join_tasks, case)
    inj, sc = injected(task)
    run = simulate(sc, localization="laser", seed=task.seed)
    col = [r.id for r in sc.robots].index(inj.robot)
    rho = run.arrays["est_polar"][-1, col, 0]
    assert np.isfinite(rho) == localizes


def test_a_fault_without_a_join_has_no_view():
    base = campaign_base(load_scenario("paper-fig4"), 40.0)
    tasks = plan(base, "kidnap", range(2), localization="laser")
    assert join_view(tasks[0]) is None
    assert view_table(tasks, [{"success": True}] * 2) == []


def test_the_report_counts_failures_by_view(join_tasks):
    tasks = join_tasks[:12]
    rows = [{"success": k % 3 != 0} for k in range(len(tasks))]
    md = join_views({"join": tasks, "kidnap": []}, {"join": rows, "kidnap": []})
    assert md[0].startswith("### Why")
    table = view_table(tasks, rows)
    assert sum(runs for _, runs, _ in table) == 12
    assert sum(failed for *_, failed in table) == 4
    assert md[-1].startswith("Of the 4 failed runs")
