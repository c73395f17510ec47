"""The on-board agents of the laser simulation: sensor -> detector -> mutual localizer.

Their parameters, the odometry they read and the extra bodies of the world; the stateful
shell over the pure functions of :mod:`encircle_core.sensing` and
:mod:`encircle_core.localization` is :mod:`encircle_core.sim.onboard` (Fig. 1). The world
is passed in; nothing reads the truth except to build the scene and the odometry it
corrupts.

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
    The disc (``radio.range``, multi-hop) over the carriers' true positions, with the
    scenario's loss and delay (:mod:`encircle_core.sim.onboard`): robot i holds the
    newest state (detections, odometry) of every carrier it hears.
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
Silent target (``target.cooperating: false``)
    The target is a marker carrier (its marker centred on its position) that neither
    scans nor talks. Each robot identifies it and takes its own odometric frame, centred
    at the target, as its target frame; neighbours' phases are rotated into it
    (:mod:`encircle_core.localization.target`). ``est_polar`` and ``ref`` are recorded in
    the world's axes (the simulator adds the true orientation of each robot's frame).
Odometry
    The increment over a step (end pose in the start frame) plus Gaussian noise with
    standard deviations ``rel_xy * d`` (position) and ``rel_theta * |dtheta| +
    theta_per_m * d`` (heading), d the distance travelled: noise grows with distance and
    a standing carrier's odometry is exact; ``odo_bias`` scales the reading. The reading
    is reported as a twist over the period and read back (times ``dt``), as a ROS 2
    ``Odometry`` carries it (a few ulps; :func:`odometry_readings`). The filters
    assume the larger default model of :class:`~encircle_core.localization.MultiEKFParams`.
    Every parameter can be set in the scenario's ``localization`` section
    (:mod:`encircle_core.sim.sensing_config`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated, Any, Literal, NamedTuple

import numpy as np
from annotated_types import Gt, Lt
from numpy.typing import ArrayLike, NDArray

from encircle_core.localization.chaining import ChainParams
from encircle_core.localization.multi_ekf import MultiEKFParams
from encircle_core.localization.phase_frames import FrameParams
from encircle_core.localization.registration import RegistrationParams
from encircle_core.localization.target import TargetParams
from encircle_core.parameters import NonNegative, NonNegativeInteger, Probability, check_fields
from encircle_core.sensing.detector import DetectorParams
from encircle_core.sensing.laser import LaserParams
from encircle_core.sensing.scene import MarkerParams
from encircle_core.sim.search import SearchParams

__all__ = ["TARGET", "AgentParams", "WorldBodies", "NO_BODIES", "world_bodies",
           "noisy_increments", "twist_of_reading", "reading_of_twist", "odometry_twists",
           "odometry_readings", "scan_steps"]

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
    backend
        Localizer implementation (:func:`~encircle_core.localization.bank.advance_filters`):
        ``"compiled"`` or the plain numpy ``"reference"``.
    target, frames
        A silent target's identification
        (:class:`~encircle_core.localization.target.TargetParams`) and the phase frames
        the robots lock from it (:class:`~encircle_core.localization.phase_frames.
        FrameParams`); unused while the target cooperates.
    chaining
        Localization through teammates for a robot with no filter on the target
        (:class:`~encircle_core.localization.chaining.ChainParams`; on by default,
        ``max_hops`` 0: off); unused with a silent target.
    search
        What a robot without a belief does (:class:`~encircle_core.sim.search.
        SearchParams`: it turns in place after a few seconds).
    """

    laser: LaserParams = field(default_factory=LaserParams)
    detector: DetectorParams = field(default_factory=DetectorParams)
    marker: MarkerParams = field(default_factory=MarkerParams)
    registration: RegistrationParams = field(default_factory=_default_registration)
    ekf: MultiEKFParams = field(default_factory=_default_ekf)
    odo_rel_xy: NonNegative = 0.02
    odo_rel_theta: NonNegative = 0.02
    odo_theta_per_m: NonNegative = 0.02
    odo_bias: Annotated[float, Gt(-1), Lt(1)] = 0.0
    track_robots: bool = True
    spawn_weight: Probability = 0.01
    respawn_every: NonNegativeInteger = 10
    backend: Literal["compiled", "reference"] = "compiled"
    target: TargetParams = field(default_factory=TargetParams)
    frames: FrameParams = field(default_factory=FrameParams)
    chaining: ChainParams = field(default_factory=ChainParams)
    search: SearchParams = field(default_factory=SearchParams)

    def __post_init__(self) -> None:
        check_fields(self, "AgentParams")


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


def world_bodies(scenario: Any) -> WorldBodies:
    """The ``world`` of ``scenario`` (a :class:`~encircle_core.sim.scenario.Scenario`, not
    imported here: the scenario's sections import this module): clutter with a marker is
    a silent marker carrier, clutter without one a post of the robot's body diameter, a
    false feature a post of the marker's width (:mod:`encircle_core.sim.sensing_config`)."""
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
    sigma = np.empty(u.shape)
    sigma[:, 0], sigma[:, 1], sigma[:, 2] = sxy, sxy, sth
    return read + sigma * rng.standard_normal(u.shape)


def twist_of_reading(reading: ArrayLike, dt: float) -> NDArray[np.float64]:
    """The twist an odometry reports for a period's reading ``(dx, dy, dtheta)``: the
    reading over ``dt`` (what a ROS 2 ``Odometry`` message carries)."""
    return np.asarray(reading, dtype=float) / dt


def reading_of_twist(twist: ArrayLike, dt: float) -> NDArray[np.float64]:
    """The period's reading a receiver takes from a twist: the twist times ``dt``."""
    return np.asarray(twist, dtype=float) * dt


def odometry_twists(u: ArrayLike, params: AgentParams, rng: np.random.Generator, dt: float
                    ) -> NDArray[np.float64]:
    """``(n, 3)`` the twists the odometry reports over a period ``dt`` of the true
    increments ``u (n, 3)`` (:func:`noisy_increments` over ``dt``)."""
    return twist_of_reading(noisy_increments(u, params, rng), dt)


def odometry_readings(u: ArrayLike, params: AgentParams, rng: np.random.Generator, dt: float
                      ) -> NDArray[np.float64]:
    """``(n, 3)`` the readings a carrier's software takes over a period ``dt``: the
    reported twists times ``dt``, so that the loop's agents get the bits a ROS 2
    ``Odometry`` message gives (docs/architecture.md, "Software in the loop")."""
    return reading_of_twist(odometry_twists(u, params, rng, dt), dt)


def scan_steps(params: AgentParams, dt: float) -> int:
    """Control steps between scans: ``round(laser period / dt)``, at least 1."""
    return max(1, int(round(params.laser.period / dt)))
