"""Planner Versions 2 and 3 in the robots' full loop (analysis/claims_versions.py): the
verdicts hold against the derivation, and a sign flip of the Version 2 term planted in the
implementation (numpy exosystem, compiled kernel) through the mutate import hook refutes."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from analysis.claims_versions import CLAIMS, predictions, prony_poles
from analysis.mutate.runner import planted, run_against_claims
from proofs.registry import _run_check

BY_ID = {c.id: c for c in CLAIMS}


def test_prony_recovers_the_poles_of_a_sum_of_damped_oscillations() -> None:
    t = np.arange(0.0, 40.0, 0.1)
    poles = np.array([-0.07 + 0.26j, -0.08 - 0.26j])
    c = (0.3 * np.exp(poles[0] * t) + 0.2j * np.exp(poles[1] * t))
    assert np.allclose(np.sort_complex(prony_poles(t, c, 2)), np.sort_complex(poles),
                       atol=1e-8)


def test_version_2_speed_and_mode_come_from_its_law() -> None:
    claim = BY_ID["v2-closed-loop"]
    pred = predictions(claim.asserted, 3, 0.05, {"K_phi": 0.1, "s": 20.0}, 0.0)
    assert pred["speed"] == pytest.approx(2 * np.pi / (3 * 20.0), rel=1e-12)
    lam = 0.1 * (np.cos(2 * np.pi / 3) - 1) + 1j * np.sin(2 * np.pi / 3) / 20.0
    assert pred["eigenvalues"][0] == pytest.approx(np.log(1 + 0.05 * lam) / 0.05, rel=1e-9)


@pytest.mark.parametrize("cid", sorted(BY_ID))
@pytest.mark.slow
def test_each_version_in_the_loop_is_confirmed_and_its_mutants_refuted(cid: str) -> None:
    claim = BY_ID[cid]
    rec = _run_check(claim, claim.asserted)
    assert rec["verdict"] == "confirmed", rec["evidence"]
    assert rec["evidence"]["ideal"]["eigenvalue_rel_error"] < 0.01
    for m in claim.mutants:
        assert _run_check(claim, claim.statement_of(m))["verdict"] == "refuted", m.change


def _plant(rel: str, original: str, replacement: str, line: str) -> dict[str, Any]:
    site, source = planted(rel, original, replacement, line)
    return run_against_claims(rel, site, ["v2-closed-loop"], source)


@pytest.mark.slow
def test_version_2_term_negated_in_the_numpy_exosystem_refutes() -> None:
    rec = _plant("encircle_core/control/exosystems.py", "nb.delta / gains.s",
                 "-nb.delta / gains.s", "return nb.delta / gains.s")
    assert rec["claim_outcomes"] == {"v2-closed-loop": "confirmed -> refuted"}


@pytest.mark.slow
def test_version_2_term_negated_in_the_compiled_kernel_refutes() -> None:
    # every kernel recompiles from the mutated source in an empty numba cache
    rec = _plant("encircle_core/kernel/control.py", "delta / p[P_S]",
                 "-delta / p[P_S]", "dphi[i] = delta / p[P_S] + K_phi * e")
    assert rec["claim_outcomes"] == {"v2-closed-loop": "confirmed -> refuted"}
