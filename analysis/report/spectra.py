"""Section 4: the spectra of the Appendix error dynamics (Props. 1-3) for several ``n`` and
every version, and the sampled-data stability regions of the planner as implemented
(explicit Euler at period ``h``, :mod:`proofs.lyapunov.sampled`).

Choices: the gains are :class:`proofs.lyapunov.ring.Gains` (``K_phi = 1``, ``s = 10``,
``K_Omega = 0.25``), the ones the certificates use; the closed-form eigenvalues of
:mod:`proofs.circulant` are drawn over the numerical eigenvalues of the matrices of
:func:`proofs.lyapunov.ring.error_dynamics` and the largest distance between the two sets
is quoted (above ``1e-6`` the section reports an error: a double root of the Lemma's
quadratic, e.g. Version 3 at ``n = 4``, ``m = 1`` with these gains, is a Jordan block that
``eigvals`` resolves only to about the square root of machine epsilon, 1e-8). The
stability regions are the closed-form per-mode conditions evaluated on a grid; random
points are re-checked by the spectral radius of the Euler map and the boundary by the
discrete-time SDP certificates.
"""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import sympy as sp  # noqa: E402

from analysis.report.base import Context, SectionResult, fmt, image  # noqa: E402
from analysis.report.mathml import MathSet  # noqa: E402
from encircle_core.io import write_atomic  # noqa: E402

TITLE = "4. Spectra and sampled-data stability"
NS = (3, 4, 6, 10)
EIG_TOL = 1e-6
H_PLANNER = 0.05  # the simulator's control period dt (scenario default)


def closed_form_eigs(version: int, n: int, gains: Any) -> np.ndarray:
    """Every eigenvalue of the error dynamics from the closed forms of
    :mod:`proofs.circulant` (Props. 1-3), modes ``m = 0..n-1``."""
    from proofs import circulant as pc

    subs = {pc.Kphi: gains.K_phi, pc.f_sym: 1.0 / gains.s, pc.KOm: gains.K_Omega}
    exprs = {1: (pc.eig_prop1(),), 2: (pc.eig_prop2(),), 3: pc.eig_prop3()}[version]
    out = []
    for e in exprs:
        fn = sp.lambdify((pc.m_sym, pc.n_sym), e.subs(subs), "numpy")
        out.append(np.asarray(fn(np.arange(n) + 0j, n + 0j), complex) * np.ones(n))
    return np.concatenate(out)


def set_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Hausdorff distance between two finite sets of complex numbers."""
    d = np.abs(a[:, None] - b[None, :])
    return float(max(d.min(axis=1).max(), d.min(axis=0).max()))


def _save(fig: Any, ctx: Context, name: str) -> Any:
    fig.tight_layout()
    path = ctx.figure(name)
    write_atomic(path, lambda fh: fig.savefig(fh, format="png", dpi=110))
    plt.close(fig)
    return path


def eigen_figure(ctx: Context, version: int, gains: Any) -> tuple[Any, float]:
    """Eigenvalues of the error dynamics in the complex plane for each ``n`` of :data:`NS`;
    returns the figure and the largest closed-form vs numerical distance."""
    from proofs.lyapunov.ring import error_dynamics

    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    worst = 0.0
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(NS)))
    for n, c in zip(NS, colors, strict=True):
        num = np.linalg.eigvals(error_dynamics(version, n, gains))
        cf = closed_form_eigs(version, n, gains)
        worst = max(worst, set_distance(num, cf))
        ax.plot(num.real, num.imag, "o", ms=7, mfc="none", color=c, label=f"n = {n}: eig(A)")
        ax.plot(cf.real, cf.imag, "x", ms=5, color=c)
    ax.plot([], [], "kx", label="closed form (Props. 1-3)")
    ax.axvline(0.0, color="k", lw=0.7)
    ax.axhline(0.0, color="k", lw=0.4)
    ax.set_xlabel("Re lambda [1/s]")
    ax.set_ylabel("Im lambda [1/s]")
    ax.set_title(f"Version {version}: eigenvalues of the error dynamics "
                 f"(K_phi = {gains.K_phi:g}, s = {gains.s:g}, K_Omega = {gains.K_Omega:g})",
                 fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    return _save(fig, ctx, f"spectrum-v{version}.png"), worst


def stable_grid(version: int, n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Closed-form sampled-data stability (module docstring of
    :mod:`proofs.lyapunov.sampled`) on arrays ``a = K_phi h`` and ``b`` (``h/s`` for
    Version 2, ``K_Omega h^2`` for Version 3), every mode ``k`` of ``n`` at once."""
    from proofs.lyapunov import ring

    k = ring.frequencies(n)
    m = ring.mode_m(n, k)
    A, B, M = a[..., None], b[..., None], m
    if version == 2:
        sn = ring.mode_sin(n, k)
        sn[2 * k == n] = 0.0
        return np.all((1 - A * M) ** 2 + (B * sn) ** 2 < 1, axis=-1)
    return np.all((B * M > 0) & ((A - B) * M > 0) & ((A - B) * M < 2)
                  & ((2 * A - B) * M < 4), axis=-1)


def recheck_grid(version: int, n: int, rng: np.random.Generator, count: int,
                 a_hi: float, b_hi: float) -> tuple[int, int]:
    """Random points of the plane: how many the closed form and the spectral radius of
    the Euler map classify alike (points within 1e-6 of the boundary excluded)."""
    from proofs.lyapunov.sampled import spectral_radius

    same = total = 0
    for a, b in zip(rng.uniform(0, a_hi, count), rng.uniform(0, b_hi, count), strict=True):
        r = spectral_radius(version, n, float(a), float(b))
        if abs(r - 1.0) < 1e-6:
            continue
        total += 1
        same += bool(stable_grid(version, n, np.array(a), np.array(b))) == (r < 1.0)
    return same, total


def region_figure(ctx: Context, version: int, ns: tuple[int, ...], certify_n: int,
                  gains: Any) -> tuple[Any, dict[str, Any]]:
    """Stable region of ``(K_phi h, b)`` per ``n`` (contours), the SDP-certified boundary
    at ``n = certify_n`` and the operating point of the default gains at ``h = 0.05 s``."""
    from proofs.lyapunov import sampled

    a_hi, b_hi = (2.2, 1.2) if version == 2 else (2.6, 2.6)
    a, b = np.meshgrid(np.linspace(0, a_hi, 321), np.linspace(1e-4, b_hi, 241))
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    colors = plt.cm.plasma(np.linspace(0, 0.8, len(ns)))
    for n, c in zip(ns, colors, strict=True):
        ax.contour(a, b, stable_grid(version, n, a, b).astype(float), levels=[0.5],
                   colors=[c], linewidths=1.4)
        ax.plot([], [], color=c, label=f"n = {n}: stability boundary")
    rng = ctx.rng(f"sampled-v{version}")
    same, total = recheck_grid(version, certify_n, rng, 300, a_hi, b_hi)
    cert = []
    if version == 2:
        for bb in np.linspace(0.1, 0.9, 5):
            cert.append((sampled.certified_a_max(2, certify_n, float(bb))[0], bb))
        ax.plot([0, min(a_hi, b_hi)], [0, min(a_hi, b_hi)], "k--", lw=0.9,
                label="K_phi s = 1 (order kept to the right, order-v2)")
        op = (gains.K_phi * H_PLANNER, H_PLANNER / gains.s)
        ylabel = "b = h / s"
    else:
        for aa in np.linspace(0.3, 1.5, 5):  # inside the stable range of n = 4
            cert.append((aa, sampled.certified_b_max(certify_n, float(aa))))
        op = (gains.K_phi * H_PLANNER, gains.K_Omega * H_PLANNER**2)
        ylabel = "b = K_Omega h^2"
    ax.plot(*zip(*cert, strict=True), "ks", mfc="none", ms=7,
            label=f"SDP-certified boundary, n = {certify_n}")
    ax.plot(*op, "r*", ms=11, label=f"default gains at h = {H_PLANNER:g} s")
    ax.set_xlabel("a = K_phi h")
    ax.set_ylabel(ylabel)
    ax.set_title(f"Version {version}: sampled-data (Euler) stability regions", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right" if version == 2 else "upper left")
    return _save(fig, ctx, f"sampled-v{version}.png"), {"same": same, "total": total}


def v1_bound_figure(ctx: Context, ns_cert: tuple[int, ...]) -> tuple[Any, float]:
    """Version 1: the largest stable ``K_phi h`` against ``n`` (closed form, and SDP
    certificates at ``ns_cert``); returns the largest relative gap between the two."""
    from proofs.lyapunov import sampled

    ns = np.arange(2, 31)
    closed = [sampled.a_max_closed_form(1, int(n)) for n in ns]
    cert = [sampled.certified_a_max(1, n)[0] for n in ns_cert]
    gap = max(abs(c - sampled.a_max_closed_form(1, n)) / sampled.a_max_closed_form(1, n)
              for c, n in zip(cert, ns_cert, strict=True))
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    ax.step(ns, closed, where="mid", color="k", lw=1.2, label="2 / m_max (closed form)")
    ax.plot(ns_cert, cert, "o", mfc="none", ms=8, label="SDP-certified (discrete Lyapunov)")
    ax.axhline(0.1 * H_PLANNER, color="r", ls=":", label="paper-fig4: K_phi h = 0.005")
    ax.set_xlabel("n (robots)")
    ax.set_ylabel("largest stable K_phi h")
    ax.set_yscale("log")
    ax.set_title("Version 1: sampled-data stability bound", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    return _save(fig, ctx, "sampled-v1.png"), gap


def _equations(math: MathSet) -> list[str]:
    from proofs import circulant as pc

    lam = sp.Symbol("lambda_m")
    p3 = pc.eig_prop3()
    return ["Closed-form eigenvalues on the Fourier mode m = 0, ..., n-1 "
            "(`circulant-spectra`, proved for every n):",
            "Version 1 (Prop. 1):", math.md(sp.Eq(lam, pc.eig_prop1()), display=True),
            "Version 2 (Prop. 2, with the corrected sign of D):",
            math.md(sp.Eq(lam, pc.eig_prop2()), display=True),
            "Version 3 (Prop. 3, the roots of the Lemma's quadratic):",
            math.md(sp.Eq(sp.Symbol("lambda_m^±"), p3[0]), display=True),
            "(and the other root with the minus sign: "
            + math.md(p3[1]) + ").",
            "Mode 0 is the invariant direction 1 (eigenvalue 0, the common motion); the "
            "decay rate is the smallest -Re lambda over the other modes."]


def build(ctx: Context) -> SectionResult:
    """Eigenvalue plots (Versions 1-3, several n) and sampled-data stability regions.

    Parameters
    ----------
    ctx
        The report being built; ``--quick`` certifies fewer boundary points.

    Returns
    -------
    Markdown with the equations (MathML), six figures and the re-checks they passed.
    """
    from proofs.lyapunov.ring import Gains

    gains = Gains()
    math = MathSet()
    md = [f"## {TITLE}",
          "The paper proves convergence through the spectra of circulant matrices "
          "(Appendix). Here those spectra are drawn for several team sizes, next to the "
          "closed forms, and the planner as the simulator runs it (explicit Euler at the "
          "control period h) is checked for stability in the gain plane.",
          *_equations(math)]
    figures: list[str] = []
    errors: list[str] = []
    for version in (1, 2, 3):
        path, worst = eigen_figure(ctx, version, gains)
        figures.append(ctx.rel(path))
        md.append(image(ctx, path, f"Version {version}: eigenvalues of the Appendix error "
                        f"dynamics for n = {', '.join(map(str, NS))} (circles: numerical "
                        f"eigenvalues of A; crosses: closed form). Largest distance between "
                        f"the two sets: {fmt(worst, 3)}"))
        if not worst <= EIG_TOL:
            errors.append(f"spectrum V{version}: closed form and eig(A) differ by {worst:.3g}")
    md.append("### Sampled-data stability")
    md.append("The simulator steps the phases by explicit Euler at h = 0.05 s, so the error "
              "obeys e_{k+1} = (I + h A) e_k (`lyapunov-sampled-data`, conditional). "
              "Stable regions below are the closed-form per-mode conditions; squares are "
              "SDP certificates (a discrete-time Lyapunov matrix found by bisection), and "
              "random points of each plane are re-checked by the spectral radius of the "
              "Euler map.")
    ns_cert = (3, 4) if ctx.quick else (3, 4, 5, 6, 8, 10)
    path, gap = v1_bound_figure(ctx, ns_cert)
    figures.append(ctx.rel(path))
    md.append(image(ctx, path, "Version 1: largest stable K_phi h against n; the SDP "
                    f"certificates match the closed form to {fmt(gap, 2)} (relative); "
                    "paper-fig4 runs 200 times below the bound"))
    for version in (2, 3):
        path, chk = region_figure(ctx, version, NS, 4, gains)
        figures.append(ctx.rel(path))
        md.append(image(ctx, path, f"Version {version}: stable region of the Euler-stepped "
                        f"planner per n (inside the curves); {chk['same']} of "
                        f"{chk['total']} random points classified alike by the closed form "
                        "and the spectral radius"))
        if chk["same"] != chk["total"]:
            errors.append(f"sampled-data V{version}: closed form and spectral radius "
                          f"disagree on {chk['total'] - chk['same']} points")
    if errors:
        md.append("> **Re-checks failed:** " + "; ".join(errors) + ".")
    return SectionResult("\n\n".join(md), figures=figures, errors=errors, math=math.spans)
