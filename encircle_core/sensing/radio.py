"""Limited-range radio with loss, delay and multi-hop relaying (Sec. 2, item 2).

Model, per communication step:

* **Links.** Robots i != j are linked when both are active and ``|p_i - p_j| <=
  comm_range`` (the communication set D_c is a disk; D_p must lie inside it, see
  :func:`check_dp_inside_dc`). Each link independently fails this step with probability
  ``loss_prob`` (fading, collisions), symmetrically.
* **Relaying.** Messages are flooded: every robot rebroadcasts what it receives, so a
  message reaches every robot of its sender's connected component of the surviving-link
  graph (``multihop=True``), or only direct neighbours (``multihop=False``).
* **Delay.** A message from j reaches i ``delay_steps + hop_delay_steps * hops(i, j)``
  steps after it was sent, plus a uniform random jitter in ``{0, ..., jitter_steps}``.
  Messages wait in a small queue; a robot *holds*, for each sender, the newest message
  that has arrived (older ones arriving late are discarded), for ``hold_steps`` steps.
  A robot always holds its own current message.

:class:`Channel` is the model the simulation loop uses: a fixed delay, per-message loss
(optionally Gilbert-Elliott bursts per link) and a timeout after which a silent sender is
forgotten; the stations' messages are looked up by the caller by (sender, sent step).

Connectivity is computed vectorized (``scipy.sparse.csgraph``); randomness comes only
from the generator passed to :meth:`Radio.deliver`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, shortest_path

from encircle_core.errors import ConfigError
from encircle_core.parameters import (
    Count,
    NonNegativeInteger,
    OpenProbability,
    Positive,
    Probability,
    UnitInterval,
    check_fields,
)
from encircle_core.sensing.perception import PerceptionSet

__all__ = ["RadioParams", "Message", "Radio", "link_graph", "reachability",
           "check_dp_inside_dc", "ChannelParams", "Channel", "channel_params"]


@dataclass(frozen=True)
class RadioParams:
    """Radio parameters (ranges in m, delays in communication steps).

    Parameters
    ----------
    comm_range
        Radius of D_c [m].
    loss_prob
        Per-link, per-step failure probability in [0, 1).
    delay_steps
        Fixed latency of every message (>= 0).
    hop_delay_steps
        Extra latency per relay hop (>= 0).
    jitter_steps
        Maximum extra random latency (>= 0).
    hold_steps
        A received message is held for this many steps after its arrival (>= 1).
    multihop
        Relay within connected components (True) or reach direct neighbours only.
    """

    comm_range: Positive = 3.0
    loss_prob: Probability = 0.0
    delay_steps: NonNegativeInteger = 0
    hop_delay_steps: NonNegativeInteger = 0
    jitter_steps: NonNegativeInteger = 0
    hold_steps: Count = 1
    multihop: bool = True

    def __post_init__(self) -> None:
        check_fields(self, "RadioParams")


class Message(NamedTuple):
    """A message as held by a receiver."""

    sender: int
    sent_step: int
    arrival_step: int
    payload: Any


def check_dp_inside_dc(perception: PerceptionSet, params: RadioParams,
                       marker_offset: float = 0.0) -> None:
    """Raise :class:`ConfigError` unless D_p is inside D_c (the paper's assumption).

    Parameters
    ----------
    perception
        The perception set (sector at the robot's origin).
    params
        Radio parameters.
    marker_offset
        Distance [m] between a carrier's reference point and its marker: a detected
        marker within ``perception.radius`` means a robot within ``radius + |offset|``.
    """
    need = perception.radius + abs(marker_offset)
    if params.comm_range < need:
        raise ConfigError(f"radio comm_range ({params.comm_range} m) must be at least the "
                          f"perception radius plus the marker offset ({need} m): D_p must "
                          "be inside D_c")


def link_graph(positions: ArrayLike, comm_range: float, active: ArrayLike | None = None,
               loss_prob: float = 0.0, rng: np.random.Generator | None = None
               ) -> NDArray[np.bool_]:
    """Symmetric ``(N, N)`` adjacency of the links that work this step (no self-loops).

    Parameters
    ----------
    positions
        ``(N, 2)`` robot positions [m].
    comm_range
        Radius of D_c [m].
    active
        ``(N,)`` which robots take part (default all).
    loss_prob
        Per-link failure probability; needs ``rng`` when positive.
    rng
        Random generator.
    """
    p = np.asarray(positions, dtype=float).reshape(-1, 2)
    n = p.shape[0]
    act = np.ones(n, dtype=bool) if active is None else np.asarray(active, dtype=bool)
    d2 = np.sum((p[:, None, :] - p[None, :, :]) ** 2, axis=-1)
    adj = (d2 <= comm_range**2) & act[:, None] & act[None, :]
    np.fill_diagonal(adj, False)
    if loss_prob > 0:
        if rng is None:
            raise ValueError("loss_prob > 0 needs a random generator")
        up = np.triu(rng.random((n, n)) >= loss_prob, 1)
        adj &= up | up.T
    return adj


def reachability(adj: ArrayLike, multihop: bool = True
                 ) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """Who receives whom, and over how many hops.

    Parameters
    ----------
    adj
        ``(N, N)`` symmetric adjacency.
    multihop
        Flood within connected components, or direct neighbours only.

    Returns
    -------
    reach
        ``(N, N)`` bool, ``reach[i, j]`` when i receives j's message (diagonal True).
    hops
        ``(N, N)`` hop counts (``inf`` when unreachable, 0 on the diagonal).
    """
    a = np.asarray(adj, dtype=bool)
    n = a.shape[0]
    if not multihop:
        hops = np.where(a, 1.0, np.inf)
        np.fill_diagonal(hops, 0.0)
        return np.isfinite(hops), hops
    graph = csr_matrix(a)
    _, labels = connected_components(graph, directed=False)
    reach = labels[:, None] == labels[None, :]
    hops = shortest_path(graph, method="D", directed=False, unweighted=True) if n else \
        np.zeros((0, 0))
    return reach, hops


@dataclass
class Radio:
    """The stateful radio shell: a delay queue and what each robot holds.

    Parameters
    ----------
    params
        Radio parameters.

    Notes
    -----
    Call :meth:`deliver` once per communication step with every robot's current
    message; it returns, per robot, ``{sender: Message}`` of the messages it holds.
    """

    params: RadioParams = field(default_factory=RadioParams)
    step: int = 0
    _queue: list[tuple[int, int, int, int, Any]] = field(default_factory=list, repr=False)
    _held: dict[tuple[int, int], Message] = field(default_factory=dict, repr=False)

    def deliver(self, positions: ArrayLike, messages: list[Any], rng: np.random.Generator,
                active: ArrayLike | None = None) -> list[dict[int, Message]]:
        """Broadcast ``messages`` from ``positions``, advance one step, return holdings.

        Parameters
        ----------
        positions
            ``(N, 2)`` positions [m] of all robots (fixed N; use ``active`` for absent ones).
        messages
            ``N`` payloads (anything); ``None`` means the robot sends nothing this step.
        rng
            Random generator (link losses and jitter).
        active
            ``(N,)`` bool, robots present this step (default all).

        Returns
        -------
        List of N dicts ``{sender: Message}``: what each robot holds after this step
        (inactive robots hold nothing).
        """
        p = self.params
        pos = np.asarray(positions, dtype=float).reshape(-1, 2)
        n = pos.shape[0]
        if len(messages) != n:
            raise ValueError(f"{len(messages)} messages for {n} robots")
        act = np.ones(n, dtype=bool) if active is None else np.asarray(active, dtype=bool)
        adj = link_graph(pos, p.comm_range, act, p.loss_prob, rng)
        reach, hops = reachability(adj, p.multihop)
        now = self.step
        senders = np.array([j for j in range(n) if act[j] and messages[j] is not None],
                           dtype=np.int64)
        if senders.size:
            rec, snd = np.nonzero(reach[:, senders] & act[:, None])
            snd = senders[snd]
            lat = p.delay_steps + p.hop_delay_steps * hops[rec, snd]
            if p.jitter_steps:
                lat = lat + rng.integers(0, p.jitter_steps + 1, size=lat.shape)
            lat = np.where(rec == snd, 0, lat).astype(np.int64)
            for i, j, d in zip(rec.tolist(), snd.tolist(), lat.tolist(), strict=True):
                self._queue.append((now + d, i, j, now, messages[j]))
        due = [q for q in self._queue if q[0] <= now]
        self._queue = [q for q in self._queue if q[0] > now]
        for arrival, i, j, sent, payload in due:
            old = self._held.get((i, j))
            if old is None or sent >= old.sent_step:
                self._held[(i, j)] = Message(j, sent, arrival, payload)
        self._held = {k: m for k, m in self._held.items()
                      if now - m.arrival_step < p.hold_steps}
        out: list[dict[int, Message]] = [{} for _ in range(n)]
        for (i, j), m in self._held.items():
            if i < n and act[i]:
                out[i][j] = m
        self.step += 1
        return out


@dataclass(frozen=True)
class ChannelParams:
    """Parameters of :class:`Channel` (probabilities per message, times in steps).

    Parameters
    ----------
    loss
        Probability that a message is lost (per receiver and sender), in [0, 1); in the
        good state when ``burst`` is given.
    delay_steps
        Latency of every message (>= 0).
    timeout_steps
        A sender counts as heard while its newest held message arrived at most this many
        steps ago (0: only in the step it arrives).
    burst
        ``(p_good_to_bad, p_bad_to_good, loss_bad)``: a Gilbert-Elliott chain per
        (receiver, sender) pair, switching once per step; ``loss_bad`` is the loss
        probability in the bad state. None: independent losses.
    """

    loss: Probability = 0.0
    delay_steps: NonNegativeInteger = 0
    timeout_steps: NonNegativeInteger = 0
    burst: tuple[Probability, OpenProbability, UnitInterval] | None = None

    def __post_init__(self) -> None:
        check_fields(self, "ChannelParams")


class Channel:
    """Who holds whose newest message, with loss, burst loss and a fixed delay.

    Vectorized over a fixed set of ``n`` stations. Every step each station broadcasts one
    message (its state at that step); the caller says who is in reach of whom
    (:func:`~encircle_core.sim.radio_ideal.hearing_matrix`, or :func:`reachability`), the
    channel drops each (receiver, sender) message with the loss probability and delivers
    the rest ``delay_steps`` later. With a fixed delay messages arrive in order, so the
    newest arrival is the newest message. Payloads stay with the caller, looked up by
    (sender, sent step).

    Parameters
    ----------
    n
        Number of stations.
    params
        Channel parameters.
    """

    def __init__(self, n: int, params: ChannelParams) -> None:
        self.n = n
        self.params = params
        self.held = np.full((n, n), -1, dtype=np.int64)
        self.arrived = np.full((n, n), -1, dtype=np.int64)
        self.bad = np.zeros((n, n), dtype=bool)
        self._queue: list[tuple[int, int, NDArray[np.bool_]]] = []

    def step(self, k: int, reach: ArrayLike, rng: np.random.Generator
             ) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        """Broadcast at step ``k`` and deliver what is due.

        Parameters
        ----------
        k
            The step (increasing by one per call).
        reach
            ``(n, n)`` bool, ``reach[i, j]``: i is in reach of j's broadcast this step
            (absent or silent stations: all False in their column; diagonal ignored).
        rng
            The run's generator (one ``random((n, n))`` draw per step with loss, two with
            bursts).

        Returns
        -------
        held
            ``(n, n)`` the sent step of the newest message i holds from j (-1: none;
            the diagonal is ``k``, a station knows its own state).
        heard
            ``(n, n)`` bool, j counts as heard by i (see ``timeout_steps``; diagonal True).
        """
        p = self.params
        mask = np.array(reach, dtype=bool)
        np.fill_diagonal(mask, False)
        loss: float | NDArray[np.float64] = p.loss
        if p.burst is not None:
            g2b, b2g, loss_bad = p.burst
            u = rng.random((self.n, self.n))
            self.bad = np.where(self.bad, u >= b2g, u < g2b)
            loss = np.where(self.bad, loss_bad, p.loss)
        if p.burst is not None or p.loss > 0:
            mask &= rng.random((self.n, self.n)) >= loss
        self._queue.append((k + p.delay_steps, k, mask))
        while self._queue and self._queue[0][0] <= k:
            _, sent, m = self._queue.pop(0)
            self.held[m] = sent
            self.arrived[m] = k
        heard = (self.held >= 0) & (k - self.arrived <= p.timeout_steps)
        held = self.held.copy()
        np.fill_diagonal(held, k)
        np.fill_diagonal(heard, True)
        return held, heard

    def forget(self, station: int) -> None:
        """Station ``station`` (re)starts: nobody holds its old messages, it holds none."""
        for a in (self.held, self.arrived):
            a[station, :] = -1
            a[:, station] = -1
        self._queue = [(t, s, m & ~self._mask_of(station)) for t, s, m in self._queue]

    def _mask_of(self, station: int) -> NDArray[np.bool_]:
        m = np.zeros((self.n, self.n), dtype=bool)
        m[station, :] = m[:, station] = True
        return m


def channel_params(loss: float, delay: float, timeout: float, dt: float,
                   burst: tuple[float, float, float] | None = None) -> ChannelParams:
    """:class:`ChannelParams` from seconds: ``delay`` and ``timeout`` rounded to steps of
    ``dt``."""
    return ChannelParams(loss, int(round(delay / dt)), int(round(timeout / dt)), burst)
