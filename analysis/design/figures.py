"""Figures of a gain design: designed against hand-picked gains.

* :func:`plot_formation_errors`: the worst relative error of each formation quantity
  (radius, spacing, phase gap, angular speed; :func:`analysis.design.settle.
  formation_errors`) against time, one panel per quantity, the 2% band and each run's
  settle time marked;
* :func:`plot_wheel_speeds`: the largest wheel speed ``|v +- omega b / 2|`` of the
  recorded commands against time, with ``max_wheel_speed``;
* :func:`plot_pole_map`: the planner's phase-error poles (Appendix, on ``1'e = 0``) for
  the team sizes the scenario goes through, the radius pole ``-K_rho`` and the DFL
  error poles, of each gain set.

Each takes runs (or gain sets) by label and writes one PNG atomically; each returns the
path. :func:`analysis.design.validate.compare_gains` makes the runs.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from analysis.design.linear import pole_map  # noqa: E402
from analysis.design.optimize import team_sizes  # noqa: E402
from analysis.design.settle import (  # noqa: E402
    QUANTITIES,
    first_stretch,
    formation_errors,
    settle_times,
)
from encircle_core.io import write_atomic  # noqa: E402
from encircle_core.sim.run import Run  # noqa: E402
from encircle_core.sim.scenario import Scenario  # noqa: E402

__all__ = ["plot_formation_errors", "plot_pole_map", "plot_wheel_speeds"]

_LABELS = {"radius": "|rho - R| / R", "spacing": "|d - 2R sin(pi/n)| / 2R sin(pi/n)",
           "phase": "|gap - 2pi/n| / (2pi/n)", "angular_speed": "|w - Omega| / Omega"}


def _save(fig: Any, path: str | Path) -> Path:
    fig.tight_layout()
    out = write_atomic(path, lambda fh: fig.savefig(fh, format="png", dpi=120))
    plt.close(fig)
    return out


def plot_formation_errors(runs: Mapping[str, Run], path: str | Path, *,
                          band: float = 0.02) -> Path:
    """Formation errors against time (log scale, floored at 1e-9), one panel per quantity,
    for each run; the band dashed and each run's settle time per quantity dotted."""
    fig, axes = plt.subplots(len(QUANTITIES), 1, figsize=(7.0, 8.0), sharex=True)
    for k, (label, run) in enumerate(runs.items()):
        err = formation_errors(run)
        st = settle_times(run, band)
        total = st["settle_time"]
        text = f"{label}: settles at {'never' if total is None else f'{total:.1f} s'}"
        for j, (ax, q) in enumerate(zip(axes, QUANTITIES, strict=True)):
            ax.semilogy(err["t"], np.maximum(err[q], 1e-9), color=f"C{k}", lw=1.0,
                        label=text if j == 0 else None)
            ts = st["per_quantity"][q]
            if ts is not None:
                ax.axvline(ts, color=f"C{k}", ls=":", lw=0.9)
    for ax, q in zip(axes, QUANTITIES, strict=True):
        ax.axhline(band, color="0.3", ls="--", lw=0.8)
        ax.set_ylabel(_LABELS[q], fontsize=8)
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("t [s]")
    loc = next(iter(runs.values())).localization
    axes[0].set_title(f"formation errors before the first event ({loc} localization); "
                      f"{band:.0%} band dashed", fontsize=9)
    return _save(fig, path)


def plot_wheel_speeds(runs: Mapping[str, Run], path: str | Path) -> Path:
    """Largest ``|v +- omega b / 2|`` over the robots against time, with the limit."""
    fig, ax = plt.subplots(figsize=(7.0, 3.2))
    limit = None
    for k, (label, run) in enumerate(runs.items()):
        ks = first_stretch(run)
        cmd = run.arrays["cmd"][ks]
        half = 0.5 * run.scenario.robot.wheel_base
        wheel = np.maximum(np.abs(cmd[..., 0] + cmd[..., 1] * half),
                           np.abs(cmd[..., 0] - cmd[..., 1] * half))
        peak = np.nanmax(wheel, axis=1)
        ax.plot(run.arrays["t"][ks], peak, color=f"C{k}", lw=1.0,
                label=f"{label} (peak {np.nanmax(peak):.3f} m/s)")
        limit = run.scenario.robot.max_wheel_speed
    if limit is not None:
        ax.axhline(limit, color="r", ls="--", lw=0.9, label=f"limit {limit} m/s")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("max wheel speed [m/s]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_pole_map(scenario: Scenario, gain_sets: Mapping[str, Mapping[str, float]],
                  path: str | Path) -> Path:
    """Planner error poles (every team size of the scenario) and DFL poles per gain set."""
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    markers = "osd^v<>"
    for k, (label, gains) in enumerate(gain_sets.items()):
        sc = scenario.with_gains(**gains)
        tr = sc.tracker
        for j, n in enumerate(team_sizes(sc)):
            poles = pole_map(sc.planner.gains, n, tr.Kp, tr.Kd)
            ax.plot(poles["planner"].real, poles["planner"].imag, markers[j % 7],
                    color=f"C{k}", mfc="none", label=f"{label}: planner n={n}")
        ax.plot(poles["radius"].real, poles["radius"].imag, "+", color=f"C{k}", ms=9,
                label=f"{label}: radius")
        ax.plot(poles["tracker"].real, poles["tracker"].imag, "x", color=f"C{k}", ms=8,
                label=f"{label}: DFL")
    ax.axvline(0, color="0.5", lw=0.8)
    ax.set_xscale("symlog", linthresh=0.05)
    ax.set_xlabel("Re s [1/s]")
    ax.set_ylabel("Im s [1/s]")
    ax.set_title("error-dynamics poles (planner on 1'e = 0; DFL per axis)", fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    ax.grid(alpha=0.3)
    return _save(fig, path)
