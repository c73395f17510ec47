"""The formation's error split into its modes, each with a decay rate fitted above its
noise floor (the claim ``closed-loop-local``).

Modes, per sample, over the robots present: ``radius`` = max_i |rho_i - R| / R (true
radii about the target), ``phase`` = max_i |d_i - 2 pi/n| / (2 pi/n) (true phase gaps),
``tracker`` = max_i |p_i - p_i^r| [m] (true position against the planner's reference
point). Fit band of a mode in an event window: ``floor`` is the median of the mode over
the window's last 30 s. Radius and phase: one decade, from ``FLOOR_FACTOR`` floors up to
ten times that, capped by ``HIGH`` (beyond it the loop is not local); there the slowest
mode carrying the error dominates, and the sampler's noise does not. Tracker: its own mode
shows only after the event's peak (later the error is forced by the reference's modes),
so its band is the decay from 2/3 of that peak (first 10 s) to a tenth of it, and above
``FLOOR_FACTOR`` floors. A mode with fewer than ``MIN_POINTS`` samples in its band is not
excited in that window.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

FLOOR_FACTOR = 10.0
HIGH = {"radius": 0.1, "phase": 0.1, "tracker": 0.01}
MIN_POINTS = 20
MODES = ("radius", "phase", "tracker")


def mode_errors(t: NDArray[Any], pose: NDArray[Any], active: NDArray[Any], target: NDArray[Any],
                ref: NDArray[Any], R: float) -> dict[str, NDArray[np.float64]]:
    """The three mode errors of a run's arrays (``run.npz`` names), NaN while fewer than two
    robots are present."""
    from analysis.closed_loop_sim import phase_gaps

    rel = pose[..., :2] - target[:, None, :]
    rho = np.hypot(rel[..., 0], rel[..., 1])
    ph = np.arctan2(rel[..., 1], rel[..., 0])
    p_ref = target[:, None, :] + ref[..., :1] * np.stack([np.cos(ref[..., 1]),
                                                          np.sin(ref[..., 1])], -1)
    trk = np.linalg.norm(pose[..., :2] - p_ref, axis=-1)
    out = {m: np.full(len(t), np.nan) for m in MODES}
    for k in range(len(t)):
        idx = np.flatnonzero(active[k])
        if len(idx) < 2:
            continue
        d = phase_gaps(ph[k, idx])
        out["phase"][k] = np.max(np.abs(d - 2 * np.pi / len(idx))) / (2 * np.pi / len(idx))
        out["radius"][k] = np.max(np.abs(rho[k, idx] - R)) / R
        out["tracker"][k] = np.max(trk[k, idx])
    return out


def fit_mode(t: NDArray[Any], E: NDArray[Any], mode: str, t_end: float) -> dict[str, Any]:
    """The decay rate of one mode in one event window (``t``, ``E`` its samples), fitted as
    the least-squares slope of ``log E`` on the band of the module notes; the band and the
    floor are returned with it (``rate`` None: not excited above its floor)."""
    tail = E[(t > t_end - 30.0) & np.isfinite(E)]
    floor = float(np.median(tail)) if tail.size else float("nan")
    lo = FLOOR_FACTOR * floor
    hi = min(HIGH[mode], 10.0 * lo)
    after = np.ones(len(t), bool)
    if mode == "tracker":
        first = np.flatnonzero((t < t[0] + 10.0) & np.isfinite(E))
        k_peak = first[np.argmax(E[first])] if first.size else 0
        peak = float(E[k_peak]) if first.size else float("nan")
        lo, hi = max(lo, peak / 10.0), 2.0 * peak / 3.0
        # the first decay from the peak only: stop where it first reaches the band's foot
        below = np.flatnonzero((np.arange(len(t)) > k_peak) & (E <= lo))
        after = (np.arange(len(t)) >= k_peak) & (np.arange(len(t)) <= (
            below[0] if below.size else len(t)))
    band = np.isfinite(E) & (E > lo) & (E < hi) & after
    row: dict[str, Any] = {"noise_floor": floor, "band": [lo, hi], "fit_points": int(band.sum())}
    if band.sum() < MIN_POINTS:
        return {**row, "rate": None}
    slope = -float(np.polyfit(t[band], np.log(E[band]), 1)[0])
    return {**row, "rate": slope, "fit_s": [float(t[band][0]), float(t[band][-1])]}
