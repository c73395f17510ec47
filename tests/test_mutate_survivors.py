"""Behaviours no check pinned until a mutation run showed a slip surviving there."""

from __future__ import annotations

import numpy as np
import pytest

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
    from analysis.mutate.equivalent import EQUIVALENT, why_equivalent
    from analysis.mutate.mapping import ROOT
    from analysis.mutate.operators import find_site
    from analysis.mutate.runner import rank_on_line

    for key, why in EQUIVALENT.items():
        file, line, operator, original, replacement = key[:5]
        site = find_site((ROOT / file).read_text(), operator, original, replacement, line,
                         key[5] if len(key) > 5 else None)
        assert site.line > 0 and len(why) > 40
        assert why_equivalent(file, line, operator, original, replacement,
                              rank_on_line(file, site)) == why
        if len(key) > 5:  # the other mutants of those texts on that line are not excused
            for other in {0, 1} - {key[5]}:
                assert why_equivalent(file, line, operator, original, replacement,
                                      other) is None


@pytest.mark.slow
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


def _partition(labels: np.ndarray) -> set[frozenset[int]]:
    return {frozenset(np.flatnonzero(labels == k).tolist()) for k in np.unique(labels)}


def test_cell_grid_components_equal_the_disc_graph_components(
        rng: np.random.Generator) -> None:
    # encircle_core/kernel/ring.py, _first_link: "no pair found" returned as (1, -1) linked
    # every pair of neighbouring cells; the radio's ring survived every check and test
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from encircle_core.kernel.ring import cell_components

    for _ in range(20):
        m, r = int(rng.integers(20, 80)), float(rng.uniform(0.3, 1.0))
        x, y = rng.uniform(0, 6, m), rng.uniform(0, 6, m)
        labels, count = cell_components(x, y, r)
        i, j = np.nonzero(np.hypot(x[:, None] - x, y[:, None] - y) <= r)
        count_ref, ref = connected_components(coo_matrix((np.ones(len(i)), (i, j)),
                                                         shape=(m, m)), directed=False)
        assert count == count_ref and _partition(labels) == _partition(ref)


def test_greedy_matching_of_the_registration_equals_the_compiled_one(
        rng: np.random.Generator) -> None:
    # encircle_core/localization/registration.py, _greedy_matches: the distances it sorts
    # read one row off (d2[rows + 1, cols]) survived; the kernel's version is the reference
    from encircle_core.kernel.localization import _greedy_matches as compiled
    from encircle_core.localization.registration import _greedy_matches

    for _ in range(200):
        d2 = rng.uniform(0, 1, (int(rng.integers(2, 7)), int(rng.integers(2, 7))))
        gate = float(rng.uniform(0.2, 0.8))
        assert _greedy_matches(d2, gate) == compiled(d2, gate)


def test_closed_form_spectra_of_c_and_d_are_their_eigenvalues() -> None:
    # proofs/circulant.py, eig_C_minus_I: cos(2 pi m/n) - 1 -> + 1 survived (the closed
    # forms feed Props. 1-3's formulas in the notebooks, not a claim)
    from proofs import circulant
    from proofs.reference import ring

    for n in range(3, 9):
        C, D, _, _ = ring(n)
        for m in range(n):
            v = np.exp(2j * np.pi * m * np.arange(n) / n)  # the DFT vector v_m
            lam_c, lam_d = (complex(e(m, n)) for e in (circulant.eig_C_minus_I,
                                                       circulant.eig_D))
            np.testing.assert_allclose((C - np.eye(n)) @ v, lam_c * v, atol=1e-12)
            np.testing.assert_allclose(D @ v, lam_d * v, atol=1e-12)


def test_exact_lyapunov_check_accepts_exactly_the_rates_its_matrix_certifies() -> None:
    # proofs/closed_loop.py, lyapunov_exact: a 2 alpha P -> 1 alpha P in the continuous
    # condition survived: it certified rates beyond what P does
    from scipy.linalg import eigh, solve_continuous_lyapunov

    from proofs.closed_loop import lyapunov_exact, rational_P, tracker_matrices

    for Kp, Kd in ((1.0, 2.0), (4.0, 3.0), (0.5, 0.4)):
        A, F = tracker_matrices(Kp, Kd, 0.05)
        abscissa = -float(np.max(np.linalg.eigvals(A).real))
        P = solve_continuous_lyapunov((A + 0.8 * abscissa * np.eye(2)).T, -np.eye(2))
        Pf, Pm = rational_P(np.linalg.inv(P))
        # -(A'P + PA) - 2 alpha P >= 0 iff 2 alpha <= the least generalized eigenvalue
        certified = float(eigh(-(A.T @ Pm + Pm @ A), Pm, eigvals_only=True)[0]) / 2
        assert 0.8 * abscissa <= certified * (1 + 1e-6) and certified <= abscissa
        lam = 1.01 * float(np.max(np.abs(np.linalg.eigvals(F)))) ** 2
        check = lyapunov_exact
        assert check(Pf, Kp, Kd, 0.05, 0.999 * certified, lam)["continuous_lyapunov"]
        assert not check(Pf, Kp, Kd, 0.05, 1.001 * certified, lam)["continuous_lyapunov"]


@pytest.mark.slow
def test_the_lowpass_slip_is_killed_by_the_filter_test() -> None:
    # proofs/lyapunov/l2gain.py: (hold/tau) * (3 w - x) -> (hold/tau) / (3 w - x) in the
    # Monte Carlo's low-pass inputs survived: the bound stays a (weaker) lower bound
    from analysis.mutate.mapping import ROOT
    from analysis.mutate.operators import find_site
    from analysis.mutate.runner import run_mutant

    rel = "proofs/lyapunov/l2gain.py"
    site = find_site((ROOT / rel).read_text(), "arithmetic",
                     "(hold / tau)[:, None] * (rng.standard_normal((len(tau), n)) * 3 - x)",
                     "(hold / tau)[:, None] / (rng.standard_normal((len(tau), n)) * 3 - x)",
                     "x = x + (hold / tau)")
    test = "tests/test_l2gain.py::test_lowpass_inputs_are_first_order_filtered_white_noise"
    rec = run_mutant({"file": rel, "site": site.as_dict(), "claims": [], "baseline": {},
                      "tests": [test], "numba": False, "test_timeout": 300.0})
    assert rec["killed_by_tests"] == [test]


@pytest.mark.slow
def test_both_slips_of_the_block_normalisation_are_killed_by_its_test() -> None:
    # proofs/lyapunov/sdp.py, _blocks_lmi: P >= I as the cone p + r - 2 >= ||(p - r, 2 q)||;
    # either 2 -> 1 leaves the certified rates as they were (a P that meets the LMI below
    # the exact rate is positive definite, and its multiples meet either normalisation)
    # but returns blocks that break the normalisation P_k >= I the function states
    from analysis.mutate.mapping import ROOT
    from analysis.mutate.operators import find_site
    from analysis.mutate.runner import run_mutant

    rel = "proofs/lyapunov/sdp.py"
    line = "cons = [cp.SOC(p + r - 2, cp.vstack([p - r, 2 * q]), axis=0),"
    test = "tests/test_lyapunov.py::test_block_certificates_meet_their_normalisation"
    for nth in (0, 1):
        site = find_site((ROOT / rel).read_text(), "constant", "2", "1", line, nth)
        rec = run_mutant({"file": rel, "site": site.as_dict(), "claims": [], "baseline": {},
                          "tests": [test], "numba": False, "test_timeout": 300.0})
        assert rec["killed_by_tests"] and rec["killed_by_tests"][0].startswith(test)


def test_the_extra_white_noise_block_returns_the_same_ratios() -> None:
    # proofs/lyapunov/l2gain.py: nb = steps // per + 2 is recorded equivalent; with one
    # generator per noise family the mutant must return exactly the original's numbers
    import sys
    import types

    from analysis.mutate.mapping import ROOT
    from analysis.mutate.operators import find_site, mutate_source
    from proofs.lyapunov import l2gain, ring

    rel = "proofs/lyapunov/l2gain.py"
    source = (ROOT / rel).read_text()
    site = find_site(source, "constant", "1", "2", "nb = steps // per + 1")
    mutant = types.ModuleType("l2gain_mutant")
    sys.modules[mutant.__name__] = mutant
    try:
        exec(compile(mutate_source(source, site.index, site.operator, site.variant),
                     rel, "exec"), mutant.__dict__)
        for version in (1, 3):
            args = (version, 5, ring.Gains())
            kwargs = {"samples": 4, "horizon": 12.0, "dt": 0.05}
            assert mutant.monte_carlo_gain(*args, np.random.default_rng(2), **kwargs) == \
                l2gain.monte_carlo_gain(*args, np.random.default_rng(2), **kwargs)
    finally:
        del sys.modules[mutant.__name__]


def test_the_controller_starts_at_the_measured_polar_state_and_the_reference_speed(
        rng: np.random.Generator) -> None:
    # encircle_core/control/controller.py, init_state: its column indices and the order of
    # flat_map's arguments survived the claims, and its only test compared three
    # implementations that all start from it; held here to the polar speed of the
    # exosystems' first rates, sqrt(rho'^2 + (rho phi')^2), computed independently
    from encircle_core.control.controller import init_state
    from encircle_core.control.dfl import TrackerGains
    from encircle_core.control.exosystems import PlannerGains, planner_rates
    from encircle_core.control.ordering import ring_neighbours

    gains = PlannerGains(version=1, R=0.5, K_rho=0.1, K_phi=0.1, Omega=0.06)
    tracker = TrackerGains()
    for n in (3, 5):
        polar = np.column_stack([rng.uniform(0.3, 2.0, n), rng.uniform(-np.pi, np.pi, n),
                                 rng.uniform(-np.pi, np.pi, n)])
        nb = ring_neighbours(polar[:, 2])
        state = init_state(polar, nb, np.zeros(n), gains, tracker)
        np.testing.assert_array_equal(state.rho_r, polar[:, 0])
        np.testing.assert_array_equal(state.phi_r, polar[:, 2])
        np.testing.assert_array_equal(state.Omega_r, np.zeros(n))
        rates = planner_rates(polar[:, 0], nb, np.zeros(n), np.zeros(n), gains)
        speed = np.hypot(rates.drho, polar[:, 0] * rates.dphi)
        np.testing.assert_allclose(state.xi, np.maximum(speed, tracker.xi_min), rtol=1e-12)
        assert np.all(speed > tracker.xi_min)  # the speed decides, not the floor
