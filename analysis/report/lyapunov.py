"""Section 5: Lyapunov certificates of the Appendix error dynamics (Versions 1-3): the
certified decay rate ``alpha`` of each method beside the exact spectral rate, for small n,
each certificate re-checked independently (:mod:`proofs.lyapunov.check`), and the time each
method takes against n (:func:`analysis.bench.certify.figure`, its quick sizes in both
report modes: the full sizes reach n = 100,000 and take minutes)."""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from analysis.report.base import Context, SectionResult, image, missing_note, table  # noqa: E402

TITLE = "5. Lyapunov certificates"
SIZES = {False: (2, 3, 4, 5, 6, 8, 10), True: (2, 3)}
FULL_MAX_N = 10  # the naive SDP is cheap up to here (see the certify benchmark)


def certificates(ns: tuple[int, ...]) -> list[dict[str, Any]]:
    """Certify Versions 1-3 at each ``n`` with the full, reduced and all-n methods.

    Returns
    -------
    One row per (version, n): ``exact`` rate, ``alpha`` and ``ratio`` per method, and
    ``ok`` (every certificate passed its independent check).
    """
    from proofs.lyapunov import alln, certify, check
    from proofs.lyapunov.ring import Gains

    gains = Gains()
    rows = []
    for version in (1, 2, 3):
        fam = alln.family(version, gains)
        for n in ns:
            certs = {"reduced": certify(version, n, gains, "reduced"),
                     "all-n": alln.instantiate(fam, n)}
            if n <= FULL_MAX_N:
                certs["full"] = certify(version, n, gains, "full")
            ok = True
            for cert in certs.values():
                if cert.P is not None:
                    ok &= bool(check.check_dense(cert.A, cert.P, cert.alpha, version, n)["ok"])
                if cert.P_blocks is not None:
                    ok &= bool(check.check_blocks(cert.A_blocks, cert.P_blocks, cert.alpha,
                                                  version, n, gains)["ok"])
            row: dict[str, Any] = {"version": version, "n": n,
                                   "exact": certs["reduced"].exact, "ok": ok}
            for method, cert in certs.items():
                row[method] = {"alpha": cert.alpha, "ratio": cert.ratio}
            rows.append(row)
    return rows


def _figure(ctx: Context, rows: list[dict[str, Any]]) -> Any:
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), sharey=False)
    for ax, version in zip(axes, (1, 2, 3), strict=True):
        sel = [r for r in rows if r["version"] == version]
        ns = [r["n"] for r in sel]
        ax.plot(ns, [r["exact"] for r in sel], "k-", lw=1.5, label="exact rate (spectrum)")
        for method, mk in (("full", "s"), ("reduced", "o"), ("all-n", "x")):
            pts = [(r["n"], r[method]["alpha"]) for r in sel if method in r]
            if pts:
                ax.plot(*zip(*pts, strict=True), mk, mfc="none", label=f"alpha, {method}")
        ax.set_title(f"Version {version}")
        ax.set_xlabel("n (robots)")
        ax.set_ylabel("decay rate [1/s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    path = ctx.figure("lyapunov-rates.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def build(ctx: Context) -> SectionResult:
    """Tabulate ``alpha / exact`` for Versions 1-3 and small n (if the API exists).

    Parameters
    ----------
    ctx
        The report being built; ``--quick`` certifies n = 2, 3 only.

    Returns
    -------
    Markdown with the rate figure and table, or a note that the certificate API is missing.
    """
    md = [f"## {TITLE}"]
    try:
        from proofs.lyapunov.ring import Gains
        rows = certificates(SIZES[ctx.quick])
    except ImportError as exc:
        md.append(missing_note("Lyapunov certificates",
                               f"the certificate API of `proofs.lyapunov` is not there yet "
                               f"({exc})."))
        return SectionResult("\n\n".join(md), missing=["lyapunov"])
    from analysis.bench.certify import figure as scaling_figure

    g = Gains().as_dict()
    path = _figure(ctx, rows)
    scaling = ctx.figure("lyapunov-scaling.png")
    times = scaling_figure(scaling, quick=True)
    md += ["For the Appendix error dynamics (`e_phi` for Versions 1-2, `(e_Omega, e_phi)` for "
           "Version 3) each method finds `P > 0` and the largest `alpha` with "
           "`A'P + PA + 2 alpha P <= 0` on `1'e = 0` (an SDP; bisection to a relative "
           "tolerance of 2e-4 with a small back-off, so `alpha/exact` just below 1 is a "
           "tight certificate). `full`: the naive SDP on the whole state; `reduced`: the "
           "SDP split into the circulant's Fourier blocks; `all-n`: one polynomial family "
           "certified for every n, instantiated at n. Every certificate is re-checked "
           "independently (eigenvalues of the LMI on the subspace; blocks against the FFT "
           "spectrum): column `checked`.",
           "Gains: " + ", ".join(f"`{k} = {v}`" for k, v in g.items()) + ". The paper "
           "proves convergence (Props. 1-3) but gives no rate; the exact rate is ours, "
           "from the spectrum (e.g. `K_phi (1 - cos(2 pi/n))` for Version 1).",
           image(ctx, path, "Certified decay rate alpha of each method against the exact "
                 "spectral rate, Versions 1-3"),
           table(("version", "n", "exact rate [1/s]", "alpha full", "alpha/exact full",
                  "alpha reduced", "alpha/exact reduced", "alpha all-n",
                  "alpha/exact all-n", "checked"),
                 [(r["version"], r["n"], r["exact"],
                   *[v for m in ("full", "reduced", "all-n")
                     for v in ((r[m]["alpha"], r[m]["ratio"]) if m in r else ("-", "-"))],
                   "yes" if r["ok"] else "**FAILED**") for r in rows]),
           image(ctx, scaling, "Time to certify against n (log-log, one run each on this "
                 "machine while the report was built, so noisy): the naive full SDP, the "
                 "symmetry-reduced SDP and the all-n family instantiated at n"),
           "Largest n certified per method in this run: " + "; ".join(
               f"Version {v}: " + ", ".join(f"{m} n = {max(t[m])} in {t[m][max(t[m])]:.2f} s"
                                            for m in ("full", "reduced", "all-n") if t[m])
               for v, t in times.items()) + "."]
    failed = [f"V{r['version']} n={r['n']}" for r in rows if not r["ok"]]
    if failed:
        md.append(f"> **Independent check failed** for {', '.join(failed)}.")
    return SectionResult("\n\n".join(md), figures=[ctx.rel(path), ctx.rel(scaling)])
