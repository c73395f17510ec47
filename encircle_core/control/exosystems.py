"""Reference trajectory planners (exosystems), Eqs. (2)-(6).

Stepping scheme (the planner as implemented, analysed in ``proofs/``):

* radius, Eq. (2): exact, ``rho_{k+1} = R + (rho_k - R) exp(-K_rho h)``;
* phases (and Omega^r in Version 3): explicit Euler at step ``h`` with the neighbour terms
  frozen over the step, both updated from the state at step k:
  ``phi_{k+1} = phi_k + h phi'_k`` and ``Omega_{k+1} = Omega_k + h K_Omega e_k``.

Discretization error: on the linear error dynamics ``e' = M e`` the Euler map is
``I + h M``, so a mode with eigenvalue ``lambda`` decays per unit time by
``log|1 + h lambda| / h = Re(lambda) + O(h |lambda|^2)``; the local error is
``h^2 |M|^2 |e| / 2`` per step and the global error over a horizon T is O(h). Euler is exact
on the splay state (where e = 0 and every phase rate is the same constant) and it preserves
every linear invariant of the flow exactly, among them ``1' e = 0``. It is stable for
Version 1 iff ``K_phi h < 1`` (for even n; slightly more for odd n); see ``proofs/`` for
all versions.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.ordering import RingNeighbours
from encircle_core.errors import ConfigError
from encircle_core.parameters import Positive, check_fields

FloatArray = NDArray[np.float64]


#: The key each planner version needs (Eqs. (3), (4), (5)-(6)).
PLANNER_NEEDS = {1: "Omega", 2: "s", 3: "K_Omega"}


def version_problems(version: Any, values: dict[str, Any]) -> list[str]:
    """The planner's checks across fields, one line each: the key ``version`` needs
    (:data:`PLANNER_NEEDS`) and a nonzero Omega in Version 1 (a standing reference makes
    the DFL tracker singular). The scenario's checks and :class:`PlannerGains` both run
    these."""
    need = PLANNER_NEEDS.get(version) if isinstance(version, int) else None
    if need is None:
        return []
    if values.get(need) is None:
        return [f"Version {version} needs planner.{need}"]
    if version == 1 and values["Omega"] == 0:
        return ["planner.Omega must be nonzero (a standing reference makes the DFL tracker "
                "singular)"]
    return []


@dataclass(frozen=True)
class PlannerGains:
    """Gains of the exosystems (their field annotations are the scenario's ``planner``
    schema, :mod:`encircle_core.parameters`).

    Parameters
    ----------
    version
        1 (Eq. 3, given Omega), 2 (Eq. 4, given escape window s) or 3 (Eqs. 5-6).
    R
        Encirclement radius (m), Eq. (2).
    K_rho, K_phi
        Radius and phase gains (1/s), Eqs. (2)-(6).
    Omega
        Angular speed (rad/s), Version 1 (nonzero).
    s
        Escape window (s), Version 2.
    K_Omega
        Frequency-agreement gain (1/s^2), Version 3.

    Raises
    ------
    ConfigError
        Built with a value out of its domain or without the key its version needs (every
        problem at once, one line each).
    """

    version: Literal[1, 2, 3]
    R: Positive
    K_rho: Positive
    K_phi: Positive
    Omega: float | None = None
    s: Positive | None = None
    K_Omega: Positive | None = None

    def __post_init__(self) -> None:
        check_fields(self, "planner", version_problems(self.version, vars(self)))

    def per_robot(self, **gains: FloatArray) -> PlannerGains:
        """These gains with some of ``K_rho``, ``K_phi``, ``Omega`` given per robot as
        ``(n,)`` arrays (robots running their own gains; every function of this module
        broadcasts over them). Each distinct value is checked as the scalar is (the same
        field constraints). Called once per run, when the gains are resolved.

        Raises
        ------
        ConfigError
            For another name or a value out of its domain.
        """
        new = copy.copy(self)
        for name, value in gains.items():
            if name not in ("K_rho", "K_phi", "Omega"):
                raise ConfigError(f"planner gain {name!r} cannot be set per robot")
            arr = np.asarray(value, dtype=float)
            for one in np.unique(arr):
                try:
                    dataclasses.replace(self, **{name: float(one)})
                except ConfigError as exc:
                    raise ConfigError(f"per robot: {exc}") from None
            object.__setattr__(new, name, arr)
        return new

    def columns(self, cols: NDArray[np.int64]) -> PlannerGains:
        """The gains of the robots ``cols``: per-robot arrays are indexed (their values
        were checked by :meth:`per_robot`, so not again: this runs every period), the
        team's scalars pass through."""
        per = {k: getattr(self, k)[cols] for k in ("K_rho", "K_phi", "Omega")
               if isinstance(getattr(self, k), np.ndarray)}
        if not per:
            return self
        new = copy.copy(self)
        for name, arr in per.items():
            object.__setattr__(new, name, arr)
        return new


class PlannerRates(NamedTuple):
    """Reference outputs' first and second time derivatives (and Omega^r' in Version 3)."""

    drho: FloatArray
    ddrho: FloatArray
    dphi: FloatArray
    ddphi: FloatArray
    dOmega: FloatArray


def radius_rates(rho_r: FloatArray, gains: PlannerGains) -> tuple[FloatArray, FloatArray]:
    """Eq. (2): ``rho^r' = K_rho (R - rho^r)`` and ``rho^r'' = -K_rho rho^r'``."""
    drho = gains.K_rho * (gains.R - rho_r)
    return drho, -gains.K_rho * drho


def radius_step(rho_r: FloatArray, gains: PlannerGains, h: float) -> FloatArray:
    """Exact flow of Eq. (2) over ``h`` seconds."""
    return gains.R + (rho_r - gains.R) * np.exp(-gains.K_rho * h)


def phase_rates(
    nb: RingNeighbours, Omega_r: FloatArray, forcing: FloatArray, gains: PlannerGains
) -> tuple[FloatArray, FloatArray]:
    """``phi^r'`` and ``Omega^r'`` from the neighbour terms.

    Version 1, Eq. (3): ``phi' = Omega + K_phi e``;
    Version 2, Eq. (4): ``phi' = Delta / s + K_phi e``;
    Version 3, Eqs. (5)-(6): ``Omega' = K_Omega e``, ``phi' = Omega^r + K_phi e + forcing``;
    with ``e_i = phi_bar_i - phi_i``. ``Omega'`` is zero for Versions 1-2.
    """
    e = nb.phase_error
    if gains.version == 1:
        return gains.Omega + gains.K_phi * e, np.zeros_like(e)
    if gains.version == 2:
        return nb.delta / gains.s + gains.K_phi * e, np.zeros_like(e)
    return Omega_r + gains.K_phi * e + forcing, gains.K_Omega * e


def planner_rates(
    rho_r: FloatArray,
    nb: RingNeighbours,
    Omega_r: FloatArray,
    forcing: FloatArray,
    gains: PlannerGains,
    neighbour_dphi: tuple[FloatArray, FloatArray] | None = None,
) -> PlannerRates:
    """First and second derivatives of the reference outputs (what the DFL needs).

    ``phi^r''`` differentiates Eqs. (3)-(6) along the flow, which needs the neighbours'
    rates: ``e_i' = (phi'_{succ} + phi'_{pred}) / 2 - phi'_i`` and
    ``Delta_i' = (phi'_{succ} - phi'_{pred}) / 2``. By default they are taken from the
    rates computed here for every robot (each robot broadcasts its reference phase and
    rate); ``neighbour_dphi = (dphi_succ, dphi_pred)`` overrides them.
    """
    drho, ddrho = radius_rates(rho_r, gains)
    dphi, dOmega = phase_rates(nb, Omega_r, forcing, gains)
    if neighbour_dphi is None:
        neighbour_dphi = (dphi.take(nb.succ), dphi.take(nb.pred))
    d_succ, d_pred = neighbour_dphi
    de = 0.5 * (d_succ + d_pred) - dphi
    ddphi = gains.K_phi * de
    if gains.version == 2:
        ddphi = ddphi + 0.5 * (d_succ - d_pred) / gains.s
    elif gains.version == 3:
        ddphi = ddphi + dOmega
    return PlannerRates(drho, ddrho, dphi, ddphi, dOmega)


def phase_step(
    phi_r: FloatArray, Omega_r: FloatArray, rates: PlannerRates, h: float
) -> tuple[FloatArray, FloatArray]:
    """Explicit Euler step of the phase exosystems (see the module notes)."""
    return phi_r + h * rates.dphi, Omega_r + h * rates.dOmega


class ExosystemRun(NamedTuple):
    """Time series of :func:`run_exosystem` (rows are steps 0..steps)."""

    t: FloatArray
    rho_r: FloatArray
    phi_r: FloatArray
    Omega_r: FloatArray
    dphi: FloatArray
    phase_error: FloatArray


def run_exosystem(
    phi0: FloatArray,
    gains: PlannerGains,
    h: float,
    steps: int,
    *,
    rho0: FloatArray | None = None,
    forcing: FloatArray | None = None,
    Omega0: FloatArray | None = None,
) -> ExosystemRun:
    """Step the planner alone (Eqs. 2-6, the scheme of the module notes), everyone hearing
    everyone, the ring re-derived from the phases at every step.

    Parameters
    ----------
    phi0
        ``(n,)`` initial reference phases.
    rho0
        ``(n,)`` initial reference radii (default: R).
    forcing
        ``(n,)`` Version 3 forcing terms (default 0).
    Omega0
        ``(n,)`` initial Omega^r (default 0, as in Eq. 5).
    """
    from encircle_core.control.ordering import ring_neighbours

    phi = np.array(phi0, dtype=float)
    n = phi.shape[0]
    rho = np.full(n, gains.R) if rho0 is None else np.array(rho0, dtype=float)
    forcing = np.zeros(n) if forcing is None else np.asarray(forcing, dtype=float)
    Om = np.zeros(n) if Omega0 is None else np.array(Omega0, dtype=float)
    out = {k: np.empty((steps + 1, n)) for k in ("rho", "phi", "Om", "dphi", "e")}
    for k in range(steps + 1):
        nb = ring_neighbours(phi)
        dphi, dOm = phase_rates(nb, Om, forcing, gains)
        out["rho"][k], out["phi"][k], out["Om"][k] = rho, phi, Om
        out["dphi"][k], out["e"][k] = dphi, nb.phase_error
        phi = phi + h * dphi
        Om = Om + h * dOm
        rho = radius_step(rho, gains, h)
    return ExosystemRun(np.arange(steps + 1) * h, out["rho"], out["phi"], out["Om"],
                        out["dphi"], out["e"])
