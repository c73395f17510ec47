"""Multiple registration of two robots' anonymous detections (after Franchi et al. 2009).

This is a *reconstruction*: the IFAC 2010 paper only cites the mutual localizer of Franchi,
Oriolo and Stegagno (2009), whose details are not available here. The choices made:

Frames and marker model
    Robot i's frame: origin at its reference point, x forward, y left. Detections are
    anonymous marker centres; a marker sits at ``e = (offset, 0)`` in its carrier's frame
    (:class:`encircle_core.sensing.MarkerParams.offset`; ``offset = 0`` means detections
    are of the reference point itself). The unknown is ``q = (x, y, theta)``, the pose of
    j in i's frame.

Two-point solution (:func:`two_point_pose`)
    Take a detection ``a`` in i's scan as "j's marker is here" and ``b`` in j's scan as
    "i's marker is here". Then ``a = t + R(theta) e`` and ``b = R(-theta)(e - t)``, which
    give ``R(theta)(e - b) = a - e``: ``theta`` is the angle between ``e - b`` and ``a - e``
    (both have the length of the marker-to-marker distance, which gives a 1-dof
    consistency test, ``pair_gate``), and ``t`` is the mean of its two estimates
    ``a - R(theta) e`` and ``e - R(theta) b``. The covariance is the first-order
    propagation of the two detections' covariances (numerical Jacobian, central
    differences), plus a small floor.

Score
    Under a hypothesis, j's *remaining* detections are mapped into i's frame (covariance:
    the detection's rotated, plus the hypothesis' own uncertainty propagated) and matched
    one-to-one, greedily by increasing Mahalanobis distance, to i's remaining detections
    with the chi-square gate ``gate`` (2 dof). The score is the number of matches: features
    (third robots, the target, posts) that both robots see where the hypothesis says.
    No negative evidence (features that should be seen but are not) is used: occlusion
    and the blind zone would make it unreliable without a visibility model.

Survivors
    Hypotheses with ``score >= min_score`` and ``score >= best - score_slack``; near
    duplicates (position within ``merge_distance`` and heading within ``merge_angle``,
    wrapped) are merged into the higher-scored one. With anonymous markers and symmetric
    formations several hypotheses survive: the multi-EKF (:mod:`.multi_ekf`) tells them
    apart as the robots move.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.control.geometry import wrap_angle
from encircle_core.errors import ConfigError
from encircle_core.kernel.localization import register_kernel
from encircle_core.localization.se2 import rot
from encircle_core.parameters import NonNegative, NonNegativeInteger, Positive, check_fields
from encircle_core.sensing.detector import Detections

__all__ = ["RegistrationParams", "Hypothesis", "two_point_pose", "two_point_cov",
           "marker_predictions", "register", "register_detections", "merge_duplicates",
           "register_compiled"]

_J = np.array([[0.0, -1.0], [1.0, 0.0]])


@dataclass(frozen=True)
class RegistrationParams:
    """Parameters of the multiple registration.

    Parameters
    ----------
    offset
        x of the marker centre in its carrier's frame [m] (0: detections are of the
        reference point; :class:`~encircle_core.sensing.MarkerParams` default -0.05).
    pair_gate
        Chi-square (1 dof) gate on the difference of the marker-to-marker distance seen
        by i and by j, for a pair to make a hypothesis (default 99.9 %).
    gate
        Chi-square (2 dof) gate for two detections to be the same feature (99.9 %).
    min_score
        Fewest shared features for a hypothesis to survive (0 keeps pairs that nothing
        contradicts, as for two robots alone).
    score_slack
        Survivors score at least ``best - score_slack``.
    merge_distance, merge_angle
        Hypotheses closer than both [m, rad] are duplicates.
    cov_floor
        Standard deviations ``(sx, sy, stheta)`` [m, m, rad] added to each hypothesis'
        covariance.
    """

    offset: float = 0.0
    pair_gate: Positive = 10.83
    gate: Positive = 13.82
    min_score: NonNegativeInteger = 0
    score_slack: NonNegativeInteger = 1
    merge_distance: Positive = 0.05
    merge_angle: Positive = 0.05
    cov_floor: tuple[NonNegative, NonNegative, NonNegative] = (1e-3, 1e-3, 1e-3)

    def __post_init__(self) -> None:
        check_fields(self, "RegistrationParams")


@dataclass(frozen=True)
class Hypothesis:
    """One relative-pose hypothesis of robot j in robot i's frame.

    Attributes
    ----------
    pose
        ``(3,)`` x, y [m], theta [rad] of j in i's frame.
    cov
        ``(3, 3)`` covariance.
    score
        Number of features the two scans share under this pose.
    pair
        ``(a, b)``: index of the detection in i's scan taken as j, and in j's scan as i.
    merged
        How many raw hypotheses were merged into this one (1: none).
    """

    pose: NDArray[np.float64]
    cov: NDArray[np.float64]
    score: int
    pair: tuple[int, int]
    merged: int = 1


def two_point_pose(a: ArrayLike, b: ArrayLike, offset: float = 0.0) -> NDArray[np.float64]:
    """Relative pose of j in i's frame from one mutual sighting, vectorized.

    Parameters
    ----------
    a
        ``(..., 2)`` j's marker seen by i, in i's frame [m].
    b
        ``(..., 2)`` i's marker seen by j, in j's frame [m].
    offset
        Marker centre's x in its carrier's frame [m].

    Returns
    -------
    ``(..., 3)`` pose ``(x, y, theta)``: ``theta`` rotates ``e - b`` onto ``a - e`` and the
    position is the mean of ``a - R e`` and ``e - R b`` (``e = (offset, 0)``).
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    e = np.array([offset, 0.0])
    u, w = a - e, e - b
    th = wrap_angle(np.arctan2(u[..., 1], u[..., 0]) - np.arctan2(w[..., 1], w[..., 0]))
    r = rot(th)
    re = np.einsum("...ij,j->...i", r, e)
    rb = np.einsum("...ij,...j->...i", r, b)
    t = 0.5 * ((a - re) + (e - rb))
    return np.concatenate([t, th[..., None]], -1)


def two_point_cov(a: ArrayLike, b: ArrayLike, cov_a: ArrayLike, cov_b: ArrayLike,
                  offset: float = 0.0, step: float = 1e-6) -> NDArray[np.float64]:
    """First-order covariance ``(..., 3, 3)`` of :func:`two_point_pose`.

    Central-difference Jacobian with respect to the four coordinates of ``a`` and ``b``,
    propagated through ``blockdiag(cov_a, cov_b)``.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    x = np.concatenate([a, b], -1)
    jac = np.empty((*x.shape[:-1], 3, 4))
    for k in range(4):
        d = np.zeros(4)
        d[k] = step
        qp = two_point_pose((x + d)[..., :2], (x + d)[..., 2:], offset)
        qm = two_point_pose((x - d)[..., :2], (x - d)[..., 2:], offset)
        diff = qp - qm
        diff[..., 2] = wrap_angle(diff[..., 2])
        jac[..., k] = diff / (2 * step)
    c = np.zeros((*x.shape[:-1], 4, 4))
    c[..., :2, :2] = cov_a
    c[..., 2:, 2:] = cov_b
    return jac @ c @ np.swapaxes(jac, -1, -2)


def marker_predictions(q: ArrayLike, offset: float = 0.0
                       ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Where each robot should see the other's marker under the poses ``q (..., 3)``.

    Returns
    -------
    ``(z_ij, z_ji)``: j's marker in i's frame ``t + R e`` and i's marker in j's frame
    ``R'(e - t)``, each ``(..., 2)``.
    """
    q = np.asarray(q, dtype=float)
    e = np.array([offset, 0.0])
    r = rot(q[..., 2])
    t = q[..., :2]
    z_ij = t + np.einsum("...ij,j->...i", r, e)
    z_ji = np.einsum("...ji,...j->...i", r, e - t)
    return z_ij, z_ji


def _as_detections(points: ArrayLike, covs: ArrayLike, name: str
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    # writable copies: a read-only array (a received message's) is another numba signature,
    # compiled at run time in every process that meets it
    p = np.array(points, dtype=float).reshape(-1, 2)
    c = np.array(covs, dtype=float).reshape(-1, 2, 2)
    if len(p) != len(c):
        raise ConfigError(f"{name}: {len(p)} points but {len(c)} covariances")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(c))):
        raise ConfigError(f"{name}: detections must be finite")
    return p, c


def _greedy_matches(d2: NDArray[np.float64], gate: float) -> int:
    """Size of the greedy one-to-one matching of a distance matrix under a gate."""
    ok = d2 <= gate
    if not ok.any():
        return 0
    rows, cols = np.nonzero(ok)
    order = np.argsort(d2[rows, cols], kind="stable")
    used_r, used_c, n = set(), set(), 0
    for k in order:
        r, c = int(rows[k]), int(cols[k])
        if r not in used_r and c not in used_c:
            used_r.add(r)
            used_c.add(c)
            n += 1
    return n


def merge_duplicates(hyps: list[Hypothesis], distance: float, angle: float
                     ) -> list[Hypothesis]:
    """Merge near-duplicate hypotheses into the first (best) of each group.

    Parameters
    ----------
    hyps
        Hypotheses, best first.
    distance, angle
        Two hypotheses are duplicates when their positions are within ``distance`` [m]
        and their headings within ``angle`` [rad] (wrapped).

    Returns
    -------
    The representatives in their original order, ``merged`` counting their group.
    """
    kept: list[Hypothesis] = []
    for h in hyps:
        for k, g in enumerate(kept):
            if (np.hypot(*(h.pose[:2] - g.pose[:2])) < distance
                    and abs(float(wrap_angle(h.pose[2] - g.pose[2]))) < angle):
                kept[k] = Hypothesis(g.pose, g.cov, g.score, g.pair, g.merged + h.merged)
                break
        else:
            kept.append(h)
    return kept


def register(points_i: ArrayLike, covs_i: ArrayLike, points_j: ArrayLike, covs_j: ArrayLike,
             params: RegistrationParams | None = None) -> list[Hypothesis]:
    """All consistent relative poses of robot j in robot i's frame.

    Parameters
    ----------
    points_i, covs_i
        ``(Ki, 2)``, ``(Ki, 2, 2)`` i's anonymous detections in i's frame.
    points_j, covs_j
        ``(Kj, 2)``, ``(Kj, 2, 2)`` j's anonymous detections in j's frame.
    params
        Registration parameters.

    Returns
    -------
    Surviving hypotheses, best score first (ties: the most self-consistent pair first);
    empty when either scan is empty or no pair is consistent.
    """
    params = RegistrationParams() if params is None else params
    pi_, ci = _as_detections(points_i, covs_i, "detections of i")
    pj, cj = _as_detections(points_j, covs_j, "detections of j")
    ki, kj = len(pi_), len(pj)
    if ki == 0 or kj == 0:
        return []
    e = np.array([params.offset, 0.0])
    ia, jb = np.meshgrid(np.arange(ki), np.arange(kj), indexing="ij")
    ia, jb = ia.ravel(), jb.ravel()
    a, b = pi_[ia], pj[jb]
    # 1-dof consistency: |a - e| (in i) and |e - b| (in j) are the same distance
    u, w = a - e, e - b
    nu, nw = np.linalg.norm(u, axis=-1), np.linalg.norm(w, axis=-1)
    gu = u / np.maximum(nu, 1e-12)[:, None]
    gw = w / np.maximum(nw, 1e-12)[:, None]
    var = (np.einsum("ki,kij,kj->k", gu, ci[ia], gu)
           + np.einsum("ki,kij,kj->k", gw, cj[jb], gw))
    consistent = (nu - nw) ** 2 / var <= params.pair_gate
    if not consistent.any():
        return []
    ia, jb, a, b = ia[consistent], jb[consistent], a[consistent], b[consistent]
    pair_chi = ((nu - nw) ** 2 / var)[consistent]
    q = two_point_pose(a, b, params.offset)
    p = two_point_cov(a, b, ci[ia], cj[jb], params.offset)
    p = p + np.diag(np.square(np.asarray(params.cov_floor, dtype=float)))
    # score: j's remaining detections mapped into i's frame against i's remaining ones
    r = rot(q[:, 2])  # (H, 2, 2)
    mapped = q[:, None, :2] + np.einsum("hij,kj->hki", r, pj)  # (H, Kj, 2)
    dr = r @ _J  # dR/dtheta = R J
    jac = np.zeros((len(q), kj, 2, 3))
    jac[..., :2, :2] = np.eye(2)
    jac[..., 2] = np.einsum("hij,kj->hki", dr, pj)
    cov_m = (np.einsum("hij,kjl,hml->hkim", r, cj, r)
             + jac @ p[:, None] @ np.swapaxes(jac, -1, -2))  # (H, Kj, 2, 2)
    diff = pi_[None, :, None, :] - mapped[:, None, :, :]  # (H, Ki, Kj, 2)
    s = ci[None, :, None] + cov_m[:, None]
    d2 = np.einsum("hmni,hmni->hmn", diff, np.linalg.solve(s, diff[..., None])[..., 0])
    h_idx = np.arange(len(q))
    d2[h_idx, ia, :] = np.inf
    d2[h_idx, :, jb] = np.inf
    score = np.array([_greedy_matches(d2[h], params.gate) for h in h_idx], dtype=int)
    best = int(score.max())
    keep = (score >= params.min_score) & (score >= best - params.score_slack)
    order = np.lexsort((pair_chi, -score))
    hyps = [Hypothesis(q[h], p[h], int(score[h]), (int(ia[h]), int(jb[h])))
            for h in order if keep[h]]
    return merge_duplicates(hyps, params.merge_distance, params.merge_angle)


def register_detections(det_i: Detections, det_j: Detections,
                        params: RegistrationParams | None = None) -> list[Hypothesis]:
    """:func:`register` on two :class:`~encircle_core.sensing.Detections` (i's, then j's)."""
    return register(det_i.points, det_i.covs, det_j.points, det_j.covs, params)


def register_compiled(points_i: ArrayLike, covs_i: ArrayLike, points_j: ArrayLike,
                      covs_j: ArrayLike, params: RegistrationParams | None = None
                      ) -> list[Hypothesis]:
    """:func:`register` by the compiled kernel (same hypotheses, to round-off)."""
    params = RegistrationParams() if params is None else params
    pi_, ci = _as_detections(points_i, covs_i, "detections of i")
    pj, cj = _as_detections(points_j, covs_j, "detections of j")
    if len(pi_) == 0 or len(pj) == 0:
        return []
    q, p, score, ia, jb, merged = register_kernel(
        pi_, ci, pj, cj, float(params.offset), float(params.pair_gate), float(params.gate),
        int(params.min_score), int(params.score_slack), float(params.merge_distance),
        float(params.merge_angle), np.asarray(params.cov_floor, dtype=float), 1e-6)
    return [Hypothesis(q[h], p[h], int(score[h]), (int(ia[h]), int(jb[h])), int(merged[h]))
            for h in range(len(q))]
