"""Figures the notebooks show, as matplotlib figures (:func:`figure_png` turns them into
PNG bytes). The numbers come from :mod:`analysis.studies`; nothing is computed here that
is not drawn.

Choices: the region maps sample the gain plane on a logarithmic grid from a tenth to ten
times the current point (Version 1: ``K_phi`` against the team size ``n = 2 .. 20``,
whose order is always kept), and mark the current point with a star.
"""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from analysis.studies.spectra import SpectrumMap, order_region, sampled_region  # noqa: E402
from proofs.lyapunov import ring  # noqa: E402

__all__ = ["decay_figure", "eigen_map_figure", "region_figure", "scaling_figure",
           "wheel_figure"]


def eigen_map_figure(spec: SpectrumMap) -> Any:
    """The eigenvalues of the error dynamics, with the Euler stability disc at ``dt``, and
    the per-frequency decay rates in continuous time and as sampled."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    sc = ax.scatter(spec.eig.real, spec.eig.imag, c=spec.freq, cmap="viridis", zorder=3)
    fig.colorbar(sc, ax=ax, label="frequency k")
    r = 1.0 / spec.dt
    ax.add_patch(Circle((-r, 0.0), r, fill=True, alpha=0.08, color="C2"))
    ax.add_patch(Circle((-r, 0.0), r, fill=False, color="C2", lw=1.0,
                        label=f"|1 + dt lambda| < 1 (dt = {spec.dt:g} s)"))
    span = max(float(np.max(np.abs(spec.eig))), 1e-9) * 1.3
    ax.set_xlim(-span, 0.25 * span)
    ax.set_ylim(-span * 0.7, span * 0.7)
    ax.axvline(0.0, color="k", lw=0.6)
    ax.axvline(-spec.exact_rate, color="C3", ls="--", lw=0.8, label="slowest mode")
    ax.set_xlabel("Re lambda [1/s]")
    ax.set_ylabel("Im lambda [1/s]")
    ax.set_title(f"Version {spec.version}, n = {spec.n}: eigenvalues on 1'e = 0")
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    k = np.unique(spec.freq)
    cont = [-np.max(spec.eig[spec.freq == kk].real) for kk in k]
    samp = [-np.log(np.max(np.abs(spec.euler[spec.freq == kk]))) / spec.dt for kk in k]
    bx.plot(k, cont, "o-", label="continuous: -max Re lambda")
    bx.plot(k, samp, "x--", label="Euler at dt: -log|1 + dt lambda|/dt")
    bx.axhline(0.0, color="k", lw=0.6)
    bx.set_xlabel("frequency k")
    bx.set_ylabel("decay rate [1/s]")
    state = "stable" if spec.sampled_stable else "UNSTABLE"
    order = "order kept" if spec.order_kept else "order NOT kept"
    bx.set_title(f"K_phi dt = {spec.a:.3g} in ({spec.a_min:.3g}, {spec.a_max:.3g}): "
                 f"{state}; {order}", fontsize=9)
    bx.legend(fontsize=7)
    bx.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def region_figure(version: int, n: int, gains: ring.Gains, dt: float, points: int = 60
                  ) -> Any:
    """Where the sampled planner is stable at ``dt`` and where the phase order is kept,
    in the plane of ``K_phi`` and the version's second gain (module notes)."""
    kp = np.geomspace(gains.K_phi / 10, gains.K_phi * 10, points)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    if version == 1:
        ns = np.arange(2, 21)
        stable = np.array([sampled_region(1, int(m), dt, kp, np.array([0.0]))[0] for m in ns])
        ax.contourf(kp, ns, stable.astype(float), levels=[0.5, 1.5], colors=["C2"], alpha=0.3)
        ax.contour(kp, ns, stable.astype(float), levels=[0.5], colors=["C2"])
        ax.plot([gains.K_phi], [n], "k*", ms=12)
        ax.set_ylabel("n")
        ax.set_title(f"Version 1, dt = {dt:g} s: green = sampled-data stable "
                     "(order always kept)", fontsize=9)
    else:
        y0 = gains.s if version == 2 else gains.K_Omega
        ys = np.geomspace(y0 / 10, y0 * 10, points)
        stable = sampled_region(version, n, dt, kp, ys)
        order = order_region(version, n, kp, ys)
        ax.contourf(kp, ys, stable.astype(float), levels=[0.5, 1.5], colors=["C2"], alpha=0.3)
        ax.contourf(kp, ys, order.astype(float), levels=[0.5, 1.5], colors=["C0"], alpha=0.25)
        for reg, col in ((stable, "C2"), (order, "C0")):
            if reg.any() and not reg.all():
                ax.contour(kp, ys, reg.astype(float), levels=[0.5], colors=[col])
        ax.plot([gains.K_phi], [y0], "k*", ms=12)
        ax.set_yscale("log")
        ax.set_ylabel("s [s]" if version == 2 else "K_Omega [1/s^2]")
        ax.set_title(f"Version {version}, n = {n}, dt = {dt:g} s: green = sampled-data "
                     "stable, blue = order kept", fontsize=9)
    ax.set_xscale("log")
    ax.set_xlabel("K_phi [1/s]")
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    return fig


def decay_figure(t: np.ndarray, errors: dict[str, np.ndarray],
                 fits: dict[str, list[dict[str, Any]]], events: list[float]) -> Any:
    """``|e_phi|`` on a log scale for each source, with the fitted and predicted slopes
    over each fit window."""
    fig, ax = plt.subplots(figsize=(9, 4))
    for j, (name, e) in enumerate(errors.items()):
        ax.semilogy(t, e, lw=0.9, color=f"C{j}", label=f"|e_phi| of the {name} phases")
        for f in fits.get(name, []):
            fit = f["fit"]
            if fit is None:
                continue
            tt = np.linspace(fit["start"], fit["end"], 50)
            k = int(np.argmin(np.abs(t - fit["start"])))
            ax.semilogy(tt, e[k] * np.exp(-f["predicted_sampled"] * (tt - t[k])), "k--", lw=0.8)
    for ev in events:
        ax.axvline(ev, color="0.6", ls=":", lw=0.8)
    ax.plot([], [], "k--", lw=0.8, label="predicted slowest mode")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|e_phi| [rad]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    return fig


def scaling_figure(rows: list[dict[str, Any]]) -> Any:
    """Certificate time against ``n`` per method (log-log) and the certified fraction of
    the exact rate."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    for method in dict.fromkeys(r["method"] for r in rows):
        rs = [r for r in rows if r["method"] == method]
        ns = [r["n"] for r in rs]
        ax.loglog(ns, [r["seconds"] for r in rs], "o-", label=method)
        bx.semilogx(ns, [r["ratio"] for r in rs], "o-", label=method)
    ax.set_xlabel("n")
    ax.set_ylabel("seconds")
    ax.set_title("time per certificate")
    bx.set_xlabel("n")
    bx.set_ylabel("alpha / exact rate")
    bx.set_title("certified rate over the exact one")
    for a in (ax, bx):
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=7)
    fig.tight_layout()
    return fig


def wheel_figure(t: np.ndarray, wheels: np.ndarray, limit: float) -> Any:
    """The larger wheel speed of each robot against the limit."""
    fig, ax = plt.subplots(figsize=(9, 2.8))
    ax.plot(t, wheels, lw=0.8)
    ax.axhline(limit, color="C3", ls="--", lw=1.0, label=f"limit {limit:g} m/s")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("wheel speed [m/s]")
    ax.set_ylim(0, 1.1 * max(limit, float(np.nanmax(wheels)) if np.isfinite(wheels).any()
                             else limit))
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig
