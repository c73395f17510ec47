"""What the carriers' sensors read in a laser run: the scans and the odometry that their
localizers used, recorded by re-running the run from its ``run.json`` (the loop is
deterministic for a scenario and seed; the re-run must give ``run.npz`` bit for bit)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from encircle_core.errors import ConfigError
from encircle_core.localization.se2 import compose
from encircle_core.sim.run import Run

__all__ = ["SensorRecord", "replay"]


@dataclass
class SensorRecord:
    """Every carrier's odometric pose at every control step it takes part in, and its
    scans, recorded through :class:`encircle_core.sim.onboard.SensorTap`.

    A carrier's odometric frame is its body at its first step (pose zero there); its
    pose at step k composes its readings of the steps before k. Carrier ids as
    :mod:`encircle_core.sim.agent` has them (``TARGET`` for the target)."""

    step: int = 0
    """Control steps read so far (the odometry of step k arrives at its end)."""
    pose: dict[int, NDArray[np.float64]] = field(default_factory=dict)
    odom: dict[tuple[int, int], tuple[NDArray[np.float64], NDArray[np.float64]]] = \
        field(default_factory=dict)
    """``(step, carrier) -> (odometric pose, the reading of the step before)``."""
    scan_log: list[tuple[int, list[int], NDArray[np.float32]]] = field(default_factory=list)
    """``(step, carriers, (C, B) ranges as float32)``, as a LaserScan carries them."""

    def odometry(self, carriers: list[int], readings: NDArray[np.float64]) -> None:
        zero = np.zeros(3)
        for c in [c for c in self.pose if c not in carriers]:
            del self.pose[c]
        for c, u in zip(carriers, np.asarray(readings, dtype=float), strict=True):
            if c not in self.pose:
                self.pose[c] = zero
                self.odom[(self.step, c)] = (zero, zero)
            self.pose[c] = compose(self.pose[c], u)
            self.odom[(self.step + 1, c)] = (self.pose[c], u.copy())
        self.step += 1

    def scans(self, carriers: list[int], ranges: NDArray[np.float64]) -> None:
        self.scan_log.append((self.step, list(carriers), np.asarray(ranges, dtype=np.float32)))

    def left(self, rid: int) -> None:
        self.pose.pop(rid, None)
        self.odom.pop((self.step, rid), None)


def replay(run: Run, origin: str) -> SensorRecord:
    """Re-run the laser run ``run`` (loaded from ``origin``) with a :class:`SensorRecord`
    on its agents.

    Raises
    ------
    ConfigError
        When ``run`` is not a laser run, or the re-run does not reproduce its arrays bit
        for bit (the code changed since it was run, or the files were edited): the
        recorded scans would then not be the run's.
    """
    from encircle_core.sim.simulate import run_strategy
    from encircle_core.sim.strategies import make_localization

    if run.localization != "laser":
        raise ConfigError(f"{origin}: a {run.localization!r} run has no scans or odometry "
                          "to record (run it with the laser)")
    rng = np.random.default_rng(run.seed)
    loc = make_localization("laser", run.scenario, list(run.ids), rng)
    record = SensorRecord()
    loc.agents.tap = record
    again = run_strategy(run.scenario, loc, rng)
    differ = [k for k, a in run.arrays.items()
              if k not in again.arrays or a.shape != again.arrays[k].shape
              or not np.array_equal(a, again.arrays[k], equal_nan=a.dtype.kind == "f")]
    if differ:
        raise ConfigError(f"{origin}: re-running run.json does not reproduce run.npz "
                          f"({', '.join(differ)} differ): its scans cannot be recorded")
    return record
