"""The URG-04LX-class laser range finder (Sec. 6): parameters and noisy scans.

A scan is ``(R, B)`` ranges [m], one row per scanning robot, beams ordered by increasing
angle in the robot frame (x forward, y left; beam 0 is the rightmost, at -120 deg).
Conventions for the values:

* finite: a valid return in ``[min_range, max_range]`` (true range plus Gaussian noise);
* ``inf``: no return within ``max_range`` (a "max-range" reading);
* ``nan``: an invalid reading: a dropout, or a return closer than ``min_range``.

Finite readings are float32 values (in float64 arrays), as a ROS 2 ``LaserScan`` carries
them.

The true ranges come from exact ray casting (:func:`.raycast.cast_rays`) against the scene,
which gives occlusion for free; a robot's own marker is excluded (it is in the blind zone).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Annotated, Any

import numpy as np
from annotated_types import Ge, Gt, Lt
from numpy.typing import ArrayLike, NDArray

from encircle_core.parameters import (
    NUMPY_INTEGERS,
    NonNegative,
    Positive,
    Probability,
    check_fields,
    finite_numbers,
)
from encircle_core.sensing.perception import PerceptionSet
from encircle_core.sensing.raycast import cast_rays
from encircle_core.sensing.scene import Scene

__all__ = ["LaserParams", "laser_problems", "true_ranges", "float32_ranges", "add_noise",
           "scan"]


@dataclass(frozen=True)
class LaserParams:
    """Hokuyo URG-04LX-class laser (defaults as in Sec. 6 / docs/architecture.md, "Hardware").

    Parameters
    ----------
    n_beams
        Number of beams (683).
    fov
        Angular range [rad] (240 deg); beams are evenly spread over ``[-fov/2, fov/2]``,
        0.352 deg apart by default. The rear ``2 pi - fov`` (120 deg) is blind.
    rate_hz
        Scans per second (10).
    min_range, max_range
        Valid range interval [m] (0.02 m; 2 m, the paper's artificial limit).
    range_sigma
        Standard deviation of the Gaussian range noise [m] (about 1 cm).
    range_sigma_rel
        Extra noise proportional to the range (URG-04LX spec: 1 % beyond 1 m; 0 by default).
    dropout_prob
        Probability that a beam returns an invalid reading (``nan``), independently.
    """

    n_beams: Annotated[int, Ge(2), NUMPY_INTEGERS] = 683
    fov: Annotated[float, Gt(0), Lt(2 * math.pi)] = float(np.deg2rad(240.0))
    rate_hz: Positive = 10.0
    min_range: NonNegative = 0.02
    max_range: Positive = 2.0
    range_sigma: NonNegative = 0.01
    range_sigma_rel: NonNegative = 0.0
    dropout_prob: Probability = 0.01

    def __post_init__(self) -> None:
        check_fields(self, "LaserParams", rule=laser_problems)

    @cached_property
    def beam_angles(self) -> NDArray[np.float64]:
        """``(B,)`` beam angles in the robot frame [rad], increasing."""
        a = np.linspace(-self.fov / 2, self.fov / 2, self.n_beams)
        a.setflags(write=False)
        return a

    @property
    def resolution(self) -> float:
        """Angle between consecutive beams [rad] (0.352 deg by default)."""
        return self.fov / (self.n_beams - 1)

    @property
    def period(self) -> float:
        """Time between scans [s]."""
        return 1.0 / self.rate_hz

    def perception_set(self) -> PerceptionSet:
        """The sector the laser covers, as a :class:`PerceptionSet`."""
        return PerceptionSet(radius=self.max_range, half_angle=self.fov / 2,
                             min_range=self.min_range)


def laser_problems(values: Mapping[str, Any], owner: str) -> list[str]:
    """The laser's rule across fields, one line: ``min_range < max_range``
    (:class:`LaserParams` and the scenario's ``localization.laser`` run it). A value left
    out of ``values`` or outside its own domain is the field checks' to report."""
    lo, hi = values.get("min_range"), values.get("max_range")
    if finite_numbers(lo, hi) and lo >= hi:
        return [f"{owner}.min_range ({lo}) must be below max_range ({hi})"]
    return []


def true_ranges(poses: ArrayLike, scene: Scene, params: LaserParams = LaserParams(),
                owners: ArrayLike | None = None, return_index: bool = False
                ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Noise-free ranges ``(R, B)`` of the robots at ``poses (R, 3)``.

    Parameters
    ----------
    poses
        ``(R, 3)`` world poses of the scanning robots (laser at the reference point).
    scene
        The scene; robot r ignores the segments with ``owner == owners[r]``.
    params
        Laser parameters.
    owners
        ``(R,)`` carrier index of each scanning robot in ``scene``; default ``0..R-1``
        (the scanning robots are the first carriers).
    return_index
        Also return the index of the segment each beam hits (-1 for none).

    Returns
    -------
    ``(R, B)`` ranges [m] (``inf`` beyond ``max_range``), and optionally the indices.
    """
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    own = np.arange(p.shape[0]) if owners is None else np.asarray(owners, dtype=np.int64)
    return cast_rays(p[:, :2], p[:, 2], params.beam_angles, scene.segments,
                     params.max_range, owner=scene.owner, exclude=own,
                     return_index=return_index)


def float32_ranges(ranges: NDArray[np.float64]) -> NDArray[np.float64]:
    """``ranges`` rounded to float32 and held as float64 (``inf`` and ``nan`` kept): the
    values a ``LaserScan`` carries."""
    return ranges.astype(np.float32).astype(np.float64)


def add_noise(ranges: ArrayLike, params: LaserParams, rng: np.random.Generator
              ) -> NDArray[np.float64]:
    """Apply the sensor model to true ranges: Gaussian noise, limits and dropouts.

    Parameters
    ----------
    ranges
        True ranges [m], ``inf`` for no hit.
    params
        Laser parameters.
    rng
        The only source of randomness.

    Returns
    -------
    Measured ranges with the conventions of this module, float32 values (held as
    float64): a laser driver reports a ``LaserScan``'s float32 ranges, so the simulated
    readings are what such a message carries. A noisy reading above ``max_range`` becomes
    ``inf`` (the range limit is applied to the measurement), one below ``min_range``
    becomes ``nan``.
    """
    r = np.asarray(ranges, dtype=float)
    sigma = params.range_sigma + params.range_sigma_rel * np.where(np.isfinite(r), r, 0.0)
    noisy = float32_ranges(r + sigma * rng.standard_normal(r.shape))
    out = np.where(noisy > params.max_range, np.inf, noisy)
    bad = (out < params.min_range) | (rng.random(r.shape) < params.dropout_prob)
    out[bad] = np.nan
    return out


def scan(poses: ArrayLike, scene: Scene, params: LaserParams, rng: np.random.Generator,
         owners: ArrayLike | None = None) -> NDArray[np.float64]:
    """One noisy scan per robot: :func:`true_ranges` followed by :func:`add_noise`.

    Parameters
    ----------
    poses
        ``(R, 3)`` world poses of the scanning robots.
    scene
        Scene built with :func:`.scene.scene_segments`.
    params
        Laser parameters.
    rng
        Random generator (noise and dropouts).
    owners
        As in :func:`true_ranges`.

    Returns
    -------
    ``(R, B)`` measured ranges [m] (finite / ``inf`` / ``nan``, see the module notes).
    """
    return add_noise(true_ranges(poses, scene, params, owners), params, rng)
