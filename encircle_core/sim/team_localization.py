"""The laser strategy on the batched agents (:class:`~encircle_core.sim.team.Team`), for a
cooperating target: what :class:`~encircle_core.sim.strategies.LaserLocalization` (the
reference) does, with the same numbers and fewer array operations per step.

Where its time went (docs/architecture.md, "One robot's software"): per step the
reference stacks the carriers' poses three times, computes the radio disc by matrix
powers, composes poses through small arrays and looks for new dominant hypotheses; here
the carriers of a step are stacked once, the disc is skipped when the team fits in a box
within range (everyone hears everyone, the disc's own answer), relative poses are taken
row by row on floats (:func:`~encircle_core.localization.se2.relative_pose_rows`, the
same numbers), and new dominants are looked for only after a filter step.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.geometry import polar_of_pose
from encircle_core.localization.se2 import relative_pose_rows
from encircle_core.sim.radio_ideal import hearing_matrix
from encircle_core.sim.strategies import Belief, LaserLocalization, World
from encircle_core.sim.team import Team

if TYPE_CHECKING:
    from encircle_core.sensing.radio import Channel
    from encircle_core.sim.agent import AgentParams, WorldBodies

__all__ = ["TeamLocalization"]


class TeamLocalization(LaserLocalization):
    """:class:`~encircle_core.sim.strategies.LaserLocalization` on a :class:`Team`
    (a cooperating target only)."""

    agents: Team

    def _onboard(self, params: AgentParams, rng: np.random.Generator, bodies: WorldBodies,
                 channel: Channel | None, stations: dict[int, int], lag: int) -> Team:
        return Team(params, rng, bodies, channel, stations)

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
        self._step = (carriers, np.flatnonzero(world.active))
        scanning = k % self.scan_every == 0
        if scanning:
            self.scan(carriers, poses, None)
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

    def believe(self, world: World, cols: NDArray[np.int64]) -> Belief:
        est = np.full((len(cols), 3), np.nan)
        rids = [self.ids[c] for c in cols]
        for r, rid in enumerate(rids):
            q = self.agents.pose_in_target_frame(rid)
            if q is not None:
                est[r] = q
        return Belief(est, polar_of_pose(est), None, self.agents.hypothesis_counts(rids))

    def odometry(self, before: World, after: World) -> None:
        carriers, on = self._step
        p0 = np.vstack([before.pose[on], before.target])
        p1 = np.vstack([after.pose[on], after.target])
        self.agents.odometry(carriers, relative_pose_rows(p0, p1))
