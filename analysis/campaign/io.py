"""Campaign files: ``results.csv`` (one row per run), ``summary.json`` (per level or swept
value), ``timings.json`` (wall-clock, kept apart so that the first two are the same
whatever the executor), all written atomically.

``results.csv`` columns carry their units in brackets; floats have 6 significant digits;
a value that does not apply (the robot of a radio fault, the recovery time of a failed
run) is an empty cell, never ``nan``.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from analysis.campaign.criteria import __doc__ as CRITERIA_DOC
from analysis.campaign.faults import Fault
from encircle_core.io import write_atomic, write_json_atomic

UNITS = {"R": "m", "K_rho": "1/s", "K_phi": "1/s", "Omega": "rad/s", "s": "s",
         "K_Omega": "1/s^2", "Kp": "1/s^2", "Kd": "1/s", "xi_min": "m/s", "range": "m",
         "duration": "s", "dt": "s", "wheel_base": "m", "max_wheel_speed": "m/s",
         "body_diameter": "m", "loss": "probability", "delay": "s"}
"""Units of the scenario keys a sweep may name (by their last part)."""
QUANTILES = (0.0, 0.25, 0.5, 0.75, 0.9, 1.0)
Z95 = 1.959963984540054
"""The standard normal's 97.5% quantile (two-sided 95%)."""


def wilson_interval(successes: int, runs: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a success rate (95% by default).

    Unlike the normal approximation p +- z sqrt(p (1 - p) / n) it stays inside [0, 1] and
    does not collapse to a point at 0 or n successes (100 of 100 gives 0.963-1), which is
    where a campaign's rates sit.
    """
    if runs < 1 or not 0 <= successes <= runs:
        raise ValueError(f"need 0 <= successes <= runs and runs >= 1, not {successes}/{runs}")
    p, n = successes / runs, runs
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def fmt(value: Any) -> str:
    """A CSV cell: 6 significant digits for floats, empty for None."""
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return str(bool(value))
    if isinstance(value, float | np.floating):
        return f"{float(value):.6g}"
    return str(value)


def columns(fault: Fault, sweep_key: str | None) -> list[tuple[str, str]]:
    """``(row field, CSV header)`` pairs."""
    cols = [("seed", "seed"), ("fault", "fault"), ("level", f"level [{fault.unit}]")]
    if sweep_key is not None:
        unit = UNITS.get(sweep_key.rsplit(".", 1)[-1])
        cols.append(("sweep_value", f"{sweep_key} [{unit}]" if unit else sweep_key))
    return cols + [("fault_time", "fault_time [s]"), ("robot", "robot"),
                   ("n_after", "n_after"), ("success", "success"),
                   ("recovery_time", "recovery_time [s]"), ("radius_err", "radius_err [rel]"),
                   ("spacing_err", "spacing_err [rel]"), ("phase_err", "phase_err [rel]")]


def results_csv(rows: Sequence[dict[str, Any]], fault: Fault, sweep_key: str | None = None
                ) -> str:
    """The text of ``results.csv``."""
    cols = columns(fault, sweep_key)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([h for _, h in cols])
    for r in rows:
        w.writerow([fmt(r[k]) for k, _ in cols])
    return buf.getvalue()


def _round(x: float) -> float:
    return float(f"{x:.6g}")


def summarize(rows: Sequence[dict[str, Any]], fault: Fault, meta: dict[str, Any]
              ) -> dict[str, Any]:
    """Per (level, swept value): runs, successes, success rate with its Wilson 95%
    interval, recovery-time quantiles of the successful runs, the worst final errors and
    the seeds that failed; with the fault's definitions."""
    groups: dict[tuple[Any, Any], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["level"], r["sweep_value"]), []).append(r)
    out = []
    for (level, value), rs in groups.items():
        rec = np.array([r["recovery_time"] for r in rs if r["success"]], dtype=float)
        ok = sum(bool(r["success"]) for r in rs)
        out.append({
            "level": level, "sweep_value": value, "runs": len(rs), "successes": ok,
            "success_rate": _round(ok / len(rs)),
            "success_rate_wilson95": [_round(x) for x in wilson_interval(ok, len(rs))],
            "recovery_time_quantiles_s": (
                {f"q{int(q * 100)}": _round(float(np.quantile(rec, q))) for q in QUANTILES}
                if len(rec) else None),
            "worst_final_err_rel": {k: _round(max(r[k] for r in rs))
                                    for k in ("radius_err", "spacing_err", "phase_err")},
            "failed_seeds": [r["seed"] for r in rs if not r["success"]]})
    return {"fault": {"name": fault.name, "description": fault.description,
                      "magnitude": fault.magnitude, "unit": fault.unit,
                      "default": fault.default},
            "criteria": " ".join(CRITERIA_DOC.split()), **meta, "levels": out}


def write_outputs(out: Path, rows: Sequence[dict[str, Any]], fault: Fault,
                  meta: dict[str, Any], timings: dict[str, Any]) -> dict[str, Path]:
    """Write ``results.csv``, ``summary.json``, ``timings.json`` and ``campaign.png``."""
    from analysis.campaign.plot import plot_campaign

    summary = summarize(rows, fault, meta)
    text = results_csv(rows, fault, meta.get("sweep_key"))
    paths = {"results": write_atomic(out / "results.csv", lambda fh: fh.write(text.encode())),
             "summary": write_json_atomic(out / "summary.json", summary),
             "timings": write_json_atomic(out / "timings.json", timings)}
    paths["plot"] = plot_campaign(rows, summary, out / "campaign.png")
    return paths
