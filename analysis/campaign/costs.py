"""What a campaign run costs, per fault, and what ``encircle report --full`` will take.

``python -m analysis.campaign.costs --seeds K`` runs K seeds of every fault at its default
magnitude, one at a time in this process, in the loop and at the duration the full
report uses (:data:`analysis.report.campaigns.SIZES`), and prints each run's wall-clock and
CPU seconds. CPU seconds are what a shared machine does not inflate; the projection
divides the full report's total CPU by the cores (:func:`project`). ``--profile FAULT``
profiles one seed instead and prints where its time goes.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import pstats
import sys
import time
from typing import Any

from analysis.campaign.faults import FAULTS
from analysis.campaign.runner import Task, campaign_base, one_run
from encircle_core.sim.scenario import load_scenario


def _full_size() -> Any:
    from analysis.report.campaigns import SIZES

    return SIZES["full"]


def time_runs(seeds: int, faults: list[str] | None = None) -> dict[str, list[dict[str, float]]]:
    """Per fault, one ``{seed, wall_s, cpu_s, success}`` per run (seeds 0..K-1)."""
    size = _full_size()
    base = campaign_base(load_scenario("paper-fig4"), size.duration)
    out: dict[str, list[dict[str, float]]] = {}
    for name in faults or list(FAULTS):
        f = FAULTS[name]
        out[name] = []
        for seed in range(seeds):
            c0, w0 = time.process_time(), time.perf_counter()
            row, _ = one_run(Task(base, name, f.default, seed, size.localization, f.tol))
            out[name].append({"seed": seed, "wall_s": round(time.perf_counter() - w0, 2),
                              "cpu_s": round(time.process_time() - c0, 2),
                              "success": bool(row["success"])})
            print(name, out[name][-1], file=sys.stderr, flush=True)
    return out


def project(runs: dict[str, list[dict[str, float]]], cores: int = 2) -> dict[str, float]:
    """The full report's campaign CPU (mean CPU per run of each fault times its seeds,
    plus the target-speed curve's levels x seeds at the target-speed mean) and its wall
    time on ``cores`` cores kept busy."""
    size = _full_size()
    mean = {k: sum(r["cpu_s"] for r in v) / len(v) for k, v in runs.items() if v}
    faults = sum(m * size.seeds for m in mean.values())
    curve = mean.get("target-speed", 0.0) * len(size.curve_levels) * size.curve_seeds
    return {"faults_cpu_s": round(faults), "curve_cpu_s": round(curve),
            "total_cpu_s": round(faults + curve),
            "wall_min_on_cores": round((faults + curve) / cores / 60, 1), "cores": cores}


def profile(fault: str, seed: int = 0, top: int = 25) -> str:
    """cProfile of one run of ``fault`` at its default (the full report's loop and
    duration): the ``top`` functions by own time, then by cumulative time."""
    size = _full_size()
    base = campaign_base(load_scenario("paper-fig4"), size.duration)
    f = FAULTS[fault]
    prof = cProfile.Profile()
    prof.runcall(one_run, Task(base, fault, f.default, seed, size.localization, f.tol))
    buf = io.StringIO()
    stats = pstats.Stats(prof, stream=buf)
    stats.sort_stats("tottime").print_stats(top)
    stats.sort_stats("cumulative").print_stats(top)
    return buf.getvalue()


def main(argv: list[str] | None = None) -> int:
    """``python -m analysis.campaign.costs [--seeds K] [--fault NAME ...] [--profile NAME]``."""
    p = argparse.ArgumentParser(prog="python -m analysis.campaign.costs",
                                description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=2, help="seeds per fault (0..K-1)")
    p.add_argument("--fault", action="append", choices=list(FAULTS),
                   help="only this fault (repeatable; default: every fault)")
    p.add_argument("--profile", choices=list(FAULTS), help="profile one seed of this fault")
    args = p.parse_args(argv)
    if args.profile:
        print(profile(args.profile))
        return 0
    runs = time_runs(args.seeds, args.fault)
    print(json.dumps({"runs": runs, "projection": project(runs)}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
