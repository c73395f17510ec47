"""The on-board agents of the laser simulation: sensor -> detector -> mutual localizer.

A thin stateful shell over the pure functions of :mod:`encircle_core.sensing` and
:mod:`encircle_core.localization` (DESIGN.md section 4, Fig. 1). The world is passed in;
nothing here reads the truth except to build the scene and the odometry it corrupts.

Choices made (documented here because the paper leaves them open)
-------------------------------------------------------------------
Carriers
    Every active robot and the target carry the same cardboard marker and the same laser
    (:class:`~encircle_core.sensing.LaserParams`; 10 Hz, scans every
    ``round(period / dt)`` control steps). The *cooperating target* is a robot that
    says so: it scans, detects and broadcasts its anonymous detections and its
    odometry, but keeps no filters itself and does not move by its own controller
    (stationary, or moved by the scenario's waypoints). Its heading is fixed at 0 in
    the world (a target translating along its waypoints without turning), which makes
    the target-centred frame below axis-aligned with the world frame, so ``est_polar``
    and the true polar coordinates are directly comparable.
Radio
    The ideal disc (``radio.range``, multi-hop) over the carriers' true positions: robot
    i holds, each step, the odometry increment and (at scan steps) the detections of
    every carrier it hears. No loss, no delay.
Mutual localizer (per robot i, per carrier j it hears)
    When i holds no filter on j, it runs the multiple registration
    (:func:`~encircle_core.localization.register_detections`) on its and j's detections
    of the same scan; surviving hypotheses start a :class:`~encircle_core.localization.MultiEKF`
    on the pose of j in i's frame. Later scans' registrations are spawned into the bank
    with a small weight (``spawn_weight``, every ``respawn_every`` scans). Both robots'
    odometry increments are composed between scans; at each scan the bank is predicted
    with them and updated with both detection sets. Between scans the estimate i acts on
    is the dominant hypothesis moved by the increments accumulated since the scan. A filter whose
    carrier is not heard (kidnapped, out of radio range) is dropped, and registration
    starts again when it is heard again.
Common frame and control
    Robot i's configuration is the pose of i in the *target's* frame: the inverse of the
    dominant hypothesis of its filter on the target. All robots thus express their
    (rho, gamma, phi) and their reference phases in the same target-centred frame (x
    axis: the target's heading), so the phases they broadcast need no rotation. Filters
    on other robots are kept (the paper's mutual localization) but the controller only
    needs the one on the target.
Odometry
    The increment over a step (end pose in the start frame) plus Gaussian noise with
    standard deviations ``rel_xy * d`` (position) and ``rel_theta * |dtheta| +
    theta_per_m * d`` (heading), d the distance travelled: noise grows with distance and
    a standing carrier's odometry is exact. The filters assume the larger default model
    of :class:`~encircle_core.localization.MultiEKFParams`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.localization.multi_ekf import MultiEKF, MultiEKFParams
from encircle_core.localization.registration import RegistrationParams, register_detections
from encircle_core.localization.se2 import compose, inverse
from encircle_core.sensing.detector import Detections, DetectorParams, detect
from encircle_core.sensing.laser import LaserParams, scan
from encircle_core.sensing.scene import MarkerParams, Scene, scene_segments

if TYPE_CHECKING:
    from encircle_core.sim.scenario import Scenario

__all__ = ["TARGET", "AgentParams", "WorldBodies", "world_bodies", "noisy_increments",
           "Localizer", "Agents"]

TARGET = -1
"""Carrier id of the target (robot ids are >= 0)."""


def _default_registration() -> RegistrationParams:
    return RegistrationParams(offset=MarkerParams().offset)


def _default_ekf() -> MultiEKFParams:
    # p_detect 0.5, not 0.9: the visibility model knows no occlusion by other robots, and a
    # true hypothesis whose marker is hidden must not lose a factor 10 per scan to a wrong
    # one predicting it out of view (measured on paper-fig4: brief wrong dominants shrink
    # from ~16 s to ~1.5 s per robot over 300 s).
    return MultiEKFParams(offset=MarkerParams().offset, p_detect=0.5)


@dataclass(frozen=True)
class AgentParams:
    """Sensing and localization parameters of every on-board agent.

    Parameters
    ----------
    laser, detector, marker
        Sensor, detector and marker models (the marker is the same on every carrier).
    registration, ekf
        Mutual localizer parameters; their ``offset`` must be ``marker.offset``. The
        filter's ``p_detect`` is 0.5 here (a soft missed-detection penalty, as occlusion
        by other robots is not modelled).
    odo_rel_xy, odo_rel_theta, odo_theta_per_m
        Odometry noise actually applied (see the module notes) [-, -, rad/m].
    odo_bias
        Fractional scale error of the odometry: a reading is ``(1 + odo_bias) u`` plus
        the noise (the filters do not know it).
    track_robots
        Also keep filters on the other robots (True), or only on the target.
    spawn_weight
        Every scan, the registration also runs for the carriers i already tracks and its
        hypotheses are spawned into the bank with this weight (duplicates merge), so that
        a registration made from a wrong pair (the true mutual sighting not yet in view)
        can be overturned once the true one shows; 0 registers only once.
    respawn_every
        Spawn every this many scans (10: once a second); 0 never.
    """

    laser: LaserParams = field(default_factory=LaserParams)
    detector: DetectorParams = field(default_factory=DetectorParams)
    marker: MarkerParams = field(default_factory=MarkerParams)
    registration: RegistrationParams = field(default_factory=_default_registration)
    ekf: MultiEKFParams = field(default_factory=_default_ekf)
    odo_rel_xy: float = 0.02
    odo_rel_theta: float = 0.02
    odo_theta_per_m: float = 0.02
    odo_bias: float = 0.0
    track_robots: bool = True
    spawn_weight: float = 0.01
    respawn_every: int = 10


class WorldBodies(NamedTuple):
    """Bodies in the scans that neither move nor talk (the scenario's ``world``)."""

    silent_markers: NDArray[np.float64]
    """``(M, 3)`` poses of silent marker carriers."""
    posts: NDArray[np.float64]
    """``(P, 2)`` centres of square posts (plain bodies and false features)."""
    post_sides: NDArray[np.float64]
    """``(P,)`` their sides [m]."""
    post_yaws: NDArray[np.float64]
    """``(P,)`` their orientations [rad]."""


def world_bodies(scenario: Scenario) -> WorldBodies:
    """The scenario's ``world``: clutter with a marker is a silent marker carrier, clutter
    without one a post of the robot's body diameter, a false feature a post of the
    marker's width (:mod:`encircle_core.sim.sensing_config`)."""
    w = scenario.world
    marker_w = MarkerParams().width
    silent = [[*c.position, c.heading] for c in w.clutter if c.marker]
    posts = [(c.position, scenario.robot.body_diameter, c.heading)
             for c in w.clutter if not c.marker]
    posts += [(f.position, marker_w, f.yaw) for f in w.false_features]
    return WorldBodies(np.array(silent, dtype=float).reshape(-1, 3),
                       np.array([p[0] for p in posts], dtype=float).reshape(-1, 2),
                       np.array([p[1] for p in posts], dtype=float),
                       np.array([p[2] for p in posts], dtype=float))


NO_BODIES = WorldBodies(np.zeros((0, 3)), np.zeros((0, 2)), np.zeros(0), np.zeros(0))


def noisy_increments(u: ArrayLike, params: AgentParams, rng: np.random.Generator
                     ) -> NDArray[np.float64]:
    """Odometry readings ``(n, 3)`` of the true increments ``u (n, 3)``.

    ``(1 + odo_bias) u`` plus noise of standard deviations ``odo_rel_xy * d`` on x and y
    and ``odo_rel_theta * |dtheta| + odo_theta_per_m * d`` on the heading, ``d = hypot(dx,
    dy)``; one draw of ``rng.standard_normal((n, 3))``.
    """
    u = np.asarray(u, dtype=float).reshape(-1, 3)
    d = np.hypot(u[:, 0], u[:, 1])
    sxy = params.odo_rel_xy * d
    sth = params.odo_rel_theta * np.abs(u[:, 2]) + params.odo_theta_per_m * d
    read = u if params.odo_bias == 0 else (1.0 + params.odo_bias) * u
    return read + np.stack([sxy, sxy, sth], -1) * rng.standard_normal(u.shape)


class Localizer:
    """Robot i's mutual localizer: one :class:`MultiEKF` per carrier it tracks."""

    def __init__(self, params: AgentParams) -> None:
        self.params = params
        self.filters: dict[int, MultiEKF] = {}

    def predict(self, u_own: NDArray[np.float64], odometry: dict[int, NDArray[np.float64]]
                ) -> None:
        """Predict every filter with i's and j's increments; drop those of unheard j."""
        for j in list(self.filters):
            if j in odometry:
                self.filters[j].predict(u_own, odometry[j])
            else:
                del self.filters[j]

    def observe(self, own: Detections, heard: dict[int, Detections],
                respawn: bool = True) -> None:
        """Update with a scan: register the carriers without a filter, update the others
        (and, when ``respawn``, spawn their fresh registrations into the bank)."""
        for j in list(self.filters):
            if j not in heard:
                del self.filters[j]
        for j, det in heard.items():
            f = self.filters.get(j)
            if f is not None:
                f.update_detections(own, det)
                if not respawn or self.params.spawn_weight <= 0:
                    continue
            hyps = register_detections(own, det, self.params.registration)
            if not hyps:
                continue
            if f is None:
                self.filters[j] = MultiEKF.from_hypotheses(hyps, self.params.ekf)
            else:
                f.spawn(hyps, self.params.spawn_weight)

    def estimate(self, j: int) -> NDArray[np.float64] | None:
        """Dominant pose of j in i's frame, or None without a filter."""
        f = self.filters.get(j)
        return None if f is None else f.dominant()[0]


class Agents:
    """The on-board stacks of all robots, and the target's sensor and radio.

    Parameters
    ----------
    params
        Sensing and localization parameters.
    rng
        The run's generator: laser noise and dropouts, odometry noise.
    """

    def __init__(self, params: AgentParams, rng: np.random.Generator,
                 bodies: WorldBodies = NO_BODIES) -> None:
        self.params = params
        self.bodies = bodies
        self.rng = rng
        self.localizers: dict[int, Localizer] = {}
        self.odo: dict[int, NDArray[np.float64]] = {}
        self._scans = -1

    def join(self, rid: int) -> None:
        """Robot ``rid`` starts (again) with no filters."""
        self.localizers[rid] = Localizer(self.params)
        self.odo.pop(rid, None)

    def leave(self, rid: int) -> None:
        """Robot ``rid`` is removed from the world."""
        self.localizers.pop(rid, None)
        self.odo.pop(rid, None)

    def _heard(self, carriers: list[int], hears: NDArray[np.bool_], i: int
               ) -> list[int]:
        row = hears[carriers.index(i)]
        keep = [c for c, h in zip(carriers, row, strict=True) if h]
        if not self.params.track_robots:
            keep = [c for c in keep if c == TARGET]
        return keep

    def odometry(self, carriers: list[int], true_increments: ArrayLike) -> None:
        """Read every carrier's odometry over a control step (accumulated until a scan).

        Parameters
        ----------
        carriers
            Ids of the carriers (robots, then :data:`TARGET`), in the rows' order.
        true_increments
            ``(C, 3)`` true increments (end pose in the start frame).
        """
        u = noisy_increments(true_increments, self.params, self.rng)
        for c, uc in zip(carriers, u, strict=True):
            self.odo[c] = compose(self.odo.get(c, np.zeros(3)), uc)

    def sense(self, carriers: list[int], poses: ArrayLike, hears: NDArray[np.bool_]) -> None:
        """Predict with the accumulated odometry, then scan, detect and update.

        Every carrier scans the scene of all markers (robots and target); robot i holds
        the odometry and detections of the carriers it hears.

        Parameters
        ----------
        carriers
            Carrier ids in the order of ``poses``' rows.
        poses
            ``(C, 3)`` true world poses of the carriers.
        hears
            ``(C, C)`` who holds whose broadcast this step.
        """
        prm = self.params
        odo = {c: self.odo.get(c, np.zeros(3)) for c in carriers}
        self.odo = {}
        self._scans += 1
        p = np.asarray(poses, dtype=float).reshape(-1, 3)
        ranges = scan(p, self._scene(p), prm.laser, self.rng)
        dets = dict(zip(carriers, detect(ranges, prm.laser, prm.detector), strict=True))
        respawn = prm.respawn_every > 0 and self._scans % prm.respawn_every == 0
        for i, loc in self.localizers.items():
            heard = self._heard(carriers, hears, i)
            loc.predict(odo[i], {j: odo[j] for j in heard})
            loc.observe(dets[i], {j: dets[j] for j in heard}, respawn)

    def _scene(self, scanners: NDArray[np.float64]) -> Scene:
        """The markers of the scanning carriers (first, so that each skips its own), the
        silent markers and the posts."""
        b = self.bodies
        carriers = np.vstack([scanners, b.silent_markers]) if len(b.silent_markers) \
            else scanners
        if not len(b.posts):
            return scene_segments(carriers, self.params.marker)
        return scene_segments(carriers, self.params.marker, posts=b.posts,
                              post_side=b.post_sides, post_yaw=b.post_yaws)

    def pose_in_target_frame(self, rid: int) -> NDArray[np.float64] | None:
        """Robot ``rid``'s estimate of its own pose ``(x, y, theta)`` in the target's frame.

        The inverse of the dominant hypothesis of its filter on the target; None while it
        has none.
        """
        loc = self.localizers.get(rid)
        est = None if loc is None else loc.estimate(TARGET)
        if est is None:
            return None
        zero = np.zeros(3)
        q = compose(compose(inverse(self.odo.get(rid, zero)), est),
                    self.odo.get(TARGET, zero))
        return inverse(q)
