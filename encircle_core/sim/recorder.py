"""The recorder of the simulation loop: the arrays of ``run.npz`` (docs/architecture.md,
"Run files") and which steps fill them, one step at a time or a block of steps that the
compiled period ran between two events."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.controller import ControllerState
from encircle_core.control.geometry import wrap_angle
from encircle_core.sim.runfile import empty_arrays
from encircle_core.sim.strategies import World

__all__ = ["Recorder", "target_path"]


def target_path(position: tuple[float, float] | list[float],
                waypoints: list[list[float]] | None, t: NDArray[np.float64]
                ) -> NDArray[np.float64]:
    """``(len(t), 2)`` the target's position at times ``t``, vectorized: static at
    ``position``, or piecewise-linear through ``waypoints`` ``[t, x, y]``, held at both
    ends, with the arithmetic of :func:`encircle_core.sim.scenario_checks.target_at`
    (``x0 + w (x1 - x0)``, ``w = (t - t0) / (t1 - t0)``), so each row is that function's."""
    t = np.asarray(t, dtype=float)
    if not waypoints:
        return np.broadcast_to(np.asarray(position[:2], dtype=float), (len(t), 2)).copy()
    wp = np.asarray(waypoints, dtype=float)
    out = np.empty((len(t), 2))
    out[:] = wp[-1, 1:3]
    if len(wp) > 1:
        seg = np.searchsorted(wp[1:, 0], t, side="left")  # first segment with t <= t1
        inside = seg < len(wp) - 1
        k = seg[inside]
        t0, t1 = wp[k, 0], wp[k + 1, 0]
        w = (t[inside] - t0) / (t1 - t0)
        for c in (1, 2):
            out[inside, c - 1] = wp[k, c] + w * (wp[k + 1, c] - wp[k, c])
    out[t <= wp[0, 0]] = wp[0, 1:3]
    return out


@dataclass
class Recorder:
    """The arrays of ``run.npz`` and which steps fill them (docs/architecture.md)."""

    steps: np.ndarray
    out: dict[str, NDArray[Any]]
    slot: int = 0

    @classmethod
    def empty(cls, steps: int, every: int, dt: float, N: int) -> Recorder:
        return cls(np.arange(0, steps + 1, every), empty_arrays(steps, every, dt, N))

    def record(self, k: int, world: World, idx: NDArray[np.int64], polar: NDArray[np.float64],
               sub: ControllerState, v: NDArray[np.float64], omega: NDArray[np.float64],
               frame: NDArray[np.float64] | None = None,
               hypotheses: NDArray[np.float64] | None = None) -> None:
        """Record step ``k`` if it is a recorded one: ``idx`` the acting robots, ``polar``
        their beliefs, ``sub`` their controller state, ``v, omega`` (N,) the commands,
        ``frame`` the orientations of their target frames (added to the phases),
        ``hypotheses`` (one per active robot) how many hypotheses its filters hold."""
        if self.slot >= len(self.steps) or self.steps[self.slot] != k:
            return
        s, o, on = self.slot, self.out, np.flatnonzero(world.active)
        o["pose"][s] = world.pose
        o["active"][s] = world.active
        o["target"][s] = world.target[:2]
        phi_r = sub.phi_r
        if frame is not None:
            polar = polar.copy()
            polar[:, 2] = wrap_angle(polar[:, 2] + frame)
            phi_r = phi_r + frame
        o["est_polar"][s, idx] = polar
        o["ref"][s, idx, 0] = sub.rho_r
        o["ref"][s, idx, 1] = wrap_angle(phi_r)
        o["cmd"][s, on, 0] = v[on]
        o["cmd"][s, on, 1] = omega[on]
        o["Omega_r"][s, idx] = sub.Omega_r
        if hypotheses is not None:
            o["hypotheses"][s, on] = hypotheses
        self.slot += 1

    def record_block(self, k0: int, cols: NDArray[np.int64], target: NDArray[np.float64],
                     pose: NDArray[np.float64], polar: NDArray[np.float64],
                     ref: NDArray[np.float64], cmd: NDArray[np.float64],
                     Omega_r: NDArray[np.float64]) -> None:
        """Record the recorded steps among ``k0, k0 + 1, ...`` (one row of each array per
        step) of a block in which exactly the robots ``cols`` were active and acting:
        their world ``pose``, ``polar`` state, reference ``(rho^r, phi^r)``, commands and
        Omega^r, and the ``target`` path; what :meth:`record` writes step by step."""
        end = self.slot + int(np.searchsorted(self.steps[self.slot:], k0 + len(pose)))
        if end == self.slot:
            return
        rows = np.arange(self.slot, end)
        j = self.steps[rows] - k0
        o, grid = self.out, np.ix_(rows, cols)
        o["pose"][grid] = pose[j]
        o["active"][grid] = True
        o["target"][rows] = target[j]
        o["est_polar"][grid] = polar[j]
        o["ref"][grid + (0,)] = ref[j, :, 0]
        o["ref"][grid + (1,)] = wrap_angle(ref[j, :, 1])
        o["cmd"][grid] = cmd[j]
        o["Omega_r"][grid] = Omega_r[j]
        self.slot = end
