"""Compiled ring of Eqs. (3)-(6) from the radio disc D_c: who hears whom, then each
robot's successor and predecessor among the phases it holds.

Same semantics as the hearing-matrix reference (:func:`encircle_core.sim.radio_ideal.
hearing_matrix` with :func:`encircle_core.control.ordering.heard_neighbours`), without the
``n x n`` matrix:

* links: ``sqrt(dx^2 + dy^2) <= range``, the reference's formula, on candidates from one
  sort by x (a robot within range is within range in x, also after rounding);
* if the team's bounding box has a diagonal within range, everyone hears everyone (rounding
  is monotone, so every computed distance is within the computed diagonal): one ring,
  one sort, O(n log n);
* ``multihop``: connected components by union-find (over cell lists of side
  ``range / sqrt 2`` for more than 64 robots, else over an x-sorted sweep); every member
  of a component hears the whole component, so each component is one ring, from one
  stable sort of its wrapped phases (equal phases ordered by index);
* no ``multihop``: a component whose bounding box is within range is a clique and gets its
  ring from one sort as well; in any other component each robot picks, among the robots
  within range, the nearest phase ahead and behind (ties by index exactly as the matrix
  reference: the lowest index ahead, the highest behind), O(robots in its x-strip).

Gaps are the differences of the wrapped phases, computed as the reference computes them, so
they agree bit for bit; successor indices can differ from the matrix reference only between
two robots whose phases differ by less than the rounding of the gap (the gaps are the same).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from encircle_core.kernel.control import TWO_PI, wrap_2pi

SMALL_SORT = 24  # insertion sort below this many members
CELL_LISTS = 64  # components from cell lists above this many robots, else an x sweep


@njit(cache=True)
def merge_order(keys):
    """Stable argsort of ``keys`` (bottom-up merge sort; numba's own ``argsort(kind=
    "mergesort")`` costs seconds of compilation per key type, this a fraction of one)."""
    n = keys.shape[0]
    a = np.arange(n)
    b = np.empty(n, dtype=np.int64)
    width = 1
    while width < n:
        for lo in range(0, n, 2 * width):
            mid = min(lo + width, n)
            hi = min(lo + 2 * width, n)
            i, j, k = lo, mid, lo
            while i < mid and j < hi:
                if keys[a[j]] < keys[a[i]]:
                    b[k] = a[j]
                    j += 1
                else:
                    b[k] = a[i]
                    i += 1
                k += 1
            while i < mid:
                b[k] = a[i]
                i += 1
                k += 1
            while j < hi:
                b[k] = a[j]
                j += 1
                k += 1
        a, b = b, a
        width *= 2
    return a


@njit(cache=True)
def _insertion(out, w, lo, hi):
    """Stable insertion sort of ``out[lo:hi]`` by ``w``, in place."""
    for k in range(lo + 1, hi):
        cur = out[k]
        key = w[cur]
        j = k - 1
        while j >= lo and w[out[j]] > key:
            out[j + 1] = out[j]
            j -= 1
        out[j + 1] = cur


@njit(cache=True)
def _bucket_order(members, w):
    """``members`` sorted by ``w`` in [0, 2 pi), stably: a counting pass into ~m buckets
    by ``floor(w m / 2 pi)`` (monotone in w, rounding included, so buckets are in value
    order), then each bucket sorted stably by the exact values."""
    m = members.shape[0]
    nb = 16
    while nb < m:
        nb *= 2
    scale = nb / TWO_PI
    bucket = np.empty(m, dtype=np.int64)
    count = np.zeros(nb + 1, dtype=np.int64)
    for k in range(m):
        b = min(int(w[members[k]] * scale), nb - 1)
        bucket[k] = b
        count[b + 1] += 1
    for b in range(nb):
        count[b + 1] += count[b]
    out = np.empty(m, dtype=members.dtype)
    fill = count[:-1].copy()
    for k in range(m):
        b = bucket[k]
        out[fill[b]] = members[k]
        fill[b] += 1
    for b in range(nb):
        lo, hi = count[b], count[b + 1]
        if hi - lo > SMALL_SORT:
            part = out[lo:hi].copy()
            keys = np.empty(hi - lo)
            for k in range(hi - lo):
                keys[k] = w[part[k]]
            out[lo:hi] = part[merge_order(keys)]
        elif hi - lo > 1:
            _insertion(out, w, lo, hi)
    return out


@njit(cache=True)
def _stable_order(members, w):
    """``members`` (ascending indices) sorted by ``w``, equal values by index."""
    if members.shape[0] > SMALL_SORT:
        return _bucket_order(members, w)
    out = members.copy()
    _insertion(out, w, 0, out.shape[0])
    return out


@njit(cache=True)
def sort_ring(members, w, succ, pred, gap_ahead, gap_behind):
    """One ring of ``members`` (ascending indices) from one stable sort of their wrapped
    phases ``w`` (as :func:`encircle_core.control.ordering.ring_neighbours`)."""
    order = _stable_order(members, w)
    m = order.shape[0]
    for k in range(m):
        i = order[k]
        if k + 1 < m:
            j = order[k + 1]
            gap = w[j] - w[i]
        else:
            j = order[0]
            gap = (w[j] - w[i]) + TWO_PI
        succ[i] = j
        gap_ahead[i] = gap
        pred[j] = i
        gap_behind[j] = gap


@njit(cache=True)
def _find(parent, i):
    root = i
    while parent[root] != root:
        root = parent[root]
    while parent[i] != root:
        nxt = parent[i]
        parent[i] = root
        i = nxt
    return root


@njit(cache=True)
def _within_box(x, y, members, r):
    """Whether the bounding box of ``members`` has a diagonal of at most ``r``."""
    x0 = x1 = x[members[0]]
    y0 = y1 = y[members[0]]
    for k in range(1, members.shape[0]):
        i = members[k]
        x0 = min(x0, x[i])
        x1 = max(x1, x[i])
        y0 = min(y0, y[i])
        y1 = max(y1, y[i])
    w = x1 - x0
    h = y1 - y0
    return np.sqrt(w * w + h * h) <= r


@njit(cache=True)
def _linked(x, y, i, j, r):
    dx = x[i] - x[j]
    dy = y[i] - y[j]
    return np.sqrt(dx * dx + dy * dy) <= r


@njit(cache=True)
def disc_components(x, y, r, by_x):
    """Connected components of the disc graph: ``label`` (0.. in order of the lowest
    index of each component) and their count. ``by_x``: the indices sorted by x."""
    m = x.shape[0]
    parent = np.arange(m)
    lim = r * (1.0 + 1e-12)
    for a in range(m):
        i = by_x[a]
        for b in range(a + 1, m):
            j = by_x[b]
            if x[j] - x[i] > lim:
                break
            ri = _find(parent, i)
            rj = _find(parent, j)
            if ri != rj and _linked(x, y, i, j, r):
                _union(parent, ri, rj)
    return _labels(parent)


@njit(cache=True)
def _first_link(x, y, cell_of, starts, a, b, r):
    """Whether some robot of cell run ``a`` is within ``r`` of some robot of run ``b``;
    returns one such pair (or -1, -1)."""
    for p in range(starts[a], starts[a + 1]):
        i = cell_of[p]
        for q in range(starts[b], starts[b + 1]):
            j = cell_of[q]
            if _linked(x, y, i, j, r):
                return i, j
    return -1, -1


@njit(cache=True)
def cell_components(x, y, r):
    """:func:`disc_components` on a grid of square cells of side ``r / sqrt 2`` (less a
    1e-9 margin): robots in one cell are within range of each other (linked at once), and
    two cells up to two apart are linked by the first pair within range found, so the cost
    is O(n log n) plus the pairs tried. Returns ``(label, count)``, or ``count = -1`` when
    the grid would not fit an int64 key (then use :func:`disc_components`)."""
    m = x.shape[0]
    side = r / np.sqrt(2.0) * (1.0 - 1e-9)
    x0 = x.min()
    y0 = y.min()
    nx = int(np.floor((x.max() - x0) / side)) + 1
    ny = int(np.floor((y.max() - y0) / side)) + 1
    if float(nx) * float(ny) > 2.0 ** 62:
        return np.zeros(m, dtype=np.int64), -1
    key = np.empty(m, dtype=np.int64)
    for i in range(m):
        key[i] = int(np.floor((x[i] - x0) / side)) * ny + int(np.floor((y[i] - y0) / side))
    cell_of = merge_order(key)
    # runs of equal keys: the occupied cells
    run_key = np.empty(m, dtype=np.int64)
    starts = np.empty(m + 1, dtype=np.int64)
    n_runs = 0
    for p in range(m):
        k = key[cell_of[p]]
        if n_runs == 0 or run_key[n_runs - 1] != k:
            run_key[n_runs] = k
            starts[n_runs] = p
            n_runs += 1
    starts[n_runs] = m
    parent = np.arange(m)
    for a in range(n_runs):
        head = cell_of[starts[a]]
        for p in range(starts[a] + 1, starts[a + 1]):
            parent[cell_of[p]] = head
    keys = run_key[:n_runs]
    for a in range(n_runs):
        cx = keys[a] // ny
        cy = keys[a] - cx * ny
        for ox in range(0, 3):
            for oy in range(-2, 3):
                if ox == 0 and oy <= 0:
                    continue  # each unordered pair of cells once
                bx = cx + ox
                by = cy + oy
                if bx >= nx or by < 0 or by >= ny:
                    continue
                want = bx * ny + by
                lo, hi = 0, n_runs  # binary search of the sorted cell keys
                while lo < hi:
                    mid = (lo + hi) // 2
                    if keys[mid] < want:
                        lo = mid + 1
                    else:
                        hi = mid
                b = lo
                if b >= n_runs or keys[b] != want:
                    continue
                ra = _find(parent, cell_of[starts[a]])
                rb = _find(parent, cell_of[starts[b]])
                if ra == rb:
                    continue
                i, _ = _first_link(x, y, cell_of, starts, a, b, r)
                if i >= 0:
                    _union(parent, ra, rb)
    return _labels(parent)


@njit(cache=True)
def _union(parent, ra, rb):
    """Join the components of roots ``ra`` and ``rb`` under the lower index."""
    if ra < rb:
        parent[rb] = ra
    else:
        parent[ra] = rb


@njit(cache=True)
def _labels(parent):
    """Component labels 0.. in order of each component's lowest index, and their count."""
    m = parent.shape[0]
    label = np.full(m, -1)
    count = 0
    for i in range(m):
        root = _find(parent, i)
        if label[root] < 0:
            label[root] = count
            count += 1
        label[i] = label[root]
    return label, count


@njit(cache=True)
def _nearest_heard(x, y, w, i, rank, by_x, r, succ, pred, gap_ahead, gap_behind):
    """Robot ``i``'s successor and predecessor among the robots within ``r`` of it, with
    the matrix reference's ahead/behind angles and tie rules."""
    m = x.shape[0]
    lim = r * (1.0 + 1e-12)
    best_a = np.inf
    best_b = np.inf
    sa = -1
    pb = -1
    for direction in (1, -1):
        b = rank[i] + direction
        while 0 <= b < m:
            j = by_x[b]
            if abs(x[j] - x[i]) > lim:
                break
            b += direction
            if not _linked(x, y, i, j, r):
                continue
            diff = w[j] - w[i]
            if diff > 0.0 or (diff == 0.0 and j > i):
                ahead = diff
            else:
                ahead = diff + TWO_PI
            if diff < 0.0 or (diff == 0.0 and j < i):
                behind = -diff
            else:
                behind = TWO_PI - diff
            if ahead < best_a or (ahead == best_a and j < sa):
                best_a = ahead
                sa = j
            if behind < best_b or (behind == best_b and j > pb):
                best_b = behind
                pb = j
    if sa < 0:
        succ[i] = i
        pred[i] = i
        gap_ahead[i] = TWO_PI
        gap_behind[i] = TWO_PI
    else:
        succ[i] = sa
        pred[i] = pb
        gap_ahead[i] = best_a
        gap_behind[i] = best_b


@njit(cache=True)
def radio_ring(x, y, phases, r, multihop, succ, pred, gap_ahead, gap_behind):
    """The ring of every robot from its heard phases (see the module notes), into the last
    four arrays. ``x, y``: world positions; ``phases``: reference phases (any real)."""
    m = x.shape[0]
    if m == 0:
        return
    w = np.empty(m)
    for i in range(m):
        w[i] = wrap_2pi(phases[i])
    everyone = np.arange(m)
    if _within_box(x, y, everyone, r):
        sort_ring(everyone, w, succ, pred, gap_ahead, gap_behind)
        return
    by_x = merge_order(x)
    count = -1
    if m > CELL_LISTS:
        label, count = cell_components(x, y, r)
    if count < 0:
        label, count = disc_components(x, y, r, by_x)
    size = np.zeros(count + 1, dtype=np.int64)
    for i in range(m):
        size[label[i] + 1] += 1
    start = np.cumsum(size)
    fill = start[:-1].copy()
    grouped = np.empty(m, dtype=np.int64)
    for i in range(m):  # counting sort by label keeps indices ascending in each component
        grouped[fill[label[i]]] = i
        fill[label[i]] += 1
    rank = np.empty(m, dtype=np.int64)
    for a in range(m):
        rank[by_x[a]] = a
    for c in range(count):
        members = grouped[start[c]:start[c + 1]]
        if multihop or _within_box(x, y, members, r):
            sort_ring(members, w, succ, pred, gap_ahead, gap_behind)
        else:
            for i in members:
                _nearest_heard(x, y, w, i, rank, by_x, r, succ, pred, gap_ahead, gap_behind)
