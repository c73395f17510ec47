"""Identification of a non-cooperating target (Sec. 3, 5 of the paper): the robot-like
feature in the scans that no teammate's registration explains.

A silent target neither scans nor talks, so what a robot sees of it is one more anonymous
marker detection. Each robot keeps the detections its confirmed mutual-localization
filters do not explain (its own and its teammates' views) as candidate tracks in its
odometric frame, with outlier gating, and locks on the persistent, still one it sees
itself. The paper leaves this open; the choices, and the measurements behind each
parameter of :class:`TargetParams`, are in ``docs/architecture.md``, "A silent target".
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated

import numpy as np
from annotated_types import Gt, Le
from numpy.typing import ArrayLike, NDArray

from encircle_core.localization.registration import marker_predictions
from encircle_core.localization.se2 import compose, inverse, transform
from encircle_core.parameters import Count, NonNegative, Positive, check_fields

__all__ = ["TargetParams", "Track", "TargetTracker", "unexplained"]


@dataclass(frozen=True)
class TargetParams:
    """Parameters of the identification (m, scans); the choices behind each are in
    ``docs/architecture.md``, "A silent target"."""

    explain_radius: Positive = 0.08
    gate: Positive = 0.15
    q: Positive = 0.0005
    q_rel_xy: Positive = 0.05
    q_rel_theta: Positive = 0.05
    q_theta_per_m: Positive = 0.05
    r: Positive = 0.01
    r_teammate: Positive = 0.03
    min_hits: Count = 20
    min_support: Count = 1
    support_scans: Count = 20
    forget_scans: Count = 100
    keep_locked_scans: Count = 600
    still_slack: Positive = 0.03
    max_drift: Positive = 0.0002
    confirm_travel: NonNegative = 0.1
    chi2_gate: Positive = 11.8
    outlier_views: Count = 8
    views_gain: Annotated[float, Gt(0), Le(1)] = 0.2

    def __post_init__(self) -> None:
        check_fields(self, "TargetParams")


@dataclass(eq=False)
class Track:
    """A candidate: position ``x`` in F_i with covariance ``P``, and its history."""

    x: NDArray[np.float64]
    P: NDArray[np.float64]
    hits: int = 0
    last_seen: int = 0
    seen_by: dict[int, int] = field(default_factory=dict)
    own_hits: int = 0
    x0: NDArray[np.float64] | None = None
    born: int = 0
    outliers: int = 0
    x_views: NDArray[np.float64] | None = None

    def still(self, scan: int, params: TargetParams) -> bool:
        """It has stayed within ``still_slack + max_drift * age`` of where it was first
        seen (the target is still or slow; teammates move at several cm/s)."""
        if self.x0 is None:
            return True
        slack = params.still_slack + params.max_drift * (scan - self.born)
        moved = np.hypot(*(self.x - self.x0))
        if self.x_views is not None:
            moved = max(moved, np.hypot(*(self.x_views - self.x0)))
        return bool(moved <= slack)

    def support(self, scan: int, window: int) -> int:
        """Distinct robots that saw it within the last ``window`` scans."""
        return sum(1 for s in self.seen_by.values() if scan - s < window)


def unexplained(points: ArrayLike, markers: ArrayLike, radius: float) -> NDArray[np.bool_]:
    """Which ``points (k, 2)`` lie farther than ``radius`` from every ``markers (M, 2)``."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    m = np.asarray(markers, dtype=float).reshape(-1, 2)
    if not len(m) or not len(p):
        return np.ones(len(p), dtype=bool)
    d2 = np.sum((p[:, None, :] - m[None, :, :]) ** 2, axis=-1)
    return np.all(d2 > radius**2, axis=1)


class TargetTracker:
    """Robot i's candidate tracks and its locked target (``docs/architecture.md``,
    "A silent target").

    Parameters
    ----------
    params
        Identification parameters.
    offset
        Marker centre's x in its carrier's frame [m].
    """

    def __init__(self, params: TargetParams, offset: float) -> None:
        self.params = params
        self.offset = offset
        self.tracks: list[Track] = []
        self.locked: Track | None = None
        self._last_q: NDArray[np.float64] | None = None

    def _drift(self, q_odo: NDArray[np.float64]) -> None:
        """Grow every track's covariance by the drift of F_i since the last scan: ``q``
        plus the odometry noise of i's increment (the multi-EKF's model: std
        ``q_rel_xy * s`` in position, ``q_rel_theta * |dtheta| + q_theta_per_m * s`` in
        heading, s the distance travelled) carried to the track's distance."""
        prm = self.params
        s = dth = 0.0
        if self._last_q is not None:
            u = compose(inverse(self._last_q), q_odo)
            s, dth = float(np.hypot(u[0], u[1])), abs(float(u[2]))
        self._last_q = q_odo.copy()
        s_xy = prm.q_rel_xy * s
        s_th = prm.q_rel_theta * dth + prm.q_theta_per_m * s
        for t in self.tracks:
            d = float(np.hypot(*(t.x - q_odo[:2])))
            t.P = t.P + (prm.q**2 + s_xy**2 + (d * s_th) ** 2) * np.eye(2)

    def update(self, scan: int, me: int, q_odo: ArrayLike, own: ArrayLike,
               teammates: dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]]) -> None:
        """One scan of robot ``me``.

        Parameters
        ----------
        scan
            The scan index.
        me
            Robot i's id (for the supporters).
        q_odo
            ``(3,)`` i's odometric pose Q_i at the scan (its pose in F_i).
        own
            ``(k, 2)`` i's detections (its frame).
        teammates
            ``{j: (X_ij (3,), det_j (k_j, 2))}``: the dominant pose of j in i's frame and
            j's detections, for the teammates whose filters stand at this scan.
        """
        prm = self.params
        poses = np.array([x for x, _ in teammates.values()]).reshape(-1, 3)
        markers = marker_predictions(poses, self.offset)[0].reshape(-1, 2)
        own = np.asarray(own, dtype=float).reshape(-1, 2)
        on_lock = np.zeros((0, 2))
        if self.locked is not None:
            on_lock = transform(inverse(np.asarray(q_odo, dtype=float)), self.locked.x)[None]
        keep = unexplained(own, markers, prm.explain_radius) | \
            ~unexplained(own, on_lock, prm.gate)
        views = [(me, p, prm.r) for p in own[keep]]
        mine = np.array([[self.offset, 0.0]])
        for j, (x_ij, det) in teammates.items():
            pts = transform(x_ij, np.asarray(det, dtype=float).reshape(-1, 2))
            keep = unexplained(pts, np.vstack([markers, mine]), prm.explain_radius) | \
                ~unexplained(pts, on_lock, prm.gate)
            views += [(j, p, prm.r_teammate) for p in pts[keep]]
        self._drift(np.asarray(q_odo, dtype=float))
        for who, p, r in views:
            self._associate(scan, who, transform(q_odo, p), r, who == me)
        teammates_now = transform(q_odo, markers)
        self.tracks = [t for t in self.tracks if (
            scan - t.last_seen < prm.keep_locked_scans if t is self.locked else
            scan - t.last_seen < prm.forget_scans
            and unexplained(t.x, teammates_now, prm.explain_radius)[0])]
        if self.locked is not None and (not any(t is self.locked for t in self.tracks)
                                        or not self.locked.still(scan, prm)):
            self.locked = None
        if self.locked is None:
            ok = [t for t in self.tracks if t.hits >= prm.min_hits and t.still(scan, prm)
                  and t.support(scan, prm.support_scans) >= prm.min_support]
            here = np.asarray(q_odo, dtype=float)[:2]
            if ok:
                self.locked = max(ok, key=lambda t: (
                    t.own_hits >= prm.min_hits, t.support(scan, prm.support_scans),
                    t.own_hits, t.hits, -float(np.hypot(*(t.x - here)))))

    def _associate(self, scan: int, who: int, z: NDArray[np.float64], r: float,
                   own: bool) -> None:
        best, d_best = None, self.params.gate
        for t in self.tracks:
            d = float(np.hypot(*(z - t.x)))
            if d < d_best:
                best, d_best = t, d
        if best is not None:
            nu = z - best.x
            if float(nu @ np.linalg.solve(best.P + r**2 * np.eye(2), nu)) > \
                    self.params.chi2_gate:
                best.outliers += 1
                if best.outliers < self.params.outlier_views:
                    return
                best.P = best.P + np.outer(nu, nu)
            best.outliers = 0
        if best is None:
            self.tracks.append(Track(z.copy(), r**2 * np.eye(2), 1, scan, {who: scan},
                                     int(own), z.copy(), scan))
            return
        if own:
            best.x_views = z.copy() if best.x_views is None else \
                best.x_views + self.params.views_gain * (z - best.x_views)
        if own and best.seen_by.get(who) != scan:
            best.own_hits += 1
        S = best.P + r**2 * np.eye(2)
        K = best.P @ np.linalg.inv(S)
        best.x = best.x + K @ (z - best.x)
        best.P = (np.eye(2) - K) @ best.P
        if best.seen_by.get(who) != scan and best.last_seen != scan:
            best.hits += 1
        best.last_seen = scan
        best.seen_by[who] = scan

    def target(self) -> NDArray[np.float64] | None:
        """The locked target's position in F_i, or None."""
        return None if self.locked is None else self.locked.x.copy()
