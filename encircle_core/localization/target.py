"""Identification of a non-cooperating target (Sec. 3, 5 of the paper): the robot-like
feature in the scans that no teammate's registration explains.

A silent target neither scans nor talks, so no registration can be run with it. What a
robot sees of it is one more anonymous marker detection. The paper leaves open how that
detection is singled out and where the robots take their common phase reference from;
this module documents the choices.

How the target is identified (per robot i, at each of its scans)
    1. *Explained* detections: a detection within ``explain_radius`` of where i's
       dominant mutual-localization hypotheses put a teammate's marker
       (:func:`~encircle_core.localization.registration.marker_predictions`) is that
       teammate. The rest are *unexplained*. Only *confirmed* filters explain: those
       predicted over at least ``confirm_travel`` [m] of the two robots' motion since
       registration. Two robots standing still that both see only the silent target
       register each other with the target as each other's marker (the distances
       agree); motion tells that hypothesis from the truth, so until then a filter
       explains nothing.
    2. Teammates' views: every teammate j whose filter stands at the same scan lends its
       detections, mapped into i's frame by the dominant pose of j; those that fall on a
       robot's predicted marker (i's own included) are explained, the rest are more
       unexplained views.
    3. Tracks: unexplained views are mapped into i's *odometric frame* F_i (the frame of
       i's pose when it joined, carried along by its odometry) and associated (nearest
       within ``gate``) with candidate tracks, each a static-position Kalman filter; i's
       own views count with std ``r``, a teammate's with ``r_teammate``. Between scans a
       track's covariance grows by the drift of F_i: ``q`` plus i's odometry noise over
       its increment (the multi-EKF's model, ``q_rel_xy``, ``q_rel_theta``,
       ``q_theta_per_m``) carried to the track's distance (measured, seed 0: the true
       target moves in F_i by a median 0.7 mm per 100 scans, at most 3 cm while a
       joining robot turns far from it). A view farther than the chi-square gate
       ``chi2_gate`` from its track is an outlier and is dropped, unless
       ``outlier_views`` come in a row (then the track takes it, its covariance widened
       by the innovation: a moving candidate is followed and found moving). Why: the
       detector sees the target's marker almost edge-on (bearings within about 0.1 rad
       of edge-on) 4-7 cm off with a claimed 7 mm std (seed 0: 43 of 8911 views of the
       target); with a flat 1 cm-per-scan random walk instead, a track unseen for a few
       seconds jumped onto such a view and rho was 5 cm off for 4 s (radius errors of
       8.5-10% in the windows). A view no track takes starts a new track. A track not
       seen for ``forget_scans`` scans is dropped, and so is a track other than the
       locked one on which a teammate's marker is now predicted (a teammate not yet
       localized; the locked track is spared, as a wrong hypothesis may predict a
       teammate there: views within ``gate`` of the locked track are never explained
       away, and it is kept for ``keep_locked_scans`` scans without views, e.g. hidden
       behind teammates).
    4. Choice: a track is *eligible* when it has stayed put (within ``still_slack +
       max_drift * age`` [m] of where it was first seen, both the track and a running mean
       of i's own views with gain ``views_gain``, as the track lags a mover: a still or slow
       target, not a teammate circling at several cm/s; measured, seed 0: judged on the
       track alone, the joining robot 4 locked for one scan on a teammate, rho 0.49 m off,
       which alone made rho's RMS error 3.5 mm instead of 0.8 mm; a locked track that moves
       is unlocked, so a robot that joins and locks on a teammate not yet localized lets it
       go as soon as it has moved) and was seen in ``min_hits`` scans by at least
       ``min_support`` distinct robots (i and its teammates) within the last
       ``support_scans`` scans. Robot i locks on the eligible track that it sees itself
       persistently (``min_hits`` of its own scans) before one known from teammates only (a
       teammate's view is mapped by a hypothesis that may be wrong, which can make a
       persistent phantom), then on the most supporters (seen consistently by several
       robots), then the most own and total hits (laser artefacts come and go), then the
       nearest (the robots are deployed about their target); it keeps the lock while the
       track lives (so a robot-like object appearing later does not steal it), and chooses
       again only when the locked track is dropped. ``min_support`` is 1 by default: at the
       start the robots see the target but not each other (markers are on their backs), so
       no teammate's view can confirm it yet, and insisting on two would leave them standing
       still; the teammates' support then ranks candidates once mutual localization is up.

Two candidates
    Any silent marker carrier is a candidate: a robot that fell silent (a kidnapped robot
    put down within sight, its radio off) looks exactly like the target. Before the lock
    the choice goes to the candidate the robot sees itself, then the best-supported; once
    locked, a robot keeps its target (a silent robot appearing later does not steal it)
    until the target has been unseen for ``keep_locked_scans`` scans
    (tests/test_noncooperating.py). Robots that lock on different candidates find no
    hypothesis consistent with both targets and stay off each other's rings.

The common phase reference (:mod:`encircle_core.localization.phase_frames`)
    Robot i expresses its polar state about the target, and its exosystem's phase, in the
    axes of F_i, centred at the target's position in F_i. A neighbour j broadcasts its
    phase in F_j's axes together with its odometric heading, its target's position in F_j
    and its locked frame rotations; i rotates j's phase into F_i by ``R_ij``, the
    orientation of F_j in F_i. Only phase differences enter Eqs. (3)-(6), so each robot's
    frame may differ (and drift with its odometry) as long as the rotations are
    consistent. The paper's robots share the target's frame (Sec. 3: "each robot can
    directly derive an estimate of its configuration with respect to a common
    target-centred frame"); with a silent target there is no such frame to measure, and
    this is how the rotations are obtained:

    1. *Estimate.* At each new scan of i's filter on j (confirmed by ``confirm_travel`` of
       motion), ``theta(Q_i) + theta(X_ij) - theta(Q_j)``, ``Q`` the odometric poses at that
       scan and ``X_ij`` the heaviest hypothesis among those that map j's target onto i's
       own within ``tol`` = 6 cm (the target is a landmark both see), if its weight is at
       least ``dominance`` = 0.8. The true hypothesis misses by 0-2 cm (seed 0); a tolerance
       of 25 cm let a wrong hypothesis 17 cm off lock (seed 6 at 6 s, with the tracks'
       earlier flat random walk).
    2. *Lock.* ``lock_scans`` = 20 agreeing estimates in a row (2 s) lock ``R_ij``; a locked
       value follows estimates within ``agree`` = 0.3 rad (odometry drift) and ignores all
       others, for good (until i or j leaves or joins again). Why: in a regular formation
       the anonymous detections are symmetric under a rotation by 2 pi k / n about the
       target, so a hypothesis ``X_ij`` rotated so explains both scans, and the odometry too
       (the rotation is fixed in F_i, where the target is still); the landmark check cannot
       rule it out. Only the transient, before the formation is regular, tells them apart.
       Measured (seed 0): the multi-EKF's dominant hypothesis flips between the truth and
       the rotation by 2 pi/3 at 0.99 / 0.01 weights either way (why, our reading, not
       measured: hypotheses respawned with weight 0.01 every 10 scans merge into the
       symmetric one, weights summed, and equal likelihoods leave the ratio to chance); the
       former rule (a disagreeing estimate replaces the lock after 600 in a row) turned pair
       1->3 by -2.1 rad at 113 s and broke the ring.
    3. *Cycles.* Robot i's row is :func:`~.phase_frames.consensus` over its locks and
       those of the teammates it hears: for each j the value most paths agree on, the
       direct edge (i's lock and j's inverted, half a vote each when they disagree) and
       every ``R_ik + R_kj``; ties go to i's own lock, and i's lock is corrected when
       strictly more votes disagree. Why: a filter may never hold the true hypothesis
       (seed 0, old rules: robot 3 did not see the joining robot 4, its filter held only
       symmetric hypotheses, and both 3->4 and 4->3 locked wrong by 2 pi/3 at 228 s,
       while the paths through robots 1 and 2 were right). Three robots with one pair
       locked wrong both ways cannot be corrected (one vote against one).
       The locks are exchanged with the broadcast state; the value taken is the
       teammate's current lock (they change only by drift, so a delay does not matter).

    Before any path reaches j, i leaves j off its ring. Measured with these rules
    (laser, compiled filters): ``noncooperating`` 700 s seeds 0-7 and 200 s seeds 3-15
    pass every window of issue 9 (seeds 0-2 at 700 s and 3-7 at 200 s, worst: radius
    1.07%, gaps 0.80%, speed 2.6%; rho RMS <= 0.9 mm after the first fix, max 1.1 cm);
    every pair's rotation of seed 0 stays within 0.037 rad of the truth for all 700 s.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.errors import ConfigError, require_positive
from encircle_core.localization.registration import marker_predictions
from encircle_core.localization.se2 import compose, inverse, transform

__all__ = ["TargetParams", "Track", "TargetTracker", "unexplained"]


@dataclass(frozen=True)
class TargetParams:
    """Parameters of the identification (m, scans); see the module notes."""

    explain_radius: float = 0.08
    gate: float = 0.15
    q: float = 0.0005
    q_rel_xy: float = 0.05
    q_rel_theta: float = 0.05
    q_theta_per_m: float = 0.05
    r: float = 0.01
    r_teammate: float = 0.03
    min_hits: int = 20
    min_support: int = 1
    support_scans: int = 20
    forget_scans: int = 100
    keep_locked_scans: int = 600
    still_slack: float = 0.03
    max_drift: float = 0.0002
    confirm_travel: float = 0.1
    chi2_gate: float = 11.8
    outlier_views: int = 8
    views_gain: float = 0.2

    def __post_init__(self) -> None:
        if not (0 < self.views_gain <= 1):
            raise ConfigError(f"target identification views_gain must be in (0, 1], got "
                              f"{self.views_gain}")
        if not (np.isfinite(self.confirm_travel) and self.confirm_travel >= 0):
            raise ConfigError(f"target identification confirm_travel must be >= 0, got "
                              f"{self.confirm_travel}")
        require_positive("target identification", self, (
            "explain_radius", "gate", "q", "r", "r_teammate", "still_slack", "max_drift",
            "chi2_gate", "q_rel_xy", "q_rel_theta", "q_theta_per_m"))
        for key in ("min_hits", "min_support", "support_scans", "forget_scans",
                    "keep_locked_scans", "outlier_views"):
            v = getattr(self, key)
            if not (isinstance(v, int | np.integer) and v >= 1):
                raise ConfigError(f"target identification {key} must be an integer >= 1, "
                                  f"got {v}")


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
    """Robot i's candidate tracks and its locked target (module notes).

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
