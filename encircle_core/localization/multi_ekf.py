"""Multi-hypothesis EKF on the relative pose of robot j in robot i's frame.

This is a *reconstruction* of the multi-EKF of Franchi, Oriolo and Stegagno (2009), which
the IFAC 2010 paper only cites; its details are not available here. The choices made:

State
    One EKF per hypothesis on ``q = (x, y, theta)``, the pose of j in i's frame, with a
    log-weight. All hypotheses are stored as arrays and processed together
    (``(H, 3)`` states, ``(H, 3, 3)`` covariances, ``(H,)`` log-weights).

Prediction (:meth:`MultiEKF.predict`)
    Both robots report odometry increments ``u = (dx, dy, dtheta)`` in their own frame
    (the pose at the end of the step in the frame at its start). Then
    ``q' = (-) u_i (+) q (+) u_j``, linearized exactly (:mod:`.se2` Jacobians), with the
    increments' covariances as process noise. By default a covariance grows with the
    increment (``odo_*`` parameters): standard deviations ``floor + rel * |step|``.

Update (:meth:`MultiEKF.update`)
    i's detections are compared with ``h1(q) = t + R(theta) e`` (where j's marker should
    be) and j's with ``h2(q) = R(theta)'(e - t)`` (where i's marker should be),
    ``e = (offset, 0)``. Each hypothesis takes the nearest detection in Mahalanobis
    distance (innovation covariance ``H P H' + C_det``) within the chi-square gate, and is
    updated sequentially (h1, then h2 re-linearized), Joseph form.

Weights
    Likelihood ratio of each robot's scan against "all detections are clutter", the
    detections being j's marker (for the associated one) or something else. Something
    else has the density ``lambda_h(d) = clutter_density + p_detect sum_m N(d - o_m; C_d
    + other_sigma^2 I)``, where ``o_m`` are the estimated markers of the other carriers
    (``others``, in i's frame; in j's frame through the hypothesis). So every
    unassociated detection multiplies the weight by ``lambda_h(d) / clutter_density``
    and the associated one by ``p_detect N(nu; 0, S) / clutter_density``. A detection
    that another carrier explains is thus weak evidence: without this, a wrong
    hypothesis that associates other robots' markers in both scans outscores the true
    one whose marker is out of one robot's view (measured on paper-fig4). A predicted
    marker inside the observer's perception set and seen within ``max_incidence`` of its
    face normal, with no associated detection, by ``1 - p_detect``; any other by 1.
    With ``occlusion`` on, a marker that another body hides (:mod:`.visibility`: the
    observer's detections and the dominant estimates of the other carriers, ``others``
    in :meth:`MultiEKF.update`) is not visible either.
    Weights are normalized after each update, hypotheses below ``prune_weight`` are
    dropped (never the best), near duplicates (``merge_distance``, ``merge_angle``) are
    merged into the heavier one, weights summed (no moment matching: the heavier state and
    covariance are kept).
    :meth:`MultiEKF.spawn` adds fresh hypotheses (e.g. from a new registration).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import logsumexp

from encircle_core.control.geometry import wrap_angle
from encircle_core.errors import ConfigError
from encircle_core.localization.registration import Hypothesis, marker_predictions
from encircle_core.localization.se2 import (
    compose,
    compose_jacobians,
    inverse,
    inverse_jacobian,
    rot,
)
from encircle_core.localization.visibility import occluded
from encircle_core.parameters import (
    NonNegative,
    OpenProbability,
    Positive,
    Probability,
    RightAngle,
    check_fields,
)
from encircle_core.sensing.detector import Detections
from encircle_core.sensing.perception import PerceptionSet

__all__ = ["MultiEKFParams", "MultiEKF", "odometry_cov"]

_J = np.array([[0.0, -1.0], [1.0, 0.0]])


@dataclass(frozen=True)
class MultiEKFParams:
    """Parameters of the multi-hypothesis EKF.

    Parameters
    ----------
    offset
        Marker centre's x in its carrier's frame [m] (as in the registration).
    gate
        Chi-square (2 dof) association gate.
    p_detect
        Probability that a marker inside the perception set is detected, in (0, 1).
    clutter_density
        Density of false or foreign detections [1/m^2] (likelihood-ratio reference).
    prune_weight
        Hypotheses with a normalized weight below this are dropped.
    merge_distance, merge_angle
        Hypotheses closer than both [m, rad] are merged.
    odo_floor_xy, odo_rel_xy
        Position noise of an odometry increment: std ``floor + rel * distance`` [m].
    odo_floor_theta, odo_rel_theta, odo_theta_per_m
        Heading noise: std ``floor + rel * |dtheta| + per_m * distance`` [rad].
    perception
        Perception set of both robots, for the missed-detection factor.
    max_incidence
        A predicted marker seen more than this [rad] off its face normal counts as not
        visible (the detector rejects it; :class:`~encircle_core.sensing.DetectorParams`).
    marker_yaw
        Angle of the marker's face normal from its carrier's x axis [rad]
        (:class:`~encircle_core.sensing.MarkerParams`).
    occlusion
        Whether hidden markers count as not visible (:mod:`.visibility`).
    marker_half_width, occluder_radius, occlusion_depth, occlusion_pad
        The occlusion model's marker half-width [m] (half of ``MarkerParams.width``),
        occluder disc radius [m] (half the robot's ``body_diameter``), depth tolerance [m]
        and angular pad [rad] (two beam spacings of the default laser).
    other_sigma
        Position uncertainty [m] of the other carriers' estimated markers in the
        likelihood's alternative (module notes); 0: the alternative is clutter only.
    """

    offset: float = 0.0
    gate: Positive = 13.82
    p_detect: OpenProbability = 0.9
    clutter_density: Positive = 1.0
    prune_weight: Probability = 1e-3
    merge_distance: Positive = 0.05
    merge_angle: Positive = 0.05
    odo_floor_xy: NonNegative = 1e-4
    odo_rel_xy: NonNegative = 0.05
    odo_floor_theta: NonNegative = 1e-4
    odo_rel_theta: NonNegative = 0.05
    odo_theta_per_m: NonNegative = 0.05
    perception: PerceptionSet = field(default_factory=PerceptionSet)
    max_incidence: RightAngle = float(np.deg2rad(80.0))
    marker_yaw: float = 0.0
    occlusion: bool = True
    other_sigma: NonNegative = 0.02
    marker_half_width: Positive = 0.06
    occluder_radius: Positive = 0.065
    occlusion_depth: NonNegative = 0.15
    occlusion_pad: NonNegative = float(np.deg2rad(240.0) / 682 * 2)

    def __post_init__(self) -> None:
        check_fields(self, "MultiEKFParams")


def odometry_cov(u: ArrayLike, params: MultiEKFParams) -> NDArray[np.float64]:
    """Default covariance ``(3, 3)`` of an odometry increment ``u = (dx, dy, dtheta)``."""
    u = np.asarray(u, dtype=float)
    dist = float(np.hypot(u[0], u[1]))
    sxy = params.odo_floor_xy + params.odo_rel_xy * dist
    sth = (params.odo_floor_theta + params.odo_rel_theta * abs(float(u[2]))
           + params.odo_theta_per_m * dist)
    return np.diag([sxy**2, sxy**2, sth**2])


def _increment(u: ArrayLike, name: str) -> NDArray[np.float64]:
    v = np.asarray(u, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ConfigError(f"{name} must be 3 finite numbers (dx, dy, dtheta), got {u!r}")
    return v


class MultiEKF:
    """A bank of EKFs, one per relative-pose hypothesis of j in i's frame.

    Parameters
    ----------
    poses
        ``(H, 3)`` initial states.
    covs
        ``(H, 3, 3)`` initial covariances.
    weights
        ``(H,)`` initial weights (normalized here); uniform by default.
    params
        Filter parameters.
    """

    def __init__(self, poses: ArrayLike, covs: ArrayLike, weights: ArrayLike | None = None,
                 params: MultiEKFParams | None = None) -> None:
        self.params = MultiEKFParams() if params is None else params
        x = np.asarray(poses, dtype=float).reshape(-1, 3)
        p = np.asarray(covs, dtype=float).reshape(-1, 3, 3)
        if len(x) == 0 or len(p) != len(x):
            raise ConfigError(f"multi-EKF needs >= 1 hypothesis with one covariance each, "
                              f"got {len(x)} poses and {len(p)} covariances")
        w = np.ones(len(x)) if weights is None else np.asarray(weights, dtype=float)
        if w.shape != (len(x),) or not np.all(np.isfinite(w) & (w > 0)):
            raise ConfigError("multi-EKF weights must be positive and finite, one per pose")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(p))):
            raise ConfigError("multi-EKF poses and covariances must be finite")
        self.x = x.copy()
        self.x[:, 2] = wrap_angle(self.x[:, 2])
        self.P = 0.5 * (p + np.swapaxes(p, -1, -2))
        self.logw = np.log(w) - logsumexp(np.log(w))

    @classmethod
    def from_hypotheses(cls, hyps: Sequence[Hypothesis], params: MultiEKFParams | None = None
                        ) -> MultiEKF:
        """A filter bank with one EKF per registration hypothesis, equal weights."""
        if len(hyps) == 0:
            raise ConfigError("multi-EKF needs at least one hypothesis")
        return cls(np.stack([h.pose for h in hyps]), np.stack([h.cov for h in hyps]),
                   None, params)

    # ------------------------------------------------------------------ views
    @property
    def weights(self) -> NDArray[np.float64]:
        """``(H,)`` normalized weights."""
        return np.exp(self.logw)

    def __len__(self) -> int:
        return len(self.x)

    def dominant(self) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
        """State, covariance and weight of the heaviest hypothesis."""
        k = int(np.argmax(self.logw))
        return self.x[k].copy(), self.P[k].copy(), float(np.exp(self.logw[k]))

    # ------------------------------------------------------------- prediction
    def predict(self, u_i: ArrayLike, u_j: ArrayLike, cov_i: ArrayLike | None = None,
                cov_j: ArrayLike | None = None) -> None:
        """Propagate every hypothesis with both robots' odometry increments.

        Parameters
        ----------
        u_i, u_j
            ``(3,)`` increments ``(dx, dy, dtheta)`` of i and j, each in its own frame.
        cov_i, cov_j
            ``(3, 3)`` their covariances; default :func:`odometry_cov`.
        """
        ui, uj = _increment(u_i, "odometry of i"), _increment(u_j, "odometry of j")
        qi = odometry_cov(ui, self.params) if cov_i is None else np.asarray(cov_i, float)
        qj = odometry_cov(uj, self.params) if cov_j is None else np.asarray(cov_j, float)
        a = inverse(ui)
        b = compose(self.x, uj)  # (H, 3)
        j_q, j_uj = compose_jacobians(self.x, uj)
        ja, jb = compose_jacobians(a, b)
        f = jb @ j_q
        g_j = jb @ j_uj
        g_i = ja @ inverse_jacobian(ui)
        self.x = compose(a, b)
        self.P = (f @ self.P @ np.swapaxes(f, -1, -2) + g_i @ qi @ np.swapaxes(g_i, -1, -2)
                  + g_j @ qj @ np.swapaxes(g_j, -1, -2))

    # ----------------------------------------------------------------- update
    def _measure(self, which: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Predicted marker ``(H, 2)`` and its Jacobian ``(H, 2, 3)`` (0: i sees j, 1: j sees i)."""
        e = np.array([self.params.offset, 0.0])
        z_ij, z_ji = marker_predictions(self.x, self.params.offset)
        r = rot(self.x[:, 2])
        h = np.zeros((len(self.x), 2, 3))
        if which == 0:
            h[:, :, :2] = np.eye(2)
            h[:, :, 2] = (r @ _J) @ e
            return z_ij, h
        rt = np.swapaxes(r, -1, -2)
        h[:, :, :2] = -rt
        h[:, :, 2] = -np.einsum("hij,jk,hk->hi", rt, _J, e - self.x[:, :2])
        return z_ji, h

    def _occluders(self, which: int, points: NDArray[np.float64],
                   others: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(H, M, 2)`` occluders in the observer's frame: its detections ``points``, then
        ``others`` (in i's frame), mapped into j's frame by each hypothesis for ``which`` 1."""
        n = len(self.x)
        if which == 1:
            r = rot(self.x[:, 2])
            others = np.einsum("hji,hmj->hmi", r, others[None] - self.x[:, None, :2])
        else:
            others = np.broadcast_to(others, (n, *others.shape))
        return np.concatenate([np.broadcast_to(points, (n, *points.shape)), others], axis=1)

    def _visible(self, which: int, z: NDArray[np.float64], occ: NDArray[np.float64] | None
                 = None) -> NDArray[np.bool_]:
        """Whether each hypothesis' predicted marker ``z (H, 2)`` should be detected, given
        the occluders ``occ (H, M, 2)`` (ignored unless ``occlusion``)."""
        prm = self.params
        normal = (self.x[:, 2] if which == 0 else -self.x[:, 2]) + prm.marker_yaw
        dist = np.maximum(np.linalg.norm(z, axis=1), 1e-12)
        cos_inc = np.abs(z[:, 0] * np.cos(normal) + z[:, 1] * np.sin(normal)) / dist
        vis = prm.perception.contains(z) & (cos_inc >= np.cos(prm.max_incidence))
        if prm.occlusion and occ is not None:
            vis &= ~occluded(z, occ, prm.marker_half_width, prm.occluder_radius,
                             prm.occlusion_depth, prm.occlusion_pad)
        return vis

    def _update_one(self, which: int, points: NDArray[np.float64], covs: NDArray[np.float64],
                    others: NDArray[np.float64]) -> NDArray[np.float64]:
        """Gated nearest-neighbour update with one robot's detections; log-likelihoods."""
        prm = self.params
        z, h = self._measure(which)
        occ = self._occluders(which, points, others)
        visible = self._visible(which, z, occ)
        loglik = np.where(visible, np.log1p(-prm.p_detect), 0.0)
        if len(points) == 0:
            return loglik
        # log(lambda_h(d) / clutter) of every detection (module notes)
        alt = np.zeros((len(self.x), len(points)))
        if prm.other_sigma > 0 and len(others):
            c = covs + prm.other_sigma**2 * np.eye(2)  # (K, 2, 2)
            e = points[None, :, None] - occ[:, None, len(points):]  # (H, K, M, 2)
            q = np.einsum("hkmi,hkmi->hkm", e,
                          np.linalg.solve(c[None, :, None], e[..., None])[..., 0])
            dens = np.exp(-0.5 * q) / (2 * np.pi * np.sqrt(np.linalg.det(c)))[None, :, None]
            alt = np.log1p(prm.p_detect * dens.sum(axis=2) / prm.clutter_density)
        loglik = loglik + alt.sum(axis=1)
        hp = h @ self.P @ np.swapaxes(h, -1, -2)  # (H, 2, 2)
        s = hp[:, None] + covs[None]  # (H, K, 2, 2)
        nu = points[None] - z[:, None]  # (H, K, 2)
        d2 = np.einsum("hki,hki->hk", nu, np.linalg.solve(s, nu[..., None])[..., 0])
        k = np.argmin(d2, axis=1)
        hs = np.arange(len(self.x))
        ok = d2[hs, k] <= prm.gate
        if not ok.any():
            return loglik
        hh, kk = hs[ok], k[ok]
        s_ok, nu_ok = s[hh, kk], nu[hh, kk]
        sign, logdet = np.linalg.slogdet(s_ok)
        loglik[hh] = (np.log(prm.p_detect) - np.log(prm.clutter_density)
                      - np.log(2 * np.pi) - 0.5 * logdet - 0.5 * d2[hh, kk]
                      + alt[hh].sum(axis=1) - alt[hh, kk])
        p, hm = self.P[hh], h[hh]
        gain = p @ np.swapaxes(hm, -1, -2) @ np.linalg.inv(s_ok)  # (n, 3, 2)
        self.x[hh] = self.x[hh] + np.einsum("nij,nj->ni", gain, nu_ok)
        self.x[hh, 2] = wrap_angle(self.x[hh, 2])
        ikh = np.eye(3) - gain @ hm
        self.P[hh] = (ikh @ p @ np.swapaxes(ikh, -1, -2)
                      + gain @ covs[kk] @ np.swapaxes(gain, -1, -2))
        return loglik

    def update(self, points_i: ArrayLike, covs_i: ArrayLike, points_j: ArrayLike,
               covs_j: ArrayLike, others: ArrayLike | None = None) -> NDArray[np.float64]:
        """Update with both robots' anonymous detections, then reweight, prune and merge.

        Parameters
        ----------
        points_i, covs_i
            ``(Ki, 2)``, ``(Ki, 2, 2)`` i's detections in i's frame.
        points_j, covs_j
            ``(Kj, 2)``, ``(Kj, 2, 2)`` j's detections in j's frame.
        others
            ``(M, 2)`` estimated marker centres of the other carriers (neither i nor j) in
            i's frame, occluders for the visibility prediction; default none.

        Returns
        -------
        ``(H,)`` log-likelihood ratio of each hypothesis for this update (before pruning).
        """
        pi_ = np.asarray(points_i, dtype=float).reshape(-1, 2)
        ci = np.asarray(covs_i, dtype=float).reshape(-1, 2, 2)
        pj = np.asarray(points_j, dtype=float).reshape(-1, 2)
        cj = np.asarray(covs_j, dtype=float).reshape(-1, 2, 2)
        if len(pi_) != len(ci) or len(pj) != len(cj):
            raise ConfigError("multi-EKF update: one covariance per detection is required")
        oth = np.zeros((0, 2)) if others is None else np.asarray(others, float).reshape(-1, 2)
        ll = self._update_one(0, pi_, ci, oth) + self._update_one(1, pj, cj, oth)
        self.logw = self.logw + ll
        self.logw -= logsumexp(self.logw)
        self._prune_and_merge()
        return ll

    def update_detections(self, det_i: Detections, det_j: Detections,
                          others: ArrayLike | None = None) -> NDArray[np.float64]:
        """:meth:`update` with two :class:`~encircle_core.sensing.Detections` (i's, j's)."""
        return self.update(det_i.points, det_i.covs, det_j.points, det_j.covs, others)

    def spawn(self, hyps: Sequence[Hypothesis], weight: float = 0.01) -> None:
        """Add hypotheses (e.g. from a new registration), each with normalized ``weight``.

        The existing weights are scaled by ``1 - n * weight``; when the ``n`` new ones would
        take more than half the mass, the result is renormalized (so each gets less than
        ``weight``). New hypotheses that duplicate an existing one are merged into it.
        """
        if not 0 < weight < 1:
            raise ConfigError(f"spawn weight must be in (0, 1), got {weight}")
        if len(hyps) == 0:
            return
        n = len(hyps)
        self.x = np.concatenate([self.x, np.stack([h.pose for h in hyps])])
        self.P = np.concatenate([self.P, np.stack([h.cov for h in hyps])])
        self.logw = np.concatenate([self.logw + np.log1p(-min(n * weight, 0.5)),
                                    np.full(n, np.log(weight))])
        self.logw -= logsumexp(self.logw)
        self._prune_and_merge()

    def _prune_and_merge(self) -> None:
        prm = self.params
        order = np.argsort(-self.logw, kind="stable")
        keep = order[self.logw[order] >= np.log(prm.prune_weight)] if prm.prune_weight > 0 \
            else order
        if len(keep) == 0:
            keep = order[:1]
        reps: list[int] = []
        mass: list[float] = []
        for k in keep:
            for m, r in enumerate(reps):
                if (np.hypot(*(self.x[k, :2] - self.x[r, :2])) < prm.merge_distance
                        and abs(float(wrap_angle(self.x[k, 2] - self.x[r, 2])))
                        < prm.merge_angle):
                    mass[m] = float(np.logaddexp(mass[m], self.logw[k]))
                    break
            else:
                reps.append(int(k))
                mass.append(float(self.logw[k]))
        idx = np.array(reps)
        self.x, self.P = self.x[idx], self.P[idx]
        lw = np.array(mass)
        self.logw = lw - logsumexp(lw)
