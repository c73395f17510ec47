"""How often the true hypothesis dominates the mutual localizer's filters (a run metric).

Definitions (choices the paper leaves open):

* A filter's *dominant* hypothesis is its heaviest one. It is *true* at a scan step when
  it lies within ``tol_xy`` [m] (position) and ``tol_theta`` [rad] (heading, wrapped) of
  the true pose of the carrier in the observer's frame. Defaults: 5 cm and 5 deg, an order
  of magnitude above the tracked error (millimetres) and well below the distance between
  two carriers' markers (at least a marker width), so a wrong dominant cannot pass.
* A pair's *first fix* is the first scan step at which the observer holds a filter on the
  carrier; the fraction counts the scan steps from then on at which the pair has a filter
  (a filter dropped while the carrier is unheard is not counted while it is absent).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.control.geometry import wrap_angle
from encircle_core.localization.se2 import relative_pose

__all__ = ["true_dominates", "true_hypothesis_fraction", "DominanceLog"]

Pair = tuple[int, int]


def true_dominates(est: ArrayLike, truth: ArrayLike, tol_xy: float = 0.05,
                   tol_theta: float = float(np.deg2rad(5.0))) -> NDArray[np.bool_]:
    """Whether each dominant pose ``est (..., 3)`` is within tolerance of ``truth (..., 3)``.

    NaN estimates are False.
    """
    e = np.asarray(est, dtype=float)
    t = np.asarray(truth, dtype=float)
    with np.errstate(invalid="ignore"):
        ok = ((np.hypot(e[..., 0] - t[..., 0], e[..., 1] - t[..., 1]) <= tol_xy)
              & (np.abs(wrap_angle(e[..., 2] - t[..., 2])) <= tol_theta))
    return ok & np.all(np.isfinite(e), axis=-1)


def true_hypothesis_fraction(est: ArrayLike, truth: ArrayLike, pairs: Sequence[Pair],
                             tol_xy: float = 0.05,
                             tol_theta: float = float(np.deg2rad(5.0))) -> dict[str, object]:
    """Fraction of scan steps after the first fix in which the true hypothesis dominates.

    Parameters
    ----------
    est
        ``(S, P, 3)`` dominant pose of each pair's filter at each scan step, NaN where the
        pair has no filter.
    truth
        ``(S, P, 3)`` the true pose of the carrier in the observer's frame.
    pairs
        The P pairs ``(observer id, carrier id)``, in the columns' order.
    tol_xy, tol_theta
        Tolerances of :func:`true_dominates`.

    Returns
    -------
    ``{"overall": fraction or None, "steps": n, "tol_xy", "tol_theta", "pairs":
    [{"observer", "carrier", "steps", "fraction", "first_fix_step"}]}``; a pair never fixed
    has ``steps`` 0 and ``fraction`` None.
    """
    if not len(pairs):  # no filter ever (e.g. a run too short for a first fix)
        return {"overall": None, "steps": 0, "tol_xy": float(tol_xy),
                "tol_theta": float(tol_theta), "pairs": []}
    e = np.asarray(est, dtype=float).reshape(-1, len(pairs), 3)
    t = np.asarray(truth, dtype=float).reshape(e.shape)
    ok = true_dominates(e, t, tol_xy, tol_theta)
    has = np.all(np.isfinite(e), axis=-1)
    rows, total, good = [], 0, 0
    for p, (i, j) in enumerate(pairs):
        k = np.flatnonzero(has[:, p])
        n = int(len(k))
        g = int(ok[k, p].sum())
        total, good = total + n, good + g
        rows.append({"observer": int(i), "carrier": int(j), "steps": n,
                     "fraction": g / n if n else None,
                     "first_fix_step": int(k[0]) if n else None})
    return {"overall": good / total if total else None, "steps": total,
            "tol_xy": float(tol_xy), "tol_theta": float(tol_theta), "pairs": rows}


class DominanceLog:
    """Collects, scan step by scan step, the dominant poses and the truth for
    :func:`true_hypothesis_fraction`."""

    def __init__(self) -> None:
        self._steps: list[dict[Pair, tuple[NDArray[np.float64], NDArray[np.float64]]]] = []

    def record(self, dominants: Mapping[Pair, ArrayLike], carriers: Sequence[int],
               poses: ArrayLike) -> None:
        """One scan step.

        Parameters
        ----------
        dominants
            Dominant pose of every filter by (observer, carrier), e.g.
            :meth:`~encircle_core.sim.onboard.Agents.new_dominants` (one scan's).
        carriers
            Carrier ids, the rows of ``poses``.
        poses
            ``(C, 3)`` true world poses of the carriers at the scan.
        """
        w = np.asarray(poses, dtype=float).reshape(-1, 3)
        row = {c: k for k, c in enumerate(carriers)}
        pairs = list(dominants)
        if not pairs:
            self._steps.append({})
            return
        ij = np.array([(row[i], row[j]) for i, j in pairs])
        truth = relative_pose(w[ij[:, 0]], w[ij[:, 1]])  # every pair at once
        self._steps.append({pair: (np.asarray(dominants[pair], dtype=float), truth[k])
                            for k, pair in enumerate(pairs)})

    def arrays(self) -> tuple[NDArray[np.float64], NDArray[np.float64], list[Pair]]:
        """``(est, truth, pairs)`` as :func:`true_hypothesis_fraction` takes them."""
        pairs = sorted({p for s in self._steps for p in s})
        col = {p: k for k, p in enumerate(pairs)}
        est = np.full((len(self._steps), len(pairs), 3), np.nan)
        truth = np.full_like(est, np.nan)
        for n, s in enumerate(self._steps):
            for p, (q, t) in s.items():
                est[n, col[p]], truth[n, col[p]] = q, t
        return est, truth, pairs

    def summary(self, tol_xy: float = 0.05, tol_theta: float = float(np.deg2rad(5.0)),
                carrier: int | None = None) -> dict[str, object]:
        """:func:`true_hypothesis_fraction` of everything recorded, or only of the pairs
        whose carrier is ``carrier`` (e.g. the target's id)."""
        est, truth, pairs = self.arrays()
        cols = [k for k, p in enumerate(pairs) if carrier is None or p[1] == carrier]
        return true_hypothesis_fraction(est[:, cols], truth[:, cols],
                                        [pairs[k] for k in cols], tol_xy, tol_theta)
