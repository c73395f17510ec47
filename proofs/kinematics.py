"""Polar unicycle kinematics, the flatness map and the radius exosystem (Sec. 4, Eq. (2)).

Everything is derived from the Cartesian unicycle ``x' = v cos th, y' = v sin th, th' = omega``
with ``rho = |(x, y)|``, ``phi = atan2(y, x)`` and ``gamma = phi + pi - th`` (Fig. 2).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache

import numpy as np
import sympy as sp

t = sp.symbols("t", real=True)
rho, gamma, phi, v, omega = sp.symbols("rho gamma phi v omega", real=True)
R, K_rho, rho0 = sp.symbols("R K_rho rho_0", positive=True)
# flat outputs and their derivatives: rho, rho', rho'', phi, phi', phi''
r0, r1, r2, p0, p1, p2 = sp.symbols("r0 r1 r2 p0 p1 p2", real=True)


@lru_cache(maxsize=1)
def polar_model_derived() -> dict[str, sp.Expr]:
    """Derive ``(rho', gamma', phi')`` of the polar unicycle from the Cartesian model
    (cached: two claims read it, and the derivation takes about a second).

    Returns
    -------
    dict
        ``rho_dot``, ``gamma_dot``, ``phi_dot`` in the symbols ``rho, gamma, phi, v, omega``
        (``rho > 0``). The result is ``-v cos gamma``, ``v sin(gamma)/rho - omega`` and
        ``v sin(gamma)/rho``: the paper's ``gamma' = sin(gamma)/rho - omega`` misses ``v``.
    """
    x, y, th = (sp.Function(name, real=True)(t) for name in ("x", "y", "theta"))
    flow = {x.diff(t): v * sp.cos(th), y.diff(t): v * sp.sin(th), th.diff(t): omega}
    rho_c = sp.sqrt(x**2 + y**2)
    phi_c = sp.atan2(y, x)
    gamma_c = phi_c + sp.pi - th
    rp = sp.symbols("rho_p", positive=True)
    back = {x: rp * sp.cos(phi), y: rp * sp.sin(phi)}
    out = {}
    for name, expr in (("rho_dot", rho_c), ("gamma_dot", gamma_c), ("phi_dot", phi_c)):
        d = expr.diff(t).subs(flow)
        d = d.subs(back).subs(th, phi + sp.pi - gamma)
        out[name] = sp.simplify(sp.trigsimp(sp.simplify(d))).subs(rp, rho)
    return out


def polar_model_paper() -> dict[str, sp.Expr]:
    """The polar model exactly as printed in Sec. 4."""
    return {"rho_dot": -v * sp.cos(gamma), "gamma_dot": sp.sin(gamma) / rho - omega,
            "phi_dot": v * sp.sin(gamma) / rho}


def flat_map_symbolic() -> dict[str, sp.Expr]:
    """Flatness map for forward motion (``v > 0``) from ``(rho, phi)`` and two derivatives.

    ``v = sqrt(rho'^2 + rho^2 phi'^2)``, ``gamma = atan2(rho phi', -rho')``,
    ``omega = phi' - gamma'`` (``gamma'`` by the chain rule), ``theta = phi + pi - gamma``.
    """
    Y, X = r0 * p1, -r1
    vv = sp.sqrt(X**2 + Y**2)
    gam = sp.atan2(Y, X)
    dgam = sp.simplify(sp.diff(gam, r0) * r1 + sp.diff(gam, r1) * r2 + sp.diff(gam, p1) * p2)
    return {"v": vv, "gamma": gam, "gamma_dot": dgam, "omega": sp.simplify(p1 - dgam),
            "theta": p0 + sp.pi - gam}


def check_flat_map() -> dict[str, str]:
    """Residuals of the polar model along the flatness map (all ``"0"`` when it is exact).

    Substitutes the map into ``rho' = -v cos gamma`` and ``phi' = v sin(gamma)/rho``
    (``gamma' = v sin(gamma)/rho - omega`` then holds by construction of ``omega``), and
    checks that ``theta = phi + pi - gamma`` is the Cartesian heading of the velocity.
    """
    fm = flat_map_symbolic()
    rp = sp.symbols("rp", positive=True)
    res_rho = r1 - (-fm["v"] * sp.cos(fm["gamma"]))
    res_phi = p1 - fm["v"] * sp.sin(fm["gamma"]) / r0
    res_gam = fm["gamma_dot"] - (fm["v"] * sp.sin(fm["gamma"]) / r0 - fm["omega"])
    # Cartesian velocity of y = rho (cos phi, sin phi) equals v (cos theta, sin theta)
    vx = r1 * sp.cos(p0) - r0 * p1 * sp.sin(p0)
    vy = r1 * sp.sin(p0) + r0 * p1 * sp.cos(p0)
    res_th = sp.expand_trig(vx - fm["v"] * sp.cos(fm["theta"])), sp.expand_trig(
        vy - fm["v"] * sp.sin(fm["theta"]))
    out = {}
    for name, e in (("rho", res_rho), ("phi", res_phi), ("gamma", res_gam),
                    ("theta_x", res_th[0]), ("theta_y", res_th[1])):
        out[name] = str(sp.simplify(e.subs(r0, rp)))
    return out


@lru_cache(maxsize=1)
def flat_map_numeric() -> Callable[..., tuple[np.ndarray, ...]]:
    """Lambdified flat map: ``(r0, r1, r2, p0, p1, p2) -> (gamma, v, omega, th)``."""
    fm = flat_map_symbolic()
    return sp.lambdify((r0, r1, r2, p0, p1, p2),
                       (fm["gamma"], fm["v"], fm["omega"], fm["theta"]), "numpy")


def eq2_solution() -> sp.Expr:
    """Closed-form solution of Eq. (2), ``rho' = K_rho (R - rho)``, ``rho(0) = rho_0``."""
    f = sp.Function("rho_r")
    sol = sp.dsolve(sp.Eq(f(t).diff(t), K_rho * (R - f(t))), f(t), ics={f(0): rho0})
    return sp.simplify(sol.rhs)


def steady_state_flat() -> dict[str, sp.Expr]:
    """Flatness map on the circle ``rho = R``, ``phi' = Omega`` (the splay state of Eq. (1))."""
    Om = sp.symbols("Omega", real=True)
    fm = flat_map_symbolic()
    sub = {r0: R, r1: 0, r2: 0, p1: Om, p2: 0}
    return {k: sp.simplify(e.subs(sub)) for k, e in fm.items()}
