"""The broadcast reference phases (Sec. 2, item 2; Eqs. (3)-(6) need the neighbours'):
who is on robot i's ring and which phases it orders.

Every control step each acting robot broadcasts its reference phase ``phi_i^r(k)`` with the
rate ``dphi_i^r(k-1)`` that produced it (the planner's explicit Euler step). The radio disc
D_c (``radio.range``, multi-hop) says who is in reach; the :class:`~encircle_core.sensing.
radio.Channel` drops messages with probability ``radio.loss`` (or in Gilbert-Elliott
bursts) and delivers the rest ``radio.delay`` later (rounded to control steps).

Choices
-------
* A robot orders the phases it *holds*: the newest received from each sender it still
  hears (``radio.timeout``), as sent, with no extrapolation over the delay. With a delay d
  every robot sees its neighbours ``w d`` behind (w the ring's rate), so on the splay
  state ``phi_bar_i - phi_i = -w d`` for all i and Version 1's ring turns at ``w = Omega /
  (1 + K_phi d)`` instead of Omega (a 2 % slowdown for K_phi = 0.1 1/s, d = 0.2 s).
* The neighbours' rates in phi^r'' (the tracker's feed-forward) are the broadcast ones; a
  rate not received yet (the first message of a robot) is replaced by the receiver's own
  last rate (0 in its first step).
* The DFL's xi at an exosystem start uses the instantaneous disc (an initialization only).
* ``radio.ideal`` (no loss, no delay): every robot holds its neighbours' current phases;
  this is computed directly (no channel), as before the channel existed.
* Robots whose phases live in different frames (the silent target) rotate what they hold
  into their own (``rotations``, :mod:`encircle_core.localization.target`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.ordering import RingNeighbours, heard_neighbours
from encircle_core.sensing.radio import Channel, channel_params
from encircle_core.sim.radio_ideal import hearing_matrix, radio_neighbours

if TYPE_CHECKING:
    from encircle_core.sim.scenario import RadioConfig

__all__ = ["PhaseRadio", "radio_channel"]


def _burst(radio: RadioConfig) -> tuple[float, float, float] | None:
    return None if radio.burst is None else (radio.burst.p_good_to_bad,
                                             radio.burst.p_bad_to_good, radio.burst.loss_bad)


def radio_channel(radio: RadioConfig, n: int, dt: float) -> Channel:
    """The :class:`~encircle_core.sensing.radio.Channel` of ``radio`` for ``n`` stations."""
    return Channel(n, channel_params(radio.loss, radio.delay, radio.timeout_s(), dt,
                                     _burst(radio)))


class PhaseRadio:
    """The phase broadcast of ``N`` robots.

    Parameters
    ----------
    radio
        The scenario's radio section.
    N
        Number of robot columns.
    dt
        Control period [s].
    rng
        The run's generator (message losses).
    """

    def __init__(self, radio: RadioConfig, N: int, dt: float,
                 rng: np.random.Generator) -> None:
        self.radio = radio
        self.rng = rng
        self.ideal = radio.ideal
        self.N = N
        self.dt = dt
        # made on first use: the ideal radio without phase frames never needs its N x N state
        self.channel: Channel | None = None
        p = channel_params(radio.loss, radio.delay, radio.timeout_s(), dt, _burst(radio))
        self.H = p.delay_steps + p.timeout_steps + 2
        self.phi = np.full((self.H, N), np.nan)
        self.dphi = np.full((self.H, N), np.nan)

    def reach(self, pose: NDArray[np.float64], idx: NDArray[np.int64]) -> NDArray[np.bool_]:
        """``(n, n)`` who is in reach of whom among the robots ``idx`` (instantaneous)."""
        return hearing_matrix(pose[idx, :2], self.radio.range, self.radio.multihop)

    def forget(self, col: int) -> None:
        """Robot ``col`` leaves or (re)joins."""
        if self.channel is not None:
            self.channel.forget(col)

    def neighbours(self, k: int, pose: NDArray[np.float64], idx: NDArray[np.int64],
                   phi_r: NDArray[np.float64], rotations: NDArray[np.float64] | None = None
                   ) -> tuple[RingNeighbours, tuple[NDArray[np.float64],
                                                    NDArray[np.float64]] | None]:
        """Ring neighbours of the acting robots ``idx`` at step ``k`` and the neighbours'
        broadcast rates (None with the ideal radio: the rates of this step).

        ``phi_r (n,)`` are their reference phases now (what they broadcast). A rate not
        received yet is replaced by the receiver's own last one (0 before it has one).
        ``rotations (n, n)``: robot a adds ``rotations[a, b]`` to b's phase (b's phase
        frame into a's; NaN: a cannot convert it and leaves b off its ring).
        """
        if self.ideal and rotations is None:
            # one sort per connected component: the same ring as a hearing matrix, and
            # consistent where per-robot gaps round (phases 1e-138 apart)
            return radio_neighbours(phi_r, pose[idx, :2], self.radio.range,
                                    self.radio.multihop), None
        hears = self.reach(pose, idx)
        n = len(idx)
        slot = k % self.H
        self.phi[slot] = np.nan
        self.phi[slot, idx] = phi_r
        reach = np.zeros((self.N, self.N), dtype=bool)
        reach[np.ix_(idx, idx)] = hears
        if self.channel is None:
            self.channel = radio_channel(self.radio, self.N, self.dt)
        held, heard = self.channel.step(k, reach, self.rng)
        held, heard = held[np.ix_(idx, idx)], heard[np.ix_(idx, idx)]
        sent = np.where(heard, held, k) % self.H
        P = self.phi[sent, idx[None, :]]
        D = self.dphi[sent, idx[None, :]]
        own_dphi = np.nan_to_num(self.dphi[slot, idx])
        diag = np.arange(n)
        if rotations is not None:
            P = P + rotations
        P[diag, diag] = phi_r
        heard &= np.isfinite(P)
        D = np.where(np.isfinite(D), D, own_dphi[:, None])
        D[diag, diag] = own_dphi
        nb = heard_neighbours(np.where(heard, P, 0.0), heard)  # row a: robot a's view
        return nb, (D[diag, nb.succ], D[diag, nb.pred])

    def sent_rates(self, k: int, idx: NDArray[np.int64], dphi: NDArray[np.float64]) -> None:
        """The rates ``dphi (n,)`` computed at step ``k`` go with the phases of step k+1.

        Kept whenever the phases go through the channel, the ideal radio with phase frames
        (a silent target) included: without them every heard rate was 0 and the
        feed-forward phi^r'' of Version 1 was ``-K_phi Omega`` on the splay state.
        """
        if self.channel is not None:
            slot = (k + 1) % self.H
            self.dphi[slot] = np.nan
            self.dphi[slot, idx] = dphi
