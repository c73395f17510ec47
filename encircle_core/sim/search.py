"""What a robot without a belief does: it stands still, then turns in place to look for
the target or a teammate (docs/architecture.md, "Campaigns at scale": a robot that joins
facing away from the target sees nothing and, standing still, never localizes).

:func:`waited` and :func:`turn_rate` are the one rule, for the simulation loop (all
robots at once) and for one robot's :class:`~encircle_core.sim.robot_agent.Agent`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from encircle_core.parameters import NonNegative, Positive, check_fields

__all__ = ["SearchParams", "waited", "turn_rate"]


@dataclass(frozen=True)
class SearchParams:
    """How a robot without a belief of its pose about the target searches.

    Parameters
    ----------
    after
        Seconds without a belief (since it joined, or since it lost its belief) before
        it turns; a robot waiting for its first registration keeps still this long.
    turn_rate
        Its turn rate [rad/s] while it searches (in place, v = 0); 0 turns searching off
        (it stands still until it has a belief).
    """

    after: Positive = 5.0
    turn_rate: NonNegative = 0.5

    def __post_init__(self) -> None:
        check_fields(self, "SearchParams")


def waited(before: NDArray[np.float64] | float, waiting: NDArray[np.bool_] | bool,
           dt: float) -> NDArray[np.float64] | float:
    """The time without a belief after one more control step of ``dt``: grown by ``dt``
    where ``waiting`` (active, no belief), 0 elsewhere (rows or one robot)."""
    return (before + dt) * waiting


def turn_rate(time_waited: NDArray[np.float64] | float, params: SearchParams
              ) -> NDArray[np.float64] | float:
    """The turn rate of a robot that has waited ``time_waited`` without a belief: 0
    until ``after``, then ``turn_rate`` (rows or one robot)."""
    return params.turn_rate * (time_waited > params.after)
