"""Behaviours no check pinned until a mutation run showed a slip surviving there."""

from __future__ import annotations

import numpy as np

from proofs import ordering as od


def test_free_variables_give_increasing_phases_from_zero_below_two_pi(
        rng: np.random.Generator) -> None:
    # proofs/ordering.py, _phases_from_z: the first phase 0.0 -> 1.0 survived every check
    for _ in range(20):
        z = rng.normal(0.0, 2.0, int(rng.integers(2, 9)))
        phases = np.asarray(od.phases_from_free(z))
        assert phases[0] == 0.0
        assert np.all(np.diff(phases) > 0) and phases[-1] < 2 * np.pi
        gaps = np.diff(np.append(phases, 2 * np.pi))
        np.testing.assert_allclose(gaps / gaps.sum(), np.exp(z) / np.exp(z).sum())


def test_recorded_equivalent_mutants_still_name_a_mutant_of_the_code() -> None:
    from analysis.mutate.equivalent import EQUIVALENT
    from analysis.mutate.mapping import ROOT
    from analysis.mutate.operators import find_site

    for (file, line, operator, original, replacement), why in EQUIVALENT.items():
        site = find_site((ROOT / file).read_text(), operator, original, replacement, line)
        assert site.line > 0 and len(why) > 40


def test_the_surviving_slip_is_now_killed_by_that_test() -> None:
    from analysis.mutate.mapping import ROOT
    from analysis.mutate.operators import find_site
    from analysis.mutate.runner import run_mutant

    rel = "proofs/ordering.py"
    site = find_site((ROOT / rel).read_text(), "constant", "0.0", "1.0",
                     "return np.concatenate([[0.0], np.cumsum(d[:-1])])")
    rec = run_mutant({"file": rel, "site": site.as_dict(), "claims": [], "baseline": {},
                      "tests": ["tests/test_mutate_survivors.py"], "numba": False,
                      "test_timeout": 300.0})
    assert rec["killed_by_tests"] == ["tests/test_mutate_survivors.py::"
                                      "test_free_variables_give_increasing_phases_from_zero_"
                                      "below_two_pi"]


def test_the_printed_polar_model_is_the_statement_kinematics_polar_checks() -> None:
    # proofs/kinematics.py, polar_model_paper: gamma' = sin(gamma)/rho + omega survived
    import sympy as sp

    from proofs import kinematics as kin
    from proofs.registry import all_claims

    claim = next(c for c in all_claims() if c.id == "kinematics-polar")
    names = {"v": kin.v, "gamma": kin.gamma, "rho": kin.rho, "omega": kin.omega}
    for key, expr in kin.polar_model_paper().items():
        asserted = sp.sympify(claim.asserted[key], locals=names)
        assert sp.simplify(expr - asserted) == 0, key


def test_the_flatness_map_satisfies_the_polar_model_and_the_heading() -> None:
    # proofs/kinematics.py, check_flat_map: a slip in the Cartesian velocity survived
    from proofs import kinematics as kin

    assert set(kin.check_flat_map().values()) == {"0"}
