"""``encircle certify``: the certificates it writes pass an independent check.

The check here shares nothing with ``proofs.lyapunov``: ``A`` is rebuilt from the paper's
Appendix, the subspace ``1'e = 0`` gets its own basis (SVD null space) and the decay rate
is the spectral abscissa of ``A`` on that subspace.
"""

from __future__ import annotations

import numpy as np
import pytest

from analysis.cli import main
from analysis.commands.certify import VERSION_GAINS

GAINS = {"K_phi": 1.0, "Omega": 0.06, "s": 10.0, "K_Omega": 0.25}


def appendix_A(version: int, n: int, g: dict[str, float]) -> np.ndarray:
    """Error dynamics from the Appendix (Props. 1-2) and Eqs. (5)-(6), rebuilt here."""
    C = np.zeros((n, n))
    D = np.zeros((n, n))
    for i in range(n):
        C[i, (i + 1) % n] += 0.5
        C[i, (i - 1) % n] += 0.5
        D[i, (i + 1) % n] += 0.5  # Delta_i = (phi_{i+1} - phi_{i-1})/2
        D[i, (i - 1) % n] -= 0.5
    L = C - np.eye(n)
    if version == 1:
        return g["K_phi"] * L
    if version == 2:
        return g["K_phi"] * L + D / g["s"]
    Z = np.zeros((n, n))
    return np.block([[Z, g["K_Omega"] * np.eye(n)], [L, g["K_phi"] * L]])


def subspace(version: int, n: int) -> np.ndarray:
    ones = np.ones((1, n))
    if version == 3:
        ones = np.block([[ones, np.zeros((1, n))], [np.zeros((1, n)), ones]])
    _, _, vt = np.linalg.svd(ones)
    return vt[ones.shape[0]:].T


def true_rate(version: int, n: int, g: dict[str, float], A: np.ndarray | None = None
              ) -> float:
    if A is not None and A.shape[0] <= 400:
        V = subspace(version, n)
        return -float(np.max(np.linalg.eigvals(V.T @ A @ V).real))
    # large n: the Lemma's quadratic per ring eigenvalue mu of C - I (closed form)
    mu = np.cos(2 * np.pi * np.arange(1, n) / n) - 1
    if version in (1, 2):
        return -float(np.max(g["K_phi"] * mu))
    disc = np.sqrt((g["K_phi"] * mu) ** 2 + 4 * g["K_Omega"] * mu + 0j)
    return -float(np.max(((g["K_phi"] * mu + disc) / 2).real))


def run_certify(tmp_path, version: int, n: int, method: str) -> dict[str, np.ndarray]:
    out = tmp_path / f"v{version}_{n}_{method}.npz"
    gains = ",".join(f"{k}={v}" for k, v in GAINS.items() if k in VERSION_GAINS[version])
    rc = main(["certify", "--version", str(version), "--n", str(n), "--gains", gains,
               "--method", method, "--out", str(out)])
    assert rc == 0
    with np.load(out) as z:
        return {k: z[k] for k in z.files}


def independent_check(z: dict[str, np.ndarray], version: int, n: int) -> float:
    A, P, alpha = z["A"], z["P"], float(z["alpha"])
    assert np.allclose(A, appendix_A(version, n, GAINS), atol=1e-14)
    V = subspace(version, n)
    Ps = V.T @ P @ V
    L = V.T @ (A.T @ P + P @ A + 2 * alpha * P) @ V
    assert np.linalg.eigvalsh((Ps + Ps.T) / 2)[0] > 0
    lmax = np.linalg.eigvalsh((L + L.T) / 2)[-1]
    assert lmax <= 0
    # the stored basis spans the same subspace and is orthonormal
    B = z["basis"]
    assert np.allclose(B.T @ B, np.eye(B.shape[1]), atol=1e-10)
    assert np.allclose(V @ (V.T @ B), B, atol=1e-10)
    return alpha / true_rate(version, n, GAINS, A)


@pytest.mark.parametrize("version", [1, 2, 3])
def test_full_n5_passes_independent_check(tmp_path, version):
    z = run_certify(tmp_path, version, 5, "full")
    ratio = independent_check(z, version, 5)
    assert 0.99 <= ratio <= 1.0
    assert abs(float(z["ratio"]) - ratio) < 1e-9
    assert bool(z["check_exact_ok"]) and float(z["check_exact_lmi_min_pivot"]) > 0


@pytest.mark.parametrize("version", [1, 2, 3])
def test_reduced_n300_passes_independent_check(tmp_path, version):
    z = run_certify(tmp_path, version, 300, "reduced")
    ratio = independent_check(z, version, 300)
    assert 0.99 <= ratio <= 1.0


@pytest.mark.slow
@pytest.mark.parametrize(("version", "n"), [(1, 1000), (2, 600), (3, 300)])
def test_alln_n_about_1000_passes_independent_check(tmp_path, version, n):
    z = run_certify(tmp_path, version, n, "all-n")
    ratio = independent_check(z, version, n)
    assert 0.9 <= ratio <= 1.0


@pytest.mark.slow
def test_reduced_n10000_certifies_blockwise(tmp_path):
    z = run_certify(tmp_path, 3, 10_000, "reduced")
    assert not bool(z["dense"])
    assert bool(z["check_blocks_ok"])
    rate = true_rate(3, 10_000, GAINS)
    assert 0.99 <= float(z["alpha"]) / rate <= 1.0


@pytest.mark.parametrize("argv", [
    ["--gains", "K_phi=1,bogus=2"], ["--gains", "K_phi=-1"], ["--gains", "K_Omega=nan"],
    ["--gains", "K_phi=0"], ["--n", "0"], ["--method", "magic"], ["--version", "4"],
])
def test_bad_input_exits_2(tmp_path, capsys, argv):
    base = {"--version": "1", "--n": "5", "--method": "reduced"}
    args = dict(base)
    args[argv[0]] = argv[1]
    flat = ["certify", "--out", str(tmp_path / "x.npz")]
    for k, v in args.items():
        flat += [k, v]
    assert main(flat) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "error" in err
    assert not (tmp_path / "x.npz").exists()


def test_output_explains_alpha_and_echoes_the_gains(tmp_path, capsys):
    out = tmp_path / "c.npz"
    assert main(["certify", "--version", "3", "--n", "8", "--gains", "K_phi=0.5",
                 "--method", "reduced", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "1/s" in text and "time constant 1/alpha" in text
    assert "K_phi = 0.5 1/s" in text and "K_Omega = 0.25 1/s^2 (default)" in text
    with np.load(out) as z:
        alpha = float(z["alpha"])
        recorded = __import__("json").loads(str(z["gains"]))
    assert f"{1 / alpha:.4g} s" in text
    assert recorded == {"K_phi": 0.5, "K_Omega": 0.25}  # no Omega, no s for Version 3


@pytest.mark.parametrize("version,gain", [(3, "s=10"), (3, "Omega=0.1"), (1, "K_Omega=1"),
                                          (2, "Omega=0.1")])
def test_gains_that_do_not_apply_are_refused(tmp_path, capsys, version, gain):
    out = tmp_path / "x.npz"
    assert main(["certify", "--version", str(version), "--n", "5", "--gains", gain,
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "does not apply" in err
    assert not out.exists()


def test_missing_gains_refused_unless_defaults_printed(tmp_path, capsys):
    out = tmp_path / "x.npz"
    assert main(["certify", "--version", "2", "--n", "5", "--out", str(out)]) == 2
    assert "--gains is required" in capsys.readouterr().err
    assert main(["certify", "--version", "2", "--n", "5", "--default-gains",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "K_phi = 1 1/s (default)" in text and "s = 10 s (default)" in text


def test_help_explains_the_methods(capsys):
    with pytest.raises(SystemExit):
        main(["certify", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for word in ("full:", "reduced:", "all-n:", "Fourier mode", "every n", "1/s"):
        assert word in text
