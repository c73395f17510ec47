"""Sampled-data planner: the discrete-time certificates' stability bound on K_phi h is
confirmed by simulation - the Appendix recursion and encircle_core's planner - converging
just below it and diverging just above it."""

from __future__ import annotations

import numpy as np
import pytest

from proofs.lyapunov import ring, sampled

H = 0.1  # control period (10 Hz scans)
G = ring.Gains(K_phi=1.0, Omega=0.06, s=10.0, K_Omega=0.25)


def b_of(version: int, g: ring.Gains = G, h: float = H) -> float:
    return {1: 0.0, 2: h / g.s, 3: g.K_Omega * h * h}[version]


def gains_at(a: float, g: ring.Gains = G, h: float = H) -> ring.Gains:
    return ring.Gains(K_phi=a / h, Omega=g.Omega, s=g.s, K_Omega=g.K_Omega)


@pytest.mark.parametrize("n", [5, 6])
@pytest.mark.parametrize("version", [1, 2, 3])
def test_certified_bound_matches_jury_and_spectrum(version, n):
    b = b_of(version)
    a_cert, P = sampled.certified_a_max(version, n, b)
    a_cf = sampled.a_max_closed_form(version, n, b)
    assert 0.999 * a_cf <= a_cert <= a_cf
    assert sampled.spectral_radius(version, n, a_cert, b) < 1
    assert sampled.spectral_radius(version, n, 1.001 * a_cf, b) > 1
    M = sampled.euler_blocks(version, n, a_cert, b)
    for Pk, Mk in zip(P, M, strict=True):
        assert np.linalg.eigvalsh(Pk)[0] > 0
        assert np.linalg.eigvalsh(Mk.T @ Pk @ Mk - Pk)[-1] < 0


def test_version1_even_bound_is_one():
    assert sampled.a_max_closed_form(1, 6) == pytest.approx(1.0)
    assert sampled.a_max_closed_form(1, 5) == pytest.approx(2 / (1 + np.cos(np.pi / 5)))


def test_version3_needs_komega_h_below_kphi():
    # K_Omega h^2 >= K_phi h is unstable for any n, however small the gains
    assert sampled.spectral_radius(3, 7, 0.01, 0.0101) > 1
    assert sampled.spectral_radius(3, 7, 0.01, 0.0099) < 1


def test_euler_map_is_i_plus_hA_on_the_appendix_errors():
    for version in (1, 2, 3):
        Md = sampled.euler_matrix(version, 6, G, H)
        W = ring.subspace_basis(version, 6)
        ev = np.linalg.eigvals(W.T @ Md @ W)
        # Version 3 blocks are in the scaled state (h e_Omega, e_phi): a similarity
        blocks = sampled.euler_blocks(version, 6, G.K_phi * H, b_of(version))
        bev = np.linalg.eigvals(blocks).ravel()
        assert np.max(np.abs(np.abs(ev).max() - np.abs(bev).max())) < 1e-12


@pytest.mark.parametrize("n", [5, 6])
@pytest.mark.parametrize("version", [1, 2, 3])
@pytest.mark.slow
def test_appendix_recursion_converges_below_and_diverges_above(version, n):
    a_cert, _ = sampled.certified_a_max(version, n, b_of(version))
    for fac, converges in ((0.99, True), (1.01, False)):
        e = sampled.simulate_phases(version, n, gains_at(fac * a_cert), H, 4000,
                                    np.random.default_rng(7))
        growth = e[-1] / e[0]
        assert (growth < 1e-2) if converges else (growth > 1e2), (fac, growth)


@pytest.mark.parametrize("n", [5, 6])
@pytest.mark.parametrize("version", [1, 2, 3])
@pytest.mark.slow
def test_encircle_core_planner_converges_below_and_diverges_above(version, n):
    exo = pytest.importorskip("encircle_core.control.exosystems")
    a_cert, _ = sampled.certified_a_max(version, n, b_of(version))
    for fac, converges in ((0.99, True), (1.01, False)):
        a = fac * a_cert
        kw = {1: {"Omega": G.Omega}, 2: {"s": G.s}, 3: {"K_Omega": G.K_Omega}}[version]
        pg = exo.PlannerGains(version=version, R=0.5, K_rho=1.0, K_phi=a / H, **kw)
        phi0 = 2 * np.pi * np.arange(n) / n + 1e-6 * np.random.default_rng(3).standard_normal(n)
        run = exo.run_exosystem(phi0, pg, H, 4000)
        e = np.max(np.abs(run.phase_error), axis=1)
        growth = e[-1] / e[0] if converges else np.max(e) / e[0]
        assert (growth < 1e-2) if converges else (growth > 1e2), (fac, growth)


@pytest.mark.parametrize("a", [0.1, 0.5, 1.0])
def test_version3_komega_bound_certified(a):
    lo, hi = sampled.b_range_closed_form(6, a)
    b_cert = sampled.certified_b_max(6, a)
    assert 0.999 * hi <= b_cert <= hi and lo < b_cert
    assert sampled.spectral_radius(3, 6, a, 1.001 * hi) > 1


@pytest.mark.parametrize("use_core", [False, True])
@pytest.mark.slow
def test_version3_komega_bound_confirmed_by_simulation(use_core):
    n, a = 6, 0.5
    b_cert = sampled.certified_b_max(n, a)
    for fac, converges in ((0.98, True), (1.02, False)):
        K_Omega = fac * b_cert / H**2
        if use_core:
            exo = pytest.importorskip("encircle_core.control.exosystems")
            pg = exo.PlannerGains(version=3, R=0.5, K_rho=1.0, K_phi=a / H, K_Omega=K_Omega)
            phi0 = (2 * np.pi * np.arange(n) / n
                    + 1e-6 * np.random.default_rng(3).standard_normal(n))
            e = np.max(np.abs(exo.run_exosystem(phi0, pg, H, 6000).phase_error), axis=1)
        else:
            g = ring.Gains(K_phi=a / H, Omega=G.Omega, s=G.s, K_Omega=K_Omega)
            e = sampled.simulate_phases(3, n, g, H, 6000, np.random.default_rng(7))
        growth = e[-1] / e[0] if converges else np.max(e) / e[0]
        assert (growth < 1e-2) if converges else (growth > 1e2), (fac, growth)
