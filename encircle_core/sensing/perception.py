"""The perception set D_p of Sec. 2 as data.

D_p is the region, rigidly attached to a robot, in which its robot detector can measure
relative positions. For the URG-04LX-class laser of Sec. 6 it is a frontal circular sector:
radius 2 m (the paper's artificial limit), central angle 240 deg (the rear 120 deg blind),
minus the first 0.02 m (the laser's minimum range). Extra blind sectors (a mast, a cable)
can be added. The same object is used by the sensor model (:mod:`.laser`) and by the
Section 5 checks, so the two cannot drift apart.

Frame: the robot frame, x forward, y left, origin at the laser (which is the robot's
reference point, see :mod:`.scene`). Units: m, rad.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any

import numpy as np
from annotated_types import Ge, Gt, Le
from numpy.typing import ArrayLike, NDArray

from encircle_core.control.geometry import wrap_angle
from encircle_core.parameters import NonNegative, Positive, check_fields, finite_numbers

__all__ = ["PerceptionSet", "perception_problems"]

#: A bearing in [-pi, pi] [rad].
Bearing = Annotated[float, Ge(-math.pi), Le(math.pi)]


def perception_problems(values: Mapping[str, Any], owner: str) -> list[str]:
    """The perception set's rules across fields, one line each: ``min_range < radius`` and
    ``lo < hi`` for every blind sector (values outside their own domains are left to the
    field checks, as are those left out of ``values``)."""
    lines = []
    lo, hi = values.get("min_range"), values.get("radius")
    if finite_numbers(lo, hi) and lo >= hi:
        lines.append(f"{owner}.min_range ({lo}) must be below radius ({hi})")
    sectors = values.get("blind_sectors")
    for k, sector in enumerate(sectors if isinstance(sectors, tuple) else ()):
        if isinstance(sector, tuple) and len(sector) == 2 and finite_numbers(*sector) \
                and sector[0] >= sector[1]:
            lines.append(f"{owner}.blind_sectors[{k}]: {sector} is not an interval lo < hi")
    return lines


@dataclass(frozen=True)
class PerceptionSet:
    """A frontal circular sector with optional blind angular intervals.

    Parameters
    ----------
    radius
        Outer radius [m] (paper: 2 m).
    half_angle
        Half of the sector's central angle [rad], in (0, pi]; 240 deg total by default.
    min_range
        Inner radius [m]: closer points are not measured (URG-04LX: 0.02 m).
    blind_sectors
        Extra blind bearing intervals ``((lo, hi), ...)`` [rad] with ``lo < hi`` in
        [-pi, pi]; a point whose bearing lies in one is outside D_p.

    Notes
    -----
    The boundary is closed: a point at exactly ``radius`` or at exactly ``half_angle``
    is inside, matching the laser's outermost beams at +-120 deg.
    """

    radius: Positive = 2.0
    half_angle: Annotated[float, Gt(0), Le(math.pi)] = float(np.deg2rad(120.0))
    min_range: NonNegative = 0.02
    blind_sectors: tuple[tuple[Bearing, Bearing], ...] = ()

    def __post_init__(self) -> None:
        check_fields(self, "PerceptionSet", rule=perception_problems)

    @property
    def central_angle(self) -> float:
        """Central angle of the sector [rad] (Sec. 5 asks for at least pi + epsilon)."""
        return 2.0 * self.half_angle

    @property
    def blind_angle(self) -> float:
        """Total blind bearing range [rad]: the rear gap plus the extra blind sectors.

        Extra sectors are assumed disjoint and inside the frontal sector.
        """
        extra = sum(hi - lo for lo, hi in self.blind_sectors)
        return 2.0 * np.pi - self.central_angle + extra

    def contains_polar(self, ranges: ArrayLike, bearings: ArrayLike) -> NDArray[np.bool_]:
        """Membership of points given by range [m] and bearing [rad] (broadcast).

        Parameters
        ----------
        ranges, bearings
            Arrays of the same (broadcastable) shape; bearings need not be wrapped.

        Returns
        -------
        Boolean array of the broadcast shape.
        """
        r = np.asarray(ranges, dtype=float)
        b = wrap_angle(bearings)
        inside = (r >= self.min_range) & (r <= self.radius) & (np.abs(b) <= self.half_angle)
        for lo, hi in self.blind_sectors:
            inside &= ~((b > lo) & (b < hi))
        return inside

    def contains(self, points: ArrayLike) -> NDArray[np.bool_]:
        """Membership of points ``(..., 2)`` in the robot frame (x forward, y left).

        Parameters
        ----------
        points
            ``(..., 2)`` array of positions [m] relative to the robot, in its frame.

        Returns
        -------
        ``(...)`` boolean array.
        """
        p = np.asarray(points, dtype=float)
        if p.shape[-1] != 2:
            raise ValueError(f"points must have a trailing dimension of 2, got {p.shape}")
        return self.contains_polar(np.hypot(p[..., 0], p[..., 1]),
                                   np.arctan2(p[..., 1], p[..., 0]))

    def meets_section5(self, R: float, n: int) -> bool:
        """The sufficient sensing condition of Sec. 5 for an n-robot circle of radius R.

        Parameters
        ----------
        R
            Desired encirclement radius [m].
        n
            Number of robots on the circle.

        Returns
        -------
        True when D_p contains a frontal sector of central angle > pi and radius at least
        ``max(R, 2 R sin(pi/n))`` with no extra blind sector (the paper's sufficient shape;
        ``min_range`` is ignored as the paper does).

        Notes
        -----
        This only restates the paper's sufficient condition as data; whether it is indeed
        sufficient is checked elsewhere (claim ``sec5-sensing``).
        """
        need = max(R, 2.0 * R * np.sin(np.pi / n)) if n >= 2 else R
        return bool(self.central_angle > np.pi and self.radius >= need
                    and not self.blind_sectors)
