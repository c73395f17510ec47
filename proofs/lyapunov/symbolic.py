"""All-n Lyapunov certificates over a gain domain, proved symbolically.

Per mode (ring parameter ``m = 1 - cos(2 pi k/n) in (0, 2]``, the real Fourier blocks of
:func:`proofs.lyapunov.ring.mode_blocks`, block reduction proved in ``dft-block-reduction``):

* Versions 1-2: ``A_k = -K_phi m I + f sin(theta_k) J`` (``J`` skew), ``P_k = I``:
  ``A_k' P_k + P_k A_k + 2 alpha P_k = 2 (alpha - K_phi m) I``: the certificate holds iff
  ``alpha(m) <= K_phi m`` - decided symbolically for the asserted ``alpha(m)``.
* Version 3: ``A_k = [[0, K_Omega], [-m, -K_phi m]]`` on ``(e_Omega, e_phi)``. For a rate
  ``alpha(m)`` put ``M = A_k + alpha I`` (trace ``T``, determinant ``Delta``). The explicit
  certificate is ``P_k = -(Delta I + adj(M)' adj(M)) / (2 T Delta)``; it solves
  ``M'P + PM = -I`` identically (checked), and it is positive definite exactly when
  ``T < 0`` and ``Delta > 0`` (``Delta I + adj'adj > 0`` and ``-2 T Delta > 0``). So the
  certificate is valid on the whole domain iff ``-T > 0`` and ``Delta > 0`` there.

Positivity over the domain (``K_phi, K_Omega, m > 0``): the asserted rate is a ``Min`` of
branches; on the branch ``alpha = c a_i`` the constraint ``a_j - a_i = u >= 0`` is solved for
one gain or ``m`` and substituted, and sympy must prove ``-T`` and ``Delta`` positive for
every positive value of the remaining symbols and ``u >= 0`` (a proof for the whole
domain, no sampling). If no branch parametrisation proves it, exact rational points of a
grid are tried for a counterexample (refutation); otherwise the result is open.

At team size n the rate is ``alpha_n = alpha(m_1)``, ``m_1 = 1 - cos(2 pi/n)``: every
branch is nondecreasing in m (checked) and ``m_1`` is the smallest mode (prop1).
"""

from __future__ import annotations

import itertools
from typing import Any

import sympy as sp

K = sp.Symbol("K_phi", positive=True)
KO = sp.Symbol("K_Omega", positive=True)
m = sp.Symbol("m", positive=True)
u = sp.Symbol("u", nonnegative=True)
_GRID = [sp.Rational(x) for x in ("1/8", "1/2", "1", "2", "8")]
_M_GRID = [sp.Rational(x) for x in ("1/100", "1/10", "1/2", "1", "2")]


def domain_symbols(domain: dict[str, str]) -> dict[sp.Symbol, sp.Symbol]:
    """Replace ``K_phi``/``K_Omega`` by symbols with the asserted domain."""
    kinds = {"positive": {"positive": True}, "nonnegative": {"nonnegative": True},
             "real": {"real": True}}
    return {K: sp.Symbol("K_phi", **kinds[domain["K_phi"]]),
            KO: sp.Symbol("K_Omega", **kinds[domain["K_Omega"]])}


def parse_rate(text: str) -> sp.Expr:
    return sp.sympify(text, locals={"K_phi": K, "K_Omega": KO, "m": m})


def hurwitz_terms(version: int, alpha: sp.Expr) -> dict[str, sp.Expr]:
    """The quantities that must be positive for the per-mode certificate at rate alpha."""
    if version in (1, 2):
        return {"K_phi m - alpha": K * m - alpha}
    A = sp.Matrix([[0, KO], [-m, -K * m]])
    M = A + alpha * sp.eye(2)
    return {"-trace(A + alpha I)": -M.trace(), "det(A + alpha I)": sp.expand(M.det())}


def explicit_certificate() -> dict[str, str]:
    """``P = -(Delta I + adj(M)' adj(M)) / (2 T Delta)`` solves ``M'P + PM = -I``."""
    a, b, c, d = sp.symbols("a b c d")
    M = sp.Matrix([[a, b], [c, d]])
    T, Dl = M.trace(), M.det()
    adj = M.adjugate()
    P = -(Dl * sp.eye(2) + adj.T * adj) / (2 * T * Dl)
    return {"P": str(P.applyfunc(sp.factor).tolist()),
            "M'P + PM + I": str(sp.simplify(M.T * P + P * M + sp.eye(2)).tolist()),
            "P > 0 iff": "T < 0 and Delta > 0 (Delta I + adj'adj > 0, -2 T Delta > 0)"}


def _branches(alpha: sp.Expr) -> list[tuple[sp.Expr, list[sp.Expr]]]:
    """``[(branch value, [constraints >= 0])]`` of a rate ``c * Min(a_1, ..., a_k)``."""
    mins = list(alpha.atoms(sp.Min))
    if not mins:
        return [(alpha, [])]
    mn = mins[0]
    out = []
    for i, ai in enumerate(mn.args):
        cons = [aj - ai for j, aj in enumerate(mn.args) if j != i]
        out.append((alpha.subs(mn, ai), cons))
    return out


def _prove_branch(terms: list[sp.Expr], cons: list[sp.Expr]) -> str | None:
    """A substitution under which every term is provably positive, or ``None``."""
    if not cons:
        ok = all(sp.simplify(t).is_positive for t in terms)
        return "no constraint" if ok else None
    con = cons[0]
    for var in (KO, m, K):
        if not con.has(var):
            continue
        sol = sp.solve(sp.Eq(con, u), var)
        for s in sol:
            subs = [sp.factor(sp.simplify(t.subs(var, s))) for t in terms]
            if s.is_positive and all(x.is_positive for x in subs):
                return f"{var} = {s} (u >= 0): " + "; ".join(str(x) for x in subs)
    return None


def prove_rate(version: int, rate: str, domain: dict[str, str]) -> dict[str, Any]:
    """Decide whether the per-mode certificate holds at ``alpha(m) = rate`` for every gain in
    the domain and every mode ``m > 0``: ``{"proved": bool, "counterexample": ... }``."""
    alpha = parse_rate(rate)
    terms = hurwitz_terms(version, alpha)
    out: dict[str, Any] = {"rate": str(alpha), "terms": {k: str(v) for k, v in terms.items()}}
    monotone = all(sp.simplify(sp.diff(b, m)).is_nonnegative for b, _ in _branches(alpha))
    out["rate_nondecreasing_in_m"] = bool(monotone)
    proofs = []
    used = {"K_phi"} | ({"K_Omega"} if alpha.has(KO) or version == 3 else set())
    positive_domain = all(domain[k] == "positive" for k in used)
    for b, cons in _branches(alpha):
        t_b = list(hurwitz_terms(version, b).values())
        proofs.append(_prove_branch(t_b, cons))
    out["branch_proofs"] = [str(p) for p in proofs]
    out["proved_on_positive_gains"] = all(p is not None for p in proofs) and monotone
    out["proved"] = out["proved_on_positive_gains"] and positive_domain
    if out["proved"]:
        return out
    # exact search for a counterexample point (the domain's boundary included)
    kvals = {sym: ([sp.Integer(0)] + _GRID if domain[name] != "positive" else _GRID)
             for sym, name in ((K, "K_phi"), (KO, "K_Omega"))}
    for kv, kov, mv in itertools.product(kvals[K], kvals[KO], _M_GRID):
        pt = {K: kv, KO: kov, m: mv}
        vals = {k: v.subs(pt) for k, v in terms.items()}
        if not all(v.is_finite for v in vals.values()):
            continue
        if any(v <= 0 for v in vals.values()):
            out["counterexample"] = {"K_phi": float(kv), "K_Omega": float(kov), "m": float(mv),
                                     "alpha": float(alpha.subs(pt)),
                                     **{k: float(v) for k, v in vals.items()}}
            break
    return out
