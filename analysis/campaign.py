"""Monte Carlo fault campaigns: many seeded runs of a scenario with one injected fault.

Each run draws its fault from ``numpy.random.default_rng(seed)``, simulates the perturbed
scenario, and measures whether and how fast the formation recovers: the recovery time is
the time from the fault until the Fig. 5 quantities enter the tolerance band (consecutive
distances within ``tol`` of 2R sin(pi/n), distances to the target within ``tol`` of R) and
stay there to the end of the run.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from encircle_core.errors import ConfigError
from encircle_core.sim.metrics import formation_series
from encircle_core.sim.scenario import Scenario, scenario_from_dict
from encircle_core.sim.simulate import simulate

FIELDS = ("seed", "fault", "fault_time", "robot", "param", "n_after", "success",
          "recovery_time", "final_gap_err", "final_rho_err")


@dataclass(frozen=True)
class Fault:
    """A fault applied to a scenario dict: ``apply(data, rng) -> (data, time, robot, param)``
    (``robot`` -1 and ``param`` NaN where they do not apply)."""

    name: str
    description: str
    apply: Callable[[dict[str, Any], np.random.Generator],
                    tuple[dict[str, Any], float, int, float]]


def _active_at_start(data: dict[str, Any]) -> list[dict[str, Any]]:
    return [r for r in data["robots"] if r.get("active", True)]


def strip_events(data: dict[str, Any]) -> dict[str, Any]:
    """The scenario without its own events (and the robots that only joined by them), so
    that the campaign's fault is the only perturbation."""
    data["robots"] = _active_at_start(data)
    data["events"] = []
    return data


def _kidnap(data: dict[str, Any], rng: np.random.Generator) -> tuple[dict, float, int]:
    robots = _active_at_start(data)
    if len(robots) < 2:
        raise ConfigError("fault 'kidnap' needs at least 2 robots active at the start")
    victim = robots[int(rng.integers(len(robots)))]["id"]
    t = float(rng.uniform(0.3, 0.5) * data["duration"])
    data["events"] = [{"time": t, "kind": "kidnap", "robot": victim}]
    return data, t, victim, float("nan")


def _join(data: dict[str, Any], rng: np.random.Generator) -> tuple[dict, float, int]:
    body = data.get("robot", {}).get("body_diameter", 0.13)
    R = data["planner"]["R"]
    tx, ty = data.get("target", {}).get("position", [0.0, 0.0])
    new_id = max(r["id"] for r in data["robots"]) + 1
    for _ in range(100):
        r, a = rng.uniform(1.5 * R + body, 3.0 * R + body), rng.uniform(-np.pi, np.pi)
        p = [tx + r * np.cos(a), ty + r * np.sin(a), float(rng.uniform(-np.pi, np.pi))]
        if all(np.hypot(p[0] - q["pose"][0], p[1] - q["pose"][1]) > 2 * body
               for q in data["robots"]):
            break
    t = float(rng.uniform(0.3, 0.5) * data["duration"])
    data["robots"].append({"id": new_id, "pose": [float(x) for x in p], "active": False})
    data["events"] = [{"time": t, "kind": "join", "robot": new_id}]
    return data, t, new_id, float("nan")


def _short_radio(data: dict[str, Any], rng: np.random.Generator) -> tuple[dict, float, int]:
    R = data["planner"]["R"]
    chord = 2 * R * np.sin(np.pi / len(data["robots"]))
    radio = dict(data.get("radio", {}))
    radio["range"] = float(rng.uniform(0.8, 1.6) * chord)
    data["radio"] = radio
    data["events"] = []
    return data, 0.0, -1, radio["range"]


FAULTS = {f.name: f for f in (
    Fault("kidnap", "a random robot is removed at 30-50% of the run", _kidnap),
    Fault("join", "a new robot joins from a random spot at 30-50% of the run", _join),
    Fault("short-radio", "radio range 0.8-1.6 times the splay chord 2R sin(pi/n), from the "
          "start (param: the range)", _short_radio),
)}


def recovery(run_arrays: dict[str, np.ndarray], R: float, t_fault: float,
             tol: float) -> tuple[float, float, float]:
    """Recovery time after ``t_fault`` (NaN if never), and the final relative errors."""
    a = run_arrays
    s = formation_series(a["t"], a["pose"], a["active"], a["target"])
    n = a["active"].sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        want = 2 * R * np.sin(np.pi / np.maximum(n, 1))
        gap_err = np.nanmax(np.abs(s["gap_dist"] - want[:, None]), axis=1) / want
        rho_err = np.nanmax(np.abs(s["rho"] - R), axis=1) / R
    gap_err = np.where(n >= 2, gap_err, 0.0)
    ok = (gap_err <= tol) & (rho_err <= tol)
    after = a["t"] >= t_fault
    bad = np.flatnonzero(after & ~ok)
    if not ok[-1]:
        rec = float("nan")
    elif len(bad) == 0:
        rec = 0.0
    else:
        rec = float(a["t"][bad[-1] + 1] - t_fault)
    return rec, float(gap_err[-1]), float(rho_err[-1])


def one_run(base: dict[str, Any], fault: str, seed: int, tol: float) -> dict[str, Any]:
    """Simulate one seeded run with the fault applied; one row of ``results.csv``."""
    import copy

    rng = np.random.default_rng(seed)
    data, t_fault, robot, param = FAULTS[fault].apply(strip_events(copy.deepcopy(base)), rng)
    sc = scenario_from_dict(data, origin=f"{fault} seed {seed}")
    run = simulate(sc, seed=seed, localization="ideal")
    rec, gap, rho = recovery(run.arrays, sc.planner.R, t_fault, tol)
    return {"seed": seed, "fault": fault, "fault_time": round(t_fault, 6), "robot": robot,
            "param": param, "n_after": int(run.arrays["active"][-1].sum()),
            "success": bool(np.isfinite(rec)), "recovery_time": rec, "final_gap_err": gap,
            "final_rho_err": rho}


def run_campaign(scenario: Scenario, fault: str, seeds: Iterable[int], *,
                 executor: str = "processes", workers: int = 2, tol: float = 0.02,
                 progress: bool = False) -> list[dict[str, Any]]:
    """All runs of a campaign, in seed order."""
    if fault not in FAULTS:
        raise ConfigError(f"unknown fault {fault!r} (choose from {', '.join(FAULTS)})")
    if executor == "dask":
        try:
            import dask  # noqa: F401
        except ImportError:
            raise ConfigError("executor 'dask' needs the dask package, which is not "
                              "installed; use --executor processes") from None
        raise ConfigError("executor 'dask' is not supported yet; use --executor processes")
    if executor != "processes":
        raise ConfigError(f"unknown executor {executor!r} (processes or dask)")
    base = scenario.model_dump(mode="json")
    seeds = list(seeds)
    if workers <= 1 or len(seeds) == 1:
        rows = [one_run(base, fault, s, tol) for s in seeds]
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = [pool.submit(one_run, base, fault, s, tol) for s in seeds]
            if progress:
                from tqdm import tqdm

                for _ in tqdm(futures, desc=f"campaign {fault}", unit="run"):
                    _.result()
            rows = [f.result() for f in futures]
    return rows


def results_csv(rows: list[dict[str, Any]]) -> str:
    """``results.csv`` text, one row per run."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=FIELDS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    return buf.getvalue()
