"""The laser loop end to end: ``paper-fig4`` with on-board laser localization, 700 s.

``value`` is the wall time of the run as ``simulate`` runs it (the robots' agents
batched by :class:`~encircle_core.sim.team.Team`, compiled filters and sensing), after a
1 s warm-up run that loads the numba caches. ``baseline`` is the same loop, in the same
process, on the reference on-board code (:class:`~encircle_core.sim.onboard.Agents`,
``onboard="reference"``, the same compiled filters; the two give the same numbers). Both
run the same scenario and seed; the baseline over a possibly shorter run scaled linearly
to 700 s. ``ratio`` is ``baseline / value`` (the speed-up). The note adds both runs'
CPU seconds (``process_time``, steadier than wall time on a shared machine). Quick
mode times shorter runs, scaled the same way, and says so in the record's ``note``.

The baseline is this checkout's reference, not an earlier version of the code: it shares
the loop, the compiled control period, scans, filters and dominance check with the
batched agents, so the ratio is the batching's gain alone and understates the speed-up
over earlier code (measured process against process, docs/architecture.md, "Where the
laser loop's time goes"); the note says so. ``--against REV`` adds that figure in the same
run: this checkout's ``encircle simulate paper-fig4`` against the one of git revision REV,
each in a subprocess (record ``simulate_fig4_laser_vs_revision``, also in the note).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from encircle_core.sim.scenario import Scenario, load_scenario
from encircle_core.sim.simulate import run_strategy
from encircle_core.sim.strategies import make_localization

NAME = "laser_loop"
TARGET = 700.0


def with_backend(scenario: Scenario, backend: str) -> Scenario:
    """``scenario`` with its localizer implementation set (``localization.filter.backend``)."""
    loc = scenario.localization.model_dump() if scenario.localization is not None else {}
    loc.setdefault("filter", {})["backend"] = backend
    return scenario.replace(localization=loc)


def _timed(duration: float, onboard: str) -> tuple[float, float]:
    """Wall and CPU seconds of a paper-fig4 laser run of ``duration`` [s] on ``onboard``."""
    sc = load_scenario("paper-fig4")
    sc = sc.replace(duration=duration)
    rng = np.random.default_rng(sc.seed)
    loc = make_localization("laser", sc, [r.id for r in sc.robots], rng, onboard)
    t0, c0 = time.perf_counter(), time.process_time()
    run_strategy(sc, loc, rng)
    return time.perf_counter() - t0, time.process_time() - c0


def measure(fast_duration: float, reference_duration: float, quick: bool
            ) -> dict[str, Any]:
    """One ``sim_fig4_laser_700s`` record from runs of the given simulated durations [s]."""
    _timed(1.0, "team")  # warm-up: the numba caches
    fast, fast_cpu = (s * TARGET / fast_duration for s in _timed(fast_duration, "team"))
    ref, ref_cpu = (s * TARGET / reference_duration
                    for s in _timed(reference_duration, "reference"))
    scaled = "" if fast_duration == TARGET else f" over {fast_duration:g} s scaled to 700 s"
    ref_scaled = "" if reference_duration == TARGET else \
        f" over {reference_duration:g} s scaled to 700 s"
    note = (f"value: the batched agents (Team){scaled or ' over the full 700 s'}; "
            f"baseline: the reference on-board code (Agents){ref_scaled or ' over 700 s'}, "
            "same process, sharing the loop, the compiled period, scans, filters and "
            "dominance check (so not a figure against earlier code); CPU "
            f"{fast_cpu:.2f} s against {ref_cpu:.2f} s ({ref_cpu / fast_cpu:.2f}x)"
            + ("; quick mode (shorter runs)" if quick else ""))
    return {"name": "sim_fig4_laser_700s", "value": fast, "unit": "s", "baseline": ref,
            "ratio": ref / fast, "note": note}


def against_revision(revision: str, duration: float, quick: bool) -> dict[str, Any]:
    """``simulate_fig4_laser_vs_revision``: ``encircle simulate paper-fig4`` (the laser
    loop) of this checkout (``value``) against git revision ``revision``'s
    (``baseline``), best of alternated subprocess runs; ``ratio`` the speed-up."""
    from analysis.bench._revision import compare

    got = compare(revision, "paper-fig4", duration, 1 if quick else 2)
    scaled = "" if duration == TARGET else f" over {duration:g} s"
    note = (f"encircle simulate paper-fig4{scaled} in a subprocess, this checkout against "
            f"{revision} ({got['commit']}), best of {1 if quick else 2} alternated runs "
            f"after a warm-up each; CPU {got['cpu']:.2f} s against {got['old_cpu']:.2f} s "
            f"({got['old_cpu'] / got['cpu']:.2f}x)")
    return {"name": "simulate_fig4_laser_vs_revision", "value": got["wall"], "unit": "s",
            "baseline": got["old_wall"], "ratio": got["old_wall"] / got["wall"],
            "note": note}


def run(quick: bool, against: str | None = None) -> list[dict[str, Any]]:
    """Full mode: both runs over the whole 700 s; quick: 35 s of each. With ``against``
    (a git revision) also :func:`against_revision`, whose figure the first note repeats."""
    if against is not None:
        from analysis.bench._revision import resolve

        resolve(against)  # a bad revision is refused before anything runs
    duration = 35.0 if quick else TARGET
    records = [measure(duration, duration, quick)]
    if against is not None:
        rec = against_revision(against, duration, quick)
        records[0]["note"] += (f"; encircle simulate against {against}: {rec['value']:.2f} s "
                               f"against {rec['baseline']:.2f} s wall ({rec['ratio']:.2f}x; "
                               "record simulate_fig4_laser_vs_revision)")
        records.append(rec)
    return records
