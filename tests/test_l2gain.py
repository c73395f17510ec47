"""L2 gain from broadcast-phase noise to the phase error: the bounded-real-lemma bound
agrees with a frequency sweep (and Version 1's closed form) and bounds the gains seen in
Monte Carlo simulation of the noisy phase dynamics, which come close to it."""

from __future__ import annotations

import numpy as np
import pytest

from proofs.lyapunov import l2gain, ring

G = ring.Gains(K_phi=1.0, Omega=0.06, s=10.0, K_Omega=0.25)


@pytest.mark.parametrize("n", [5, 6])
@pytest.mark.parametrize("version", [1, 2, 3])
def test_brl_matches_frequency_sweep(version, n):
    A, B, C = l2gain.restricted(version, n, G)
    gamma, P = l2gain.brl_gain(A, B, C)
    sweep, _ = l2gain.hinf_sweep(A, B, C)
    assert gamma == pytest.approx(sweep, rel=1e-5)
    assert np.linalg.eigvalsh(0.5 * (P + P.T))[0] > -1e-9
    if version == 1:
        assert gamma == pytest.approx(l2gain.v1_gain_closed_form(n), rel=1e-6)


def test_noise_common_mode_does_not_reach_the_phase_error():
    n = 6
    for version in (1, 2, 3):
        Bw = l2gain.noise_input(version, n, G)
        Cz = l2gain.output_matrix(version, n)
        A = ring.error_dynamics(version, n, G)
        # transfer of w = 1 to z is zero at every frequency (A is singular at w = 0)
        for w in (0.01, 0.3, 3.0):
            T = Cz @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, Bw @ np.ones(n))
            assert np.max(np.abs(T)) < 1e-10
        assert np.max(np.abs(Bw @ np.ones(n))) > 0 or version != 3


@pytest.mark.slow
@pytest.mark.parametrize("version", [1, 3])
def test_monte_carlo_below_and_near_the_bound(version):
    n = 6
    A, B, C = l2gain.restricted(version, n, G)
    gamma, _ = l2gain.brl_gain(A, B, C)
    mc = l2gain.monte_carlo_gain(version, n, G, np.random.default_rng(11), samples=48,
                                 horizon=150.0)
    best = max(mc.values())
    assert best <= gamma * (1 + 1e-3)
    assert best >= 0.8 * gamma
    assert mc["white"] < mc["sinusoid"]  # broadband noise is attenuated


def test_lowpass_inputs_are_first_order_filtered_white_noise():
    # x_{i+1} = (1 - a) x_i + 3 a w_i with a = hold/tau: the lag-one regression recovers
    # 1 - a and the innovations are white with standard deviation 3 a, for each tau
    tau, hold = np.array([2.0, 8.0]), 0.1
    x = l2gain.lowpass_noise(np.random.default_rng(4), tau, hold, 6000, 3)
    for k, t in enumerate(tau):
        a = hold / t
        prev, nxt = x[:-1, k].ravel(), x[1:, k].ravel()
        slope = prev @ nxt / (prev @ prev)
        innovations = nxt - (1 - a) * prev
        assert abs(slope - (1 - a)) < 0.2 * a
        assert abs(np.std(innovations) / (3 * a) - 1) < 0.05
        lag = innovations[3:] @ innovations[:-3] / (innovations @ innovations)
        assert abs(lag) < 0.05
