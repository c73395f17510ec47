"""Settling of the formation in a simulated run: the time after which every quantity of
the formation stays inside a relative band (2% by default) until the first event.

The quantities (per active robot, at every recorded sample), each relative to the value
the paper expects for the n robots active from t = 0 (docs/architecture.md, Fig. 5):

* ``radius``: distance to the target against R;
* ``spacing``: distance to the successor in the cyclic phase order against 2 R sin(pi/n);
* ``phase``: phase gap to the successor against 2 pi / n;
* ``angular_speed``: angular speed about the target (central differences of the phase,
  :func:`encircle_core.sim.metrics.formation_series`) against the expected one (Omega for
  Version 1).

The settle time of a quantity is the first recorded instant from which its worst robot
stays within the band up to the last sample before the first event; the formation's
settle time is the largest of them. ``None`` when the band is not held at the last
sample before the event (not settled).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.geometry import TWO_PI
from encircle_core.errors import ConfigError
from encircle_core.sim.metrics import expected_angular_speed, formation_series
from encircle_core.sim.run import Run

__all__ = ["QUANTITIES", "band_settle_time", "first_stretch", "formation_errors",
           "peak_wheel_speed", "settle_time", "settle_times", "stretch_errors"]

#: The formation quantities, in the order they are reported.
QUANTITIES = ("radius", "spacing", "phase", "angular_speed")


def first_stretch(run: Run) -> NDArray[np.int64]:
    """Recorded samples from t = 0 strictly before the first event (the whole run if none)."""
    t = run.arrays["t"]
    times = [float(e["time"]) for e in run.events]
    if not times:
        times = [float(e.time) for e in run.scenario.events if e.time <= t[-1]]
    end = min(times) if times else np.inf
    ks = np.flatnonzero(t < end - 1e-9) if np.isfinite(end) else np.arange(len(t))
    return ks


def formation_errors(run: Run) -> dict[str, NDArray[np.float64]]:
    """Worst relative error over the robots of each quantity (:data:`QUANTITIES`), per
    sample of :func:`first_stretch`; also ``t``. NaN where a quantity is undefined (the
    angular speed at the first and last samples)."""
    ks = first_stretch(run)
    if len(ks) < 3:
        raise ConfigError("the run has fewer than 3 samples before its first event")
    return stretch_errors(run, ks, int(ks[0]))


def stretch_errors(run: Run, ks: NDArray[np.int64], k_team: int,
                   angular_speed: float | None = None) -> dict[str, NDArray[np.float64]]:
    """As :func:`formation_errors` over the samples ``ks``, for the robots active at sample
    ``k_team`` (the team whose formation is judged); the angular speed against
    ``angular_speed`` when given (default: the paper's value)."""
    a = run.arrays
    on = a["active"][k_team]
    n = int(on.sum())
    if n < 2:
        raise ConfigError("settling of a formation needs at least 2 robots active")
    R = run.scenario.planner.R
    s = formation_series(a["t"][ks], a["pose"][ks], a["active"][ks], a["target"][ks])
    rel = a["pose"][ks][..., :2] - a["target"][ks][:, None, :]
    phase = np.mod(np.arctan2(rel[..., 1], rel[..., 0]), TWO_PI)[:, on]
    srt = np.sort(phase, axis=1)
    gaps = np.diff(np.concatenate([srt, srt[:, :1] + TWO_PI], axis=1), axis=1)
    chord = 2 * R * np.sin(np.pi / n)
    w = expected_angular_speed(run, n, k_team) if angular_speed is None else angular_speed
    rate = s["phase_rate"][:, on]
    speed = np.full(len(ks), np.nan)
    ok = np.isfinite(rate).all(axis=1)
    speed[ok] = np.max(np.abs(rate[ok] - w), axis=1) / abs(w)
    return {
        "t": a["t"][ks],
        "radius": np.max(np.abs(s["rho"][:, on] - R), axis=1) / R,
        "spacing": np.max(np.abs(s["gap_dist"][:, on] - chord), axis=1) / chord,
        "phase": np.max(np.abs(gaps - TWO_PI / n), axis=1) / (TWO_PI / n),
        "angular_speed": speed,
    }


def band_settle_time(t: NDArray[np.float64], err: NDArray[np.float64], band: float
                     ) -> float | None:
    """The first instant of ``t`` from which ``err`` (NaN: undefined, skipped) stays within
    ``band`` up to its last defined sample; None when that sample is outside it."""
    defined = np.isfinite(err)
    if not defined.any():
        return None
    last = np.flatnonzero(defined)[-1]
    if err[last] > band:
        return None
    out = np.flatnonzero(defined & (err > band))
    if len(out) == 0:
        return float(t[np.flatnonzero(defined)[0]])
    return float(t[out[-1] + 1])


def settle_times(run: Run, band: float = 0.02) -> dict[str, Any]:
    """Settle time of every quantity and of the formation (the largest), in seconds.

    Returns
    -------
    dict
        ``{"band": band, "n": n, "horizon": t_last, "settle_time": T or None,
        "per_quantity": {name: T or None}}``; ``None`` means not settled before the first
        event.
    """
    if not (np.isfinite(band) and 0 < band < 1):
        raise ConfigError(f"band must be a fraction in (0, 1), not {band!r}")
    errs = formation_errors(run)
    t = errs["t"]
    per = {q: band_settle_time(t, errs[q], band) for q in QUANTITIES}
    times = list(per.values())
    total = None if any(v is None for v in times) else max(times)  # type: ignore[type-var]
    n = int(run.arrays["active"][first_stretch(run)[0]].sum())
    return {"band": band, "n": n, "horizon": float(t[-1]), "settle_time": total,
            "per_quantity": per}


def settle_time(run: Run, band: float = 0.02) -> float | None:
    """The formation's settle time to the ``band`` (:func:`settle_times`)."""
    return settle_times(run, band)["settle_time"]


def peak_wheel_speed(run: Run, *, first_stretch_only: bool = True) -> float:
    """Largest ``|v +- omega b / 2|`` of the recorded commands (``run.arrays["cmd"]``),
    over the first stretch (before the first event) or the whole run."""
    cmd = run.arrays["cmd"]
    if first_stretch_only:
        cmd = cmd[first_stretch(run)]
    half = 0.5 * run.scenario.robot.wheel_base
    v, w = cmd[..., 0], cmd[..., 1]
    return float(np.nanmax(np.maximum(np.abs(v + w * half), np.abs(v - w * half))))
