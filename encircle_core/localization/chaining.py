"""Localization through teammates: a robot with no filter on the target takes the
target's pose from a teammate it is localized relative to (the paper's subnets of the
detection graph, Sec. 5; docs/architecture.md, "One robot's software").

Every carrier broadcasts its :class:`TargetEstimate`: the target's pose in its own frame
at one scan and a hop count (0 from its own filter on the target, h + 1 when it is itself
chained through a teammate with h). Robot i, without a filter on the target, composes for
a teammate j it holds a filter on ``X_ij (+) M_j (+) est_j (+) (-) T``: its dominant
hypothesis of j at the filter's scan f, j's motion from f to the estimate's scan, j's
estimate, and the target's motion over the same scans undone, so that the result is, as
an own filter's estimate is, the target at scan f in i's frame at scan f.
:func:`chained_estimate` is the one rule, for the agents and the reference on-board code.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from encircle_core.localization.se2 import Pose3, compose3, inverse3
from encircle_core.parameters import NonNegative, NonNegativeInteger, UnitInterval, check_fields

__all__ = ["ChainParams", "TargetEstimate", "chained_estimate", "through_teammate",
           "scans_between", "dominant_filter", "confirmed_teammates"]


@dataclass(frozen=True)
class ChainParams:
    """How a robot localizes through teammates.

    Parameters
    ----------
    max_hops
        The most hops an estimate may have travelled (1: only teammates with their own
        filter on the target; 3, the default, measured in docs/architecture.md, section
        13); 0 turns chaining off. A stale estimate passed around a loop of teammates
        gains a hop every control period and dies at the cap.
    dominance
        The weight (of the filter's normalized weights) the dominant hypothesis of the
        filter on a teammate must have for the teammate to be used.
    confirm_travel
        The distance [m] the two carriers must have moved since the filter on the
        teammate began (the sum of their odometry, as a silent target's views count it)
        before it is used: in the first scans of a run a robot waits for its own filter
        on the target rather than lending its motion to a young one (docs/architecture.md,
        section 16, "Through teammates").
    """

    max_hops: NonNegativeInteger = 3
    dominance: UnitInterval = 0.8
    confirm_travel: NonNegative = 0.5

    def __post_init__(self) -> None:
        check_fields(self, "ChainParams")


class TargetEstimate(NamedTuple):
    """A carrier's estimate of the target: the pose of the target at scan ``scan`` in the
    carrier's frame at that scan, and how many teammates it came through (0: its own
    filter on the target)."""

    scan: int
    pose: Pose3
    hops: int


def dominant_filter(filters: Mapping[int, Any], at: Mapping[int, int], j: int
                    ) -> tuple[int, Pose3, float]:
    """The scan of the filter on carrier ``j`` (``at``), its dominant hypothesis and that
    hypothesis' weight: what :func:`chained_estimate` asks of each filter."""
    bank = filters[j]
    k = int(bank.logw.argmax())
    return at[j], tuple(bank.x[k].tolist()), float(np.exp(bank.logw[k]))


def confirmed_teammates(filters: Iterable[int], travel: Mapping[int, float],
                        target: int, params: ChainParams) -> list[int]:
    """The carriers (not ``target``) whose filters have seen ``confirm_travel`` of
    motion (``travel``: each filter's, in the localizer): the teammates
    :func:`chained_estimate` may go through."""
    return [j for j in filters
            if j != target and travel.get(j, 0.0) >= params.confirm_travel]


def scans_between(a: int, b: int) -> range:
    """The scans whose increments lie between scans ``a`` and ``b`` (either order)."""
    return range(min(a, b) + 1, max(a, b) + 1)


def _motion(parts: Sequence[Pose3], forward: bool) -> Pose3 | None:
    """The composed ``parts`` (None for none), inverted when not ``forward``."""
    if not parts:
        return None
    out = parts[0]
    for u in parts[1:]:
        out = compose3(out, u)
    return out if forward else inverse3(out)


def through_teammate(x_ij: Pose3, scan: int, estimate: TargetEstimate,
                     motion: Sequence[Pose3], target_motion: Sequence[Pose3]
                     ) -> TargetEstimate:
    """The target at scan ``scan`` (the filter's) in i's frame at that scan, through j.

    ``x_ij``: i's dominant hypothesis of j at ``scan``; ``estimate``: j's broadcast
    estimate; ``motion`` and ``target_motion``: j's and the target's increments over
    :func:`scans_between` ``(scan, estimate.scan)`` in order (j's motion from ``scan``
    to the estimate's scan is their composition, or its inverse when the estimate is
    older; the target's motion over those scans is undone).
    """
    forward = estimate.scan >= scan
    pose = x_ij
    m_j = _motion(motion, forward)
    if m_j is not None:
        pose = compose3(pose, m_j)
    pose = compose3(pose, estimate.pose)
    t = _motion(target_motion, forward)
    if t is not None:
        pose = compose3(pose, inverse3(t))
    return TargetEstimate(scan, pose, estimate.hops + 1)


def chained_estimate(teammates: Iterable[int],
                     filter_on: Callable[[int], tuple[int, Pose3, float]],
                     estimate_of: Callable[[int], TargetEstimate | None],
                     increments_of: Callable[[int, range], list[Pose3] | None],
                     target_increments: Callable[[range], list[Pose3]],
                     params: ChainParams) -> TargetEstimate | None:
    """The estimate robot i takes through its teammates, or None.

    ``teammates``: the robots i holds a filter on; ``filter_on(j)``: that filter's scan,
    dominant hypothesis and its weight; ``estimate_of(j)``: j's estimate as i holds it
    (None: none, or j not heard); ``increments_of(j, scans)``: j's increments over
    ``scans`` as i holds them (None when some are missing: j is skipped);
    ``target_increments(scans)``: the target's that i holds (missing ones left out, as
    the motion since an own filter's scan leaves them out). Only filters whose dominant
    weight is at least ``dominance`` and estimates with fewer than ``max_hops`` hops
    count; the fewest hops, then the heaviest dominant, then the lowest id wins.
    """
    if params.max_hops <= 0:
        return None
    offers = []
    for j in teammates:
        est = estimate_of(j)
        if est is None or est.hops + 1 > params.max_hops:
            continue
        scan, x_ij, weight = filter_on(j)
        if weight < params.dominance:
            continue
        offers.append((est.hops, -weight, j, scan, x_ij, est))
    for _, _, j, scan, x_ij, est in sorted(offers, key=lambda o: o[:3]):
        scans = scans_between(scan, est.scan)
        motion = increments_of(j, scans)
        if motion is None:
            continue
        return through_teammate(x_ij, scan, est, motion, target_increments(scans))
    return None
