"""The team's on-board software batched: one :class:`~encircle_core.sim.robot_agent.Agent`
per robot and a :class:`~encircle_core.sim.robot_agent.Carrier` for the cooperating
target, stepped together (one ray cast, one detector call and one filter-bank call for
everyone), with the simulated radio between them.

:class:`Team` answers what :class:`~encircle_core.sim.onboard.Agents` (the reference)
answers, for a cooperating or a silent target, with the same numbers (tested over whole
runs); the agents share nothing mutable, only the radio (the world's) passes their
broadcasts, and with a silent target their frame messages and locks (as the reference
reads them: current, within the step).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.localization.bank import Advance, advance_filters
from encircle_core.localization.se2 import Pose3
from encircle_core.sensing.compiled import detect_compiled
from encircle_core.sensing.detector import detect
from encircle_core.sim.agent import NO_BODIES, AgentParams, WorldBodies, odometry_readings
from encircle_core.sim.messages import Broadcast
from encircle_core.sim.onboard import SensorTap, deliver_lossy
from encircle_core.sim.robot_agent import Agent, Carrier
from encircle_core.sim.sensor_world import cast_scans

if TYPE_CHECKING:
    from encircle_core.localization.target import TargetParams
    from encircle_core.sensing.radio import Channel

__all__ = ["Team"]

_NO_POSE = (math.nan, math.nan, math.nan)


class Team:
    """The agents of all robots and the target's carrier, with the radio.

    Parameters are those of :class:`~encircle_core.sim.onboard.Agents` (``target``
    None: the target cooperates; otherwise each agent identifies it with these
    parameters, ``lag`` scans back).
    """

    def __init__(self, params: AgentParams, rng: np.random.Generator,
                 bodies: WorldBodies = NO_BODIES, channel: Channel | None = None,
                 stations: dict[int, int] | None = None, history: int = 20,
                 target: TargetParams | None = None, lag: int = 0) -> None:
        self.params = params
        self.target_params = target
        self.lag = lag
        #: the last phase frames (their inputs' key, the rotations): the reference's cache
        self._rotations: tuple[tuple, NDArray[np.float64]] | None = None  # type: ignore[type-arg]
        self.rng = rng
        self.bodies = bodies
        self.channel = channel
        self.stations = stations or {}
        self.history = history
        self.agents: dict[int, Agent] = {}
        self.carriers: dict[int, Carrier] = {}
        self.sent: dict[int, dict[int, Broadcast]] = {}
        self._scans = -1
        self.tap: SensorTap | None = None
        #: per agent, until the next filter step, join or leave: its target estimate
        #: (:meth:`Agent.target_estimate`) and how many hypotheses it holds
        self._estimates: dict[int, tuple[tuple[int, Pose3] | None, int]] = {}

    def join(self, rid: int) -> None:
        """Robot ``rid`` starts (again) with a fresh agent."""
        self.leave(rid)
        self.agents[rid] = self.carriers[rid] = Agent(rid, self.params, self.history,
                                                      target=self.target_params, lag=self.lag)
        self._estimates.clear()

    def leave(self, rid: int) -> None:
        """Robot ``rid`` is removed from the world (its messages in flight with it)."""
        if self.tap is not None:
            self.tap.left(rid)
        self.agents.pop(rid, None)
        self.carriers.pop(rid, None)
        self._estimates.clear()
        self.sent.pop(rid, None)
        for agent in self.agents.values():
            agent.forget(rid)
        if self.channel is not None and rid in self.stations:
            self.channel.forget(self.stations[rid])

    def _carrier(self, c: int) -> Carrier:
        got = self.carriers.get(c)
        if got is None:
            got = self.carriers[c] = Carrier(c, self.params, self.history)
        return got

    def odometry(self, carriers: list[int], true_increments: ArrayLike, dt: float) -> None:
        """Every carrier reads its odometry over a control step of ``dt`` s (noise from
        the run's generator, one draw for all; the reading as a twist over ``dt``)."""
        self.read_odometry(carriers, odometry_readings(true_increments, self.params, self.rng,
                                                       dt))

    def odometry_between(self, carriers: list[int], before: NDArray[np.float64],
                         after: NDArray[np.float64], dt: float) -> None:
        """:meth:`odometry` of the carriers moving from world poses ``before (C, 3)`` to
        ``after (C, 3)``: the increments, the noise (the same one draw) and the readings
        in one compiled call (:func:`~encircle_core.kernel.onboard.odometry_rows`, the
        numbers of :func:`~encircle_core.localization.se2.relative_pose_rows` and
        :func:`~encircle_core.sim.agent.odometry_readings`)."""
        from encircle_core.kernel.onboard import odometry_readings_compiled

        prm = self.params
        normals = self.rng.standard_normal(before.shape)
        self.read_odometry(carriers, odometry_readings_compiled(
            before, after, normals, prm.odo_rel_xy, prm.odo_rel_theta, prm.odo_theta_per_m,
            prm.odo_bias, dt))

    def read_odometry(self, carriers: list[int], readings: NDArray[np.float64]) -> None:
        """The odometry ``readings (C, 3)`` of one control step, carrier by carrier."""
        if self.tap is not None:
            self.tap.odometry(carriers, readings)
        for c, u in zip(carriers, np.asarray(readings, dtype=float).tolist(), strict=True):
            self._carrier(c).read_odometry(tuple(u))

    def scan_all(self, carriers: list[int], poses: ArrayLike, silent: ArrayLike | None = None
                 ) -> None:
        """Every carrier scans (the ray caster over the scene, one draw for all)."""
        self.read_scans(carriers, cast_scans(poses, silent, self.bodies, self.params,
                                             self.rng))

    def read_scans(self, carriers: list[int], ranges: ArrayLike) -> None:
        """Every carrier's scan ``ranges (C, B)``: detected in one call, then kept."""
        prm = self.params
        if self.tap is not None:
            self.tap.scans(carriers, ranges)
        self._scans += 1
        dets = (detect_compiled if prm.backend == "compiled" else detect)(
            ranges, prm.laser, prm.detector)
        for c, det in zip(carriers, dets, strict=True):
            self._carrier(c).read_detections(self._scans, det)

    def exchange(self, k: int, carriers: list[int], talking: list[int],
                 hears: NDArray[np.bool_]) -> None:
        """Every talking carrier broadcasts at step ``k``; every agent receives what the
        radio delivers (``hears (C, C)`` in the carriers' order)."""
        now = {c: self._carrier(c).broadcast() for c in talking}
        if self.channel is None:
            row = {c: r for r, c in enumerate(carriers)}
            heard = hears.tolist()  # rows of Python bools: cheaper to index pair by pair
            for i, agent in self.agents.items():
                hi = heard[row[i]]
                agent.held = {j: now[j] for j in talking if j != i and hi[row[j]]}
            return
        for i, got in deliver_lossy(self.channel, self.stations, self.rng, k, carriers,
                                    hears, now, self.sent, self.agents).items():
            self.agents[i].held = got

    def localize(self, targets_only: bool = False) -> None:
        """Every agent's filter steps in one batch, then every agent's registrations."""
        self._estimates.clear()
        jobs: list[Advance] = []
        news = []
        for agent in self.agents.values():
            j, n = agent.news()
            jobs += j
            news.append((agent, n))
        advance_filters(jobs, self.params.ekf, self.params.backend)
        for agent, n in news:
            agent.register(n)

    def new_dominants(self, seen: dict[tuple[int, int], int]
                      ) -> dict[int, dict[tuple[int, int], NDArray[np.float64]]]:
        """As :meth:`~encircle_core.sim.onboard.Agents.new_dominants`."""
        out: dict[int, dict[tuple[int, int], NDArray[np.float64]]] = {}
        for i, agent in self.agents.items():
            loc = agent.localizer
            for j, f in loc.filters.items():
                m = loc.at.get(j)
                if m is None or seen.get((i, j)) == m:
                    continue
                seen[(i, j)] = m
                out.setdefault(m, {})[(i, j)] = f.x[int(f.logw.argmax())].copy()
        return out

    def identify(self, scanned: bool) -> None:
        """Silent target: at a scan every agent updates its candidate tracks
        (:meth:`~encircle_core.sim.robot_agent.Agent.identify`); nothing otherwise."""
        if not scanned:
            return
        self._estimates.clear()
        for agent in self.agents.values():
            agent.identify()

    def frame_rotations(self, rids: list[int]) -> NDArray[np.float64]:
        """``(n, n)`` orientation of robot b's odometric frame in robot a's (NaN when a
        cannot tell), as :meth:`~encircle_core.sim.onboard.Agents.frame_rotations`:
        every agent offers its locks its estimates from the robots' frame messages, then
        in the robots' order each takes the consensus of its locks and those of the
        teammates it hears (as they stand then: an earlier robot's correction of its own
        lock is seen by the later ones). Unchanged inputs give the last answer (the
        reference's cache, which skips the consensus and its corrections)."""
        agents = [self.agents[i] for i in rids]
        sent = {i: a.frame_message() for i, a in zip(rids, agents, strict=True)}
        for a in agents:
            a.offer_rotations(sent)
        has = [sent[i].target is not None for i in rids]
        key = (tuple(rids), tuple(not h for h in has), tuple(tuple(a.held) for a in agents),
               tuple(-1 if a.frames is None else a.frames.version for a in agents))
        if self._rotations is not None and self._rotations[0] == key:
            return self._rotations[1].copy()
        n = len(rids)
        out = np.full((n, n), np.nan)
        col = {i: b for b, i in enumerate(rids)}
        for a, (i, agent) in enumerate(zip(rids, agents, strict=True)):
            out[a, a] = 0.0
            if not has[a]:
                continue
            heard = agent.held
            got = agent.rotations({k: self.agents[k].locks() for k, h in zip(rids, has,
                                                                           strict=True)
                                   if h and k != i and k in heard})
            for j, value in got.items():
                b = col.get(j)
                if b is not None and b != a:
                    out[a, b] = value
        self._rotations = (key, out.copy())
        return out

    def _estimate(self, rid: int) -> tuple[tuple[int, Pose3] | None, int]:
        """Agent ``rid``'s target estimate and hypothesis count, kept until the filters
        change (the steps between scans ask for them again)."""
        got = self._estimates.get(rid)
        if got is None:
            agent = self.agents[rid]
            got = self._estimates[rid] = (agent.target_estimate(), agent.hypotheses())
        return got

    def hypothesis_counts(self, rids: list[int]) -> NDArray[np.float64]:
        """``(n,)`` how many hypotheses each robot's filters hold in all."""
        return np.array([float(self._estimate(r)[1]) if r in self.agents else 0.0
                         for r in rids])

    def pose_in_target_frame(self, rid: int) -> NDArray[np.float64] | None:
        """Robot ``rid``'s estimate of its own pose in the target's frame."""
        agent = self.agents.get(rid)
        return None if agent is None else agent.pose_in_target_frame()

    def poses_in_target_frame(self, rids: list[int]) -> NDArray[np.float64]:
        """``(n, 3)`` robots ``rids``' estimates of their poses in the target's frame
        (NaN rows: no estimate), stacked once."""
        rows = []
        for rid in rids:
            agent = self.agents.get(rid)
            q = None if agent is None else agent.pose_from_estimate(
                agent.estimate_to_steer_by(self._estimate(rid)[0]))
            rows.append(_NO_POSE if q is None else q)
        return np.array(rows, dtype=float).reshape(-1, 3)

    def poses_about_silent_target(self, rids: list[int]) -> NDArray[np.float64]:
        """``(n, 3)`` robots ``rids``' poses in their target frames (NaN rows: none yet),
        stacked once."""
        rows = []
        for rid in rids:
            agent = self.agents.get(rid)
            q = None if agent is None else agent.pose_about_silent_target3()
            rows.append(_NO_POSE if q is None else q)
        return np.array(rows, dtype=float).reshape(-1, 3)
