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

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.errors import ConfigError
from encircle_core.sensing.perception import PerceptionSet
from encircle_core.sensing.raycast import cast_rays
from encircle_core.sensing.scene import Scene

__all__ = ["LaserParams", "true_ranges", "float32_ranges", "add_noise", "scan"]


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

    n_beams: int = 683
    fov: float = float(np.deg2rad(240.0))
    rate_hz: float = 10.0
    min_range: float = 0.02
    max_range: float = 2.0
    range_sigma: float = 0.01
    range_sigma_rel: float = 0.0
    dropout_prob: float = 0.01

    def __post_init__(self) -> None:
        if not (isinstance(self.n_beams, int | np.integer) and self.n_beams >= 2):
            raise ConfigError(f"laser n_beams must be an integer >= 2, got {self.n_beams}")
        if not (0 < self.fov < 2 * np.pi):
            raise ConfigError(f"laser fov must be in (0, 2 pi), got {self.fov}")
        if not (np.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise ConfigError(f"laser rate_hz must be positive, got {self.rate_hz}")
        if not (0 <= self.min_range < self.max_range < np.inf):
            raise ConfigError(f"laser ranges must satisfy 0 <= min_range < max_range < inf, "
                              f"got min_range={self.min_range}, max_range={self.max_range}")
        for key in ("range_sigma", "range_sigma_rel"):
            v = getattr(self, key)
            if not (np.isfinite(v) and v >= 0):
                raise ConfigError(f"laser {key} must be >= 0, got {v}")
        if not (0 <= self.dropout_prob < 1):
            raise ConfigError(f"laser dropout_prob must be in [0, 1), got {self.dropout_prob}")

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
