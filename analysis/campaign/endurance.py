"""A long run holds: memory, formation and hypothesis counts of a long laser run.

``measure(scenario, ...)`` simulates one run while a thread samples the process's
resident memory (``/proc/self/statm``, where the system has it) and returns the peak
(``resource.getrusage``), the recorded arrays' bytes, the worst formation errors over the
run's last ``tail`` seconds (:func:`analysis.campaign.criteria.formation_errors`) and the
hypotheses the robots' filters hold per stretch of the run. ``python -m
analysis.campaign.endurance`` runs it from the command line (one process per run, so the
peak is that run's alone) and prints JSON.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from analysis.campaign.criteria import formation_errors
from analysis.campaign.faults import strip_events
from encircle_core.sim.scenario import Scenario, load_scenario, scenario_from_dict
from encircle_core.sim.simulate import simulate

PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096


def quiet_scenario(name: str = "paper-fig4", duration: float = 10_000.0,
                   record_every: int | None = None) -> Scenario:
    """``name`` without its events (and the robots that only joined by them), ``duration``
    s long, recording every ``record_every`` control steps (the scenario's own if None)."""
    data = strip_events(load_scenario(name).model_dump(mode="json", exclude_none=True))
    data["duration"] = float(duration)
    if record_every is not None:
        data["record_every"] = int(record_every)
    return scenario_from_dict(data, origin=f"{name} without events")


def crowd_scenario(n: int, duration: float, seed: int = 0) -> Scenario:
    """``n`` robots near a circle about a cooperating target, its radius R chosen so that
    the splay chord is 1.2 body diameters, the laser's range stretched to 1.6 R so that the
    target stays in view; start phases evenly spread, jittered."""
    base = load_scenario("paper-fig4").model_dump(mode="json", exclude_none=True)
    body = base["robot"]["body_diameter"]
    R = 1.2 * body / (2 * math.sin(math.pi / n))
    rng = np.random.default_rng(seed)
    robots = []
    for i in range(n):
        phi = 2 * math.pi * (i + rng.uniform(-0.1, 0.1)) / n
        rho = R * rng.uniform(1.0, 1.1)
        robots.append({"id": i + 1, "pose": [rho * math.cos(phi), rho * math.sin(phi),
                                             float(phi + math.pi / 2)], "active": True})
    base.update(name=f"crowd-{n}", duration=float(duration), robots=robots, events=[])
    base["planner"]["R"] = R
    base["radio"] = {**base["radio"], "range": 3.0 * R}
    base["localization"] = {**base.get("localization", {}),
                            "laser": {"max_range": 1.6 * R}}
    return scenario_from_dict(base, origin=f"{n} robots")


class _Sampler:
    """Resident memory every ``period`` s in a daemon thread (empty where the system has
    no ``/proc/self/statm``)."""

    def __init__(self, period: float = 1.0) -> None:
        self.period, self.samples = period, []
        self._stop = threading.Event()
        self._t0 = time.perf_counter()
        self._thread = threading.Thread(target=self._loop, daemon=True)

    def _loop(self) -> None:
        statm = Path("/proc/self/statm")
        while statm.exists() and not self._stop.wait(self.period):
            rss = int(statm.read_text().split()[1]) * PAGE
            self.samples.append((time.perf_counter() - self._t0, rss))

    def __enter__(self) -> _Sampler:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


def peak_rss_bytes() -> int:
    """This process's peak resident memory so far (ru_maxrss, KiB on Linux)."""
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


def measure(scenario: Scenario, *, localization: str = "laser", seed: int = 0,
            tail: float = 30.0, stretches: int = 10) -> dict[str, Any]:
    """Simulate ``scenario`` and report what a long run must hold (module notes).

    Returns
    -------
    ``wall_s``, ``sim_s``, ``realtime_factor`` (simulated / wall seconds), ``peak_rss_mb``
    (whole process), ``rss_mb_samples`` (wall s, MB), ``arrays_bytes`` (what the run
    recorded), ``samples``, ``final_err_rel`` (worst radius, spacing and phase errors over
    the last ``tail`` s), and ``hypotheses_per_stretch``: the run cut into ``stretches``
    equal parts, the most hypotheses any robot held in each (None with ideal localization).
    """
    before = peak_rss_bytes()
    t0 = time.perf_counter()
    with _Sampler() as sampler:
        run = simulate(scenario, localization=localization, seed=seed)
    wall = time.perf_counter() - t0
    a = run.arrays
    err = formation_errors(a, scenario.planner.R)
    last = a["t"] >= a["t"][-1] - tail
    hyp = a["hypotheses"]
    per = None
    if np.isfinite(hyp).any():
        per = [int(np.nanmax(part)) for part in np.array_split(hyp, stretches)]
    return {"scenario": scenario.name, "robots": len(scenario.robots),
            "localization": localization, "seed": seed,
            "sim_s": float(scenario.duration), "record_every": scenario.record_every,
            "wall_s": round(wall, 2), "realtime_factor": round(scenario.duration / wall, 2),
            "peak_rss_mb": round(peak_rss_bytes() / 2**20, 1),
            "peak_rss_before_mb": round(before / 2**20, 1),
            "rss_mb_samples": [(round(t, 1), round(b / 2**20, 1))
                               for t, b in sampler.samples],
            "arrays_bytes": int(sum(v.nbytes for v in a.values())),
            "samples": int(len(a["t"])),
            "final_err_rel": {k: float(err[k][last].max())
                              for k in ("radius", "spacing", "phase")},
            "hypotheses_per_stretch": per}


def main(argv: list[str] | None = None) -> int:
    """``python -m analysis.campaign.endurance [--duration S] [--record-every K]
    [--robots N] [--json PATH]``: one measured run, printed as JSON."""
    p = argparse.ArgumentParser(prog="python -m analysis.campaign.endurance",
                                description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=10_000.0, help="simulated seconds")
    p.add_argument("--record-every", type=int, default=None,
                   help="record every K control steps (default: the scenario's)")
    p.add_argument("--robots", type=int, default=None,
                   help="a crowd of N robots instead of paper-fig4 without events")
    p.add_argument("--seed", type=int, default=0, help="the run's seed")
    p.add_argument("--json", type=Path, default=None, help="also write the figures here")
    args = p.parse_args(argv)
    sc = (quiet_scenario(duration=args.duration, record_every=args.record_every)
          if args.robots is None else crowd_scenario(args.robots, args.duration))
    out = measure(sc, seed=args.seed)
    text = json.dumps(out, indent=1)
    if args.json is not None:
        from encircle_core.io import write_atomic

        write_atomic(args.json, lambda fh: fh.write(text.encode()))
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
