"""The sensors' side of the world, for agents driven by hand: what every carrier's laser
and odometry read, drawn from the run's generator in the simulation loop's order (one
scan of all carriers at the scan steps, then one odometry draw per step), so that a loop
over :class:`~encircle_core.sim.robot_agent.Agent` objects sees what
:func:`~encircle_core.sim.simulate.simulate` 's robots see.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.localization.se2 import relative_pose_rows
from encircle_core.sensing.compiled import marker_scan_compiled, scan_compiled
from encircle_core.sensing.laser import scan
from encircle_core.sim.agent import (
    AgentParams,
    WorldBodies,
    odometry_twists,
    reading_of_twist,
    scan_steps,
)
from encircle_core.sim.onboard import scene_of

if TYPE_CHECKING:
    from encircle_core.sim.scenario import Scenario

__all__ = ["SensorWorld", "cast_scans"]


def cast_scans(poses: ArrayLike, silent: ArrayLike | None, bodies: WorldBodies,
               params: AgentParams, rng: np.random.Generator) -> NDArray[np.float64]:
    """``(C, B)`` ranges of the carriers at ``poses (C, 3)`` (``silent``: marker carriers
    that do not scan), over the scene of their markers and ``bodies``; compiled or plain
    as ``params.backend`` says (the same draws)."""
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    markers = p if silent is None else np.vstack([p, silent])
    if params.backend == "compiled" and not len(bodies.posts):
        # the scene's markers in scene_of's order: the scanners, then the silent bodies'
        every = np.vstack([markers, bodies.silent_markers]) if len(bodies.silent_markers) \
            else markers
        return marker_scan_compiled(p, every, params.marker, params.laser, rng)
    cast = scan_compiled if params.backend == "compiled" else scan
    return cast(p, scene_of(markers, bodies, params.marker), params.laser, rng)


class SensorWorld:
    """Every carrier's laser and odometry in ``scenario``'s world, from the generator of
    its seed (or ``seed``)."""

    def __init__(self, scenario: Scenario, seed: int | None = None) -> None:
        from encircle_core.sim.agent import world_bodies
        from encircle_core.sim.sensing_config import agent_params

        self.params = agent_params(scenario.localization)
        self.bodies = world_bodies(scenario)
        self.dt = scenario.dt
        self.every = scan_steps(self.params, scenario.dt)
        self.rng = np.random.default_rng(scenario.seed if seed is None else seed)

    def scans(self, k: int, poses: ArrayLike) -> NDArray[np.float64] | None:
        """``(C, B)`` the carriers' scans at step ``k`` (None when it is not a scan step)."""
        if k % self.every:
            return None
        return cast_scans(poses, None, self.bodies, self.params, self.rng)

    def twists(self, before: ArrayLike, after: ArrayLike) -> NDArray[np.float64]:
        """``(C, 3)`` the twists the carriers' odometry reports over a step from world
        poses ``before`` to ``after`` (what an ``Odometry`` message carries)."""
        return odometry_twists(relative_pose_rows(before, after), self.params, self.rng,
                               self.dt)

    def odometry(self, before: ArrayLike, after: ArrayLike) -> NDArray[np.float64]:
        """``(C, 3)`` the carriers' odometry readings over a step from world poses
        ``before`` to ``after``: :meth:`twists` times ``dt``, the readings the loop's
        agents get."""
        return reading_of_twist(self.twists(before, after), self.dt)
