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

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.localization.bank import Advance, advance_filters
from encircle_core.localization.se2 import Pose3, compose3, inverse3
from encircle_core.sensing.compiled import detect_compiled
from encircle_core.sensing.detector import Detections, detect
from encircle_core.sim.agent import TARGET, AgentParams
from encircle_core.sim.onboard import Localizer

__all__ = ["Broadcast", "Carrier", "Agent", "ZERO_POSE", "fold3"]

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


@dataclass(frozen=True)
class Broadcast:
    """What a carrier's radio sends every control step (and what an inbox holds).

    Attributes
    ----------
    sender
        The carrier's id (:data:`~encircle_core.sim.agent.TARGET` for the target).
    scan
        Index of its latest scan (-1: none yet); scans are counted from the run's start,
        one every laser period, the same index on every carrier.
    detections
        Its detections in that scan (None without a scan).
    first
        Scan index of ``increments[0]``.
    increments
        Its odometry between consecutive scans, ``U(first) .. U(scan)`` (``U(s)``: from
        scan s-1 to scan s), the last ``history`` of them.
    partial
        Its odometry accumulated since scan ``scan`` (None: none since).
    """

    sender: int
    scan: int
    detections: Detections | None
    first: int
    increments: tuple[Pose3, ...]
    partial: Pose3 | None

    def increment(self, s: int, oldest: int) -> Pose3 | None:
        """``U(s)`` if this message carries it and ``s >= oldest``, else None."""
        if s < oldest or s < self.first or s > self.scan:
            return None
        return self.increments[s - self.first]


class Carrier:
    """A marker carrier's sensing and radio: odometry since its last scan, its scans'
    detections and increments over the last ``history`` scans, its broadcast."""

    def __init__(self, cid: int, params: AgentParams, history: int = 20) -> None:
        self.id = cid
        self.params = params
        self.history = history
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
        scan (``U(m)``), and forget scan ``m - history``."""
        self.detections[m] = det
        self.increments[m] = ZERO_POSE if self.partial is None else self.partial
        self.partial = None
        self.detections.pop(m - self.history, None)
        self.increments.pop(m - self.history, None)
        self.last_scan = m
        # scans come one by one, oldest first: the dict holds first..m in order
        self._sent = (next(iter(self.increments)), tuple(self.increments.values()))

    def read_scan(self, m: int, ranges: ArrayLike) -> Detections:
        """Detect the markers in scan ``m``'s ``ranges (B,)`` and keep them."""
        prm = self.params
        rows = np.asarray(ranges, dtype=float).reshape(1, -1)
        det = (detect_compiled if prm.backend == "compiled" else detect)(
            rows, prm.laser, prm.detector)[0]
        self.read_detections(m, det)
        return det

    def broadcast(self) -> Broadcast:
        """This step's message: the latest scan's detections and the increments."""
        first, incs = self._sent
        return Broadcast(self.id, self.last_scan, self.detections.get(self.last_scan),
                         first, incs, self.partial)

    def motion_since(self, f: int) -> Pose3:
        """Own motion since scan ``f``: the increments after it and the partial."""
        if self.last_scan < f:
            return ZERO_POSE
        parts = [self.increments[s] for s in range(f + 1, self.last_scan + 1)
                 if s in self.increments]
        if self.partial is not None:
            parts.append(self.partial)
        return fold3(parts)


def _message_motion(msg: Broadcast | None, f: int, oldest: int) -> Pose3:
    """A carrier's motion since scan ``f`` as its message tells (increments not older
    than ``oldest``, then the partial)."""
    if msg is None or msg.scan < f:
        return ZERO_POSE
    parts = [u for s in range(f + 1, msg.scan + 1)
             if (u := msg.increment(s, oldest)) is not None]
    if msg.partial is not None:
        parts.append(msg.partial)
    return fold3(parts)


class Agent(Carrier):
    """One robot's on-board software: a :class:`Carrier` with a mutual localizer.

    Its inputs are its own scan ranges and odometry readings and the broadcasts it
    received (:meth:`receive`); its outputs its broadcast and its estimate of its pose in
    the target's frame. The team's agents are advanced in one batch by
    :class:`~encircle_core.sim.team.Team`; :meth:`localize` is the same for one agent.
    """

    def __init__(self, rid: int, params: AgentParams, history: int = 20) -> None:
        super().__init__(rid, params, history)
        self.localizer = Localizer(params)
        self.held: dict[int, Broadcast] = {}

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
            if f is not None:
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
        for j, m, own, det_j, respawn in news:
            self.localizer.register(j, m, own, det_j, respawn)

    def localize(self) -> None:
        """Bring the filters up to the news held (:meth:`news`, the filter steps, then
        :meth:`register`)."""
        jobs, news = self.news()
        advance_filters(jobs, self.params.ekf, self.params.backend)
        self.register(news)

    def pose_in_target_frame(self) -> NDArray[np.float64] | None:
        """The own pose ``(x, y, theta)`` in the target's frame: the inverse of the
        dominant hypothesis on the target, moved by both carriers' motion since the
        filter's scan; None without a filter on the target."""
        bank = self.localizer.filters.get(TARGET)
        if bank is None:
            return None
        f = self.localizer.at[TARGET]
        est = tuple(bank.x[int(np.argmax(bank.logw))].tolist())
        a_i = self.motion_since(f)
        a_t = _message_motion(self.held.get(TARGET), f, self._oldest())
        q = inverse3(compose3(compose3(inverse3(a_i), est), a_t))
        return np.array(q)

    def hypotheses(self) -> int:
        """How many hypotheses its filters hold in all."""
        return sum(len(f.x) for f in self.localizer.filters.values())
