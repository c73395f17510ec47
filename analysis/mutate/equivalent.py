"""Mutants argued equivalent: the code computes the same thing, so no check can kill them.

Keyed by ``(file, operator, original, replacement)`` (the texts of
:class:`analysis.mutate.operators.Site`, which do not move with line numbers); the value
says why. A mutant listed here is left out of the scores and keeps its reason in
``DIR/mutation.json`` (``equivalent``).
"""

from __future__ import annotations

EQUIVALENT: dict[tuple[str, str, str, str], str] = {}


def why_equivalent(file: str, operator: str, original: str, replacement: str) -> str | None:
    """The recorded argument that this mutant is equivalent, or None."""
    return EQUIVALENT.get((file, operator, original, replacement))
