"""On-board estimation of the laser loop: every carrier's scans and odometry, what each
robot holds of the others' over the radio, and its mutual localizer (one multi-EKF per
carrier it tracks). The parameters and the choices are in :mod:`encircle_core.sim.agent`.

Messages (``radio`` of the scenario)
    Every control step each talking carrier broadcasts its state: the index m of its
    latest scan, that scan's detections, the odometry increments U(s) between its scans
    s-1 and s for the last ``history`` scans, and the increment accumulated since scan m.
    The :class:`~encircle_core.sensing.radio.Channel` drops or delays it like a phase
    message (:mod:`encircle_core.sim.phase_radio`); robot i holds the newest it received
    from each carrier and forgets a carrier after ``radio.timeout``.
Filters under delay and loss
    Robot i keeps its own scans and increments. Its filter on j stands at some scan f;
    when i holds news of j (a scan m > f) and has its own scan m, it predicts with both
    composed increments U(f+1..m) and updates with both detection sets of scan m (or
    registers, without a filter). A gap longer than the history drops the filter (it is
    registered again). The estimate i acts on is the filter's, moved by i's increments
    since scan f and by the target's since f as far as i holds them. With the ideal radio
    everything is current (this is then the loop of the ideal disc: news at scan steps).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, NamedTuple, Protocol, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.localization.bank import Advance, advance_filters, register_pair, spawn_into
from encircle_core.localization.chaining import (
    TargetEstimate,
    chained_estimate,
    confirmed_teammates,
    dominant_filter,
)
from encircle_core.localization.multi_ekf import MultiEKF
from encircle_core.localization.phase_frames import (
    FrameLocks,
    FrameParams,
    consensus,
    offer_rotation,
)
from encircle_core.localization.se2 import Pose3, compose, inverse
from encircle_core.localization.target import TargetParams, TargetTracker
from encircle_core.sensing.compiled import detect_compiled, scan_compiled
from encircle_core.sensing.detector import Detections, detect
from encircle_core.sensing.laser import scan
from encircle_core.sensing.scene import MarkerParams, Scene, scene_segments
from encircle_core.sim.agent import NO_BODIES, TARGET, AgentParams, WorldBodies, odometry_readings

if TYPE_CHECKING:
    from encircle_core.sensing.radio import Channel

__all__ = ["Localizer", "Agents", "SensorTap", "deliver_lossy", "fold", "scene_of"]

_ZERO = np.zeros(3)
_Message = TypeVar("_Message")


def fold(increments: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """The composition ``u_1 (+) u_2 (+) ...`` (the zero pose for none; ``u_1`` for one)."""
    if not increments:
        return np.zeros(3)
    out = increments[0]
    for u in increments[1:]:
        out = compose(out, u)
    return out


def scene_of(scanners: NDArray[np.float64], bodies: WorldBodies, marker: MarkerParams
             ) -> Scene:
    """The scene the carriers scan: the markers of the scanning carriers (first, so that
    each skips its own), the silent markers and the posts of ``bodies``."""
    carriers = np.vstack([scanners, bodies.silent_markers]) if len(bodies.silent_markers) \
        else scanners
    if not len(bodies.posts):
        return scene_segments(carriers, marker)
    return scene_segments(carriers, marker, posts=bodies.posts,
                          post_side=bodies.post_sides, post_yaw=bodies.post_yaws)


def deliver_lossy(channel: Channel, stations: dict[int, int], rng: np.random.Generator,
                  k: int, carriers: list[int], hears: NDArray[np.bool_],
                  now: dict[int, _Message], sent: dict[int, dict[int, _Message]],
                  receivers: Iterable[int]) -> dict[int, dict[int, _Message]]:
    """What every receiver holds at step ``k`` over the lossy, delayed ``channel``.

    ``now`` (sender -> its message at step k) is kept in ``sent`` (sender -> step ->
    message, in place) as long as the channel can still deliver it; the channel steps on
    who reaches whom (``hears (C, C)`` in the carriers' order, from a talking sender),
    drawing its losses from ``rng``; each receiver holds, of every sender it heard, the
    message of the step the channel says it holds.
    """
    keep = channel.params.delay_steps + channel.params.timeout_steps + 1
    for c, msg in now.items():
        st = sent.setdefault(c, {})
        st[k] = msg
        st.pop(k - keep - 1, None)
    n = channel.n
    reach = np.zeros((n, n), dtype=bool)
    col = [stations[c] for c in carriers]
    talk = np.array([c in now for c in carriers])
    reach[np.ix_(col, col)] = hears & talk[None, :]
    held, heard = channel.step(k, reach, rng)
    out = {}
    for i in receivers:
        si = stations[i]
        got = {}
        for j in now:
            sj = stations[j]
            if j != i and heard[si, sj]:
                msg = sent.get(j, {}).get(int(held[si, sj]))
                if msg is not None:
                    got[j] = msg
        out[i] = got
    return out


class SensorTap(Protocol):
    """Sees what the carriers' sensors read, in the order the loop reads it (the ROS 2
    bag export records scans and odometry through it); it must not draw random numbers."""

    def odometry(self, carriers: list[int], readings: NDArray[np.float64]) -> None:
        """``(C, 3)`` odometry readings of ``carriers`` over one control step."""

    def scans(self, carriers: list[int], ranges: NDArray[np.float64]) -> None:
        """``(C, B)`` ranges of the scan every carrier just took."""

    def left(self, rid: int) -> None:
        """Robot ``rid`` was removed from the world."""


class _State(NamedTuple):
    """A carrier's broadcast state at one step (see the module notes)."""

    scan: int
    partial: NDArray[np.float64] | None
    estimate: TargetEstimate | None = None


class Localizer:
    """Robot i's mutual localizer: one :class:`MultiEKF` per carrier it tracks, and the
    scan each stands at."""

    def __init__(self, params: AgentParams) -> None:
        self.params = params
        self.filters: dict[int, MultiEKF] = {}
        self.at: dict[int, int] = {}
        self.travel: dict[int, float] = {}

    def drop(self, j: int) -> None:
        self.filters.pop(j, None)
        self.at.pop(j, None)
        self.travel.pop(j, None)

    def prepare(self, j: int, m: int, own: Detections, det: Detections,
                u_own: NDArray[np.float64] | None, u_j: NDArray[np.float64] | None,
                group: tuple[int, int, int]) -> Advance | None:
        """The step that brings the filter on j to scan ``m`` (predict with the
        increments, update with both detection sets; run for all pairs at once by
        :func:`~encircle_core.localization.bank.advance_filters`), or None without a
        filter. A gap in the history (``u_own`` or ``u_j`` None) drops the filter: it is
        registered afresh."""
        f = self.filters.get(j)
        if f is not None and (u_own is None or u_j is None):
            self.drop(j)
            return None
        if f is None:
            return None
        self.travel[j] = self.travel.get(j, 0.0) + float(np.hypot(*u_own[:2])
                                                         + np.hypot(*u_j[:2]))
        self.at[j] = m
        return Advance(f, u_own, u_j, own, det, group)

    def register(self, j: int, m: int, own: Detections, det: Detections, respawn: bool
                 ) -> None:
        """Register j's scan ``m`` against i's: start a filter on j without one, or spawn
        the hypotheses into it when ``respawn``."""
        prm = self.params
        f = self.filters.get(j)
        if f is not None and not (respawn and prm.spawn_weight > 0):
            return
        hyps = register_pair(own, det, prm.registration, prm.backend)
        if not hyps:
            return
        if f is None:
            self.filters[j] = MultiEKF.from_hypotheses(hyps, prm.ekf)
            self.at[j] = m
        else:
            spawn_into(f, hyps, prm.spawn_weight, prm.ekf, prm.backend)

    def estimate(self, j: int) -> tuple[NDArray[np.float64], int] | None:
        """Dominant pose of j in i's frame at the filter's scan, and that scan."""
        f = self.filters.get(j)
        return None if f is None else (f.dominant()[0], self.at[j])


class Agents:
    """The on-board stacks of all robots, and the target's sensor and radio.

    Parameters
    ----------
    params
        Sensing and localization parameters.
    rng
        The run's generator: laser noise and dropouts, odometry noise, message losses.
    bodies
        Extra bodies in the scans.
    channel, stations
        The radio channel and each carrier's station in it; None: the ideal radio (every
        message arrives in its step, to whoever is within range).
    history
        How many scans of increments (and odometric poses) a message carries.
    target
        None: the target cooperates (it scans and talks). Otherwise it is silent and each
        robot identifies it with these parameters (:mod:`encircle_core.localization.target`).
    lag
        Scans by which the identification waits for the teammates' views (the radio
        delay in scans).
    """

    def __init__(self, params: AgentParams, rng: np.random.Generator,
                 bodies: WorldBodies = NO_BODIES, channel: Channel | None = None,
                 stations: dict[int, int] | None = None, history: int = 20,
                 target: TargetParams | None = None, lag: int = 0) -> None:
        self.params = params
        self.target_params = target
        self.trackers: dict[int, TargetTracker] = {}
        self.views: dict[int, dict[int, dict[int, tuple[NDArray[np.float64],
                                                        NDArray[np.float64]]]]] = {}
        self.q_odo: dict[int, dict[int, NDArray[np.float64]]] = {}
        self.frame_params = params.frames
        self.frames: dict[int, FrameLocks] = {}
        self._offered: dict[tuple[int, int], int] = {}
        self._rotations: tuple[tuple, NDArray[np.float64]] | None = None
        self.lag = lag
        self.rng = rng
        self.bodies = bodies
        self.channel = channel
        self.stations = stations or {}
        self.history = history
        self.localizers: dict[int, Localizer] = {}
        self.partial: dict[int, NDArray[np.float64]] = {}
        self.scans: dict[int, dict[int, tuple[Detections, NDArray[np.float64]]]] = {}
        self.last_scan: dict[int, int] = {}
        self.states: dict[int, dict[int, _State]] = {}
        self.held: dict[int, dict[int, _State]] = {}
        self._scans = -1
        self.tap: SensorTap | None = None

    def join(self, rid: int) -> None:
        """Robot ``rid`` starts (again) with no filters and no history."""
        self.leave(rid)
        self.localizers[rid] = Localizer(self.params)
        if self.target_params is not None:
            self.trackers[rid] = TargetTracker(self.target_params, self.params.marker.offset)
            self.frames[rid] = FrameLocks(self.frame_params)

    def leave(self, rid: int) -> None:
        """Robot ``rid`` is removed from the world."""
        if self.tap is not None:
            self.tap.left(rid)
        for d in (self.localizers, self.partial, self.scans, self.last_scan, self.states,
                  self.held, self.trackers, self.views, self.q_odo, self.frames):
            d.pop(rid, None)
        for locks in self.frames.values():
            locks.drop(rid)
        self._offered = {k: v for k, v in self._offered.items() if rid not in k}
        if self.channel is not None and rid in self.stations:
            self.channel.forget(self.stations[rid])

    def odometry(self, carriers: list[int], true_increments: ArrayLike, dt: float) -> None:
        """Read every carrier's odometry over a control step (accumulated until its scan).

        Parameters
        ----------
        carriers
            Ids of the carriers (robots, then :data:`TARGET`), in the rows' order.
        true_increments
            ``(C, 3)`` true increments (end pose in the start frame).
        dt
            The control period [s] (the reading travels as a twist over it).
        """
        self.read_odometry(carriers, odometry_readings(true_increments, self.params, self.rng,
                                                       dt))

    def read_odometry(self, carriers: list[int], readings: NDArray[np.float64]) -> None:
        """Accumulate the odometry ``readings (C, 3)`` of one control step (what
        :meth:`odometry` draws, or a recorded robot's own)."""
        if self.tap is not None:
            self.tap.odometry(carriers, readings)
        for c, uc in zip(carriers, readings, strict=True):
            self.partial[c] = compose(self.partial.get(c, np.zeros(3)), uc)

    def _scene(self, scanners: NDArray[np.float64]) -> Scene:
        return scene_of(scanners, self.bodies, self.params.marker)

    def scan_all(self, carriers: list[int], poses: ArrayLike, silent: ArrayLike | None = None
                 ) -> None:
        """Every carrier scans (``silent (S, 3)``: marker carriers that do not scan)."""
        prm = self.params
        p = np.asarray(poses, dtype=float).reshape(-1, 3)
        markers = p if silent is None else np.vstack([p, silent])
        compiled = prm.backend == "compiled"  # same draws from the generator either way
        ranges = (scan_compiled if compiled else scan)(p, self._scene(markers), prm.laser,
                                                       self.rng)
        self.read_scans(carriers, ranges)

    def read_scans(self, carriers: list[int], ranges: ArrayLike) -> None:
        """Every carrier's scan ``ranges (C, B)`` (what :meth:`scan_all` casts, or a
        recorded robot's own): detect, and keep the detections with the odometry
        accumulated since the carrier's previous scan."""
        prm = self.params
        if self.tap is not None:
            self.tap.scans(carriers, ranges)
        self._scans += 1
        m = self._scans
        compiled = prm.backend == "compiled"
        dets = (detect_compiled if compiled else detect)(ranges, prm.laser, prm.detector)
        for c, det in zip(carriers, dets, strict=True):
            hist = self.scans.setdefault(c, {})
            hist[m] = (det, self.partial.pop(c, np.zeros(3)))
            hist.pop(m - self.history, None)
            if self.target_params is not None:
                q = self.q_odo.setdefault(c, {})
                prev = q.get(self.last_scan.get(c, -1))
                q[m] = hist[m][1] if prev is None else compose(prev, hist[m][1])
                q.pop(m - self.history, None)
            self.last_scan[c] = m
        self.partial = {c: u for c, u in self.partial.items() if c not in carriers}

    def exchange(self, k: int, carriers: list[int], talking: list[int],
                 hears: NDArray[np.bool_], poses_reach: NDArray[np.bool_] | None = None
                 ) -> None:
        """Broadcast every talking carrier's state at step ``k`` and hold what arrives.

        ``hears (C, C)``: who is within range of whom (carriers' order). With the ideal
        radio robot i holds exactly the current states of the carriers it hears.
        """
        now = {c: _State(self.last_scan.get(c, -1), self.partial.get(c),
                         self.sent_estimate(c)) for c in talking}
        if self.channel is None:
            row = {c: r for r, c in enumerate(carriers)}
            for i in self.localizers:
                ri = row[i]
                self.held[i] = {j: now[j] for j in talking
                                if j != i and hears[ri, row[j]]}
            return
        self.held.update(deliver_lossy(self.channel, self.stations, self.rng, k, carriers,
                                       hears, now, self.states, self.localizers))

    def _increments(self, c: int, f: int, m: int) -> NDArray[np.float64] | None:
        """U_c(f+1) (+) ... (+) U_c(m) from c's scan history (None if some are gone)."""
        hist = self.scans.get(c, {})
        if any(s not in hist for s in range(f + 1, m + 1)):
            return None
        return fold([hist[s][1] for s in range(f + 1, m + 1)])

    def localize(self, targets_only: bool = False) -> None:
        """Every robot brings its filters up to the news it holds (module notes): the
        predictions and updates of all pairs in one batch
        (:func:`~encircle_core.localization.bank.advance_filters`, compiled or plain as
        ``AgentParams.backend`` says), then the registrations and spawns."""
        prm = self.params
        jobs: list[Advance] = []
        news: list[tuple[int, Localizer, int, int, Detections, Detections, bool]] = []
        for i, loc in self.localizers.items():
            held = self.held.get(i, {})
            if not prm.track_robots:
                held = {j: s for j, s in held.items() if j == TARGET}
            for j in list(loc.filters):
                if j not in held:
                    loc.drop(j)
            own = self.scans.get(i, {})
            for j, state in held.items():
                m = state.scan
                f = loc.at.get(j)
                if m < 0 or (f is not None and m <= f) or m not in own:
                    continue
                det_j = self.scans.get(j, {}).get(m)
                if det_j is None:
                    continue
                u_own = u_j = None
                if f is not None:
                    u_own, u_j = self._increments(i, f, m), self._increments(j, f, m)
                job = loc.prepare(j, m, own[m][0], det_j[0], u_own, u_j,
                                  (i, m, -1 if f is None else f))
                if job is not None:
                    jobs.append(job)
                respawn = prm.respawn_every > 0 and m % prm.respawn_every == 0
                news.append((i, loc, j, m, own[m][0], det_j[0], respawn))
        advance_filters(jobs, prm.ekf, prm.backend)
        for i, loc, j, m, own_det, det_j, respawn in news:
            loc.register(j, m, own_det, det_j, respawn)
            if i in self.trackers and loc.at.get(j) == m and \
                    loc.travel.get(j, 0.0) >= self.target_params.confirm_travel:
                self.views.setdefault(i, {}).setdefault(m, {})[j] = (
                    loc.filters[j].dominant()[0], det_j.points)

    def new_dominants(self, seen: dict[tuple[int, int], int]
                      ) -> dict[int, dict[tuple[int, int], NDArray[np.float64]]]:
        """The dominant pose of every filter that reached a scan it was not recorded at
        (``seen``: the last scan recorded per (observer, carrier), updated), grouped by
        that scan: what :class:`~encircle_core.localization.DominanceLog` records against
        the truth of that scan (under radio delay filters stand a few scans back)."""
        out: dict[int, dict[tuple[int, int], NDArray[np.float64]]] = {}
        for i, loc in self.localizers.items():
            for j, f in loc.filters.items():
                m = loc.at.get(j)
                if m is None or seen.get((i, j)) == m:
                    continue
                seen[(i, j)] = m
                out.setdefault(m, {})[(i, j)] = f.dominant()[0]
        return out

    def identify(self, scanned: bool) -> None:
        """Silent target: every robot updates its candidate tracks with the scan that its
        teammates' views have reached (its latest, or ``lag`` scans back under delay)."""
        if not scanned:
            return
        for i, tr in self.trackers.items():
            m = self.last_scan.get(i, -1) - self.lag
            own = self.scans.get(i, {}).get(m)
            if own is None or m not in self.q_odo.get(i, {}):
                continue
            views = self.views.get(i, {})
            tr.update(m, i, self.q_odo[i][m], own[0].points, views.pop(m, {}))
            for old in [s for s in views if s < m]:
                del views[old]

    def hypothesis_counts(self, rids: list[int]) -> NDArray[np.float64]:
        """``(n,)`` how many hypotheses each robot's filters hold in all (0: none yet)."""
        out = np.zeros(len(rids))
        for a, rid in enumerate(rids):
            loc = self.localizers.get(rid)
            if loc is not None:
                out[a] = sum(len(f.x) for f in loc.filters.values())
        return out

    def odometric_pose(self, rid: int) -> NDArray[np.float64] | None:
        """Robot ``rid``'s pose now in its odometric frame F (its pose at its join)."""
        m = self.last_scan.get(rid, -1)
        q = self.q_odo.get(rid, {}).get(m)
        if q is None:
            return None
        part = self.partial.get(rid)
        return q if part is None else compose(q, part)

    def frame_rotations(self, rids: list[int]) -> NDArray[np.float64]:
        """``(n, n)`` orientation of robot b's odometric frame in robot a's, NaN when a
        cannot tell (:mod:`encircle_core.localization.target`, the common phase
        reference). At each new scan of a's filter on b (confirmed by motion), a offers
        ``theta(Q_a) + theta(X_ab) - theta(Q_b)`` to its locks
        (:class:`~encircle_core.localization.phase_frames.FrameLocks`), with ``X_ab`` the
        heaviest hypothesis among those that map b's target (which b broadcasts, in F_b)
        onto a's own within ``tol`` [m], if it weighs at least ``dominance``; a's row is
        then the :func:`~encircle_core.localization.phase_frames.consensus` of its locks
        and those of the teammates it hears. NaN: no path of locks reaches b (or a has
        no target yet)."""
        prm = self.frame_params
        n = len(rids)
        out = np.full((n, n), np.nan)
        tgt = {i: self.trackers[i].target() if i in self.trackers else None for i in rids}
        for i in rids:
            self._offer_rotations(i, rids, tgt, prm)
        key = (tuple(rids), tuple(tgt[i] is None for i in rids),
               tuple(tuple(self.held.get(i, {})) for i in rids),
               tuple(self.frames[i].version if i in self.frames else -1 for i in rids))
        if self._rotations is not None and self._rotations[0] == key:
            return self._rotations[1].copy()  # nothing the consensus reads has changed
        for a, i in enumerate(rids):
            out[a, a] = 0.0
            if tgt[i] is None or i not in self.frames:
                continue
            heard = self.held.get(i, {})
            locks = {k: self.frames[k].locked for k in rids
                     if k in self.frames and tgt[k] is not None and (k == i or k in heard)}
            got = consensus(i, locks, prm.agree)
            for b, j in enumerate(rids):
                if b != a and j in got:
                    out[a, b] = got[j]
        self._rotations = (key, out.copy())
        return out

    def _offer_rotations(self, i: int, rids: list[int],
                         tgt: dict[int, NDArray[np.float64] | None], prm: FrameParams
                         ) -> None:
        """Robot i offers its locks one estimate per teammate per new filter scan."""
        loc, locks = self.localizers.get(i), self.frames.get(i)
        if loc is None or locks is None or tgt[i] is None:
            return
        for j in rids:
            f = loc.at.get(j)
            if j == i or f is None or tgt[j] is None or self._offered.get((i, j)) == f:
                continue
            self._offered[(i, j)] = f
            qa, qb = self.q_odo.get(i, {}).get(f), self.q_odo.get(j, {}).get(f)
            if qa is None or qb is None or \
                    loc.travel.get(j, 0.0) < self.target_params.confirm_travel:
                continue
            bank = loc.filters[j]
            offer_rotation(locks, j, bank.x, bank.weights, (qa, qb), (tgt[i], tgt[j]), prm)

    def pose_about_silent_target(self, rid: int) -> NDArray[np.float64] | None:
        """Robot ``rid``'s pose in its target frame (F's axes, centred at the identified
        target), or None before it has locked on a target."""
        tr = self.trackers.get(rid)
        tgt = None if tr is None else tr.target()
        q = self.odometric_pose(rid)
        if tgt is None or q is None:
            return None
        return np.array([q[0] - tgt[0], q[1] - tgt[1], q[2]])

    def motion_since(self, c: int, f: int, upto: _State | None) -> NDArray[np.float64]:
        """Carrier c's motion since its scan f as known from ``upto`` (its state as held;
        None: nothing more known)."""
        if upto is None or upto.scan < f:
            return _ZERO
        parts = [self.scans[c][s][1] for s in range(f + 1, upto.scan + 1)
                 if s in self.scans.get(c, {})]
        if upto.partial is not None:
            parts.append(upto.partial)
        return fold(parts) if parts else _ZERO

    def sent_estimate(self, c: int) -> TargetEstimate | None:
        """Carrier c's target estimate as it stands (what it broadcasts): hop 0 from its
        own filter on the target, else :meth:`chained_estimate`; None for the target."""
        loc = self.localizers.get(c)
        got = None if loc is None else loc.estimate(TARGET)
        if got is None:
            return None if loc is None else self.chained_estimate(c)
        return TargetEstimate(got[1], tuple(got[0].tolist()), 0)  # type: ignore[arg-type]

    def chained_estimate(self, rid: int) -> TargetEstimate | None:
        """Robot ``rid``'s target estimate through a teammate it holds a filter on
        (:func:`~encircle_core.localization.chaining.chained_estimate`: the teammates'
        estimates as it holds them, their increments and the target's from the shared
        history as far as its held states and its own last ``history`` scans reach), or
        None (also with a silent target). Use it only without a filter on the target."""
        prm = self.params.chaining
        loc = self.localizers.get(rid)
        if loc is None or self.target_params is not None or prm.max_hops <= 0:
            return None
        held = self.held.get(rid, {})
        oldest = self.last_scan.get(rid, -1) - self.history + 1

        def filter_on(j: int) -> tuple[int, Pose3, float]:
            return dominant_filter(loc.filters, loc.at, j)

        def estimate_of(j: int) -> TargetEstimate | None:
            state = held.get(j)
            return None if state is None else state.estimate

        def kept(c: int, scans: range) -> list[Pose3 | None]:
            state, hist = held.get(c), self.scans.get(c, {})
            return [tuple(hist[s][1].tolist()) if state is not None and s in hist
                    and oldest <= s <= state.scan else None for s in scans]

        def increments_of(j: int, scans: range) -> list[Pose3] | None:
            parts = kept(j, scans)
            return None if None in parts else parts  # type: ignore[return-value]

        def target_increments(scans: range) -> list[Pose3]:
            return [u for u in kept(TARGET, scans) if u is not None]

        return chained_estimate(confirmed_teammates(loc.filters, loc.travel, TARGET, prm),
                                filter_on,
                                estimate_of, increments_of, target_increments, prm)

    def pose_in_target_frame(self, rid: int) -> NDArray[np.float64] | None:
        """Robot ``rid``'s estimate of its own pose ``(x, y, theta)`` in the target's frame.

        The inverse of the dominant hypothesis of its filter on the target (without that
        filter, of its estimate through a teammate, :meth:`chained_estimate`), moved by
        both carriers' motion since the estimate's scan; None without either.
        """
        loc = self.localizers.get(rid)
        if loc is None:
            return None
        got = loc.estimate(TARGET)
        if got is None:
            chained = self.chained_estimate(rid)
            got = None if chained is None else (np.array(chained.pose), chained.scan)
        if got is None:
            return None
        est, f = got
        own = _State(self.last_scan.get(rid, -1), self.partial.get(rid))
        a_i = self.motion_since(rid, f, own)
        a_t = self.motion_since(TARGET, f, self.held.get(rid, {}).get(TARGET))
        return inverse(compose(compose(inverse(a_i), est), a_t))
