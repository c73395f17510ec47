"""The planner as implemented is the local law the derivation gives (Sec. 4, Eqs. (3)-(6)).

``sec4-locality`` proves, in the group ring of :mod:`proofs.groupring`, that each robot's
phase rates depend on its ring neighbours only, with the operators ``K_phi (C - I) + f D``
derived from the gaps. Whether the *code* computes that law is checked here, where both
``proofs`` and ``encircle_core`` may be imported: the ring of
:func:`encircle_core.control.ordering.ring_neighbours` and the rates of
:func:`encircle_core.control.exosystems.phase_rates` are differentiated numerically
(central differences) at random ordered phases and team sizes, for every version, and
the Jacobians must equal the derived operators' matrices (:func:`proofs.groupring.to_matrix`).
A slip in either the derivation or the planner changes the verdict.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import sympy as sp

from proofs import groupring as gr
from proofs.registry import Claim, Result, mutant

GAINS = {"K_phi": 0.7, "s": 1.7, "K_Omega": 0.3, "Omega": 0.06}
SAMPLES = 6
STEP = 1e-6


def _rates(version: int, phases: np.ndarray, omega_r: np.ndarray) -> np.ndarray:
    """The planner's ``(phi', Omega')`` stacked, as :mod:`encircle_core` computes them."""
    from encircle_core.control.exosystems import PlannerGains, phase_rates
    from encircle_core.control.ordering import ring_neighbours

    extra = {1: {"Omega": GAINS["Omega"]}, 2: {"s": GAINS["s"]},
             3: {"K_Omega": GAINS["K_Omega"]}}[version]
    gains = PlannerGains(version=version, R=0.5, K_rho=0.1, K_phi=GAINS["K_phi"], **extra)
    dphi, domega = phase_rates(ring_neighbours(phases), omega_r, np.zeros_like(phases), gains)
    return np.concatenate([dphi, domega])


def _jacobian(version: int, phases: np.ndarray) -> np.ndarray:
    """d(phi', Omega')/d phi by central differences (the order is kept: gaps >> STEP)."""
    n = len(phases)
    omega_r = np.zeros(n)
    cols = []
    for j in range(n):
        dp = np.zeros(n)
        dp[j] = STEP
        cols.append((_rates(version, phases + dp, omega_r)
                     - _rates(version, phases - dp, omega_r)) / (2 * STEP))
    return np.array(cols).T


def _derived(version: int, n: int) -> np.ndarray:
    E, Dl = gr.neighbour_operators()
    K, f, KO = GAINS["K_phi"], 1.0 / GAINS["s"], GAINS["K_Omega"]
    phi_op = {1: K * E, 2: K * E + f * Dl, 3: K * E}[version]
    omega_op = KO * E if version == 3 else sp.Integer(0)
    return np.vstack([gr.to_matrix(phi_op, n), gr.to_matrix(omega_op, n)])


def _check(a: Mapping[str, Any]) -> Result:
    rng = np.random.default_rng(20100901)
    allowed = set(a["support"])
    worst = 0.0
    rows = []
    for version in a["versions"]:
        for _ in range(SAMPLES):
            size = int(rng.integers(2, 9))
            gaps = rng.uniform(0.2, 1.0, size)
            phases = np.concatenate([[0.0], np.cumsum(2 * np.pi * gaps / gaps.sum())[:-1]])
            J, M = _jacobian(version, phases), _derived(version, size)
            err = float(np.max(np.abs(J - M)))
            worst = max(worst, err)
            reach = sorted({int((j - i + size // 2) % size - size // 2)
                            for i, j in zip(*np.nonzero(np.abs(J[:size]) > 1e-6), strict=True)})
            rows.append({"version": version, "n": size, "max_abs_difference": err,
                         "offsets_used": reach})
            if err > 1e-6 or not set(reach) <= allowed:
                cx = {"version": version, "n": size, "phases": phases.tolist(),
                      "gains": dict(GAINS), "implementation_jacobian": J.tolist(),
                      "derived_operator": M.tolist()}
                return Result("refuted", ("numeric-jacobian", "group-ring"),
                              {"samples": rows}, counterexample=cx)
    ev = {"samples": rows, "worst_difference": worst,
          "implementation": "encircle_core.control.ordering.ring_neighbours + "
                            "encircle_core.control.exosystems.phase_rates",
          "derivation": "proofs.groupring.neighbour_operators: K_phi (C - 1) + f D from the gaps"}
    return Result("confirmed", ("numeric-jacobian", "group-ring"), ev)


CLAIMS = (
    Claim("sec4-locality-code", "Sec. 4, Eqs. (3)-(6), as implemented",
          "the planner as implemented computes each robot's rates from its ring "
          "neighbours' phases with the derived operators K_phi (C - I) + f D (Version 2) "
          "and K_phi (C - I), K_Omega (C - I) (Versions 1, 3)", _check,
          {"versions": (1, 2, 3), "support": (-1, 0, 1)},
          (mutant("successor only", support=(0, 1)),),
          {"n": "n = 2..8 sampled (the implementation; the derivation is for all n)",
           "gains": "K_phi = 0.7, s = 1.7, K_Omega = 0.3, Omega = 0.06"},
          ("sec4-locality",), cost=0.3),
)
