"""Phase trajectories of the phase-ordering counterexamples (claims ``order-v2``,
``order-v3``, ``reference-collision-free``, ...): each counterexample of the form of
docs/architecture.md, "Contracts", found in a claim (its ``counterexample`` or a
dictionary of that form inside its ``evidence``) is re-simulated with the exact
reference flow of :mod:`proofs.reference` and plotted: the phases against time and the
gaps between consecutive phases, with the crossing where a gap reaches zero.

Choices: the horizon is four times the recorded crossing time (10 s without one), so that the
approach and the crossing are both visible; the crossing is recomputed from the case and
compared with the recorded ``t_cross`` (relative agreement 1e-6, else the section reports
an error).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from encircle_core.io import write_atomic  # noqa: E402

_KEYS = {"version", "n", "gains", "phi0", "t_cross"}
RTOL = 1e-6


def ordering_cases(rec: dict[str, Any]) -> Iterator[tuple[str, dict[str, Any]]]:
    """``(where, case)`` for every phase-ordering counterexample of the claim ``rec``:
    ``where`` is ``"counterexample"`` or the evidence key that holds it."""
    ce = rec.get("counterexample")
    if isinstance(ce, dict) and _KEYS <= ce.keys():
        yield "counterexample", ce
    for key, val in (rec.get("evidence") or {}).items():
        if isinstance(val, dict) and _KEYS <= val.keys():
            yield key, val


def _case(d: dict[str, Any]) -> Any:
    from proofs.reference import Case

    g = d["gains"]
    return Case(version=int(d["version"]), phi0=tuple(float(p) for p in d["phi0"]),
                K_phi=float(g["K_phi"]), Omega=float(g.get("Omega", 0.0)),
                s=float(g.get("s", 1.0)), K_Omega=float(g.get("K_Omega", 0.0)),
                xi=tuple(d["xi"]) if d.get("xi") is not None else None,
                Omega0=tuple(d["Omega0"]) if d.get("Omega0") is not None else None)


def plot_ordering_case(case_dict: dict[str, Any], title: str, path: Path
                       ) -> tuple[Path, float | None]:
    """Re-simulate one counterexample and plot its phases and gaps.

    Returns
    -------
    The figure's path and the recomputed first crossing time (``None`` if none within the
    horizon).
    """
    from proofs.reference import first_crossing, gaps, trajectory

    case = _case(case_dict)
    t_rec = case_dict.get("t_cross")
    t_end = 4.0 * float(t_rec) if t_rec else 10.0
    t_new = first_crossing(case, t_end)
    t, z = trajectory(case, t_end, samples=1201)
    phi = z[:, :case.n]
    d = gaps(phi)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7.0, 5.6), sharex=True)
    for i in range(case.n):
        ax1.plot(t, phi[:, i], lw=1.2, label=f"phi_{i + 1}")
        ax2.plot(t, d[:, i], lw=1.2, label=f"d_{i + 1} = phi_{i + 2 if i + 1 < case.n else 1}"
                 f" - phi_{i + 1}")
    ax2.axhline(0.0, color="k", lw=0.8)
    for ax in (ax1, ax2):
        if t_new is not None:
            ax.axvline(t_new, color="#b00020", ls="--", lw=1.0,
                       label=f"first crossing t = {t_new:.4g} s" if ax is ax1 else None)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    g = case_dict["gains"]
    ax1.set_title(f"{title}: Version {case.version}, n = {case.n}, "
                  + ", ".join(f"{k} = {v:g}" for k, v in g.items() if v), fontsize=9)
    ax1.set_ylabel("reference phase [rad]")
    ax2.set_ylabel("gap [rad]")
    ax2.set_xlabel("t [s]")
    fig.tight_layout()
    write_atomic(path, lambda fh: fig.savefig(fh, format="png", dpi=110))
    plt.close(fig)
    return path, t_new


def crossing_agrees(recorded: float | None, recomputed: float | None) -> bool:
    """The recorded and the recomputed crossing times agree (both absent, or within
    :data:`RTOL`)."""
    if recorded is None or recomputed is None:
        return recorded is None and recomputed is None
    return abs(recorded - recomputed) <= RTOL * max(abs(recorded), 1e-12)
