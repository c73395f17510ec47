"""The common phase reference with a silent target: the orientation of each teammate's
odometric frame in a robot's own, locked while it is distinguishable and checked around
cycles (the choices and the measurements are in ``docs/architecture.md``, "A silent
target").

Robot i's estimate of the orientation ``R_ij`` of F_j in F_i comes from its multi-EKF on
j (:meth:`~encircle_core.sim.onboard.Agents.frame_rotations` offers one per scan of that
filter). :class:`FrameLocks` locks it after ``lock_scans`` agreeing scans and from then on
only follows estimates within ``agree`` (odometry drift); an estimate farther off (a
hypothesis rotated about the target by about 2 pi k / n, which explains the scans equally
once the formation is regular) never replaces it. :func:`consensus` then takes, for every
teammate j, the value most paths of locked rotations agree on: the direct edge i -> j (i's
lock and j's inverted, half a vote each when they disagree) and every i -> k -> j through
a teammate k whose locks i hears, and corrects i's own lock when strictly more votes
disagree with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from encircle_core.localization.se2 import inverse, transform
from encircle_core.parameters import Count, Positive, UnitInterval, check_fields

__all__ = ["FrameParams", "FrameLocks", "consensus", "angle_diff"]

_TWO_PI = 2.0 * math.pi


def angle_diff(a: float, b: float) -> float:
    """``a - b`` wrapped to (-pi, pi] (scalars, as
    :func:`~encircle_core.control.geometry.wrap_angle` wraps arrays)."""
    w = math.fmod(a - b + math.pi, _TWO_PI)
    w = w + _TWO_PI - math.pi if w < 0 else w - math.pi
    return math.pi if w == -math.pi else w


@dataclass(frozen=True)
class FrameParams:
    """Parameters of the phase frames (m, rad, scans); see the module notes.

    Parameters
    ----------
    tol
        The target landmark check: a hypothesis counts if it maps j's target onto i's own
        within ``tol`` [m].
    agree
        Estimates within ``agree`` [rad] of each other agree (the symmetric hypotheses
        differ by 2 pi / n >= 0.6 rad for n <= 10).
    lock_scans
        Consecutive agreeing estimates needed to lock.
    dominance
        The weight (of the filter's normalized weights) the offered hypothesis must have.
    """

    tol: Positive = 0.06
    agree: Positive = 0.3
    lock_scans: Count = 20
    dominance: UnitInterval = 0.8

    def __post_init__(self) -> None:
        check_fields(self, "FrameParams")


@dataclass
class FrameLocks:
    """Robot i's locked rotations ``R_ij`` (F_j in F_i) and the candidates not yet locked."""

    params: FrameParams
    locked: dict[int, float] = field(default_factory=dict)
    candidate: dict[int, tuple[float, int]] = field(default_factory=dict)
    version: int = 0
    """Counts the changes of ``locked`` (what a cached consensus depends on)."""

    def offer(self, j: int, value: float) -> None:
        """One scan's estimate of ``R_ij``: it locks after ``lock_scans`` agreeing ones
        in a row; a locked value follows estimates within ``agree`` and ignores others."""
        agree = self.params.agree
        if j in self.locked:
            d = angle_diff(value, self.locked[j])
            if abs(d) <= agree:
                self.locked[j] = self.locked[j] + d
                self.version += 1
            return
        old = self.candidate.get(j)
        if old is not None and abs(angle_diff(value, old[0])) <= agree:
            value, count = old[0] + angle_diff(value, old[0]), old[1] + 1
        else:
            count = 1
        if count >= self.params.lock_scans:
            self.locked[j] = value
            self.version += 1
            self.candidate.pop(j, None)
        else:
            self.candidate[j] = (value, count)

    def miss(self, j: int) -> None:
        """No estimate of ``R_ij`` at this scan: a candidate not yet locked starts again."""
        self.candidate.pop(j, None)

    def drop(self, j: int) -> None:
        """Teammate j left or joined again (its odometric frame is a new one)."""
        if self.locked.pop(j, None) is not None:
            self.version += 1
        self.candidate.pop(j, None)


def _edge(a: int, b: int, locks: dict[int, dict[int, float]]) -> float | None:
    """``R_ab`` from a's lock, else from b's lock on a (inverted), else None."""
    if b in locks.get(a, {}):
        return locks[a][b]
    if a in locks.get(b, {}):
        return -locks[b][a]
    return None


def consensus(i: int, locks: dict[int, dict[int, float]], agree: float
              ) -> dict[int, float]:
    """For every teammate j, the ``R_ij`` most paths agree on (module notes), and i's own
    lock corrected in place where strictly more paths disagree with it.

    Parameters
    ----------
    i
        The robot.
    locks
        ``{k: {j: R_kj}}``: the locked rotations of i and of the teammates i hears.
    agree
        Paths within ``agree`` [rad] of each other agree.

    Returns
    -------
    dict
        ``{j: R_ij}`` for every j reached by some path.
    """
    known = sorted(locks)
    others = sorted({j for k in known for j in locks[k]} | set(known))
    out: dict[int, float] = {}
    for j in others:
        if j == i:
            continue
        paths: list[float] = []
        votes: list[float] = []
        own, rev = locks.get(i, {}).get(j), locks.get(j, {}).get(i)
        rev = None if rev is None else -rev
        both = own is not None and rev is not None
        split = both and abs(angle_diff(own, rev)) > agree
        for p in (own, rev) if split else (own if own is not None else rev,):
            if p is not None:
                paths.append(p)
                votes.append(0.5 if split else 1.0)
        for k in known:
            if k in (i, j):
                continue
            e1, e2 = _edge(i, k, locks), _edge(k, j, locks)
            if e1 is not None and e2 is not None:
                paths.append(e1 + e2)
                votes.append(1.0)
        if not paths:
            continue
        support = [sum(v for q, v in zip(paths, votes, strict=True)
                       if abs(angle_diff(p, q)) <= agree) for p in paths]
        best = int(np.argmax(support))  # ties: the direct edge (i's own lock first)
        ref = paths[best]
        if support[0] == support[best]:
            ref = paths[0]
        near = [ref + angle_diff(q, ref) for q in paths if abs(angle_diff(q, ref)) <= agree]
        value = float(np.mean(near))
        if own is not None and abs(angle_diff(own, ref)) > agree:
            locks[i][j] = value
        out[j] = value
    return out


def offer_rotation(locks: FrameLocks, j: int, hypotheses: np.ndarray, weights: np.ndarray,
                   odometric: tuple[np.ndarray, np.ndarray],
                   targets: tuple[np.ndarray, np.ndarray], params: FrameParams) -> None:
    """One estimate of ``R_ij`` to robot i's ``locks`` from its filter on j:
    ``theta(Q_i) + theta(X_ij) - theta(Q_j)``, ``X_ij`` the heaviest of the filter's
    ``hypotheses (H, 3)`` that maps j's target onto i's within ``tol``, if its weight is at
    least ``dominance`` (else a miss). ``odometric``: ``(Q_i, Q_j)``, both odometric poses
    at the filter's scan; ``targets``: each robot's target estimate in its frame F."""
    (qa, qb), (target_a, target_b) = odometric, targets
    p_a = transform(inverse(qa), target_a)
    p_b = transform(inverse(qb), target_b)
    miss = np.linalg.norm(transform(hypotheses, p_b) - p_a, axis=-1)
    ok = np.flatnonzero(miss <= params.tol)
    if not len(ok):
        locks.miss(j)
        return
    k = ok[np.argmax(weights[ok])]
    if weights[k] < params.dominance:
        locks.miss(j)
        return
    locks.offer(j, float(qa[2] + hypotheses[k, 2] - qb[2]))
