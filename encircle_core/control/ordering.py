"""Cyclic phase ordering on S^1 and the neighbour quantities of Eqs. (3)-(6).

For robot i with successor i+1 and predecessor i-1 in the counterclockwise order of the
phases, let ``a_i in (0, 2 pi]`` be the angle from phi_i forward to phi_{i+1} and
``b_i in (0, 2 pi]`` the angle from phi_{i-1} forward to phi_i. Then

* ``phi_bar_i - phi_i = (a_i - b_i) / 2``   (mean of successor and predecessor, on S^1),
* ``Delta_i = (a_i + b_i) / 2``              (half the phase difference from predecessor
  to successor, so that ``n_hat_i = 2 pi / Delta_i``, Version 2).

This is the Appendix's ``C phi + b`` and ``D phi + g`` with the wrap at 2 pi carried by the
gaps instead of by b and g. The small team sizes read as follows:

* n = 1: the robot is its own successor and predecessor, ``a = b = 2 pi``: ``phi_bar = phi``
  and ``Delta = 2 pi`` (so ``n_hat = 1``);
* n = 2: the other robot is both neighbours, ``a + b = 2 pi``: ``phi_bar - phi = a - pi`` and
  ``Delta = pi`` (``n_hat = 2``); in the Appendix's matrices the two entries 1/2 of C's first
  row land on one column (C = [[0, 1], [1, 0]], D = 0, b = (-pi, pi), g = (pi, pi)).

Robots with equal phases are ordered by index (the later index is ahead), so the order is
always a strict cyclic order and the gaps sum to 2 pi.

Three ways to the same neighbours: :func:`heard_neighbours` from an ``n x n`` hearing
matrix (the reference, O(n^2)); :func:`component_rings` when everyone hears its whole
group (one sort, O(n log n)); :func:`pair_neighbours` from the list of who hears whom
(O(E log E) for E links). Their gaps agree bit for bit (each is the same difference of
wrapped phases); a neighbour's index can differ only between two robots whose phases differ
by less than the rounding of that gap.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.control.geometry import TWO_PI, wrap_2pi


class RingNeighbours(NamedTuple):
    """Successor and predecessor of every robot and the gaps to them (radians)."""

    succ: NDArray[np.intp]
    pred: NDArray[np.intp]
    gap_ahead: NDArray[np.float64]
    gap_behind: NDArray[np.float64]

    @property
    def phase_error(self) -> NDArray[np.float64]:
        """``phi_bar_i - phi_i``, the i-th entry of e_phi."""
        return 0.5 * (self.gap_ahead - self.gap_behind)

    @property
    def delta(self) -> NDArray[np.float64]:
        """``Delta_i`` of Version 2, Eq. (4)."""
        return 0.5 * (self.gap_ahead + self.gap_behind)


def ring_neighbours(phases: ArrayLike) -> RingNeighbours:
    """Neighbours on the ring formed by all ``phases`` (everyone hears everyone).

    O(n log n): one sort. Equal phases are ordered by index.
    """
    phi = wrap_2pi(phases)
    n = phi.shape[0]
    order = np.argsort(phi)
    s = phi.take(order)
    gaps = np.empty(n)
    np.subtract(s[1:], s[:-1], out=gaps[:-1])
    gaps[-1] = (s[0] - s[-1]) + TWO_PI
    if n > 1 and not gaps[:-1].all():  # equal phases: redo with a stable sort (by index)
        order = np.argsort(phi, kind="stable")
        s = phi.take(order)
        np.subtract(s[1:], s[:-1], out=gaps[:-1])
    nxt = np.empty_like(order)
    nxt[:-1] = order[1:]
    nxt[-1] = order[0]
    succ = np.empty_like(order)
    pred = np.empty_like(order)
    succ[order] = nxt
    pred[nxt] = order
    gap_ahead = np.empty(n)
    gap_behind = np.empty(n)
    gap_ahead[order] = gaps
    gap_behind[nxt] = gaps
    return RingNeighbours(succ, pred, gap_ahead, gap_behind)


def heard_neighbours(phases: ArrayLike, hears: ArrayLike) -> RingNeighbours:
    """Neighbours of each robot among the robots it hears.

    Parameters
    ----------
    phases
        ``(n,)`` phases; or ``(n, n)``, row i the phases as robot i holds them (its own
        at ``[i, i]``; e.g. the others' rotated into its frame), which equals calling
        this once per robot with row i and keeping robot i's neighbours.
    hears
        ``(n, n)`` boolean, ``hears[i, j]``: robot i holds robot j's phase. The diagonal is
        ignored. A robot that hears nobody is alone on its ring (n = 1 above).

    Returns
    -------
    RingNeighbours
        For robot i, built from the phases i hears only, so robots joining or leaving
        re-wire the ring. When everyone hears everyone it equals :func:`ring_neighbours`.
    """
    phi = wrap_2pi(phases)
    n = phi.shape[0]
    hears = np.asarray(hears, dtype=bool).copy()
    np.fill_diagonal(hears, False)
    idx = np.arange(n)
    later = idx[None, :] > idx[:, None]
    if phi.ndim == 1:
        diff = phi[None, :] - phi[:, None]  # phi_j - phi_i
    else:  # as robot i holds them
        diff = phi - np.diagonal(phi)[:, None]
    ahead = np.where((diff > 0) | ((diff == 0) & later), diff, diff + TWO_PI)
    behind = np.where((diff < 0) | ((diff == 0) & ~later), -diff, TWO_PI - diff)
    ahead = np.where(hears, ahead, np.inf)
    behind = np.where(hears, behind, np.inf)
    succ = np.argmin(ahead, axis=1)
    pred = n - 1 - np.argmin(behind[:, ::-1], axis=1)  # the last of a tie is nearest
    gap_ahead = ahead[idx, succ]
    gap_behind = behind[idx, pred]
    alone = ~hears.any(axis=1)
    succ = np.where(alone, idx, succ)
    pred = np.where(alone, idx, pred)
    gap_ahead = np.where(alone, TWO_PI, gap_ahead)
    gap_behind = np.where(alone, TWO_PI, gap_behind)
    return RingNeighbours(succ, pred, gap_ahead, gap_behind)


def component_rings(phases: ArrayLike, labels: ArrayLike) -> RingNeighbours:
    """Neighbours when each robot hears exactly the robots with its label: one ring per
    label, from one sort by (label, wrapped phase, index).

    Equals :func:`heard_neighbours` with ``hears[i, j] = labels[i] == labels[j]``; a label
    held by one robot alone gives it the n = 1 ring.
    """
    phi = wrap_2pi(phases)
    lab = np.asarray(labels)
    n = phi.shape[0]
    pos = np.arange(n)
    order = np.lexsort((pos, phi, lab))
    s = phi.take(order)
    ls = lab.take(order)
    last = np.ones(n, dtype=bool)
    np.not_equal(ls[1:], ls[:-1], out=last[:-1])
    first = np.empty(n, dtype=bool)
    first[0] = True
    first[1:] = last[:-1]
    block = np.maximum.accumulate(np.where(first, pos, 0))
    nxt_pos = pos + 1
    nxt_pos[last] = block[last]
    gaps = np.empty(n)
    inner = ~last
    gaps[inner] = s[nxt_pos[inner]] - s[inner]
    gaps[last] = (s[block[last]] - s[last]) + TWO_PI
    nxt = order.take(nxt_pos)
    succ = np.empty(n, dtype=np.intp)
    pred = np.empty(n, dtype=np.intp)
    gap_ahead = np.empty(n)
    gap_behind = np.empty(n)
    succ[order] = nxt
    pred[nxt] = order
    gap_ahead[order] = gaps
    gap_behind[nxt] = gaps
    return RingNeighbours(succ, pred, gap_ahead, gap_behind)


def pair_neighbours(phases: ArrayLike, i: ArrayLike, j: ArrayLike) -> RingNeighbours:
    """Neighbours from a list of directed links: robot ``i[k]`` holds robot ``j[k]``'s
    phase (no self-links, no repeats).

    Equals :func:`heard_neighbours` with ``hears[i, j] = True`` on the listed links:
    the same ahead and behind angles, the lowest index on a tie ahead, the highest on a tie
    behind; a robot with no link is alone (n = 1).
    """
    phi = wrap_2pi(phases)
    n = phi.shape[0]
    i = np.asarray(i, dtype=np.intp)
    j = np.asarray(j, dtype=np.intp)
    diff = phi.take(j) - phi.take(i)
    ahead = np.where((diff > 0) | ((diff == 0) & (j > i)), diff, diff + TWO_PI)
    behind = np.where((diff < 0) | ((diff == 0) & (j < i)), -diff, TWO_PI - diff)
    own = np.arange(n)
    succ, pred = own.copy(), own.copy()
    gap_ahead, gap_behind = np.full(n, TWO_PI), np.full(n, TWO_PI)
    for angle, tie, nb, gap in ((ahead, j, succ, gap_ahead), (behind, -j, pred, gap_behind)):
        o = np.lexsort((tie, angle, i))
        io = i.take(o)
        head = np.ones(len(o), dtype=bool)
        np.not_equal(io[1:], io[:-1], out=head[1:])
        pick = o[head]
        nb[i.take(pick)] = j.take(pick)
        gap[i.take(pick)] = angle.take(pick)
    return RingNeighbours(succ, pred, gap_ahead, gap_behind)
