"""The control period as the simulation loop calls it: one definition, two
implementations, picked by the run's ``backend``.

``"reference"``
    :func:`encircle_core.control.controller.control_step`, the numpy period (planner rates
    Eqs. (2)-(6), flatness map, DFL, saturation, exosystem step).
``"compiled"`` (the default)
    :func:`encircle_core.kernel.period.control_step_compiled`, the same period in numba;
    the tests hold the two to 1e-9 over whole runs.

The gains are resolved once per run: the team's :class:`~encircle_core.control.
exosystems.PlannerGains` with the per-robot ones (``robots[].planner``) as arrays over
the columns, and the kernel's parameter rows of every column.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.controller import ControllerState, ControlOutput, control_step
from encircle_core.control.exosystems import PlannerGains
from encircle_core.control.ordering import RingNeighbours
from encircle_core.sim.scenario import Scenario

__all__ = ["BACKENDS", "ControlPeriod", "gains_of_robots"]

#: The numpy/compiled choice, one word across the project (the localizer's ``backend`` too).
BACKENDS = ("compiled", "reference")


def gains_of_robots(gains: PlannerGains, cols: NDArray[np.int64]) -> PlannerGains:
    """The gains of the robots ``cols``: per-robot gains (``robots[].planner``) are arrays
    over all columns, picked here; the team's scalars pass through."""
    return gains.columns(cols)


class ControlPeriod:
    """The period of a run's robots (columns ``ids``) with ``backend``."""

    def __init__(self, scenario: Scenario, ids: list[int], backend: str) -> None:
        self.backend = backend
        self.dt = scenario.dt
        self.gains = scenario.robot_gains(ids)
        self.tracker = scenario.tracker.gains
        self.robot = scenario.robot.params
        self.params: NDArray[np.float64] | None = None
        if backend == "compiled":
            from encircle_core.kernel.control import pack_params

            self.params = pack_params(self.gains, self.tracker, self.robot, self.dt, len(ids))

    def __call__(self, cols: NDArray[np.int64], state: ControllerState,
                 rel_pose: NDArray[np.float64], nb: RingNeighbours,
                 forcing: NDArray[np.float64],
                 heard_dphi: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
                 ) -> ControlOutput:
        """One period of the robots ``cols`` (their state, poses in their target frames,
        ring, forcing and the neighbours' broadcast rates)."""
        if self.params is None:
            return control_step(state, rel_pose, nb, forcing, gains_of_robots(self.gains, cols),
                                self.tracker, self.robot, self.dt, heard_dphi)
        from encircle_core.kernel.period import control_step_compiled

        return control_step_compiled(state, rel_pose, nb, forcing, self.params[cols],
                                     heard_dphi)

    def with_ideal_ring(self, cols: NDArray[np.int64], state: ControllerState,
                        rel_pose: NDArray[np.float64], positions: NDArray[np.float64],
                        forcing: NDArray[np.float64], radio_range: float, multihop: bool
                        ) -> ControlOutput:
        """The compiled period on the ideal radio's ring among the world ``positions``
        ``(m, 2)``, both in one call (the compiled backend only: the reference takes
        the ring from :func:`~encircle_core.sim.radio_ideal.radio_neighbours`)."""
        if self.params is None:
            raise ValueError("with_ideal_ring is the compiled backend's")
        from encircle_core.kernel.period import ring_step_compiled

        return ring_step_compiled(state, rel_pose, positions, radio_range, multihop,
                                  forcing, self.params[cols])
