"""``encircle bench --only cores``: each CPU timed alone and all at once, on one workload."""

from __future__ import annotations

import os

from analysis.bench import cores


def test_records_name_every_cpu_and_the_speed_up_against_the_fastest_alone() -> None:
    recs = {r["name"]: r for r in cores.run(quick=True)}
    cpus = sorted(os.sched_getaffinity(0))
    assert set(recs) == {*(f"core{c}_alone" for c in cpus), "cores_at_once_throughput"}
    fastest = min(recs[f"core{c}_alone"]["value"] for c in cpus)
    for c in cpus:
        r = recs[f"core{c}_alone"]
        assert r["unit"] == "s" and r["baseline"] == fastest and r["ratio"] >= 1.0
    together = recs["cores_at_once_throughput"]
    assert together["baseline"] == 1.0 / fastest
    assert abs(together["ratio"] - together["value"] * fastest) < 1e-12


def test_the_workload_is_the_loop_it_times() -> None:
    # more iterations take longer: the figure measures the loop, not process start-up
    assert cores.spin(2_000_000) > cores.spin(20_000)
