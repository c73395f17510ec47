"""Success criteria and recovery times of a campaign run.

A formation of n robots about the target is *in the band* at a sample when every robot's
distance to the target is within ``tol`` of R (radius), every distance to its successor
in the cyclic phase order within ``tol`` of the splay chord 2R sin(pi/n) (spacing), and
every phase gap to its successor within ``tol`` of 2 pi / n (phase). The phase test is what
the distances alone miss: for n = 2 a 2% distance band allows phase gaps from 157 to 203
deg (the chord 2R sin(gap/2) is flat at gap = pi), the phase band 180 +- 3.6 deg. For
n = 1 only the radius applies. Measured on the true poses, whatever the robots believe.

A run *succeeds* when the formation is in the band over the last ``hold`` seconds (and
that window starts at or after the fault). Its *recovery time* is the time from the fault
to the start of the final in-band stretch (0 if the formation never leaves the band after
the fault); for a fault present from the start (fault time 0) it is the settling time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from encircle_core.sim.metrics import formation_series

TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class Outcome:
    """The verdict on one run (relative errors are maxima over robots and over the final
    ``hold`` seconds)."""

    success: bool
    recovery_time: float | None
    radius_err: float
    spacing_err: float
    phase_err: float
    n_after: int


def formation_errors(arrays: dict[str, NDArray], R: float) -> dict[str, NDArray[np.float64]]:
    """Per sample, the worst relative errors of the three formation quantities.

    Returns ``radius``, ``spacing`` and ``phase`` (T,) (0 where they do not apply: fewer
    than 2 robots for spacing and phase) and ``n`` (T,) the robots active.
    """
    a = arrays
    active = a["active"].astype(bool)
    n = active.sum(axis=1)
    series = formation_series(a["t"], a["pose"], active, a["target"])
    with np.errstate(invalid="ignore", divide="ignore"):
        radius = np.nanmax(np.where(active, np.abs(series["rho"] - R) / R, 0.0), axis=1)
        chord = 2.0 * R * np.sin(np.pi / np.maximum(n, 1))
        spacing = np.nanmax(np.where(active, np.abs(series["gap_dist"] - chord[:, None]),
                                     0.0), axis=1) / chord
    rel = a["pose"][..., :2] - a["target"][:, None, :]
    phase = np.where(active, np.mod(np.arctan2(rel[..., 1], rel[..., 0]), TWO_PI), np.nan)
    s = np.sort(phase, axis=1)  # NaN (absent robots) last
    gaps = np.diff(s, axis=1)
    last = s[:, 0] + TWO_PI - s[np.arange(len(n)), np.maximum(n - 1, 0)]
    want = TWO_PI / np.maximum(n, 1)
    with np.errstate(invalid="ignore"):
        worst = np.fmax(np.nanmax(np.where(np.isfinite(gaps), np.abs(gaps - want[:, None]),
                                           0.0), axis=1, initial=0.0),
                        np.abs(last - want))
    many = n >= 2
    return {"radius": np.where(n >= 1, radius, np.inf),
            "spacing": np.where(many, spacing, 0.0),
            "phase": np.where(many, worst / want, 0.0), "n": n}


def judge(arrays: dict[str, NDArray], R: float, t_fault: float, tol: float,
          hold: float) -> Outcome:
    """Success and recovery time of a run (module notes), from its ``run.npz`` arrays."""
    t = arrays["t"]
    err = formation_errors(arrays, R)
    ok = (err["radius"] <= tol) & (err["spacing"] <= tol) & (err["phase"] <= tol)
    final = t >= t[-1] - hold
    bad_after = np.flatnonzero((t >= t_fault) & ~ok)
    success = bool(ok[final].all() and t[-1] - hold >= t_fault - 1e-9)
    rec = None
    if success:
        rec = 0.0 if len(bad_after) == 0 else float(t[bad_after[-1] + 1] - t_fault)
    return Outcome(success, rec, float(err["radius"][final].max()),
                   float(err["spacing"][final].max()), float(err["phase"][final].max()),
                   int(err["n"][-1]))
