"""Who hears whom in the ideal-localization simulator: a disc communication set D_c,
optionally relayed (multi-hop) within each connected component."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_array
from scipy.sparse.csgraph import connected_components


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
