"""Who hears whom in the ideal-localization simulator: a disc communication set D_c
(``|p_i - p_j| <= range``), optionally relayed (multi-hop) within each connected component.

:func:`hearing_matrix` is the ``n x n`` reference; :func:`radio_neighbours` gives the same
ring neighbours without it (see :mod:`encircle_core.control.ordering`):

* a team whose bounding box has a diagonal within range hears itself whole (rounding is
  monotone, so no computed distance exceeds the computed diagonal): one sort;
* otherwise the links come from a k-d tree (``scipy.spatial.cKDTree.query_pairs`` with a
  margin of 1e-9 relative, then the reference's distance formula decides), the components
  from ``scipy.sparse.csgraph``;
* ``multihop``: every member of a component hears the whole component, so each component is
  one ring, all from one sort;
* no ``multihop``: each robot's ring is made of the robots within range of it, as in the
  reference; a component with all its links is a clique and takes the one-sort ring, the
  others the per-robot nearest phases ahead and behind over the links.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import coo_array, csr_array
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from encircle_core.control.ordering import (
    RingNeighbours,
    component_rings,
    pair_neighbours,
    ring_neighbours,
)


def hearing_matrix(positions: NDArray[np.float64], radio_range: float,
                   multihop: bool) -> NDArray[np.bool_]:
    """``hears[i, j]``: robot i holds robot j's broadcast this step (diagonal False)."""
    d = np.linalg.norm(positions[:, None, :] - positions[None, :, :], axis=-1)
    link = d <= radio_range
    n = len(positions)
    if multihop and n > 2:
        if n <= 64:
            reach = link.astype(np.float64)
            for _ in range(int(np.ceil(np.log2(n)))):
                grown = (reach @ reach) > 0
                if np.array_equal(grown, reach > 0):
                    break
                reach = grown.astype(np.float64)
            link = reach > 0
        else:
            _, label = connected_components(csr_array(link), directed=False)
            link = label[:, None] == label[None, :]
    link = link.copy()
    np.fill_diagonal(link, False)
    return link


def within_range_box(positions: NDArray[np.float64], radio_range: float) -> bool:
    """Whether the bounding box of ``positions`` has a diagonal of at most the range (then
    every pair is within range)."""
    w, h = np.ptp(positions[:, 0]), np.ptp(positions[:, 1])
    return bool(np.sqrt(w * w + h * h) <= radio_range)


def disc_links(positions: NDArray[np.float64],
               radio_range: float) -> NDArray[np.intp]:
    """``(E, 2)`` pairs ``i < j`` within range, by the reference's formula
    ``sqrt(dx^2 + dy^2) <= range``."""
    pairs = cKDTree(positions).query_pairs(radio_range * (1.0 + 1e-9), output_type="ndarray")
    d = positions[pairs[:, 0]] - positions[pairs[:, 1]]
    keep = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]) <= radio_range
    return pairs[keep]


def radio_neighbours(phases: ArrayLike, positions: NDArray[np.float64], radio_range: float,
                     multihop: bool) -> RingNeighbours:
    """Ring neighbours of each robot among the phases it hears (see the module notes);
    the same as ``heard_neighbours(phases, hearing_matrix(positions, range, multihop))``."""
    positions = np.asarray(positions, dtype=float)
    n = len(positions)
    if n == 0 or within_range_box(positions, radio_range):
        return ring_neighbours(phases)
    pairs = disc_links(positions, radio_range)
    graph = coo_array((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    count, label = connected_components(graph.tocsr(), directed=False)
    ring = component_rings(phases, label)
    if multihop:
        return ring
    size = np.bincount(label, minlength=count)
    links = np.bincount(label[pairs[:, 0]], minlength=count)
    clique = (links == size * (size - 1) // 2)[label]
    if clique.all():
        return ring
    own = pair_neighbours(phases, np.concatenate([pairs[:, 0], pairs[:, 1]]),
                          np.concatenate([pairs[:, 1], pairs[:, 0]]))
    return RingNeighbours(*(np.where(clique, a, b) for a, b in zip(ring, own, strict=True)))
