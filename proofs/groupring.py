"""The ring of circulants, for every n at once: computations in ``Q[P, 1/P]``.

With the up-shift ``P`` (``(P x)_i = x_{i+1}``, indices mod n), a vector ``x`` of R^n is
``x = c(P) e_1`` for a Laurent polynomial ``c`` (``e_k = P^{1-k} e_1``; in particular
``e_n = P e_1`` and ``e_2 = P^{-1} e_1``), and a circulant ``M = sum_k m_k P^k`` acts by
multiplication: ``M x = (m c)(P) e_1``. The vectors and the circulants of team size n form
the commutative ring ``R_n = Q[P]/(P^n - 1)``, a quotient of the Laurent ring
``Q[P, 1/P]``. Hence:

* an identity between Laurent expressions holds in ``R_n`` for **every** n >= 1
  (coinciding entries for n = 1, 2 are added, as the Appendix's formulas require);
* the ones vector ``1`` is the symbol :data:`ONE` with ``P 1 = 1``, i.e.
  ``c(P) 1 = c(1) 1`` (:func:`reduce`), and ``1' (c(P) e_1) = c(1)``, ``1' 1 = n``
  (:func:`ones_dot`);
* an arbitrary vector (e.g. the phases) is ``F(P) e_1`` with ``F`` an undefined function;
* the DFT: ``v_m = (w^{m k})_k``, ``w = exp(2 pi i/n)``, satisfies ``P v_m = w^m v_m``
  (the wrap row uses ``w^{m n} = 1``), so ``c(P) v_m = c(w^m) v_m``: the eigenvalue of a
  circulant on mode m is :func:`mode_eigenvalue` with m and n symbols (:func:`dft_proof`).

Everything here is symbolic in n; no team size is enumerated.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

P = sp.Symbol("P", nonzero=True)
ONE = sp.Symbol("one")  # the ones vector
m_sym, n_sym, k_sym = sp.symbols("m n k", integer=True)
n_pos = sp.Symbol("n", integer=True, positive=True)
Phi = sp.Function("Phi")(P)  # an arbitrary vector: the phases
Omega_v = sp.Function("Omega_r")(P)  # an arbitrary vector: Omega^r
Xi = sp.Function("xi")(P)  # an arbitrary vector: the forcing terms

HALF = sp.Rational(1, 2)


def taps(coeffs: dict[int, sp.Expr]) -> sp.Expr:
    """The circulant ``sum_k coeffs[k] P^k`` (first-row entry at column ``1 + k mod n``)."""
    return sp.Add(*[sp.sympify(c) * P**k for k, c in coeffs.items()])


def vector(entries: dict[str, sp.Expr]) -> sp.Expr:
    """A vector from its entries at ``e1``, ``e2`` and ``en`` (the others 0)."""
    basis = {"e1": sp.Integer(1), "e2": 1 / P, "en": P}
    return sp.Add(*[sp.sympify(v) * basis[k] for k, v in entries.items()])


def neighbour_operators() -> tuple[sp.Expr, sp.Expr]:
    """``phi_bar - phi`` and ``Delta`` as circulants, derived from the gaps (Sec. 4).

    The gap ahead of robot i is ``a_i = phi_{i+1} - phi_i`` (``a = (P - 1) Phi``), the gap
    behind ``b_i = phi_i - phi_{i-1}`` (``b = (1 - P^{-1}) Phi``); the planner's neighbour
    terms are ``phi_bar_i - phi_i = (a_i - b_i)/2`` and ``Delta_i = (a_i + b_i)/2`` (the
    constant wrap terms, the Appendix's b and g, aside). Returns ``(E, Dl)`` with
    ``e = E Phi`` and ``Delta = Dl Phi``: the Appendix's ``C - 1`` and ``D``, obtained here
    without them.
    """
    ahead, behind = P - 1, 1 - 1 / P
    return sp.expand(HALF * (ahead - behind)), sp.expand(HALF * (ahead + behind))


C = taps({1: HALF, -1: HALF})  # Appendix C
D = taps({1: HALF, -1: -HALF})  # D with Delta = D phi + g (the paper prints -D)
B_VEC = vector({"e1": -sp.pi, "en": sp.pi})  # Appendix b
G_VEC = vector({"e1": sp.pi, "en": sp.pi})  # Appendix g


def reduce(expr: sp.Expr) -> sp.Expr:
    """Normal form: expanded, with ``c(P) 1`` replaced by ``c(1) 1`` (``P 1 = 1``)."""
    e = sp.expand(expr)
    coeff = e.coeff(ONE)
    rest = sp.expand(e - coeff * ONE)
    return sp.expand(rest + sp.simplify(coeff.subs(P, 1)) * ONE)


def is_zero(expr: sp.Expr) -> bool:
    """``expr == 0`` in ``R_n`` for every n (as a Laurent identity)."""
    e = reduce(expr)
    return sp.simplify(e) == 0


def ones_dot(expr: sp.Expr, n: sp.Expr = n_pos) -> sp.Expr:
    """``1' x`` for ``x = c(P) e_1 + a 1``: ``c(1) + n a``."""
    e = reduce(expr)
    a = e.coeff(ONE)
    c = sp.expand(e - a * ONE)
    return sp.simplify(c.subs(P, 1) + n * a)


def mode_eigenvalue(c: sp.Expr, m: sp.Expr = m_sym, n: sp.Expr = n_sym) -> sp.Expr:
    """Eigenvalue of the circulant ``c(P)`` on ``v_m``: ``c(w^m)``, ``w = exp(2 pi i/n)``,
    simplified to real/imaginary trigonometric form."""
    w_m = sp.exp(2 * sp.pi * sp.I * m / n)
    return sp.simplify(sp.expand_complex(sp.expand(c.subs(P, w_m))).rewrite(sp.cos))


@lru_cache(maxsize=1)
def dft_proof() -> dict[str, str]:
    """``P v_m = w^m v_m`` on every row (the wrap row by ``w^{m n} = 1``) and the DFT
    vectors are orthogonal: ``sum_k w^{(m - m') k} = 0`` for ``m != m' mod n``, so the
    ``v_m``, ``m = 0..n-1``, are a basis and the spectrum of ``c(P)`` is exactly
    ``{c(w^m)}``. Returns the residuals (``"0"`` when the step holds)."""
    w = sp.exp(2 * sp.pi * sp.I / n_sym)
    vk = w ** (m_sym * k_sym)
    row = w ** (m_sym * (k_sym + 1)) - w**m_sym * vk  # (P v)_k - w^m v_k, interior rows
    wrap = w ** (m_sym * n_sym) - 1  # (P v)_n = v_1: needs w^{m n} = 1
    j = sp.Symbol("j", integer=True)
    # geometric sum with ratio q = w^j != 1 (j != 0 mod n): (q^n - 1)/(q - 1), q^n = 1
    q = sp.Symbol("q")
    geo = sp.simplify(sp.summation(q**k_sym, (k_sym, 0, n_sym - 1)))
    geo_at = sp.simplify(sp.powsimp(sp.expand(((q**n_sym - 1) / (q - 1)).subs(q, w**j))))
    return {"row": str(sp.simplify(sp.powsimp(sp.expand(row)))),
            "wrap": str(sp.simplify(sp.expand_complex(sp.powsimp(wrap)))),
            "geometric_sum": str(geo),
            "orthogonality": str(sp.simplify(sp.expand_complex(geo_at)))}


def gaps(phi: sp.Expr) -> sp.Expr:
    """Gaps ``d_i = phi_{i+1} - phi_i`` (``d_n = phi_1 + 2 pi - phi_n``): ``(P - 1) phi +
    2 pi e_n``."""
    return (P - 1) * phi + 2 * sp.pi * P


def neighbour_vectors(phi: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """``(bar phi, Delta)`` from the wrap rule of the Appendix: the successor of robot n is
    robot 1 at ``phi_1 + 2 pi`` (``succ = P phi + 2 pi e_n``), the predecessor of robot 1
    is robot n at ``phi_n - 2 pi`` (``pred = P^{-1} phi - 2 pi e_1``)."""
    succ = P * phi + 2 * sp.pi * P
    pred = phi / P - 2 * sp.pi
    return (succ + pred) / 2, (succ - pred) / 2


def parse(text: str, **extra: sp.Expr) -> sp.Expr:
    """A circulant / vector expression from a string in ``C``, ``D``, ``I``, ``P``,
    ``b``, ``g`` (``I`` is the identity, i.e. 1)."""
    names = {"C": C, "D": D, "I": sp.Integer(1), "P": P, "b": B_VEC, "g": G_VEC,
             "pi": sp.pi, **extra}
    return sp.sympify(text, locals=names)


def to_matrix(expr: sp.Expr, n: int):
    """The circulant (or vector, as a column) ``expr`` at team size ``n`` as a numpy array
    (for re-runnable counterexamples): ``P^k`` becomes the k-th power of the shift."""
    import numpy as np

    Pn = np.zeros((n, n))
    Pn[np.arange(n), (np.arange(n) + 1) % n] = 1.0
    e = sp.expand(expr)
    if e.has(ONE):
        raise ValueError("to_matrix: reduce the ones vector first")
    out = np.zeros((n, n))
    for term in sp.Add.make_args(e):
        coeff, k = term.as_coeff_exponent(P)
        out += float(coeff) * np.linalg.matrix_power(Pn, int(k) % n)
    return out


def gain_symbol(name: str, domain: str) -> sp.Symbol:
    """A gain as a sympy symbol with the asserted domain: ``positive``, ``nonnegative``
    or ``real``."""
    kinds = {"positive": {"positive": True}, "nonnegative": {"nonnegative": True},
             "real": {"real": True}, "zero": {"zero": True}}
    if domain not in kinds:
        raise ValueError(f"unknown gain domain {domain!r}")
    return sp.Symbol(name, **kinds[domain])


def witness(domain: str) -> float:
    """A value in ``domain`` that is not positive (the failure point), or ``None``."""
    return {"nonnegative": 0.0, "real": -1.0, "zero": 0.0}.get(domain)
