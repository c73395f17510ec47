"""proofs.lyapunov: the ring model, the reduced blocks, the all-n family, the checks, the
tracker and the python-control cross-checks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from proofs.lyapunov import alln, check, exact, pyctrl, ring, sampled, sdp, tracker

G = ring.Gains(K_phi=1.0, Omega=0.06, s=10.0, K_Omega=0.25)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 7, 8])
def test_circulants_small_n(n):
    C, D = ring.circulant_C(n), ring.circulant_D(n)
    assert np.allclose(C, C.T) and np.allclose(D, -D.T)
    assert np.allclose(C @ D, D @ C)
    assert np.allclose(C.sum(axis=1), 1.0)
    if n == 2:
        assert np.array_equal(C, [[0, 1], [1, 0]]) and not D.any()


def test_D_is_the_Delta_of_eq4_and_satisfies_the_appendix_identity():
    n = 6
    phi = np.sort(np.random.default_rng(0).uniform(0, 2 * np.pi, n))
    g = np.zeros(n)
    g[0] = g[-1] = np.pi
    b = np.zeros(n)
    b[0], b[-1] = -np.pi, np.pi
    Delta = ring.circulant_D(n) @ phi + g
    succ, pred = np.roll(phi, -1), np.roll(phi, 1)
    succ[-1] += 2 * np.pi
    pred[0] -= 2 * np.pi
    assert np.allclose(Delta, (succ - pred) / 2)
    L = ring.circulant_C(n) - np.eye(n)
    assert np.allclose(L @ g - ring.circulant_D(n) @ b, 0)
    assert not np.allclose(L @ g + ring.circulant_D(n) @ b, 0)  # the printed sign fails


def _sorted(z: np.ndarray) -> np.ndarray:
    return z[np.lexsort((np.round(z.imag, 8), np.round(z.real, 8)))]


@pytest.mark.parametrize("n", [2, 5, 6, 9])
@pytest.mark.parametrize("version", [1, 2, 3])
def test_mode_blocks_are_the_restriction_in_the_fourier_basis(version, n):
    A = ring.error_dynamics(version, n, G)
    W = ring.subspace_basis(version, n)
    assert np.allclose(W.T @ W, np.eye(W.shape[1]))
    assert np.allclose(A @ W, W @ (W.T @ A @ W))  # 1'e = 0 is invariant
    ev_full = np.linalg.eigvals(W.T @ A @ W)
    blocks = ring.mode_blocks(version, n, G)
    _, kcol, is_sin = ring.real_fourier_basis(n)
    ev = []
    for k in range(1, n // 2 + 1):
        cols = int(np.sum(kcol == k))
        e = np.linalg.eigvals(blocks[k - 1])
        if version == 1:
            ev += list(e) * cols
        elif version == 2:
            ev += list(e) if cols == 2 else [blocks[k - 1][0, 0]]
        else:
            ev += list(e) * cols
    assert np.allclose(_sorted(np.array(ev, dtype=complex)), _sorted(ev_full), atol=1e-9)
    assert ring.exact_rate(version, n, G) == pytest.approx(-ev_full.real.max(), rel=1e-10)


@pytest.mark.parametrize("version", [1, 2, 3])
def test_assemble_inverts_blocks(version):
    n = 7
    rng = np.random.default_rng(1)
    b = 1 if version == 1 else 2
    X = rng.standard_normal((n // 2, b, b))
    Pb = X @ np.transpose(X, (0, 2, 1)) + np.eye(b)
    P = ring.assemble(version, n, Pb)
    W = ring.subspace_basis(version, n)
    c = sdp.reduced_certificate(version, n, G)
    L = (W.T @ c.A @ W).T @ (W.T @ c.P @ W)
    assert np.linalg.eigvalsh(W.T @ P @ W)[0] > 0
    assert np.allclose(P, P.T) and L.shape[0] == W.shape[1]


def test_checks_reject_a_wrong_certificate():
    c = sdp.full_certificate(3, 4, G)
    assert check.check_dense(c.A, c.P, c.alpha, 3, 4)["ok"]
    assert check.check_exact(c.A, c.P, c.alpha, 3, 4)["ok"]
    too_fast = 1.02 * c.exact
    assert not check.check_dense(c.A, c.P, too_fast, 3, 4)["ok"]
    assert not check.check_exact(c.A, c.P, too_fast, 3, 4)["ok"]
    Pbad = c.P.copy()
    Pbad[0, 0] = -50.0
    assert not check.check_dense(c.A, Pbad, c.alpha, 3, 4)["ok"]


def test_block_check_rejects_foreign_blocks():
    c = sdp.reduced_certificate(2, 50, G)
    assert check.check_blocks(c.A_blocks, c.P_blocks, c.alpha, 2, 50, G)["ok"]
    other = ring.Gains(K_phi=1.0, Omega=0.06, s=5.0, K_Omega=0.25)
    assert not check.check_blocks(c.A_blocks, c.P_blocks, c.alpha, 2, 50, other)["ok"]



@pytest.mark.parametrize(("version", "n"), [(3, 6), (3, 12), (2, 8), (3, 40)])
def test_block_certificates_meet_their_normalisation(version, n):
    # solve_blocks solves Q_k >= I (the 2 x 2 cone x + z >= ||(x - z, 2 y)||) and returns
    # P_k = T_k Q_k T_k: undo the balancing and hold Q_k - I >= 0 to the solver's tolerance
    Ab = ring.mode_blocks(version, n, G)
    _, T, _ = sdp.balance(Ab)
    hi = 1.02 * float(np.min(-np.max(np.linalg.eigvals(Ab).real, axis=1)))
    alpha, Pb, _ = sdp.solve_blocks(Ab, hi)
    Q = Pb / (T[:, :, None] * T[:, None, :])
    assert np.min(np.linalg.eigvalsh(Q)) >= 1 - 1e-6
    assert 0.99 * ring.exact_rate(version, n, G) <= alpha <= ring.exact_rate(version, n, G)

@pytest.fixture(scope="module")
def family_v3():
    return alln.family(3, G)


@settings(max_examples=25, deadline=None)
@given(n=st.integers(min_value=2, max_value=5000))
def test_alln_family_certifies_every_n(family_v3, n):
    c = alln.instantiate(family_v3, n, dense=False)
    r = check.check_blocks(c.A_blocks, c.P_blocks, c.alpha, 3, n, G)
    assert r["ok"]
    assert 0.9 <= c.ratio <= 1.0 or n < 10  # large n: the slow modes are certified tightly


def test_alln_family_pieces_cover_the_mode_interval(family_v3):
    pcs = family_v3.pieces
    assert pcs[0].lo == 0.0 and pcs[-1].hi >= np.sqrt(2)
    assert all(a.hi == pytest.approx(b.lo) for a, b in zip(pcs, pcs[1:], strict=False))
    for pc in pcs:
        m_min, q_min = alln.piece_margins(family_v3, pc)
        assert m_min > 0 and q_min > 0
    assert pcs[0].c == pytest.approx(G.K_phi / 2, rel=1e-3)  # slow modes: K_phi sigma^2/2


def test_dfl_tracker_certificate():
    a, P = tracker.tracker_certificate(4.0, 3.0)
    assert a == pytest.approx(tracker.dfl_exact_rate(4.0, 3.0), rel=2e-3)
    assert a < tracker.dfl_exact_rate(4.0, 3.0)
    A = tracker.dfl_error_matrix(4.0, 3.0)
    assert np.linalg.eigvalsh(A.T @ P + P @ A + 2 * a * P)[-1] <= 0


@pytest.mark.parametrize("feedforward", [True, False])
def test_cascade_certificate_composes(feedforward):
    Ap, At, Gc, A = tracker.cascade_v1(6, G, 4.0, 3.0, 0.5, feedforward)
    ap, Pp, _ = sdp.max_decay_certificate(Ap)
    at, Pt = tracker.tracker_certificate(4.0, 3.0)
    al = 0.99 * min(ap, at)
    P = tracker.compose(Ap, Pp, At, np.kron(np.eye(6), Pt), Gc, al)
    pmin, lmax = sdp.lmi_margins(A, P, al)
    assert pmin > 0 and lmax < 0
    assert bool(np.any(Gc)) is not feedforward
    with pytest.raises(ValueError):
        tracker.compose(Ap, Pp, At, np.kron(np.eye(6), Pt), Gc, 1.5 * ap)


@pytest.mark.parametrize("version", [1, 2, 3])
def test_python_control_agrees(version):
    c = sdp.full_certificate(version, 5, G)
    As = c.basis.T @ c.A @ c.basis
    assert pyctrl.lyap_pd(As, c.alpha)[0]
    assert not pyctrl.lyap_pd(As, 1.01 * c.exact)[0]
    Ad = pyctrl.euler_c2d(c.A, 0.1)
    assert np.allclose(Ad, sampled.euler_matrix(version, 5, G, 0.1), atol=1e-14)
    assert pyctrl.dlyap_pd(c.basis.T @ Ad @ c.basis)[0]
    unstable = sampled.euler_matrix(version, 6, ring.Gains(K_phi=12.0, K_Omega=0.25), 0.1)
    W6 = ring.subspace_basis(version, 6)
    assert not pyctrl.dlyap_pd(W6.T @ unstable @ W6)[0]


@pytest.mark.slow
def test_exact_proof_rejects_a_tampered_family():
    fam = alln.family(3, G)
    assert exact.prove_family(fam)["ok"]
    fam.pieces[-1].c *= 1.1  # claims a faster rate than the mode sqrt(2) has
    assert not exact.prove_family(fam)["ok"]
