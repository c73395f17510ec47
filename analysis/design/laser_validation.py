"""Validation of designed gains in the laser loop: the scenario run with its hand-picked and
with the designed gains over the same seeds (the campaign's executors, processes or Dask),
and per steady-state window the paired differences of the settle time and of the
steady-state radius, spacing and angular-speed errors with 95% intervals
(:mod:`analysis.design.paired`; docs/architecture.md, "Robust gain design").

The settle time of a window is counted from the start of its stretch (t = 0 or the event
before it) to the first instant from which every formation quantity of the team active at
the window's end stays within the 2% band until the stretch ends
(:func:`analysis.design.settle.stretch_errors`). A stretch that never settles counts its
whole length (a censored value, flagged ``settled: false`` per run), so not settling is
the worst a run can do.

The angular speed settles to the steady state its own loop predicts: with a radio delay,
Version 1's ring turns at ``Omega / (1 + K_phi d)``
(:func:`analysis.design.noise.delayed_ring_rate`), a bias no gains of the tracker can
remove (2.2% for the hand-picked K_phi = 0.1 at the effective 0.221 s of ``loss: 0.3,
delay: 0.2``, beyond the 2% band). The settle time is the convergence to that steady
state (each gain set with its own K_phi, by the same rule); the window's steady-state
errors stay against the paper's Omega, so the bias is counted there.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

import encircle_core as ec
from analysis.design.noise import delayed_ring_rate
from analysis.design.paired import paired_interval, verdict
from analysis.design.settle import QUANTITIES, band_settle_time, stretch_errors

__all__ = ["LABELS", "ValidationTask", "run_one", "settled_by_text", "summarize",
           "validate_in_laser_loop", "window_settle_times"]

#: The two gain sets, in the order of the report.
LABELS = ("hand-picked", "designed")
#: Steady-state errors of a window: ours by the run's metrics' names.
STEADY_KEYS = {"radius": "target_distance_max_rel_err",
               "spacing": "consecutive_distance_max_rel_err",
               "angular_speed": "angular_speed_max_rel_err"}


@dataclass(frozen=True)
class ValidationTask:
    """One laser run: the scenario (as a mapping), the gains applied to it (none: its own),
    the label and the seed."""

    scenario: dict[str, Any]
    gains: dict[str, float] | None
    label: str
    seed: int
    band: float = 0.02


def window_settle_times(run: Any, band: float = 0.02) -> list[dict[str, Any]]:
    """Per steady-state window of ``run.metrics``: the settle time of its stretch (module
    notes: the angular speed against the delayed loop's steady state), whether it
    settled, each quantity's settle time (None: not settled), the quantity that set the
    formation's (``settled_by``: the latest, or the first never settled), and the window's
    steady-state errors."""
    t = run.arrays["t"]
    settle_rate = delayed_ring_rate(run.scenario)
    events = sorted(float(e["time"]) for e in run.events)
    out = []
    for w in run.metrics["windows"]:
        before = [e for e in events if e < w["end"] - 1e-9]
        start = before[-1] if before else float(t[0])
        k_end = int(np.flatnonzero(t <= w["end"] + 1e-9)[-1])
        ks = np.flatnonzero((t >= start - 1e-9) & (t <= w["end"] + 1e-9)) if not before else (
            np.flatnonzero((t > start + 1e-9) & (t <= w["end"] + 1e-9)))
        errs = stretch_errors(run, ks, k_end, settle_rate)
        per = {q: band_settle_time(errs["t"], errs[q], band) for q in QUANTITIES}
        settled = all(v is not None for v in per.values())
        settle = max(per.values()) - start if settled else float(w["end"] - start)  # type: ignore
        # the quantity that set it: the latest settle, or the first one never settled
        late = [q for q in QUANTITIES if per[q] is None] or [max(per, key=per.get)]  # type: ignore
        out.append({"start": w["start"], "end": w["end"], "n": w["n"], "stretch_start": start,
                    "settle_time": float(settle), "settled": settled,
                    "settle_per_quantity": {q: None if v is None else float(v - start)
                                            for q, v in per.items()},
                    "settled_by": late[0],
                    "settle_angular_speed": settle_rate,
                    **{q: float(w[key]) for q, key in STEADY_KEYS.items()}})
    return out


def run_one(task: ValidationTask) -> dict[str, Any]:
    """Simulate ``task`` in the laser loop; its windows (:func:`window_settle_times`) and
    its CPU seconds."""
    t0 = time.process_time()
    sc = ec.scenario_from_dict(task.scenario, origin=f"{task.label} seed {task.seed}")
    if task.gains:
        sc = sc.with_gains(**task.gains)
    run = ec.simulate(sc, localization="laser", seed=task.seed)
    return {"label": task.label, "seed": task.seed,
            "windows": window_settle_times(run, task.band),
            "cpu_s": time.process_time() - t0}


def summarize(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Pair the rows of both labels by seed; per window the paired interval of every
    metric, and the verdict (:func:`analysis.design.paired.verdict`)."""
    by = {lab: {r["seed"]: r for r in rows if r["label"] == lab} for lab in LABELS}
    seeds = sorted(set(by["designed"]) & set(by["hand-picked"]))
    if not seeds:
        raise ValueError("no seed was run with both gain sets")
    counts = {len(by[lab][s]["windows"]) for lab in LABELS for s in seeds}
    if len(counts) != 1:
        raise ValueError(f"the runs have different numbers of windows: {sorted(counts)}")
    windows = []
    for j in range(counts.pop()):
        ref = by["hand-picked"][seeds[0]]["windows"][j]
        entry: dict[str, Any] = {"start": ref["start"], "end": ref["end"], "n": ref["n"]}
        for metric in ("settle_time", *STEADY_KEYS):
            a = [by["designed"][s]["windows"][j][metric] for s in seeds]
            b = [by["hand-picked"][s]["windows"][j][metric] for s in seeds]
            entry[metric] = paired_interval(a, b)
        entry["settled"] = {lab: sum(by[lab][s]["windows"][j]["settled"] for s in seeds)
                            for lab in LABELS}
        entry["settled_by"] = {lab: _count(by[lab][s]["windows"][j].get("settled_by")
                                           for s in seeds) for lab in LABELS}
        windows.append(entry)
    return {"seeds": seeds, "method": "paired t, 95% two-sided", "windows": windows,
            "verdict": verdict(windows)}


def validate_in_laser_loop(scenario: Any, gains: dict[str, float], seeds: list[int], *,
                           executor: str = "processes", workers: int | None = 1,
                           scheduler: str | None = None, band: float = 0.02,
                           progress: bool = False, duration: float | None = None
                           ) -> dict[str, Any]:
    """Run both gain sets over ``seeds`` on the campaign's executors and summarize them;
    also the runs' rows and the wall and CPU seconds. ``progress``: a bar on stderr;
    ``duration``: the runs' length (default the scenario's; events after it dropped)."""
    from analysis.campaign.executors import map_tasks

    data = scenario.model_dump(mode="json", exclude_none=True)
    if duration is not None:
        data["duration"] = float(duration)
        data["events"] = [e for e in data.get("events", []) if e["time"] <= duration]
        ec.scenario_from_dict(data, origin="the validation's scenario")  # refused here
    tasks = [ValidationTask(data, None if lab == "hand-picked" else dict(gains), lab, s, band)
             for s in seeds for lab in LABELS]
    t0 = time.perf_counter()
    rows, where = map_tasks(run_one, tasks, executor=executor, workers=workers,
                            scheduler=scheduler, desc="laser runs", progress=progress)
    wall = time.perf_counter() - t0
    out = summarize(rows)
    out.update({"scenario": scenario.name, "gains": {"designed": dict(gains),
                                                     "hand-picked": _own_gains(scenario)},
                "duration": data["duration"], "runs": rows, "executor": where, "wall_s": wall,
                "cpu_s": float(sum(r["cpu_s"] for r in rows))})
    return out


def settled_by_text(window: dict[str, Any]) -> str:
    """``"angular_speed 9/10, radius 1/0"``: per quantity, in how many runs (designed /
    hand-picked) it set the window's settle time; empty for a summary without the count."""
    by = window.get("settled_by")
    if by is None:
        return ""
    return ", ".join(f"{q} {by['designed'][q]}/{by['hand-picked'][q]}" for q in QUANTITIES
                     if by["designed"][q] or by["hand-picked"][q])


def _count(names: Any) -> dict[str, int]:
    """How many runs each quantity's settle time set (runs without the record skipped)."""
    out = {q: 0 for q in QUANTITIES}
    for q in names:
        if q is not None:
            out[q] += 1
    return out


def _own_gains(scenario: Any) -> dict[str, float]:
    pl, tr = scenario.planner, scenario.tracker
    return {"K_rho": pl.K_rho, "K_phi": pl.K_phi, "Kp": tr.Kp, "Kd": tr.Kd}
