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
from encircle_core.localization.se2 import relative_pose_rows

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
    """Counts, scan step by scan step, how often each pair's dominant hypothesis is true
    (:func:`true_dominates` at the log's tolerances), as :func:`true_hypothesis_fraction`
    would over the whole run; it keeps counts, not poses, so its memory does not grow with
    the run's duration. ``backend``: ``"compiled"`` checks a scan's pairs in one call of
    :func:`~encircle_core.kernel.onboard.dominance_rows` (the same arithmetic, the same
    flags, tested), ``"reference"`` with :func:`relative_pose_rows` and
    :func:`true_dominates`."""

    def __init__(self, tol_xy: float = 0.05, tol_theta: float = float(np.deg2rad(5.0)),
                 backend: str = "reference") -> None:
        self.tol_xy = float(tol_xy)
        self.tol_theta = float(tol_theta)
        self.backend = backend
        self.steps = 0
        #: per pair: [scan steps with a filter, of them with the true dominant, first fix]
        self._counts: dict[Pair, list[int]] = {}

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
        step = self.steps
        self.steps += 1
        pairs = list(dominants)
        if not pairs:
            return
        row = {c: k for k, c in enumerate(carriers)}
        est = np.array([dominants[p] for p in pairs], dtype=float).reshape(-1, 3)
        if self.backend == "compiled":
            from encircle_core.kernel.onboard import dominance_flags_compiled

            world = np.ascontiguousarray(poses, dtype=float).reshape(-1, 3)
            obs = np.array([row[i] for i, _ in pairs], dtype=np.int64)
            car = np.array([row[j] for _, j in pairs], dtype=np.int64)
            ok, has = dominance_flags_compiled(world, obs, car, est, self.tol_xy,
                                               self.tol_theta)
        else:
            w = np.asarray(poses, dtype=float).reshape(-1, 3).tolist()
            # the same numbers as relative_pose on arrays, row by row on floats
            truth = relative_pose_rows([w[row[i]] for i, _ in pairs],
                                       [w[row[j]] for _, j in pairs])
            ok = true_dominates(est, truth, self.tol_xy, self.tol_theta)
            has = np.all(np.isfinite(est), axis=-1)
        for pair, fine, good in zip(pairs, has.tolist(), ok.tolist(), strict=True):
            if not fine:
                continue
            counts = self._counts.setdefault(pair, [0, 0, step])
            counts[0] += 1
            counts[1] += good

    def summary(self, carrier: int | None = None) -> dict[str, object]:
        """What :func:`true_hypothesis_fraction` gives for everything recorded, or only for
        the pairs whose carrier is ``carrier`` (e.g. the target's id)."""
        rows, total, good = [], 0, 0
        for (i, j) in sorted(self._counts):
            if carrier is not None and j != carrier:
                continue
            n, g, first = self._counts[(i, j)]
            total, good = total + n, good + g
            rows.append({"observer": int(i), "carrier": int(j), "steps": n,
                         "fraction": g / n, "first_fix_step": first})
        return {"overall": good / total if total else None, "steps": total,
                "tol_xy": self.tol_xy, "tol_theta": self.tol_theta, "pairs": rows}
