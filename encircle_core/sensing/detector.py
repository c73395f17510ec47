"""The robot detector of Sec. 6: scan indentations of marker width.

Algorithm, per scan (vectorized over all robots' scans at once):

1. Drop the invalid beams (``nan``: dropouts); the remaining beams keep their angles.
2. Segment the scan: consecutive remaining beams belong to the same segment when both are
   finite and their ranges differ by at most ``jump``. An ``inf`` beam (nothing within
   range) is a segment of its own, farther than anything.
3. Keep the finite segments that *stand in front of both neighbours* (an indentation: the
   neighbouring beam on each side is farther by more than ``jump``; a segment touching an
   end of the scan is rejected, its extent being unknown), that have at least
   ``min_points`` beams, and whose width fits the marker: ``min_width <= w <= max_width
   + width_tolerance`` with ``w`` the chord between the extreme points plus one beam
   spacing at the segment's range (the sampling loses about one spacing on average),
   whose fitted face is seen within ``max_incidence`` of its normal, and that are not
   possibly cut by the range limit (next to a no-return beam, within about one beam's
   range step plus 4 sigma of ``max_range``).
4. Fit a line to the segment's points (total least squares), take the midpoint of the
   face's estimated ends on it (the extreme points, pushed outwards by the expected
   sampling gap, see ``_end_gap``), and push it half a marker thickness away from the
   observer (the beams hit the front face; the centre lies behind). This is the
   anonymous relative position, in the robot frame.

Covariance (see :func:`detect`): range noise averaged over the ``n`` points along the
line of sight, plus the sampling (quantization) error of the segment's ends along the
segment's own direction, plus a small isotropic floor. The detector thus misses markers
seen edge-on (fewer than ``min_points`` beams), occluded (partly occluded markers are not
in front of both neighbours), too far or in the blind zone, or right in front of a wall
(less than ``jump``), and reports marker-size clutter (posts) as false positives.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any, NamedTuple

import numpy as np
from annotated_types import Gt, Lt
from numpy.typing import ArrayLike, NDArray

from encircle_core.parameters import (
    Count,
    NonNegative,
    Positive,
    RightAngle,
    check_fields,
    finite_numbers,
)
from encircle_core.sensing.laser import LaserParams

__all__ = ["DetectorParams", "detector_problems", "Detections", "Features", "extract_features",
           "detect"]


@dataclass(frozen=True)
class DetectorParams:
    """Parameters of the indentation detector (lengths in m).

    Parameters
    ----------
    jump
        Smallest range discontinuity [m] that separates two segments.
    breakpoint_angle
        Adaptive breakpoint angle ``lambda`` [rad]: consecutive beams on a surface seen
        at up to ``90 deg - lambda`` of incidence stay in one segment (the threshold
        grows with range, see ``_breakpoint``).
    min_width, max_width
        Marker indentation width range (paper: 1-12 cm).
    width_tolerance
        Slack above ``max_width`` for range noise and beam sampling.
    min_points
        Fewest beams in a detected segment (2 rejects single-beam noise spikes).
    max_incidence
        Largest angle [rad] between the line of sight and the fitted face's normal: a
        face seen closer to edge-on gives an unreliable position and is rejected.
    marker_thickness
        Thickness of the marker [m] the detector assumes (for the depth offset of the
        centre behind the seen face and the visible edge).
    cov_floor
        Standard deviation of an isotropic floor added to every covariance.
    """

    jump: Positive = 0.05
    breakpoint_angle: Annotated[float, Gt(0), Lt(math.pi / 2)] = float(np.deg2rad(10.0))
    min_width: NonNegative = 0.01
    max_width: Positive = 0.12
    width_tolerance: NonNegative = 0.03
    min_points: Count = 2
    max_incidence: RightAngle = float(np.deg2rad(80.0))
    marker_thickness: NonNegative = 0.003
    cov_floor: NonNegative = 0.0003

    def __post_init__(self) -> None:
        check_fields(self, "DetectorParams", rule=detector_problems)


def detector_problems(values: Mapping[str, Any], owner: str) -> list[str]:
    """The detector's rule across fields, one line: ``min_width <= max_width``
    (:class:`DetectorParams` and the scenario's ``localization.detector`` run it; a value
    left out of ``values`` is the field checks' to report)."""
    lo, hi = values.get("min_width"), values.get("max_width")
    if finite_numbers(lo, hi) and lo > hi:
        return [f"{owner}.min_width ({lo}) exceeds max_width ({hi})"]
    return []


class Detections(NamedTuple):
    """Anonymous detections of one robot, in its frame (x forward, y left).

    Attributes
    ----------
    points
        ``(k, 2)`` estimated marker centres [m].
    covs
        ``(k, 2, 2)`` covariances [m^2].
    """

    points: NDArray[np.float64]
    covs: NDArray[np.float64]


class Features(NamedTuple):
    """Every indentation-shaped segment of a batch of scans (before the width gate).

    Attributes
    ----------
    robot
        ``(m,)`` row of the scan each segment comes from.
    points, covs
        ``(m, 2)`` positions and ``(m, 2, 2)`` covariances, as in :class:`Detections`.
    width
        ``(m,)`` estimated width [m].
    n_points
        ``(m,)`` number of valid beams.
    accepted
        ``(m,)`` whether the segment passes ``min_points`` and the width gate.
    """

    robot: NDArray[np.int64]
    points: NDArray[np.float64]
    covs: NDArray[np.float64]
    width: NDArray[np.float64]
    n_points: NDArray[np.int64]
    accepted: NDArray[np.bool_]


def extract_features(ranges: ArrayLike, laser: LaserParams | None = None,
                     params: DetectorParams | None = None) -> Features:
    """Segment the scans and describe every indentation (steps 1-4 of the module notes).

    Parameters
    ----------
    ranges
        ``(R, B)`` measured ranges (or ``(B,)`` for one scan) with the conventions of
        :mod:`.laser`.
    laser
        The laser that produced them (beam angles, range noise); default ``LaserParams()``.
    params
        Detector parameters; default ``DetectorParams()``.

    Returns
    -------
    :class:`Features` of all indentations, accepted or not, ordered by robot and angle.
    """
    laser = LaserParams() if laser is None else laser
    params = DetectorParams() if params is None else params
    r2 = np.atleast_2d(np.asarray(ranges, dtype=float))
    n_r, n_b = r2.shape
    if n_b != laser.n_beams:
        raise ValueError(f"scan has {n_b} beams, laser has {laser.n_beams}")
    angles = laser.beam_angles
    kept = np.flatnonzero(~np.isnan(r2.ravel()))
    rob = kept // n_b
    beam = kept % n_b
    r = r2.ravel()[kept]
    fin = np.isfinite(r)
    m = r.size
    if m == 0:
        return _empty_features()
    # a boundary between kept[i] and kept[i+1]
    same_row = rob[1:] == rob[:-1]
    thr = _breakpoint(r, laser, params)
    with np.errstate(invalid="ignore"):
        joined = same_row & fin[1:] & fin[:-1] & (
            np.abs(r[1:] - r[:-1]) <= np.minimum(thr[1:], thr[:-1]))
    starts = np.flatnonzero(np.concatenate(([True], ~joined)))
    ends = np.concatenate((starts[1:] - 1, [m - 1]))
    fin_seg = fin[starts]
    # neighbours must exist in the same scan and be farther by more than jump
    has_l = starts > 0
    has_l[has_l] = rob[starts[has_l] - 1] == rob[starts[has_l]]
    has_r = ends < m - 1
    has_r[has_r] = rob[ends[has_r] + 1] == rob[ends[has_r]]
    left = np.where(has_l, r[np.maximum(starts - 1, 0)], -np.inf)
    right = np.where(has_r, r[np.minimum(ends + 1, m - 1)], -np.inf)
    with np.errstate(invalid="ignore"):
        indent = (fin_seg & (left - r[starts] > thr[starts])
                  & (right - r[ends] > thr[ends]))
    s0, s1 = starts[indent], ends[indent]
    open_l, open_r = np.isposinf(left[indent]), np.isposinf(right[indent])
    if s0.size == 0:
        return _empty_features()
    n = s1 - s0 + 1
    k = s0.size
    # the points of every kept segment, flattened, with their segment id
    seg = np.repeat(np.arange(k), n)
    idx = np.repeat(s0, n) + (np.arange(seg.size) - np.repeat(np.cumsum(n) - n, n))
    ang = angles[beam[idx]]
    rr = r[idx]
    px, py = rr * np.cos(ang), rr * np.sin(ang)
    rbar = np.bincount(seg, rr, k) / n
    mx, my = np.bincount(seg, px, k) / n, np.bincount(seg, py, k) / n
    dx, dy = px - mx[seg], py - my[seg]
    sxx, syy = np.bincount(seg, dx * dx, k), np.bincount(seg, dy * dy, k)
    sxy = np.bincount(seg, dx * dy, k)
    # total-least-squares line through the points: direction t, normal nrm (away from us)
    phi = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    t = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    i0, i1 = np.cumsum(n) - n, np.cumsum(n) - 1  # first/last point of each segment
    p0 = np.stack([px[i0], py[i0]], axis=-1)
    p1 = np.stack([px[i1], py[i1]], axis=-1)
    t *= np.where(np.einsum("ki,ki->k", p1 - p0, t) < 0, -1.0, 1.0)[:, None]
    ub = np.stack([mx, my], axis=-1) / np.hypot(mx, my)[:, None]  # line of sight
    nrm = np.stack([t[:, 1], -t[:, 0]], axis=-1)
    nrm *= np.where(np.einsum("ki,ki->k", nrm, ub) < 0, -1.0, 1.0)[:, None]
    chord = np.hypot(*(p1 - p0).T)
    width = chord + rbar * laser.resolution
    cos_m = np.einsum("ki,ki->k", ub, nrm)  # cosine of the incidence on the face
    # a segment ending next to a no-return beam near max_range may be cut by the range
    # limit (the rest of the object lies beyond it): its extent is unknown, reject it
    tan_m = np.sqrt(np.maximum(1.0 - cos_m**2, 0.0)) / np.maximum(cos_m, 0.05)
    near_max = rbar > laser.max_range - 4 * (laser.range_sigma
                                             + laser.range_sigma_rel * rbar)
    cut = ((open_l & ((r[s0] > _cut_range(r[s0], tan_m, laser)) | near_max))
           | (open_r & ((r[s1] > _cut_range(r[s1], tan_m, laser)) | near_max)))
    accepted = ((n >= params.min_points) & (width >= params.min_width)
                & (width <= params.max_width + params.width_tolerance)
                & (cos_m >= np.cos(params.max_incidence)) & ~cut)
    # beam spacing on the face at each end: r dalpha / |cos(incidence)|
    u0 = p0 / np.hypot(*p0.T)[:, None]
    u1 = p1 / np.hypot(*p1.T)[:, None]
    cos0 = np.maximum(np.abs(np.einsum("ki,ki->k", u0, nrm)), 0.05)
    cos1 = np.maximum(np.abs(np.einsum("ki,ki->k", u1, nrm)), 0.05)
    # each end of the face lies beyond its extreme point by the sampling gap; at the end
    # whose thin edge face is visible, beams may hit that edge instead (gap 0)
    ut0, ut1 = np.einsum("ki,ki->k", u0, t), np.einsum("ki,ki->k", u1, t)
    ext0, var0 = _end_gap(rr[i0], cos0, np.maximum(ut0, 0.0), laser.resolution,
                          params.marker_thickness)
    ext1, var1 = _end_gap(rr[i1], cos1, np.maximum(-ut1, 0.0), laser.resolution,
                          params.marker_thickness)
    m = np.stack([mx, my], axis=-1)
    s_0 = np.einsum("ki,ki->k", p0 - m, t) - ext0
    s_1 = np.einsum("ki,ki->k", p1 - m, t) + ext1
    s_mid = 0.5 * (s_0 + s_1)
    pts = m + s_mid[:, None] * t + 0.5 * params.marker_thickness * nrm
    sig0 = laser.range_sigma + laser.range_sigma_rel * rr[i0]
    sig1 = laser.range_sigma + laser.range_sigma_rel * rr[i1]
    sigm = laser.range_sigma + laser.range_sigma_rel * rbar
    sss = np.bincount(seg, (dx * t[seg, 0] + dy * t[seg, 1]) ** 2, k)
    var_t = 0.25 * (var0 + var1 + (sig0 * ut0) ** 2 + (sig1 * ut1) ** 2)
    var_n = (sigm * cos_m) ** 2 / n * (1.0 + n * s_mid**2 / np.maximum(sss, 1e-12))
    covs = (var_t[:, None, None] * t[:, :, None] * t[:, None, :]
            + var_n[:, None, None] * nrm[:, :, None] * nrm[:, None, :]
            + params.cov_floor**2 * np.eye(2)[None])
    return Features(robot=rob[s0], points=pts, covs=covs, width=width,
                    n_points=n.astype(np.int64), accepted=accepted)


def _breakpoint(r: NDArray[np.float64], laser: LaserParams, params: DetectorParams
                ) -> NDArray[np.float64]:
    """Adaptive range-jump threshold at range r (Borges & Aldon 2004).

    Two consecutive beams on a surface seen at up to ``90 deg - breakpoint_angle`` from
    its normal differ in range by at most ``r sin(da) / sin(lambda - da)``; add five
    standard deviations of the difference of two noisy ranges (``5 sqrt(2) sigma``, so
    that noise alone splits a 40-beam marker in well under 1 % of the scans) and never
    go below ``jump``.
    """
    da = laser.resolution
    lam = params.breakpoint_angle
    with np.errstate(invalid="ignore"):
        d = (r * np.sin(da) / np.sin(lam - da)
             + 5.0 * np.sqrt(2.0) * (laser.range_sigma + laser.range_sigma_rel * r))
    return np.maximum(np.where(np.isfinite(r), d, 0.0), params.jump)


def _cut_range(r: NDArray[np.float64], tan_inc: NDArray[np.float64], laser: LaserParams
               ) -> NDArray[np.float64]:
    """Range beyond which a segment next to a no-return beam may be cut by max_range.

    The next beam on a face seen at incidence ``inc`` is about ``r da tan(inc)``
    farther; allow four standard deviations of the difference of two noisy ranges more
    (noise pushes readings past ``max_range`` too). In open space the detector's
    effective range is thus about ``max_range - 6 sigma``.
    """
    sig = laser.range_sigma + laser.range_sigma_rel * r
    return laser.max_range - (r * laser.resolution * tan_inc + 4 * np.sqrt(2.0) * sig)


def _end_gap(r: NDArray[np.float64], cos_inc: NDArray[np.float64],
             sin_edge: NDArray[np.float64], da: float, thickness: float
             ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mean and variance of the distance from an extreme point to the face's true end.

    Beams are ``da`` apart at a uniformly random phase. Beyond the end of the face its
    thin edge (``thickness``) subtends ``w = thickness * sin_edge / r`` more, where it
    is visible (``sin_edge > 0``); a beam there stops the segment at the end itself.
    With ``g ~ U(0, da)`` the angle from the last hit to the far side of the edge, the
    gap along the face is ``max(g - w, 0) * r / cos_inc``.
    """
    w = thickness * sin_edge / r
    a = np.maximum(da - w, 0.0)
    scale = r / cos_inc
    mean = a**2 / (2.0 * da) * scale
    second = a**3 / (3.0 * da) * scale**2
    return mean, np.maximum(second - mean**2, 0.0)


def _empty_features() -> Features:
    z = np.zeros(0)
    return Features(robot=np.zeros(0, dtype=np.int64), points=np.zeros((0, 2)),
                    covs=np.zeros((0, 2, 2)), width=z, n_points=np.zeros(0, dtype=np.int64),
                    accepted=np.zeros(0, dtype=bool))


def detect(ranges: ArrayLike, laser: LaserParams | None = None,
           params: DetectorParams | None = None) -> list[Detections]:
    """Anonymous marker detections, one :class:`Detections` per scan row.

    Parameters
    ----------
    ranges
        ``(R, B)`` measured ranges (see :mod:`.laser`).
    laser
        The laser that produced the scans.
    params
        Detector parameters.

    Returns
    -------
    List of length R; entry r holds robot r's detections in its own frame (no ids).

    Notes
    -----
    With ``u`` the unit line of sight, ``t`` the unit direction of the segment's chord,
    ``n`` its points and ``s`` the spacing of consecutive beams on it, the covariance is
    ``sigma_r^2 / n u u' + s^2 / 24 t t' + cov_floor^2 I``: the mean of ``n`` independent
    range errors, plus the error of the centre of an interval sampled with spacing ``s``
    at a random phase (variance ``s^2/24`` averaged over the phase and the interval's
    length). For a marker seen face-on at range r, ``s = r * resolution``, so the
    across-beam term is ``r * resolution / sqrt(24)``. This is an approximation (it
    ignores the selection effects of the width gate), so its calibration is measured
    (:mod:`.evaluation`) rather than assumed.
    """
    r2 = np.atleast_2d(np.asarray(ranges, dtype=float))
    f = extract_features(r2, laser, params)
    a = f.accepted
    rob, pts, covs = f.robot[a], f.points[a], f.covs[a]
    bounds = np.searchsorted(rob, np.arange(r2.shape[0] + 1))
    return [Detections(pts[bounds[i]:bounds[i + 1]], covs[bounds[i]:bounds[i + 1]])
            for i in range(r2.shape[0])]
