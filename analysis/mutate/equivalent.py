"""Mutants argued equivalent: the code computes the same thing, so no check can kill them.

Keyed by ``(file, source line, operator, original, replacement)`` (the line stripped and
the texts of :class:`analysis.mutate.operators.Site`, which do not move with line
numbers), with a sixth entry, the mutant's rank among those of the same texts on that line
(0 for the leftmost), when the line holds several and only one is equivalent; the value
says why. A mutant listed here is left out of the scores and keeps its reason in
``DIR/mutation.json`` (``equivalent``).
"""

from __future__ import annotations

EQUIVALENT: dict[tuple[str, ...], str] = {
    ("proofs/ordering.py", "best = (0.0, 0, 0)", "constant", "0.0", "1.0"):
        "v3_counterexample_equal_xi starts its running minimum at 1.0 instead of 0.0; F(0) = I "
        "has minimum 0 < 1, so the first step sets it to (0, i, j) and every later step is "
        "the original's; only when F(t) never turns negative does the column j differ, and "
        "then no initial order crosses and the claim finds no crossing either way",
    ("encircle_core/control/flatness.py",
     "return FlatReference(gamma, v, omega, wrap_angle(phi + np.pi - gamma))",
     "arithmetic", "phi + np.pi", "phi - np.pi"):
        "theta^r = phi + pi - gamma and phi - pi - gamma differ by 2 pi, and wrap_angle "
        "maps both to the same angle in (-pi, pi] (up to the rounding of one addition)",
    ("proofs/circulant.py", "def fft_check(n: int, rng: np.random.Generator, kphi: float = 1.3,",
     "constant", "1.3", "2.6"):
        "the default sample gain of fft_check, which compares the closed-form spectrum of "
        "K (C - I) + f D with the FFT of its first column: an identity for every K, so at "
        "K = 2.6 both sides still agree to rounding (no caller passes the default otherwise)",
    ("encircle_core/kernel/ring.py", "return -1, -1", "sign", "-1", "1", 1):
        "_first_link's second -1 (the pair's j when no pair is found) made 1: the only "
        "caller, cell_components, discards it (i, _ = _first_link(...)) and tests i >= 0",
    ("proofs/lyapunov/l2gain.py", "nb = steps // per + 1", "constant", "1", "2"):
        "monte_carlo_gain draws one more hold block of white noise than its loop reads (the "
        "block index k // per <= (steps - 1) // per < steps // per + 1); each family has its "
        "own generator and numpy fills the array in order, so the blocks read, the other "
        "families and the returned ratios are the same numbers",
}


def why_equivalent(file: str, line: str, operator: str, original: str, replacement: str,
                   rank: int = 0) -> str | None:
    """The recorded argument that this mutant (the ``rank``-th of its texts on its line)
    is equivalent, or None."""
    key = (file, line.strip(), operator, original, replacement)
    return EQUIVALENT.get((*key, rank)) or EQUIVALENT.get(key)
