"""One robot's on-board software as one object: its sensors' history, what it holds of
its teammates' messages, and its mutual localizer (docs/architecture.md, "One robot's
software").

:class:`Carrier` is what every marker carrier that scans and talks runs (a robot, or the
cooperating target): it composes its odometry between scans, detects markers in its
scans and broadcasts a :class:`Broadcast`. :class:`Agent` is a robot's: a carrier with a
:class:`~encircle_core.sim.onboard.Localizer` (one multi-EKF per carrier it tracks) fed
only by its own readings and the broadcasts in its inbox; it shares no mutable state with
any other agent. The numbers are those of :class:`~encircle_core.sim.onboard.Agents`
(the reference, which keeps every carrier's history in shared dicts): the same
operations in the same order, on poses kept as tuples of floats.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.control.geometry import polar_of_pose
from encircle_core.errors import ConfigError
from encircle_core.localization.bank import Advance, advance_filters
from encircle_core.localization.chaining import (
    TargetEstimate,
    chained_estimate,
    confirmed_teammates,
    dominant_filter,
)
from encircle_core.localization.phase_frames import FrameLocks, consensus, offer_rotation
from encircle_core.localization.se2 import Pose3, compose3, inverse3
from encircle_core.localization.target import TargetParams, TargetTracker
from encircle_core.sensing.compiled import detect_compiled
from encircle_core.sensing.detector import Detections, detect
from encircle_core.sim import search
from encircle_core.sim.agent import TARGET, AgentParams, scan_steps
from encircle_core.sim.agent_control import RobotController
from encircle_core.sim.messages import (
    STOP,
    Broadcast,
    Command,
    FrameMessage,
    Message,
    PhaseMessage,
)
from encircle_core.sim.onboard import Localizer

if TYPE_CHECKING:
    from encircle_core.sim.scenario import Scenario

__all__ = ["Carrier", "Agent", "ZERO_POSE", "fold3"]

ZERO_POSE: Pose3 = (0.0, 0.0, 0.0)


def fold3(increments: Sequence[Pose3]) -> Pose3:
    """``u_1 (+) u_2 (+) ...`` of tuple poses (the zero pose for none), as
    :func:`~encircle_core.sim.onboard.fold`."""
    if not increments:
        return ZERO_POSE
    out = increments[0]
    for u in increments[1:]:
        out = compose3(out, u)
    return out


class Carrier:
    """A marker carrier's sensing and radio: odometry since its last scan, its scans'
    detections and increments over the last ``history`` scans, its broadcast."""

    def __init__(self, cid: int, params: AgentParams, history: int = 20,
                 scan_period: float | None = None) -> None:
        self.id = cid
        self.params = params
        self.history = history
        self.scan_period = params.laser.period if scan_period is None else scan_period
        self.last_scan = -1
        self.partial: Pose3 | None = None
        self.detections: dict[int, Detections] = {}
        self.increments: dict[int, Pose3] = {}
        self._sent: tuple[int, tuple[Pose3, ...]] = (0, ())

    def read_odometry(self, reading: Pose3) -> None:
        """Compose one control step's odometry reading ``(dx, dy, dtheta)`` (three
        floats) into the partial."""
        self.partial = compose3(ZERO_POSE if self.partial is None else self.partial,
                                reading)

    def read_detections(self, m: int, det: Detections) -> None:
        """Keep scan ``m``'s detections with the odometry accumulated since the previous
        scan (``U(m)``), and forget scan ``m - history``. After a missed scan (a real-time
        step whose scan came too late) the increments start again at ``m``: the ones
        before cannot be composed across the gap, so what it sends stays ``U(first..m)``
        without a hole."""
        if m != self.last_scan + 1:
            self.increments.clear()
            for s in [s for s in self.detections if s <= m - self.history]:
                del self.detections[s]
        self.detections[m] = det
        self.increments[m] = ZERO_POSE if self.partial is None else self.partial
        self.partial = None
        self.detections.pop(m - self.history, None)
        self.increments.pop(m - self.history, None)
        self.last_scan = m
        # the dict holds first..m in order (restarted at a gap)
        self._sent = (next(iter(self.increments)), tuple(self.increments.values()))

    def read_scan(self, m: int, ranges: ArrayLike) -> Detections:
        """Detect the markers in scan ``m``'s ``ranges (B,)`` and keep them."""
        prm = self.params
        rows = np.asarray(ranges, dtype=float).reshape(1, -1)
        det = (detect_compiled if prm.backend == "compiled" else detect)(
            rows, prm.laser, prm.detector)[0]
        self.read_detections(m, det)
        return det

    @classmethod
    def from_scenario(cls, scenario: Scenario, cid: int) -> Carrier:
        """Carrier ``cid``'s sensing as ``scenario`` configures it (the cooperating
        target's: ``cid`` :data:`~encircle_core.sim.agent.TARGET`)."""
        from encircle_core.sim.sensing_config import agent_params

        params = agent_params(scenario.localization)
        return cls(cid, params, scan_period=scan_steps(params, scenario.dt) * scenario.dt)

    def sense(self, t: float, scan: ArrayLike | None = None,
              odometry: Pose3 | ArrayLike | None = None) -> Broadcast:
        """Round 1 of a period: read the odometry over the last period (three floats) and
        the scan taken at ``t`` (ranges ``(B,)``; its index ``round(t / scan_period)``;
        None between scans); return this period's broadcast."""
        u, ranges, m = self._readings(t, scan, odometry)
        if u is not None:
            self.read_odometry(u)
        if ranges is not None:
            self.read_scan(m, ranges)
        return self.broadcast()

    def _readings(self, t: float, scan: ArrayLike | None, odometry: Pose3 | ArrayLike | None
                  ) -> tuple[Pose3 | None, NDArray[np.float64] | None, int]:
        """The readings of :meth:`sense`, checked: every problem in one ConfigError line."""
        problems = []
        finite_t = isinstance(t, int | float | np.integer | np.floating) and \
            math.isfinite(float(t))
        if not finite_t:
            problems.append(f"t must be a finite number of seconds, got {t!r}")
        u = _floats(odometry)
        if odometry is not None and (u is None or u.shape != (3,) or not np.isfinite(u).all()):
            problems.append(f"odometry must be 3 finite numbers (dx, dy, dtheta), got "
                            f"{odometry!r}")
        ranges, m = _floats(scan), -1
        if scan is not None:
            beams = self.params.laser.n_beams
            if ranges is None or ranges.shape != (beams,):
                got = repr(scan) if ranges is None else f"shape {ranges.shape}"
                problems.append(f"scan must be {beams} ranges, got {got}")
            if finite_t:
                m = int(round(float(t) / self.scan_period))
                if m <= self.last_scan:
                    problems.append(f"scan at t={t} (index {m}) is not newer than the "
                                    f"last one (index {self.last_scan})")
        if problems:
            raise ConfigError(f"carrier {self.id}: " + "; ".join(problems))
        return (None if u is None else tuple(u.tolist())), ranges, m  # type: ignore[return-value]

    def broadcast(self) -> Broadcast:
        """This step's message: the latest scan's detections, the increments and its
        target estimate (:meth:`sent_estimate`)."""
        first, incs = self._sent
        return Broadcast(self.id, self.last_scan, self.detections.get(self.last_scan),
                         first, incs, self.partial, self.sent_estimate())

    def sent_estimate(self) -> TargetEstimate | None:
        """The target estimate it broadcasts: none for a carrier without a localizer."""
        return None

    def motion_since(self, f: int) -> Pose3:
        """Own motion since scan ``f``: the increments after it and the partial."""
        parts = self._scan_parts(f)
        return ZERO_POSE if parts is None else _then(parts, self.partial)

    def _scan_parts(self, f: int) -> list[Pose3] | None:
        """The increments after scan ``f`` (None when ``f`` is ahead of the last scan)."""
        if self.last_scan < f:
            return None
        return [self.increments[s] for s in range(f + 1, self.last_scan + 1)
                if s in self.increments]


def _floats(value: object) -> NDArray[np.float64] | None:
    """``value`` as a float array, None when it is None or not numbers."""
    if value is None:
        return None
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None


def _check_messages(agent: int, messages: Sequence[object], kind: type, what: str) -> None:
    """Every message must be a ``kind`` (or None for phases): one ConfigError line."""
    bad = sorted({type(m).__name__ for m in messages
                  if not isinstance(m, kind) and not (m is None and kind is PhaseMessage)})
    if bad:
        raise ConfigError(f"agent {agent}: {what} must hold {kind.__name__} messages, got "
                          f"{', '.join(bad)}")


def _then(parts: Sequence[Pose3], partial: Pose3 | None) -> Pose3:
    """``fold3(parts + [partial])``, ``partial`` left out when None."""
    return _then_folded(bool(parts), fold3(parts), partial)


def _then_folded(any_part: bool, folded: Pose3, partial: Pose3 | None) -> Pose3:
    """:func:`_then` from ``fold3(parts)`` (kept between scans) and whether ``parts``
    is empty: the same operations in the same order."""
    if partial is None:
        return folded
    return compose3(folded, partial) if any_part else partial


class Agent(Carrier):
    """One robot's on-board software: a :class:`Carrier` with a mutual localizer and,
    when given one, its controller.

    Its inputs are its own scan ranges and odometry readings and the broadcasts it
    received; its outputs its broadcasts and its wheel command. A control period is three
    rounds of the radio (the ideal radio delivers within the period, so a robot acts on
    its teammates' current scans and phases, as the simulation loop's robots do):

    1. :meth:`sense` ``(t, scan, odometry) -> Broadcast``: read the odometry of the
       last period and the scan (None between scans); what it sends of them.
    2. :meth:`plan` ``(inbox) -> PhaseMessage | None``: localize with the broadcasts
       received; with a belief of its pose in the target's frame its exosystem runs
       (starting at the first), and it sends its reference phase.
    3. :meth:`act` ``(phases) -> Command``: the controller's period from the phases
       received (without a belief: still, then turning in place to search,
       :mod:`encircle_core.sim.search`).

    The team's agents are localized in one batch by :class:`~encircle_core.sim.team.Team`
    (the loop's own controller then acts for them); :meth:`localize` is the same for one.
    """

    def __init__(self, rid: int, params: AgentParams, history: int = 20,
                 controller: RobotController | None = None,
                 scan_period: float | None = None, target: TargetParams | None = None,
                 lag: int = 0) -> None:
        super().__init__(rid, params, history, scan_period)
        self.localizer = Localizer(params)
        self.held: dict[int, Broadcast] = {}
        self.controller = controller
        self.belief: NDArray[np.float64] | None = None
        #: seconds without a belief, counted in :meth:`act` (:mod:`encircle_core.sim.search`)
        self.waited = 0.0
        #: the increments behind the pose in the target's frame, kept until a scan or a
        #: filter step changes them (the key, the sender's increments, own, the sender's)
        self._scans_since: tuple | None = None  # type: ignore[type-arg]
        #: a silent target's software (None while the target cooperates): the candidate
        #: tracks, the phase-frame locks, the odometric pose Q at each scan kept, the
        #: teammates' views by scan, the filter scan last offered per teammate
        self.tracker = None if target is None else TargetTracker(target, params.marker.offset)
        self.frames = None if target is None else FrameLocks(params.frames)
        self.lag = lag
        self.odometric: dict[int, Pose3] = {}
        self.views: dict[int, dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]]] = {}
        self.offered: dict[int, int] = {}
        self._frame_sent: tuple[int, tuple[Pose3, ...]] = (0, ())

    @classmethod
    def from_scenario(cls, scenario: Scenario, rid: int) -> Agent:
        """Robot ``rid``'s software as ``scenario`` configures it (sensing, filters,
        planner, tracker, wheels; scans every ``round(period / dt)`` control steps).

        Raises
        ------
        ConfigError
            For a silent target: its phase frames need the teammates' locks taken after
            this period's offers, a fourth radio round that :meth:`sense`, :meth:`plan`
            and :meth:`act` do not have (:class:`~encircle_core.sim.team.Team` runs it).
        """
        from encircle_core.sim.sensing_config import agent_params

        if not scenario.target.cooperating:
            raise ConfigError(f"agent {rid}: a silent target (target.cooperating: false) "
                              "runs on the batched ec.Team only: its phase frames need a "
                              "fourth radio round that sense, plan and act do not have")
        params = agent_params(scenario.localization)
        gains = scenario.robot_gains([rid])  # its own, as (1,) arrays when per robot
        control = RobotController(rid, gains, scenario.tracker.gains, scenario.robot.params,
                                  scenario.dt, scenario.planner.forcing.get(rid, 0.0))
        return cls(rid, params, controller=control,
                   scan_period=scan_steps(params, scenario.dt) * scenario.dt)

    def plan(self, inbox: Mapping[int, Broadcast] | Sequence[Broadcast]
             ) -> PhaseMessage | None:
        """Round 2: localize with ``inbox``; the belief starts or stops the exosystem;
        return the reference phase to broadcast (None without a belief)."""
        msgs = list(inbox.values() if isinstance(inbox, Mapping) else inbox)
        _check_messages(self.id, msgs, Broadcast, "the inbox")
        self.receive(msgs)
        self.localize()
        self.belief = self.pose_in_target_frame()
        ctl = self._controller()
        if self.belief is None:
            ctl.stop()
        elif ctl.state is None:
            ctl.start(polar_of_pose(self.belief[None, :])[0])
        return ctl.message()

    def act(self, phases: Sequence[PhaseMessage | None]) -> Command:
        """Round 3: the wheel command over the coming period, from the phases heard."""
        ctl = self._controller()
        _check_messages(self.id, list(phases), PhaseMessage, "phases")
        self.waited = search.waited(self.waited, self.belief is None, ctl.dt)
        if self.belief is None:  # still, then turning in place (the loop's rule)
            turn = search.turn_rate(self.waited, self.params.search)
            return STOP if turn == 0.0 else Command(0.0, turn)
        return ctl.act(self.belief, [p for p in phases if p is not None])

    def step(self, t: float, scan: ArrayLike | None, odometry: Pose3 | ArrayLike | None,
             inbox: Sequence[Message]) -> tuple[Command, Message]:
        """One period with one radio round, for a radio that delivers by the next period
        (a middleware in real time): the three rounds on the messages received since the
        last period (``inbox``: the teammates' latest), returning the wheel command and
        the message to send (this period's broadcast, and the reference phase for the
        next period). With such a radio each robot acts on its teammates' data one
        period old; :meth:`sense`, :meth:`plan` and :meth:`act` are the lockstep form
        that reproduces the simulation's ideal radio."""
        msgs = list(inbox)
        _check_messages(self.id, msgs, Message, "the inbox")
        _check_messages(self.id, [m.localization for m in msgs], Broadcast, "the inbox")
        _check_messages(self.id, [m.phase for m in msgs], PhaseMessage, "phases")
        sent = self.sense(t, scan, odometry)
        self.plan([m.localization for m in msgs])
        command = self.act([m.phase for m in msgs])
        return command, Message(self.id, sent, self._controller().message())

    def _controller(self) -> RobotController:
        if self.controller is None:
            raise ConfigError(f"agent {self.id} has no controller (Agent.from_scenario "
                              "gives one)")
        return self.controller

    def receive(self, inbox: Mapping[int, Broadcast] | Sequence[Broadcast]) -> None:
        """Hold the broadcasts received this step (the newest of every sender heard; a
        sender not in the inbox is not heard)."""
        msgs = inbox.values() if isinstance(inbox, Mapping) else inbox
        self.held = {b.sender: b for b in msgs if b.sender != self.id}

    def _oldest(self) -> int:
        """The oldest scan still usable: the last ``history`` scans (as the sender keeps)."""
        return self.last_scan - self.history + 1

    def _span(self, msg: Broadcast, f: int, m: int) -> tuple[Pose3 | None, Pose3 | None]:
        """Own and the sender's increments composed over scans f+1..m (None on a gap)."""
        oldest = self._oldest()
        own = [self.increments.get(s) for s in range(f + 1, m + 1)]
        theirs = [msg.increment(s, oldest) for s in range(f + 1, m + 1)]
        return (None if None in own else fold3(own),  # type: ignore[arg-type]
                None if None in theirs else fold3(theirs))  # type: ignore[arg-type]

    def news(self) -> tuple[list[Advance], list[tuple[int, int, Detections, Detections,
                                                        bool]]]:
        """The filter steps this agent's inbox calls for (steps 1-2 of
        :mod:`encircle_core.localization.bank`), and the registrations that follow."""
        prm, loc = self.params, self.localizer
        held = self.held if prm.track_robots else {
            j: b for j, b in self.held.items() if j == TARGET}
        for j in list(loc.filters):
            if j not in held:
                loc.drop(j)
        jobs: list[Advance] = []
        news = []
        oldest = self._oldest()
        for j, msg in held.items():
            m = msg.scan
            f = loc.at.get(j)
            own = self.detections.get(m)
            if m < 0 or (f is not None and m <= f) or own is None:
                continue
            if m < oldest or msg.detections is None:
                continue
            u_own = u_j = None
            if f is not None and m == f + 1:  # one scan on: _span's fold of one each
                u_own, u_j = self.increments.get(m), msg.increment(m, oldest)
            elif f is not None:
                u_own, u_j = self._span(msg, f, m)
            job = loc.prepare(j, m, own, msg.detections, u_own, u_j,
                              (self.id, m, -1 if f is None else f))
            if job is not None:
                jobs.append(job)
            respawn = prm.respawn_every > 0 and m % prm.respawn_every == 0
            news.append((j, m, own, msg.detections, respawn))
        return jobs, news

    def register(self, news: Sequence[tuple[int, int, Detections, Detections, bool]]
                 ) -> None:
        """Register (or respawn into) the filters of the news, after the filter steps."""
        loc = self.localizer
        for j, m, own, det_j, respawn in news:
            loc.register(j, m, own, det_j, respawn)
            if self.tracker is not None and loc.at.get(j) == m and \
                    loc.travel.get(j, 0.0) >= self.tracker.params.confirm_travel:
                self.views.setdefault(m, {})[j] = (loc.filters[j].dominant()[0], det_j.points)

    def localize(self) -> None:
        """Bring the filters up to the news held (:meth:`news`, the filter steps, then
        :meth:`register`)."""
        jobs, news = self.news()
        advance_filters(jobs, self.params.ekf, self.params.backend)
        self.register(news)

    def pose_in_target_frame(self) -> NDArray[np.float64] | None:
        """The own pose ``(x, y, theta)`` in the target's frame: the inverse of the
        dominant hypothesis on the target (without that filter, of the estimate through a
        teammate, :meth:`chained_estimate`), moved by both carriers' motion since the
        estimate's scan; None without either."""
        q = self.pose_in_target_frame3()
        return None if q is None else np.array(q)

    def pose_in_target_frame3(self) -> Pose3 | None:
        """:meth:`pose_in_target_frame` as a tuple of floats (the team stacks them)."""
        return self.pose_from_estimate(self.estimate_to_steer_by(self.target_estimate()))

    def estimate_to_steer_by(self, own: tuple[int, Pose3] | None
                             ) -> tuple[int, Pose3] | None:
        """``own`` (:meth:`target_estimate`), or without it the estimate through a
        teammate (:meth:`chained_estimate`): what :meth:`pose_from_estimate` moves."""
        if own is not None:
            return own
        chained = self.chained_estimate()
        return None if chained is None else (chained.scan, chained.pose)

    def sent_estimate(self) -> TargetEstimate | None:
        """Its estimate of the target as it stands (hop 0 from its own filter on the
        target, else :meth:`chained_estimate`): what it broadcasts, before this period's
        filter steps."""
        own = self.target_estimate()
        return self.chained_estimate() if own is None else TargetEstimate(*own, 0)

    def chained_estimate(self) -> TargetEstimate | None:
        """The target estimate through a teammate it holds a filter on
        (:func:`~encircle_core.localization.chaining.chained_estimate`, from the
        teammates' broadcasts it holds), or None (also with a silent target, which it
        identifies by itself). Use it only without a filter on the target."""
        prm = self.params.chaining
        if self.tracker is not None or prm.max_hops <= 0:
            return None
        loc, held, oldest = self.localizer, self.held, self._oldest()

        def filter_on(j: int) -> tuple[int, Pose3, float]:
            return dominant_filter(loc.filters, loc.at, j)

        def estimate_of(j: int) -> TargetEstimate | None:
            msg = held.get(j)
            return None if msg is None else msg.estimate

        def increments_of(j: int, scans: range) -> list[Pose3] | None:
            parts = [held[j].increment(s, oldest) for s in scans]
            return None if None in parts else parts  # type: ignore[return-value]

        def target_increments(scans: range) -> list[Pose3]:
            msg = held.get(TARGET)
            return [] if msg is None else [u for s in scans
                                           if (u := msg.increment(s, oldest)) is not None]

        return chained_estimate(confirmed_teammates(loc.filters, loc.travel, TARGET, prm),
                                filter_on,
                                estimate_of, increments_of, target_increments, prm)

    def target_estimate(self) -> tuple[int, Pose3] | None:
        """The scan of the filter on the target and its dominant hypothesis (None without
        that filter); only the filter steps, registrations and drops change it."""
        bank = self.localizer.filters.get(TARGET)
        if bank is None:
            return None
        return self.localizer.at[TARGET], tuple(bank.x[int(bank.logw.argmax())].tolist())

    def pose_from_estimate(self, estimate: tuple[int, Pose3] | None) -> Pose3 | None:
        """:meth:`pose_in_target_frame3` from :meth:`target_estimate` (which the team
        keeps between its filter steps)."""
        if estimate is None:
            return None
        f, est = estimate
        msg = self.held.get(TARGET)
        oldest = self._oldest()
        key = (f, self.last_scan, oldest, None if msg is None else msg.scan,
               None if msg is None else msg.first)
        cached = self._scans_since
        if cached is None or cached[0] != key or (
                msg is not None and cached[1] is not msg.increments):
            own = self._scan_parts(f)
            theirs = None if msg is None or msg.scan < f else [
                u for s in range(f + 1, msg.scan + 1)
                if (u := msg.increment(s, oldest)) is not None]
            cached = (key, None if msg is None else msg.increments,
                      None if own is None else (bool(own), fold3(own)),
                      None if theirs is None else (bool(theirs), fold3(theirs)))
            self._scans_since = cached
        _, _, own_fold, their_fold = cached
        a_i = ZERO_POSE if own_fold is None else _then_folded(*own_fold, self.partial)
        a_t = ZERO_POSE if their_fold is None else _then_folded(
            *their_fold, msg.partial)  # type: ignore[union-attr]
        return inverse3(compose3(compose3(inverse3(a_i), est), a_t))

    def hypotheses(self) -> int:
        """How many hypotheses its filters hold in all."""
        return sum(len(f.x) for f in self.localizer.filters.values())

    # --- a silent target (docs/architecture.md, "One robot's software") -------------

    def read_detections(self, m: int, det: Detections) -> None:
        """As :meth:`Carrier.read_detections`; with a silent target also the odometric
        pose ``Q(m) = Q(previous scan) (+) U(m)`` (``U(m)`` alone when the previous scan
        is gone), over the last ``history`` scans."""
        last = self.last_scan
        super().read_detections(m, det)
        if self.tracker is None:
            return
        q = self.odometric
        prev = q.get(last)
        u = self.increments[m]
        q[m] = u if prev is None else compose3(prev, u)
        q.pop(m - self.history, None)
        self._frame_sent = (next(iter(q)), tuple(q.values()))

    def identify(self) -> None:
        """Update the candidate tracks with the scan its teammates' views have reached
        (its latest, or ``lag`` scans back under radio delay), then forget older views
        (:class:`~encircle_core.localization.target.TargetTracker`)."""
        if self.tracker is None:
            return
        m = self.last_scan - self.lag
        own = self.detections.get(m)
        q = self.odometric.get(m)
        if own is None or q is None:
            return
        views = self.views
        self.tracker.update(m, self.id, np.array(q), own.points, views.pop(m, {}))
        for old in [s for s in views if s < m]:
            del views[old]

    def target(self) -> NDArray[np.float64] | None:
        """The locked silent target's position in its odometric frame F, or None."""
        return None if self.tracker is None else self.tracker.target()

    def odometric_pose(self) -> Pose3 | None:
        """Its pose now in its odometric frame F (its pose at its join), None before a
        scan."""
        q = self.odometric.get(self.last_scan)
        if q is None:
            return None
        return q if self.partial is None else compose3(q, self.partial)

    def pose_about_silent_target3(self) -> Pose3 | None:
        """Its pose in its target frame (F's axes, centred at the identified target) as
        floats, None before it has locked on a target."""
        tgt = self.target()
        q = self.odometric_pose()
        if tgt is None or q is None:
            return None
        return (q[0] - float(tgt[0]), q[1] - float(tgt[1]), q[2])

    def frame_message(self) -> FrameMessage:
        """What it tells its teammates for the phase frames: its target in F and its
        odometric poses over the scans it keeps."""
        first, poses = self._frame_sent
        tgt = self.target()
        if tgt is not None:
            tgt.setflags(write=False)
        return FrameMessage(self.id, tgt, first, poses)

    def offer_rotations(self, teammates: Mapping[int, FrameMessage]) -> None:
        """One estimate of ``R_ij`` per teammate j per new scan of its filter on j to its
        locks: ``theta(Q_i) + theta(X_ij) - theta(Q_j)``, ``X_ij`` the heaviest
        hypothesis that maps j's target onto its own within ``tol``, if it weighs at
        least ``dominance`` (else a miss). ``teammates``: the frame messages of the
        robots it converts phases for (in their order), its own among them."""
        tgt = self.target()
        if self.frames is None or tgt is None or self.tracker is None:
            return
        prm, loc, locks = self.params.frames, self.localizer, self.frames
        for j, msg in teammates.items():
            f = loc.at.get(j)
            if j == self.id or f is None or msg.target is None or self.offered.get(j) == f:
                continue
            self.offered[j] = f
            qa, qb = self.odometric.get(f), msg.odometric_at(f)
            if qa is None or qb is None or \
                    loc.travel.get(j, 0.0) < self.tracker.params.confirm_travel:
                continue
            bank = loc.filters[j]
            offer_rotation(locks, j, bank.x, bank.weights, (np.array(qa), np.array(qb)),
                           (tgt, msg.target), prm)

    def locks(self) -> dict[int, float]:
        """A copy of its locked rotations ``{j: R_ij}`` (what it tells its teammates)."""
        return {} if self.frames is None else dict(self.frames.locked)

    def rotations(self, teammates_locks: Mapping[int, Mapping[int, float]]
                  ) -> dict[int, float]:
        """``{j: R_ij}``: the rotation of every teammate's odometric frame in its own
        that the most paths of locks agree on
        (:func:`~encircle_core.localization.phase_frames.consensus`), from its locks and
        ``teammates_locks`` (those of the teammates it hears that have a target); its
        own lock is corrected where strictly more paths disagree with it."""
        if self.frames is None or self.target() is None:
            return {}
        locks = {k: v for k, v in teammates_locks.items() if k != self.id}
        locks[self.id] = self.frames.locked  # consensus corrects its own in place
        return consensus(self.id, locks, self.params.frames.agree)

    def forget(self, rid: int) -> None:
        """Teammate ``rid`` left or joined again: its odometric frame is a new one."""
        if self.frames is not None:
            self.frames.drop(rid)
        self.offered.pop(rid, None)
