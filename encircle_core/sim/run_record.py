"""What a finished run holds, as data: the modules that read a run (its files, its
metrics, its verdict) take this type, which :class:`encircle_core.sim.run.Run` extends
with saving and judging through them; so ``run`` imports them and none of them imports
``run`` back."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from encircle_core.sim.scenario import Scenario

__all__ = ["RunRecord"]


@dataclass
class RunRecord:
    """A finished run's data (:class:`encircle_core.sim.run.Run` adds saving and judging).

    Attributes
    ----------
    scenario
        The scenario as run: its ``duration`` and ``seed`` are the ones actually used.
    seed
        The seed of the run's ``numpy.random.Generator``.
    localization
        ``"ideal"`` or ``"laser"``.
    ids
        Robot ids, in the column order of the arrays.
    forcing
        ``(N,)`` the Version 3 forcing terms per column (zeros for Versions 1-2).
    arrays
        The ``run.npz`` arrays: ``t``, ``pose``, ``active``, ``target``, ``est_polar``,
        ``ref``, ``cmd``, ``Omega_r``.
    events
        The events as they happened (``time``, ``kind``, ``robot``, ``scheduled``).
    metrics
        Steady-state metrics (:func:`encircle_core.sim.metrics.run_metrics`) and, with the
        laser, localization metrics.
    verdict
        Whether each steady-state window reaches the paper's steady state within its
        tolerance, and why a formation did not form
        (:func:`encircle_core.sim.metrics_verdict.run_verdict`).
    """

    scenario: Scenario
    seed: int
    localization: str
    ids: list[int]
    forcing: NDArray[np.float64]
    arrays: dict[str, NDArray[Any]]
    events: list[dict[str, Any]] = field(default_factory=list)
    metrics: dict[str, Any] = field(default_factory=dict)
    verdict: dict[str, Any] = field(default_factory=dict)
