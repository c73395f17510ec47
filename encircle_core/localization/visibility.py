"""Occlusion in the multi-EKF's visibility prediction (plain numpy reference).

A predicted marker that another body hides costs no missed-detection penalty. The model
(choices the paper leaves open):

Occluders
    Other bodies are discs of radius ``occluder_radius`` (default 0.065 m: half the
    Khepera III's ``body_diameter``) centred on their *marker* centre. Only the markers
    reach the laser's scan plane (:mod:`encircle_core.sensing.scene`); the disc encloses
    a 0.12 m marker whatever its orientation, which is unknown for an anonymous detection.
    Seen from observer i, the occluders of filter (i, j) are i's own detections and the
    marker centres of the dominant hypotheses of i's filters on the other carriers. Seen
    from j (where j should see i's marker), they are j's detections and the same
    estimates mapped into j's frame through the hypothesis.
Hidden
    The marker (half-width ``half_width`` about its centre ``z``) is hidden when an
    occluder is not farther than ``depth`` behind it and their angular extents from the
    observer, padded by ``pad``, overlap. ``depth`` (0.15 m) covers the detector's
    breakpoint threshold: an object adjacent in bearing and that close in range merges
    with the marker into one segment, which the width gate rejects; the default ``pad``
    is two beam spacings (a marker also needs both neighbouring beams free).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.control.geometry import wrap_angle

__all__ = ["occluded"]


def occluded(z: ArrayLike, occ: ArrayLike, half_width: float, occ_radius: float,
             depth: float, pad: float) -> NDArray[np.bool_]:
    """Whether the markers at ``z (H, 2)`` are hidden by any of ``occ (H, M, 2)``.

    Parameters
    ----------
    z
        ``(H, 2)`` predicted marker centres in the observer's frame [m].
    occ
        ``(H, M, 2)`` (or ``(M, 2)``, shared) occluder centres in the same frame [m].
    half_width, occ_radius, depth, pad
        Marker half-width [m], occluder radius [m], depth tolerance [m], angular pad [rad]
        (see the module notes).

    Returns
    -------
    ``(H,)`` boolean.
    """
    z = np.asarray(z, dtype=float).reshape(-1, 2)
    o = np.asarray(occ, dtype=float)
    o = np.broadcast_to(o, (len(z), *o.shape[-2:])) if o.ndim == 2 else o
    if o.shape[1] == 0:
        return np.zeros(len(z), dtype=bool)
    rz = np.hypot(z[:, 0], z[:, 1])[:, None]
    ro = np.hypot(o[..., 0], o[..., 1])
    behind = ro - occ_radius >= rz + depth
    inside = (ro <= occ_radius) | (rz <= half_width)
    with np.errstate(divide="ignore", invalid="ignore"):
        az = np.arcsin(np.minimum(half_width / rz, 1.0))
        ao = np.arcsin(np.minimum(occ_radius / ro, 1.0))
    d = np.abs(wrap_angle(np.arctan2(o[..., 1], o[..., 0])
                          - np.arctan2(z[:, 1], z[:, 0])[:, None]))
    hit = ~behind & (inside | (d <= az + ao + pad))
    return hit.any(axis=1)
