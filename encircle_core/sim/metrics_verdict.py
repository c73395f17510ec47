"""The verdict of a run: does each steady-state window (:mod:`encircle_core.sim.metrics`)
reach the paper's Fig. 5 steady state within a stated tolerance, and if the formation
never forms, which robot kept it from forming and why.

The default tolerances depend on the localization mode; docs/architecture.md ("Run
files") says where each number comes from.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from encircle_core.errors import ConfigError
from encircle_core.sim.metrics import formation_series

if TYPE_CHECKING:
    from encircle_core.sim.run_record import RunRecord

__all__ = ["QUANTITIES", "TOLERANCES", "formation_warnings", "judge_window", "never_fixed",
           "parse_tolerances", "run_verdict", "tolerances_for", "worst_robot"]

#: The judged quantities: window key prefix -> (what it is, unit of the expected value).
QUANTITIES = {
    "target_distance": ("distance to the target", "m"),
    "consecutive_distance": ("distance to the successor", "m"),
    "angular_speed": ("angular speed about the target", "rad/s"),
}

#: Default relative tolerances per localization mode. ``ideal``: 2%, the campaigns'
#: success band (``analysis/campaign/faults.py``) and the bound ``tests/test_fig4.py`` and
#: ``tests/test_fig3.py`` hold the ideal runs to. ``laser``: 5% on the distances, 10% on
#: the angular speed, the bounds of the laser-loop tests (``tests/test_laser_loop.py``,
#: ``tests/test_noncooperating.py``): the angular speed is a central difference of the
#: true phase, which the estimator's noise moves by a few % (2.5% on paper-fig4).
TOLERANCES = {
    "ideal": {"target_distance": 0.02, "consecutive_distance": 0.02, "angular_speed": 0.02},
    "laser": {"target_distance": 0.05, "consecutive_distance": 0.05, "angular_speed": 0.10},
}


def tolerances_for(mode: str, given: dict[str, float] | None = None) -> dict[str, float]:
    """The tolerances of localization ``mode``, with those in ``given`` replacing them."""
    out = dict(TOLERANCES[mode])
    out.update(given or {})
    return out


def parse_tolerances(text: str) -> dict[str, float]:
    """``"0.03"`` (every quantity) or ``"angular_speed=0.2,target_distance=0.05"``.

    Raises
    ------
    ConfigError
        Naming every bad item at once (unknown quantity, not a number, not in (0, 1)).
    """
    items = [s.strip() for s in text.split(",") if s.strip()]
    if len(items) == 1 and "=" not in items[0]:
        items = [f"{q}={items[0]}" for q in QUANTITIES]
    out: dict[str, float] = {}
    problems = []
    for item in items:
        name, _, value = item.partition("=")
        name = name.strip()
        if name not in QUANTITIES:
            problems.append(f"unknown quantity {name!r} (choose from {', '.join(QUANTITIES)})")
            continue
        try:
            val = float(value)
        except ValueError:
            problems.append(f"{name}: {value.strip()!r} is not a number")
            continue
        if not (math.isfinite(val) and 0 < val < 1):
            problems.append(f"{name}: a relative tolerance is in (0, 1), not {value.strip()}")
            continue
        out[name] = val
    if not items:
        problems.append("no tolerance given")
    if problems:
        raise ConfigError("\n".join(f"tolerance: {p}" for p in problems))
    return out


def _finite(x: Any) -> float | None:
    return float(x) if x is not None and math.isfinite(float(x)) else None


def judge_window(window: dict[str, Any], tol: dict[str, float]) -> dict[str, Any]:
    """One window's verdict: per quantity its expected value, unit, measured maximum
    relative error, tolerance and pass; the window passes when every quantity does (an
    error that could not be measured, e.g. no robot moved, fails)."""
    out: dict[str, Any] = {"start": window["start"], "end": window["end"], "n": window["n"],
                           "quantities": {}}
    for q, (_, unit) in QUANTITIES.items():
        if f"{q}_expected" not in window:
            continue  # the consecutive distance needs two robots
        err = _finite(window[f"{q}_max_rel_err"])
        out["quantities"][q] = {"expected": window[f"{q}_expected"], "unit": unit,
                                "max_rel_err": err, "tolerance": tol[q],
                                "pass": err is not None and err <= tol[q]}
    out["pass"] = all(v["pass"] for v in out["quantities"].values())
    return out


def run_verdict(run: RunRecord, tolerances: dict[str, float] | None = None) -> dict[str, Any]:
    """The verdict of ``run`` (``run.json``'s ``verdict``).

    Parameters
    ----------
    run
        A run whose ``metrics`` are set.
    tolerances
        Relative tolerances by quantity (:data:`QUANTITIES`) replacing the defaults of the
        run's localization mode (:data:`TOLERANCES`).

    Returns
    -------
    ``{"pass", "tolerances", "windows": [{"start", "end", "n", "quantities": {name:
    {"expected", "unit", "max_rel_err", "tolerance", "pass"}}, "pass"}], "warnings"}``.
    The run passes when it has at least one window and every window passes: a run with
    nothing at a steady state is not judged a success.
    """
    tol = tolerances_for(run.localization, tolerances)
    windows = [judge_window(w, tol) for w in run.metrics.get("windows", [])]
    warnings = formation_warnings(run, windows)
    return {"pass": bool(windows) and all(w["pass"] for w in windows), "tolerances": tol,
            "windows": windows, "warnings": warnings}


def formation_warnings(run: RunRecord, windows: list[dict[str, Any]]) -> list[str]:
    """Why a formation did not form, one sentence each: robots that never got a fix
    (and whether the target ever came within their laser's range), a run with no
    steady-state window, and for each failed window its worst quantity and robot."""
    out = never_fixed(run)
    if not windows:
        w = run.metrics.get("window_seconds", 30.0)
        out.append(f"no steady-state window to judge: no stretch between events (or after "
                   f"the last) lasts {w:g} s")
    series = None
    for w in windows:
        bad = [(q, v) for q, v in w["quantities"].items() if not v["pass"]]
        if not bad:
            continue
        q, v = max(bad, key=lambda item: math.inf if item[1]["max_rel_err"] is None
                   else item[1]["max_rel_err"] / item[1]["tolerance"])
        if series is None:
            a = run.arrays
            series = formation_series(a["t"], a["pose"], a["active"], a["target"])
        who = worst_robot(run, series, w, q)
        what = f"the {QUANTITIES[q][0]}" if who is None else \
            f"robot {who}'s {QUANTITIES[q][0]}"
        err = "could not be measured" if v["max_rel_err"] is None else \
            f"is off by up to {v['max_rel_err']:.2%} (tolerance {v['tolerance'] * 100:g}%)"
        out.append(f"t {w['start']:.0f}-{w['end']:.0f} s, n={w['n']}: {what} {err}")
    return out


_SERIES = {"target_distance": "rho", "consecutive_distance": "gap_dist",
           "angular_speed": "phase_rate"}


def worst_robot(run: RunRecord, series: dict[str, Any], window: dict[str, Any],
                quantity: str) -> int | None:
    """The id of the robot with the largest error of ``quantity`` in ``window`` (None
    when no sample of it is finite)."""
    t = run.arrays["t"]
    sel = (t >= window["start"] - 1e-9) & (t <= window["end"] + 1e-9)
    want = window["quantities"][quantity]["expected"]
    err = np.abs(series[_SERIES[quantity]][sel] - want)
    err = np.where(np.isfinite(err), err, -1.0).max(axis=0)
    if not np.any(err >= 0):
        return None
    return run.ids[int(np.argmax(err))]


def never_fixed(run: RunRecord) -> list[str]:
    """One sentence per robot that took part but never had an estimate of its pose about
    the target (it stood still all along), with the target's closest approach."""
    a = run.arrays
    active = a["active"].astype(bool)
    has = np.isfinite(a["est_polar"][..., 0])
    out = []
    reach = _laser_range(run) if run.localization == "laser" else None
    for c, rid in enumerate(run.ids):
        if not active[:, c].any() or has[active[:, c], c].any():
            continue
        d = np.hypot(*(a["pose"][active[:, c], c, :2] - a["target"][active[:, c]]).T)
        closest = float(np.min(d))
        why = f"robot {rid} never got a fix"
        if reach is not None and closest > reach:
            why += (f": the target never came within its laser's {reach:g} m "
                    f"(closest {closest:.2f} m)")
        elif reach is not None:
            why += (f" although the target came within {closest:.2f} m (its laser reaches "
                    f"{reach:g} m)")
        out.append(why)
    return out


def _laser_range(run: RunRecord) -> float:
    from encircle_core.sim.sensing_config import agent_params

    return float(agent_params(run.scenario.localization).laser.max_range)
