"""A long laser run holds: what it records is bounded by ``record_every``, its memory does
not grow with the simulated time, the formation stays in its band and the filters'
hypothesis counts do not grow; the campaign cost projection adds up. (The 10,000 s run
itself and a 100-robot run are measured once, figures in docs/architecture.md.)"""

from __future__ import annotations

import pytest

from analysis.campaign.costs import project
from analysis.campaign.endurance import crowd_scenario, measure, quiet_scenario
from analysis.report.campaigns import SIZES


def test_recorded_memory_scales_with_one_over_record_every():
    a = measure(quiet_scenario(duration=20.0, record_every=2), tail=5.0)
    b = measure(quiet_scenario(duration=20.0, record_every=20), tail=5.0)
    assert a["samples"] == 201 and b["samples"] == 21
    assert a["arrays_bytes"] / b["arrays_bytes"] == pytest.approx(201 / 21, rel=1e-9)


def test_crowd_scenario_is_a_valid_ring_of_n_robots():
    sc = crowd_scenario(100, 5.0)
    assert len(sc.robots) == 100 and sc.planner.R > 2.0
    chord = 2 * sc.planner.R * 0.0314107590781  # sin(pi / 100)
    assert chord == pytest.approx(1.2 * sc.robot.body_diameter, rel=1e-6)


def test_projection_adds_the_faults_and_the_curve():
    size = SIZES["full"]
    runs = {"kidnap": [{"cpu_s": 10.0}, {"cpu_s": 30.0}], "target-speed": [{"cpu_s": 6.0}]}
    got = project(runs, cores=2)
    faults = (20.0 + 6.0) * size.seeds
    curve = 6.0 * len(size.curve_levels) * size.curve_seeds
    assert got["total_cpu_s"] == round(faults + curve)
    assert got["wall_min_on_cores"] == round((faults + curve) / 2 / 60, 1)


@pytest.fixture(scope="module")
def long_run():
    return measure(quiet_scenario(duration=1500.0), tail=30.0, stretches=10)


@pytest.mark.slow
def test_a_1500_s_laser_run_holds_its_formation_and_hypothesis_counts(long_run):
    hyp = long_run["hypotheses_per_stretch"]
    assert max(hyp[5:]) <= max(hyp[:5]), hyp  # the second half holds no more than the first
    assert max(hyp) <= 3 * 4, hyp  # 3 robots, each at most 4 carriers' worth of filters
    assert all(err <= 0.02 for err in long_run["final_err_rel"].values()), long_run


@pytest.mark.slow
def test_a_1500_s_laser_runs_memory_does_not_grow_with_duration(long_run):
    mb = [m for _, m in long_run["rss_mb_samples"]]
    assert len(mb) >= 8, long_run["rss_mb_samples"]
    quarter = len(mb) // 4
    # after the first quarter, resident memory stays within 10 MB of what it was then
    assert max(mb[quarter:]) <= max(mb[:quarter]) + 10.0, long_run["rss_mb_samples"]
