"""The paper's polar model beside the one derived in :mod:`proofs.kinematics`, as LaTeX,
and a numeric check of ``gamma'`` along an exact unicycle arc (notebook
``01-derivations``).

Choice: the numeric check integrates the Cartesian unicycle exactly (constant ``v``,
``omega``: a circular arc), takes ``gamma = phi + pi - theta`` (Fig. 2) on a fine grid and
differentiates it by central differences; the two formulas are evaluated on the same grid.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy as sp

from proofs import kinematics as kin

__all__ = ["LHS", "gamma_rate_check", "polar_model_comparison"]

#: LaTeX of the left-hand sides of the polar model.
LHS = {"rho_dot": r"\dot\rho", "gamma_dot": r"\dot\gamma", "phi_dot": r"\dot\phi"}


def polar_model_comparison() -> list[dict[str, Any]]:
    """Per equation of the polar model: the paper's right-hand side and ours (LaTeX), and
    whether they are identical (``sympy.simplify`` of the difference is 0)."""
    ours, paper = kin.polar_model_derived(), kin.polar_model_paper()
    rows = []
    for key, lhs in LHS.items():
        same = sp.simplify(ours[key] - paper[key]) == 0
        rows.append({"name": key, "lhs": lhs, "paper": sp.latex(paper[key]),
                     "ours": sp.latex(ours[key]), "agree": bool(same)})
    return rows


def gamma_rate_check(v: float = 0.2, omega: float = 0.5,
                     pose0: tuple[float, float, float] = (1.0, 0.3, 2.0),
                     T: float = 4.0, samples: int = 4001) -> dict[str, np.ndarray]:
    """``gamma'`` along an exact unicycle arc: finite differences against the derived
    ``v sin(gamma)/rho - omega`` and the printed ``sin(gamma)/rho - omega``."""
    t = np.linspace(0.0, T, samples)
    x0, y0, th0 = pose0
    th = th0 + omega * t
    if omega == 0:
        x, y = x0 + v * t * np.cos(th0), y0 + v * t * np.sin(th0)
    else:
        x = x0 + v / omega * (np.sin(th) - np.sin(th0))
        y = y0 - v / omega * (np.cos(th) - np.cos(th0))
    rho, phi = np.hypot(x, y), np.unwrap(np.arctan2(y, x))
    gamma = phi + np.pi - th
    numeric = np.gradient(gamma, t)
    return {"t": t[1:-1], "numeric": numeric[1:-1],
            "ours": (v * np.sin(gamma) / rho - omega)[1:-1],
            "paper": (np.sin(gamma) / rho - omega)[1:-1]}
