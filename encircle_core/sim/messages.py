"""What one robot's software sends and receives (docs/architecture.md, "One robot's
software"): frozen dataclasses, so that a message held by one agent is never changed by
another.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from encircle_core.localization.chaining import TargetEstimate
from encircle_core.localization.se2 import Pose3
from encircle_core.sensing.detector import Detections

__all__ = ["Broadcast", "PhaseMessage", "FrameMessage", "Command", "Message", "STOP"]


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
    estimate
        Its estimate of the target as it stood when sent (before this period's filter
        steps), with its hop count, for teammates that localize through it
        (:mod:`encircle_core.localization.chaining`); None: it has none (the target's
        own carrier, a robot not localized yet, a silent target).
    """

    sender: int
    scan: int
    detections: Detections | None
    first: int
    increments: tuple[Pose3, ...]
    partial: Pose3 | None
    estimate: TargetEstimate | None = None

    def increment(self, s: int, oldest: int) -> Pose3 | None:
        """``U(s)`` if this message carries it and ``s >= oldest``, else None."""
        if s < oldest or s < self.first or s > self.scan:
            return None
        return self.increments[s - self.first]


@dataclass(frozen=True)
class PhaseMessage:
    """A robot's reference phase broadcast (Sec. 2, item 2), once its exosystem runs.

    Attributes
    ----------
    sender
        Robot id.
    phase
        Its reference phase ``phi^r`` now [rad].
    Omega_r
        Its ``Omega^r`` now [rad/s] (Version 3's agreement state; 0 otherwise).
    forcing
        Its Version 3 forcing term [rad/s] (0 otherwise).
    K_phi, Omega
        Its own phase gain [1/s] and Version 1 angular speed [rad/s], which its phase
        rate takes (robots may run their own gains); None: the receiver's.
    """

    sender: int
    phase: float
    Omega_r: float
    forcing: float
    K_phi: float | None = None
    Omega: float | None = None


@dataclass(frozen=True, eq=False)
class FrameMessage:
    """What a robot tells its teammates about its odometric frame F with a silent
    target: what the phase frames (the rotation of each teammate's F into one's own)
    are estimated from.

    Attributes
    ----------
    sender
        Robot id.
    target
        ``(2,)`` its locked target's position in F (None before it has locked on one).
    first
        Scan index of ``odometric[0]``.
    odometric
        Its odometric poses ``Q(first) .. Q(last scan)`` (its pose in F at each scan),
        the last ``history`` of them.
    """

    sender: int
    target: NDArray[np.float64] | None
    first: int
    odometric: tuple[Pose3, ...]

    def odometric_at(self, s: int) -> Pose3 | None:
        """``Q(s)`` if this message carries it, else None."""
        at = s - self.first
        return self.odometric[at] if 0 <= at < len(self.odometric) else None


@dataclass(frozen=True)
class Command:
    """The wheel command over the coming control period: forward speed [m/s] and turn
    rate [rad/s]."""

    v: float
    omega: float


STOP = Command(0.0, 0.0)



@dataclass(frozen=True)
class Message:
    """Everything a robot sends in one period over a one-round radio
    (:meth:`Agent.step`): its :class:`Broadcast` and its :class:`PhaseMessage` (None
    before its exosystem runs)."""

    sender: int
    localization: Broadcast
    phase: PhaseMessage | None
