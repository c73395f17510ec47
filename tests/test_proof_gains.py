"""The one conversion of the planner's gains to the proofs' Gains: the keys a version uses
are copied, and the fallback for the others enters none of that version's matrices."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import encircle_core as ec
from analysis import dt_bound
from analysis.design import linear
from analysis.proof_gains import proof_gains
from analysis.studies import validation
from encircle_core.control.exosystems import PLANNER_NEEDS, PlannerGains
from proofs.lyapunov import ring

GAINS = {1: PlannerGains(version=1, R=0.5, K_rho=0.1, K_phi=0.2, Omega=-0.07),
         2: PlannerGains(version=2, R=0.5, K_rho=0.1, K_phi=0.2, s=17.0),
         3: PlannerGains(version=3, R=0.5, K_rho=0.1, K_phi=0.2, K_Omega=0.3)}


@pytest.mark.parametrize("version", [1, 2, 3])
def test_the_keys_a_version_uses_are_copied(version: int) -> None:
    g = GAINS[version]
    out = proof_gains(g)
    need = PLANNER_NEEDS[version]
    assert out.K_phi == g.K_phi and getattr(out, need) == getattr(g, need)
    assert proof_gains(g, K_phi=0.45).K_phi == 0.45


@pytest.mark.parametrize("version", [1, 2, 3])
def test_the_fallback_enters_no_matrix_of_the_version(version: int) -> None:
    out = proof_gains(GAINS[version])
    unused = [k for k in ("Omega", "s", "K_Omega") if k != PLANNER_NEEDS[version]]
    other = dataclasses.replace(out, **{k: 2.5 * getattr(out, k) + 1.0 for k in unused})
    for n in (3, 4, 7):
        np.testing.assert_array_equal(ring.error_dynamics(version, n, out),
                                      ring.error_dynamics(version, n, other))
        np.testing.assert_array_equal(dt_bound.ring_eigenvalues(version, n, out),
                                      dt_bound.ring_eigenvalues(version, n, other))


def test_the_analyses_convert_through_the_one_adapter(monkeypatch) -> None:
    sc = ec.load_scenario("paper-fig4").with_gains(K_phi=0.2)
    seen = []

    def spy(gains, **kw):
        seen.append(gains)
        return proof_gains(gains, **kw)

    for module in (dt_bound, linear, validation):
        monkeypatch.setattr(module, "proof_gains", spy)
    assert validation.planner_gains_of(sc) == proof_gains(sc.planner.gains)
    dt_bound.dt_bound(sc)
    linear.planner_system(sc.planner.gains, 4)
    assert len(seen) >= 3 and all(g == sc.planner.gains for g in seen)
