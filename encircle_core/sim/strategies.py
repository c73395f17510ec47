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
    has a hypothesis.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.controller import output_of_polar
from encircle_core.control.geometry import polar_of_pose
from encircle_core.errors import ConfigError
from encircle_core.localization.se2 import relative_pose
from encircle_core.sim.estimation_metrics import localization_metrics
from encircle_core.sim.radio_ideal import hearing_matrix

if TYPE_CHECKING:
    from encircle_core.sim.agent import AgentParams
    from encircle_core.sim.run import Run
    from encircle_core.sim.scenario import Scenario

__all__ = ["LOCALIZATION_MODES", "Belief", "World", "Localization", "IdealLocalization",
           "LaserLocalization", "make_localization"]

LOCALIZATION_MODES = ("ideal", "laser")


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
    """``(n, 3)`` own pose ``(x, y, theta)`` in the target's frame (what the DFL uses)."""
    polar: NDArray[np.float64]
    """``(n, 3)`` the same as ``(rho, gamma, phi)`` (``est_polar`` of the run file)."""


class Localization(Protocol):
    """A localization strategy (see the module notes)."""

    mode: str
    odometric: bool
    """Whether :meth:`odometry` wants to be called."""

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

    def metrics(self, run: Run) -> dict[str, Any]:
        """Extra ``run.metrics`` entries of this strategy."""


class IdealLocalization:
    """Every robot knows its true polar state about the target."""

    mode = "ideal"
    odometric = False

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
        from encircle_core.sim.agent import TARGET, world_bodies
        from encircle_core.sim.onboard import Agents
        from encircle_core.sim.phase_radio import radio_channel

        self.ids = ids
        self.radio = scenario.radio
        self.scan_every = max(1, int(round(params.laser.period / scenario.dt)))
        channel = None if self.radio.ideal else radio_channel(self.radio, len(ids) + 1,
                                                             scenario.dt)
        stations = {rid: c for c, rid in enumerate(ids)} | {TARGET: len(ids)}
        self.agents = Agents(params, rng, world_bodies(scenario), channel, stations)
        self.target_id = TARGET

    def join(self, col: int) -> None:
        self.agents.join(self.ids[col])

    def leave(self, col: int) -> None:
        self.agents.leave(self.ids[col])

    def _carriers(self, world: World) -> tuple[list[int], NDArray[np.float64]]:
        on = np.flatnonzero(world.active)
        poses = np.vstack([world.pose[on], world.target])
        return [self.ids[c] for c in on] + [self.target_id], poses

    def sense(self, k: int, world: World) -> None:
        carriers, poses = self._carriers(world)
        scanning = k % self.scan_every == 0
        if scanning:
            self.agents.scan_all(carriers, poses)
        hears = hearing_matrix(poses[:, :2], self.radio.range, self.radio.multihop)
        self.agents.exchange(k, carriers, carriers, hears)
        if scanning or self.agents.channel is not None:
            self.agents.localize()

    def believe(self, world: World, cols: NDArray[np.int64]) -> Belief:
        est = np.full((len(cols), 3), np.nan)
        for r, c in enumerate(cols):
            q = self.agents.pose_in_target_frame(self.ids[c])
            if q is not None:
                est[r] = q
        return Belief(est, polar_of_pose(est))

    def odometry(self, before: World, after: World) -> None:
        carriers, p0 = self._carriers(before)
        on = np.flatnonzero(before.active)
        p1 = np.vstack([after.pose[on], after.target])
        self.agents.odometry(carriers, relative_pose(p0, p1))

    def metrics(self, run: Run) -> dict[str, Any]:
        return {"localization": localization_metrics(run, run.metrics["window_seconds"])}


def make_localization(mode: str, scenario: Scenario, ids: list[int],
                      rng: np.random.Generator) -> Localization:
    """The strategy named ``mode`` (one of :data:`LOCALIZATION_MODES`) for ``scenario``.

    Raises
    ------
    ConfigError
        For an unknown mode.
    """
    if mode == "ideal":
        return IdealLocalization()
    if mode == "laser":
        from encircle_core.sim.sensing_config import agent_params

        return LaserLocalization(scenario, ids, agent_params(scenario.localization), rng)
    raise ConfigError(f"unknown localization {mode!r} "
                      f"(choose from {', '.join(LOCALIZATION_MODES)})")
