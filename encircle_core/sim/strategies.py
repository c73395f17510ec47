"""Localization strategies of the simulation loop: what robot i believes its pose in the
target's frame is.

The loop (:mod:`encircle_core.sim.simulate`) is the same for every strategy; a strategy
answers :meth:`Localization.believe` and is told what happens through its hooks
(``join``, ``leave``, ``sense`` before the controller, ``odometry`` after the motion).

``ideal``
    Each robot knows its true (rho, gamma, phi) about the target; the pose it acts on is
    :func:`~encircle_core.control.controller.output_of_polar` of it.
``laser``
    Each robot estimates it with its laser, detector and mutual localizer
    (:mod:`encircle_core.sim.agent`); it has no belief (NaN) until its filter on the target
    has a hypothesis. The robots' agents run batched (:class:`TeamLocalization`), for a
    cooperating and for a silent target; the reference, :class:`LaserLocalization` on
    the shared-state :class:`~encircle_core.sim.onboard.Agents`, gives the same numbers.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.controller import output_of_polar
from encircle_core.control.geometry import polar_of_pose
from encircle_core.errors import ConfigError
from encircle_core.localization.se2 import relative_pose, relative_pose_rows
from encircle_core.sim.estimation_metrics import localization_metrics
from encircle_core.sim.radio_ideal import hearing_matrix
from encircle_core.sim.search import SearchParams

if TYPE_CHECKING:
    from encircle_core.sensing.radio import Channel
    from encircle_core.sim.agent import AgentParams, WorldBodies
    from encircle_core.sim.onboard import Agents
    from encircle_core.sim.run import Run
    from encircle_core.sim.scenario import Scenario
    from encircle_core.sim.team import Team

__all__ = ["LOCALIZATION_MODES", "ONBOARD", "Belief", "World", "Localization",
           "IdealLocalization", "LaserLocalization", "TeamLocalization", "make_localization"]

LOCALIZATION_MODES = ("ideal", "laser")

#: The on-board implementations of the laser: the batched agents, or the reference.
ONBOARD = ("team", "reference")


class World(NamedTuple):
    """The true world at one control step (what the sensors see)."""

    pose: NDArray[np.float64]
    """``(N, 3)`` robot poses (NaN for absent robots)."""
    active: NDArray[np.bool_]
    """``(N,)`` which robots take part."""
    target: NDArray[np.float64]
    """``(3,)`` the target's pose; its heading is 0 (see :mod:`encircle_core.sim.agent`)."""


class Belief(NamedTuple):
    """What robots believe, one row per robot asked about (NaN rows: no belief yet)."""

    pose: NDArray[np.float64]
    """``(n, 3)`` own pose ``(x, y, theta)`` in the robot's target frame (what the DFL
    uses)."""
    polar: NDArray[np.float64]
    """``(n, 3)`` the same as ``(rho, gamma, phi)``; the exosystems start from it."""
    frame: NDArray[np.float64] | None = None
    """``(n,)`` the true orientation [rad] of each robot's target frame in the world, when
    the frames differ (the silent target); the recorder adds it to the phases so that
    ``est_polar`` and ``ref`` are in the world's axes. None: the frames are the world's."""
    hypotheses: NDArray[np.float64] | None = None
    """``(n,)`` how many hypotheses the robot's multi-EKFs hold, over all its filters (on
    the target and on teammates); None: no filters (ideal localization)."""


class Localization(Protocol):
    """A localization strategy (see the module notes)."""

    mode: str
    odometric: bool
    """Whether :meth:`odometry` wants to be called."""
    search: SearchParams | None
    """What a robot without a belief does (None: it stands still)."""

    def join(self, col: int) -> None:
        """Robot column ``col`` enters the world (at its scenario pose)."""

    def leave(self, col: int) -> None:
        """Robot column ``col`` is removed from the world."""

    def sense(self, k: int, world: World) -> None:
        """Step ``k`` starts in ``world`` (after the events), before the controller."""

    def believe(self, world: World, cols: NDArray[np.int64]) -> Belief:
        """The beliefs of robots ``cols``."""

    def odometry(self, before: World, after: World) -> None:
        """The robots active in ``before`` moved to ``after`` over one control step."""

    def phase_rotations(self, cols: NDArray[np.int64]) -> NDArray[np.float64] | None:
        """``(n, n)`` rotation from robot b's phase frame into robot a's (NaN: a cannot
        convert b's phase; None: one common frame)."""

    def metrics(self, run: Run) -> dict[str, Any]:
        """Extra ``run.metrics`` entries of this strategy."""


class IdealLocalization:
    """Every robot knows its true polar state about the target."""

    mode = "ideal"
    odometric = False
    search = None  # every active robot has a belief

    def join(self, col: int) -> None:
        pass

    def leave(self, col: int) -> None:
        pass

    def sense(self, k: int, world: World) -> None:
        pass

    def believe(self, world: World, cols: NDArray[np.int64]) -> Belief:
        polar = polar_of_pose(world.pose[cols], world.target[:2])
        return Belief(output_of_polar(polar), polar)

    def odometry(self, before: World, after: World) -> None:
        pass

    def phase_rotations(self, cols: NDArray[np.int64]) -> NDArray[np.float64] | None:
        return None

    def metrics(self, run: Run) -> dict[str, Any]:
        return {}


class LaserLocalization:
    """The on-board agents of :mod:`encircle_core.sim.agent` in the loop.

    Every ``round(laser period / dt)`` control steps all carriers scan; between scans the
    agents compose odometry (drawn from the run's generator).

    Parameters
    ----------
    scenario
        The scenario (radio disc, ``dt``).
    ids
        Robot ids by column.
    params
        Sensing and localization parameters.
    rng
        The run's generator.
    """

    mode = "laser"
    odometric = True

    def __init__(self, scenario: Scenario, ids: list[int], params: AgentParams,
                 rng: np.random.Generator) -> None:
        # the sensing stack, on demand
        from encircle_core.sim.agent import TARGET, scan_steps, world_bodies
        from encircle_core.sim.phase_radio import radio_channel

        self.ids = ids
        self.radio = scenario.radio
        self.dt = scenario.dt
        self.search = params.search
        self.scan_every = scan_steps(params, scenario.dt)
        channel = None if self.radio.ideal else radio_channel(self.radio, len(ids) + 1,
                                                             scenario.dt)
        stations = {rid: c for c, rid in enumerate(ids)} | {TARGET: len(ids)}
        self.cooperating = scenario.target.cooperating
        lag = 0 if channel is None else -(-channel.params.delay_steps // self.scan_every)
        self.agents = self._onboard(params, rng, world_bodies(scenario), channel, stations,
                                    lag)
        self.target_id = TARGET
        self.start_heading = np.array([r.pose[2] for r in scenario.robots])
        from encircle_core.localization.dominance import DominanceLog

        self.dominance = DominanceLog(backend=params.backend)
        self._seen: dict[tuple[int, int], int] = {}
        self._truth: dict[int, tuple[list[int], NDArray[np.float64]]] = {}
        self._scan = -1

    def _onboard(self, params: AgentParams, rng: np.random.Generator, bodies: WorldBodies,
                 channel: Channel | None, stations: dict[int, int], lag: int) -> Agents:
        """The on-board stacks (the batched agents override this)."""
        from encircle_core.sim.onboard import Agents

        return Agents(params, rng, bodies, channel, stations,
                      target=None if self.cooperating else params.target, lag=lag)

    def join(self, col: int) -> None:
        self.agents.join(self.ids[col])

    def leave(self, col: int) -> None:
        self.agents.leave(self.ids[col])

    def _carriers(self, world: World) -> tuple[list[int], NDArray[np.float64]]:
        """The talking carriers (robots, and the target when it cooperates), poses."""
        on = world.active.nonzero()[0]
        if not self.cooperating:
            return [self.ids[c] for c in on], world.pose[on]
        poses = np.concatenate((world.pose[on], world.target.reshape(1, 3)))
        ids = self.ids
        return [ids[c] for c in on.tolist()] + [self.target_id], poses

    def sense(self, k: int, world: World) -> None:
        carriers, poses = self._carriers(world)
        scanning = k % self.scan_every == 0
        if scanning:
            silent = None if self.cooperating else self._silent_target(world.target)
            self.scan(carriers, poses, silent)
        hears = hearing_matrix(poses[:, :2], self.radio.range, self.radio.multihop)
        self.agents.exchange(k, carriers, carriers, hears)
        if scanning or self.agents.channel is not None:
            self.agents.localize()
        if scanning:
            self._scan += 1
            self._truth[self._scan] = (carriers, poses.copy())
            self._truth.pop(self._scan - self.agents.history - 1, None)
        for m, dom in sorted(self.agents.new_dominants(self._seen).items()):
            if m in self._truth:
                self.dominance.record(dom, *self._truth[m])
        if not self.cooperating:
            self.agents.identify(scanning)

    def scan(self, carriers: list[int], poses: NDArray[np.float64],
             silent: NDArray[np.float64] | None) -> None:
        """Every carrier scans: our ray caster on the scene (a peer simulator overrides
        this to feed its own lidar's ranges to ``agents.read_scans``)."""
        self.agents.scan_all(carriers, poses, silent)

    def _silent_target(self, target: NDArray[np.float64]) -> NDArray[np.float64]:
        """The silent target as a marker carrier whose marker is centred on its position
        (what the robots see of it is what they encircle)."""
        off = self.agents.params.marker.offset
        c, s = np.cos(target[2]), np.sin(target[2])
        return np.array([[target[0] - c * off, target[1] - s * off, target[2]]])

    def believe(self, world: World, cols: NDArray[np.int64]) -> Belief:
        est = np.full((len(cols), 3), np.nan)
        where = self.agents.pose_in_target_frame if self.cooperating else \
            self.agents.pose_about_silent_target
        for r, c in enumerate(cols):
            q = where(self.ids[c])
            if q is not None:
                est[r] = q
        frame = None if self.cooperating else self.start_heading[cols]
        return Belief(est, polar_of_pose(est), frame, self.agents.hypothesis_counts(
            [self.ids[c] for c in cols]))

    def phase_rotations(self, cols: NDArray[np.int64]) -> NDArray[np.float64] | None:
        if self.cooperating:
            return None
        return self.agents.frame_rotations([self.ids[c] for c in cols])

    def odometry(self, before: World, after: World) -> None:
        carriers, p0 = self._carriers(before)
        _, p1 = self._carriers(World(after.pose, before.active, after.target))
        self.agents.odometry(carriers, relative_pose(p0, p1), self.dt)

    def metrics(self, run: Run) -> dict[str, Any]:
        """Estimation errors (:func:`~encircle_core.sim.estimation_metrics.localization_metrics`)
        and how often each filter's dominant hypothesis is the true one, after its first
        fix (:mod:`encircle_core.localization.dominance`): ``true_hypothesis`` for the
        filters on the target (cooperating target) and for all pairs."""
        out = localization_metrics(run, run.metrics["window_seconds"])
        out["true_hypothesis"] = {"all_pairs": self.dominance.summary()}
        if self.cooperating:
            out["true_hypothesis"]["target"] = self.dominance.summary(carrier=self.target_id)
        return {"localization": out}


class TeamLocalization(LaserLocalization):
    """:class:`LaserLocalization` on the batched agents
    (:class:`~encircle_core.sim.team.Team`), for a cooperating or a silent target: the
    same numbers with fewer array operations per step. The carriers of a step are stacked once, the
    disc is skipped when the team fits in a box within range (everyone hears everyone,
    the disc's own answer), relative poses are taken row by row on floats
    (:func:`~encircle_core.localization.se2.relative_pose_rows`, the same numbers), and
    new dominants are looked for only after a filter step (docs/architecture.md, "One
    robot's software")."""

    agents: Team

    def _onboard(self, params: AgentParams, rng: np.random.Generator, bodies: WorldBodies,
                 channel: Channel | None, stations: dict[int, int], lag: int) -> Team:
        from encircle_core.sim.team import Team

        return Team(params, rng, bodies, channel, stations,
                    target=None if self.cooperating else params.target, lag=lag)

    def _hears(self, positions: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Everyone hears everyone when the carriers fit in a box whose diagonal is
        within range (:func:`~encircle_core.sim.radio_ideal.within_range_box`, here on
        floats: the same numbers for a team's few rows); else the disc."""
        xs, ys = positions[:, 0].tolist(), positions[:, 1].tolist()
        w, h = max(xs) - min(xs), max(ys) - min(ys)
        if math.sqrt(w * w + h * h) <= self.radio.range:
            return ~np.eye(len(xs), dtype=bool)
        return hearing_matrix(positions, self.radio.range, self.radio.multihop)

    def sense(self, k: int, world: World) -> None:
        carriers, poses = self._carriers(world)
        self._step = (carriers, world.active.nonzero()[0])
        scanning = k % self.scan_every == 0
        if scanning:
            self.scan(carriers, poses,
                      None if self.cooperating else self._silent_target(world.target))
        self.agents.exchange(k, carriers, carriers, self._hears(poses[:, :2]))
        localized = scanning or self.agents.channel is not None
        if localized:
            self.agents.localize()
        if scanning:
            self._scan += 1
            self._truth[self._scan] = (carriers, poses.copy())
            self._truth.pop(self._scan - self.agents.history - 1, None)
        if localized:  # only a filter step makes a new dominant
            for m, dom in sorted(self.agents.new_dominants(self._seen).items()):
                if m in self._truth:
                    self.dominance.record(dom, *self._truth[m])
        if not self.cooperating:
            self.agents.identify(scanning)

    def believe(self, world: World, cols: NDArray[np.int64]) -> Belief:
        rids = [self.ids[c] for c in cols]
        est = self.agents.poses_in_target_frame(rids) if self.cooperating else \
            self.agents.poses_about_silent_target(rids)
        if self.agents.params.backend == "compiled":
            from encircle_core.kernel.control import polar_of_pose_compiled

            polar = polar_of_pose_compiled(est)
        else:
            polar = polar_of_pose(est)
        frame = None if self.cooperating else self.start_heading[cols]
        return Belief(est, polar, frame, self.agents.hypothesis_counts(rids))

    def odometry(self, before: World, after: World) -> None:
        carriers, on = self._step
        m = len(on)
        if self.agents.params.backend == "compiled":
            rows = m + 1 if self.cooperating else m
            p0, p1 = np.empty((rows, 3)), np.empty((rows, 3))
            p0[:m], p1[:m] = before.pose[on], after.pose[on]
            if self.cooperating:
                p0[m], p1[m] = before.target, after.target
            self.agents.odometry_between(carriers, p0, p1, self.dt)
            return
        p0, p1 = before.pose[on].tolist(), after.pose[on].tolist()
        if self.cooperating:
            p0.append(before.target.tolist())
            p1.append(after.target.tolist())
        self.agents.odometry(carriers, relative_pose_rows(p0, p1), self.dt)


def make_localization(mode: str, scenario: Scenario, ids: list[int],
                      rng: np.random.Generator, onboard: str = "team") -> Localization:
    """The strategy named ``mode`` (one of :data:`LOCALIZATION_MODES`) for ``scenario``;
    for the laser, ``onboard`` (one of :data:`ONBOARD`) picks the batched agents or the
    reference.

    Raises
    ------
    ConfigError
        For an unknown mode or on-board implementation.
    """
    if onboard not in ONBOARD:
        raise ConfigError(f"unknown onboard {onboard!r} (choose from {', '.join(ONBOARD)})")
    if mode == "ideal":
        return IdealLocalization()
    if mode == "laser":
        from encircle_core.sim.sensing_config import agent_params

        params = agent_params(scenario.localization)
        if onboard == "team":
            return TeamLocalization(scenario, ids, params, rng)
        return LaserLocalization(scenario, ids, params, rng)
    raise ConfigError(f"unknown localization {mode!r} "
                      f"(choose from {', '.join(LOCALIZATION_MODES)})")
