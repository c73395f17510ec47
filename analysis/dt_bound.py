"""The largest control period ``dt`` at which a scenario's sampled loop is stable.

Two maps are stepped at ``dt`` by explicit Euler (docs/architecture.md, "Run files",
sampled-data bound): the phase exosystems, whose error on ``1'e = 0`` steps by
``I + dt A`` with ``A`` the Appendix error dynamics of the ring
(:mod:`proofs.lyapunov.sampled`), and the DFL tracker, whose error ``(e, e')`` steps by
``F = I + dt A_t``, ``A_t = [[0, 1], [-K_p, -K_d]]`` to first order
(:func:`proofs.closed_loop.tracker_matrices`). An eigenvalue ``lambda`` of ``A`` becomes
``1 + dt lambda``, inside the unit circle iff ``dt < -2 Re lambda / |lambda|^2``; the
bound is the smallest of these over every eigenvalue of the ring of every team size the
run can have (2 up to the robots active at once, each robot becoming ready on its own with
the laser) and of the tracker (not in the loop with ``reference_only``). Robots with their
own ``K_phi`` are bounded as a team running theirs (the homogeneous ring; a mixed ring is
not computed). The bound is necessary, not sufficient (the tracker's nonlinearity and
wheel saturation are not in it); the run's verdict judges the rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from analysis.proof_gains import proof_gains
from encircle_core.sim.scenario import Scenario
from proofs.lyapunov import ring

__all__ = ["DtBound", "dt_bound", "euler_dt_max", "max_team_size", "unstable_dt_message"]


@dataclass(frozen=True)
class DtBound:
    """The bound: ``dt_max`` [s] (the loop is stable for ``dt < dt_max``), what sets it,
    and the spectral radius of that map's Euler step at the scenario's ``dt``."""

    dt_max: float
    limited_by: str
    radius_at_dt: float


def euler_dt_max(eig: NDArray[np.complex128]) -> float:
    """The largest ``h`` with ``|1 + h lambda| < 1`` for every eigenvalue (0 when one has
    ``Re lambda >= 0``: no step is stable)."""
    lam = np.asarray(eig, dtype=complex)
    if np.any(lam.real >= 0):
        return 0.0
    return float(np.min(-2.0 * lam.real / np.abs(lam) ** 2))


def max_team_size(scenario: Scenario) -> int:
    """The most robots active at once over the scenario's events."""
    n = best = sum(r.active for r in scenario.robots)
    for ev in sorted(scenario.events, key=lambda e: e.time):
        n += 1 if ev.kind == "join" else -1
        best = max(best, n)
    return best


def block_eigenvalues(blocks: NDArray[np.float64]) -> NDArray[np.complex128]:
    """The eigenvalues of a stack of 1 x 1 or 2 x 2 real blocks, from trace and
    determinant (``numpy.linalg.eigvals`` costs about 4 us a block, which made the bound
    of a 3000-robot team take 11 s)."""
    if blocks.shape[1] == 1:
        return blocks[:, 0, 0].astype(complex)
    half = 0.5 * (blocks[:, 0, 0] + blocks[:, 1, 1])
    det = blocks[:, 0, 0] * blocks[:, 1, 1] - blocks[:, 0, 1] * blocks[:, 1, 0]
    root = np.sqrt((half**2 - det).astype(complex))
    return np.concatenate([half + root, half - root])


def ring_eigenvalues(version: int, n: int, gains: ring.Gains) -> NDArray[np.complex128]:
    """The eigenvalues of the Appendix error dynamics on ``1'e = 0`` for ``n`` robots
    (those of :func:`proofs.lyapunov.ring.mode_blocks`)."""
    return block_eigenvalues(ring.mode_blocks(version, n, gains))


def tracker_eigenvalues(Kp: float, Kd: float) -> NDArray[np.complex128]:
    """The eigenvalues of the DFL tracker's error dynamics (one axis)."""
    return np.linalg.eigvals(np.array([[0.0, 1.0], [-Kp, -Kd]]))


def _ring_gains(scenario: Scenario) -> list[ring.Gains]:
    p = scenario.planner.gains
    own = {r.planner.K_phi for r in scenario.robots
           if r.planner is not None and r.planner.K_phi is not None}
    return [proof_gains(p)] + [proof_gains(p, K_phi=k) for k in sorted(own - {p.K_phi})]


def dt_bound(scenario: Scenario) -> DtBound:
    """The sampled-data bound of ``scenario`` (module notes)."""
    dt = scenario.dt
    version = scenario.planner.version
    candidates = []
    for g in _ring_gains(scenario):
        for n in range(2, max_team_size(scenario) + 1):
            eig = ring_eigenvalues(version, n, g)
            candidates.append((euler_dt_max(eig), f"the phase exosystem (Version {version}, "
                               f"n = {n}, K_phi = {g.K_phi:g} 1/s)", eig))
    if not scenario.reference_only:
        t = scenario.tracker
        eig = tracker_eigenvalues(t.Kp, t.Kd)
        candidates.append((euler_dt_max(eig), f"the DFL tracker (Kp = {t.Kp:g} 1/s^2, "
                           f"Kd = {t.Kd:g} 1/s)", eig))
    if not candidates:  # a lone robot without tracker: nothing is stepped by Euler
        return DtBound(float("inf"), "nothing (no ring, no tracker)", 0.0)
    h, what, eig = min(candidates, key=lambda c: c[0])
    return DtBound(h, what, float(np.max(np.abs(1.0 + dt * eig))))


def unstable_dt_message(scenario: Scenario) -> str | None:
    """One line when ``scenario.dt`` is at or beyond :func:`dt_bound`, else None."""
    b = dt_bound(scenario)
    if scenario.dt < b.dt_max:
        return None
    return (f"dt = {scenario.dt:g} s is outside the sampled-data stability bound: "
            f"{b.limited_by} is stable for dt < {b.dt_max:.4g} s only (its Euler step has "
            f"spectral radius {b.radius_at_dt:.3g} >= 1 at this dt)")
