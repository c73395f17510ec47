"""The eigenvalue map of the planner's error dynamics and the regions of the gain plane
where the phase order is kept and where the sampled planner is stable.

Continuous time: the Appendix error dynamics ``e' = A e`` on ``1'e = 0``
(:func:`proofs.lyapunov.ring.error_dynamics`), one block per ring frequency
``k = 1 .. n//2``. Sampled data: the planner as implemented steps the phases by explicit
Euler at ``dt`` (``encircle_core/control/exosystems.py``), so each eigenvalue ``lambda``
becomes ``1 + dt lambda``; stability needs ``|1 + dt lambda| < 1``, i.e. ``lambda`` inside
the disc of radius ``1/dt`` centred at ``-1/dt`` (closed forms in
:mod:`proofs.lyapunov.sampled`).

Order kept (closing remark of the Appendix, claims ``order-v1/v2/v3``): Version 1 always;
Version 2 iff ``K_phi s >= 1`` or ``n <= 2``; Version 3 with equal forcing terms and
``Omega^r(0) = 0`` iff ``K_Omega / K_phi^2 <= r*(n)`` (bisected numerically by
:func:`proofs.ordering.v3_ratio_threshold`; with unequal forcing terms and ``n >= 4`` the
order is not kept in general, which this map does not show).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from proofs import ordering
from proofs.lyapunov import ring, sampled

__all__ = ["SpectrumMap", "order_kept", "order_region", "sampled_region", "spectrum_map",
           "v3_order_ratio"]


@dataclass(frozen=True)
class SpectrumMap:
    """Eigenvalues of the error dynamics of one version, ``n``, gains and ``dt``.

    Attributes
    ----------
    eig
        Continuous-time eigenvalues on ``1'e = 0``, one or two per frequency block.
    freq
        The frequency ``k`` of each eigenvalue.
    euler
        ``1 + dt * eig``: the eigenvalues of the sampled planner's error map.
    exact_rate
        ``-max Re eig`` (the slowest mode's decay rate, 1/s).
    sampled_rate
        ``-log max |euler| / dt`` (the sampled planner's decay rate; negative: unstable).
    sampled_stable
        ``max |euler| < 1``.
    a, a_min, a_max
        ``K_phi dt`` and the closed-form stable interval of it at this ``dt``.
    order_kept
        Whether the initial phase order is kept for every initial order (see module notes).
    """

    version: int
    n: int
    gains: ring.Gains
    dt: float
    eig: NDArray[np.complex128]
    freq: NDArray[np.int64]
    euler: NDArray[np.complex128]
    exact_rate: float
    sampled_rate: float
    sampled_stable: bool
    a: float
    a_min: float
    a_max: float
    order_kept: bool


def _b(version: int, gains: ring.Gains, dt: float) -> float:
    """The second parameter of the Euler blocks: ``dt/s`` (V2), ``K_Omega dt^2`` (V3)."""
    if version == 2:
        return dt / gains.s
    if version == 3:
        return gains.K_Omega * dt**2
    return 0.0


@lru_cache(maxsize=64)
def v3_order_ratio(n: int) -> float:
    """``r*(n)``: the largest ``K_Omega / K_phi^2`` that keeps every order (Version 3, equal
    forcing terms), cached (about half a second per ``n``)."""
    return ordering.v3_ratio_threshold(n)


def order_kept(version: int, n: int, gains: ring.Gains) -> bool:
    """Whether every initial phase order is kept (module notes)."""
    if version == 1 or n <= 2:
        return True
    if version == 2:
        return gains.K_phi * gains.s >= 1.0
    return gains.K_Omega / gains.K_phi**2 <= v3_order_ratio(n)


def spectrum_map(version: int, n: int, gains: ring.Gains, dt: float) -> SpectrumMap:
    """Eigenvalues, decay rates and the two regions at one point of the gain space.

    Parameters
    ----------
    version
        1, 2 or 3 (Eqs. (3)-(6)).
    n
        Team size (``n >= 2``; ``n = 1`` has no error to decay).
    gains
        Planner gains.
    dt
        The planner's step (the scenario's ``dt``), s.
    """
    if n < 2:
        raise ValueError(f"the error dynamics need n >= 2 robots, not {n}")
    blocks = ring.mode_blocks(version, n, gains)
    k = ring.frequencies(n)
    if version == 2:  # the k = n/2 block is real: one eigenvalue
        eigs = [np.linalg.eigvals(B) if 2 * kk != n else B[:1, 0].astype(complex)
                for B, kk in zip(blocks, k, strict=True)]
    else:
        eigs = [np.linalg.eigvals(B).astype(complex) for B in blocks]
    freq = np.concatenate([np.full(len(e), kk) for e, kk in zip(eigs, k, strict=True)])
    eig = np.concatenate(eigs)
    euler = 1.0 + dt * eig
    radius = float(np.max(np.abs(euler)))
    b = _b(version, gains, dt)
    return SpectrumMap(
        version, n, gains, dt, eig, freq.astype(np.int64), euler,
        exact_rate=ring.exact_rate(version, n, gains),
        sampled_rate=-float(np.log(radius)) / dt if radius > 0 else float("inf"),
        sampled_stable=radius < 1.0,
        a=gains.K_phi * dt, a_min=sampled.a_min_closed_form(version, n, b),
        a_max=sampled.a_max_closed_form(version, n, b),
        order_kept=order_kept(version, n, gains))


def sampled_region(version: int, n: int, dt: float, K_phi: NDArray[np.float64],
                   second: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Where the sampled planner is stable on the grid ``K_phi x second``.

    ``second`` is ``s`` for Version 2, ``K_Omega`` for Version 3 and ignored for Version 1
    (the result still has the grid's shape). Shape ``(len(second), len(K_phi))``.
    """
    out = np.zeros((len(second), len(K_phi)), dtype=bool)
    for i, y in enumerate(second):
        b = {1: 0.0, 2: dt / y if version == 2 else 0.0, 3: y * dt**2}[version]
        lo = sampled.a_min_closed_form(version, n, b)
        hi = sampled.a_max_closed_form(version, n, b)
        a = np.asarray(K_phi) * dt
        out[i] = (a > lo) & (a < hi) if version != 1 else a < hi
    return out


def order_region(version: int, n: int, K_phi: NDArray[np.float64],
                 second: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Where every phase order is kept on the grid ``K_phi x second`` (as
    :func:`sampled_region`)."""
    kp, y = np.meshgrid(np.asarray(K_phi, float), np.asarray(second, float))
    if version == 1 or n <= 2:
        return np.ones(kp.shape, dtype=bool)
    if version == 2:
        return kp * y >= 1.0
    return y / kp**2 <= v3_order_ratio(n)
