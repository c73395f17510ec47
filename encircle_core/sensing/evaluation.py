"""Measured detector statistics: probability of detection and covariance calibration.

A *trial* is one scan by an observer at the origin (heading 0) of one marker whose centre
is at range ``rho`` and bearing ``bearing``, seen at viewing angle ``psi`` (angle between
the marker's face normal and the line of sight; 0 is face-on, pi/2 edge-on), with nothing
else in range. Trials are cast in batches, each trial far from the others so that they do
not interact. A detection within ``gate`` of the true centre counts as a hit; the error
of the nearest such detection and its covariance feed the NEES.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.sensing.detector import DetectorParams, detect
from encircle_core.sensing.laser import LaserParams, add_noise, true_ranges
from encircle_core.sensing.scene import MarkerParams, scene_segments

__all__ = ["TrialResult", "NeesResult", "marker_trials", "nees_test", "rate_by_bin"]

_SPACING = 10.0  # m between trials of a batch (> 2 * max_range)


class TrialResult(NamedTuple):
    """Outcome of :func:`marker_trials` (arrays over trials unless noted).

    Attributes
    ----------
    detected
        ``(N,)`` whether the marker was detected.
    errors
        ``(N, 2)`` estimate minus truth in the observer's frame (nan when missed).
    covs
        ``(N, 2, 2)`` reported covariances (nan when missed).
    truth
        ``(N, 2)`` true marker centres in the observer's frame.
    n_false
        ``(N,)`` detections farther than ``gate`` from the marker (false positives).
    """

    detected: NDArray[np.bool_]
    errors: NDArray[np.float64]
    covs: NDArray[np.float64]
    truth: NDArray[np.float64]
    n_false: NDArray[np.int64]


class NeesResult(NamedTuple):
    """Average NEES over ``n`` 2-D errors with its two-sided chi-square interval."""

    mean: float
    lower: float
    upper: float
    n: int
    passed: bool


def marker_trials(rho: ArrayLike, psi: ArrayLike, bearing: ArrayLike,
                  rng: np.random.Generator, laser: LaserParams | None = None,
                  detector: DetectorParams | None = None,
                  marker: MarkerParams | None = None, gate: float = 0.06,
                  batch: int = 128) -> TrialResult:
    """Scan single markers at given range, viewing angle and bearing, and detect them.

    Parameters
    ----------
    rho, psi, bearing
        ``(N,)`` marker-centre range [m], viewing angle [rad] and bearing [rad].
    rng
        Random generator (laser noise and dropouts).
    laser, detector, marker
        Model parameters (defaults when None).
    gate
        Association distance [m] between a detection and the true centre.
    batch
        Trials cast together.

    Returns
    -------
    :class:`TrialResult`.
    """
    laser = laser or LaserParams()
    detector = detector or DetectorParams()
    marker = marker or MarkerParams()
    rho, psi, bearing = np.broadcast_arrays(*(np.asarray(v, dtype=float)
                                              for v in (rho, psi, bearing)))
    n = rho.size
    truth = np.stack([rho * np.cos(bearing), rho * np.sin(bearing)], axis=-1)
    # face normal points back at the observer, turned by psi; carrier heading from it
    heading = bearing + np.pi + psi - marker.yaw
    carrier = truth - marker.offset * np.stack([np.cos(heading), np.sin(heading)], -1)
    detected = np.zeros(n, dtype=bool)
    errors = np.full((n, 2), np.nan)
    covs = np.full((n, 2, 2), np.nan)
    n_false = np.zeros(n, dtype=np.int64)
    for b0 in range(0, n, batch):
        idx = np.arange(b0, min(n, b0 + batch))
        shift = np.stack([_SPACING * np.arange(idx.size), np.zeros(idx.size)], -1)
        observers = np.column_stack([shift, np.zeros(idx.size)])
        targets = np.column_stack([carrier[idx] + shift, heading[idx]])
        scene = scene_segments(np.vstack([observers, targets]), marker)
        ranges = add_noise(true_ranges(observers, scene, laser), laser, rng)
        for j, det in zip(idx, detect(ranges, laser, detector), strict=True):
            if det.points.shape[0] == 0:
                continue
            d = np.hypot(*(det.points - truth[j]).T)
            near = d <= gate
            n_false[j] = int(np.count_nonzero(~near))
            if near.any():
                k = int(np.argmin(d))
                detected[j] = True
                errors[j] = det.points[k] - truth[j]
                covs[j] = det.covs[k]
    return TrialResult(detected, errors, covs, truth, n_false)


def nees_test(errors: ArrayLike, covs: ArrayLike, confidence: float = 0.95) -> NeesResult:
    """Average normalized estimation error squared and its chi-square acceptance interval.

    Parameters
    ----------
    errors
        ``(N, 2)`` errors; rows with nan are ignored.
    covs
        ``(N, 2, 2)`` covariances.
    confidence
        Two-sided probability of the interval.

    Returns
    -------
    :class:`NeesResult`: for a consistent estimator ``N * mean`` is chi-square with
    ``2 N`` degrees of freedom, so ``mean`` lies in ``[lower, upper]`` with probability
    ``confidence``.
    """
    e = np.asarray(errors, dtype=float)
    c = np.asarray(covs, dtype=float)
    ok = np.all(np.isfinite(e), axis=1)
    e, c = e[ok], c[ok]
    n = e.shape[0]
    if n == 0:
        return NeesResult(float("nan"), float("nan"), float("nan"), 0, False)
    nees = np.einsum("ki,ki->k", e, np.linalg.solve(c, e[..., None])[..., 0])
    mean = float(nees.mean())
    alpha = 1.0 - confidence
    from scipy.stats import chi2  # here: importing scipy.stats costs 0.4 s at start-up

    lo = float(chi2.ppf(alpha / 2, 2 * n) / n)
    hi = float(chi2.ppf(1 - alpha / 2, 2 * n) / n)
    return NeesResult(mean, lo, hi, n, lo <= mean <= hi)


def rate_by_bin(values: ArrayLike, hits: ArrayLike, edges: ArrayLike
                ) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Fraction of ``hits`` in each bin of ``values`` and the bin counts."""
    v = np.asarray(values, dtype=float)
    h = np.asarray(hits, dtype=float)
    e = np.asarray(edges, dtype=float)
    which = np.digitize(v, e) - 1
    nb = e.size - 1
    inside = (which >= 0) & (which < nb)
    count = np.bincount(which[inside], minlength=nb)
    total = np.bincount(which[inside], weights=h[inside], minlength=nb)
    with np.errstate(invalid="ignore", divide="ignore"):
        return total / count, count
