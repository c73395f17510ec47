"""Eigenvalue map and gain-plane regions of analysis.studies.spectra."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.studies.spectra import order_region, sampled_region, spectrum_map
from proofs.lyapunov.ring import Gains


def test_version1_eigenvalues_are_the_circulant_spectrum() -> None:
    sp = spectrum_map(1, 6, Gains(K_phi=0.4), 0.05)
    m = 1 - np.cos(2 * np.pi * np.arange(1, 4) / 6)
    assert np.allclose(np.sort(sp.eig.real), np.sort(-0.4 * m)) and np.allclose(sp.eig.imag, 0)
    assert sp.exact_rate == pytest.approx(0.4 * 0.5)
    assert sp.sampled_rate == pytest.approx(-np.log(1 - 0.05 * 0.4 * 0.5) / 0.05)


@pytest.mark.parametrize("n", [4, 5])
def test_sampled_stability_flips_at_the_closed_form_bound(n: int) -> None:
    dt = 0.5
    a_max = spectrum_map(1, n, Gains(K_phi=1.0), dt).a_max
    assert a_max == pytest.approx(2 / (1 - np.cos(2 * np.pi * (n // 2) / n)))
    below = spectrum_map(1, n, Gains(K_phi=0.99 * a_max / dt), dt)
    above = spectrum_map(1, n, Gains(K_phi=1.01 * a_max / dt), dt)
    assert below.sampled_stable and not above.sampled_stable
    assert below.sampled_rate > 0 > above.sampled_rate


def test_version2_order_is_kept_iff_kphi_s_at_least_one() -> None:
    assert spectrum_map(2, 5, Gains(K_phi=0.2, s=5.0), 0.05).order_kept
    assert not spectrum_map(2, 5, Gains(K_phi=0.2, s=4.9), 0.05).order_kept
    assert spectrum_map(2, 2, Gains(K_phi=0.2, s=1.0), 0.05).order_kept
    reg = order_region(2, 5, np.array([0.1, 0.2, 0.5]), np.array([1.0, 5.0, 20.0]))
    assert reg.tolist() == [[False, False, False], [False, True, True], [True, True, True]]


@pytest.mark.parametrize("version", [1, 2, 3])
def test_sampled_region_agrees_with_the_euler_eigenvalues(version: int) -> None:
    n, dt = 5, 0.8
    kphi = np.linspace(0.05, 3.0, 13)
    second = np.array([0.5, 2.0, 8.0]) if version == 2 else np.array([0.05, 0.4, 1.5])
    reg = sampled_region(version, n, dt, kphi, second)
    for i, y in enumerate(second):
        for j, k in enumerate(kphi):
            g = Gains(K_phi=k, s=y, K_Omega=y)
            assert reg[i, j] == spectrum_map(version, n, g, dt).sampled_stable, (i, j)
    assert reg.any() and not reg.all()


def test_version3_order_threshold_matches_the_ratio() -> None:
    from proofs.ordering import v3_ratio_threshold

    r = v3_ratio_threshold(4)
    assert spectrum_map(3, 4, Gains(K_phi=1.0, K_Omega=0.95 * r), 0.01).order_kept
    assert not spectrum_map(3, 4, Gains(K_phi=1.0, K_Omega=1.05 * r), 0.01).order_kept


def test_spectrum_map_needs_two_robots() -> None:
    with pytest.raises(ValueError, match="n >= 2"):
        spectrum_map(1, 1, Gains(), 0.05)
