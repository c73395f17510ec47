"""Mathematics in the report: sympy strings parsed back into expressions, written as LaTeX
in the Markdown (``$...$``, which Markdown viewers such as GitHub render) and as MathML in
the HTML (sympy's presentation printer; browsers render MathML natively, no network).

Choices:

* A *sympy string* is what ``str(expr)`` printed into ``claims.json``. It is parsed with
  sympy's standard transformations plus ``^`` as power; every identifier except a short list
  of functions and constants (``sin``, ``sqrt``, ``atan2``, ``pi``, ``I``, ...) becomes a
  plain symbol, so that ``gamma`` is an angle, not the Gamma function. Plain words and
  prose do not parse (no implicit multiplication) and stay text; a bare name or number
  parses but is not worth typesetting and stays text too.
* Lists (and lists of lists) become matrices, parenthesised tuples stay tuples.
* The invisible-times operators of sympy's printer are dropped (some fonts draw them as
  boxes); juxtaposition shows the product.
* A :class:`MathSet` collects, per section, the LaTeX of each span and its MathML; the HTML
  converter looks each ``$...$`` span up there and refuses a span it does not know (no
  silent fallback to raw LaTeX).
"""

from __future__ import annotations

import ast
import re
from typing import Any

import sympy as sp
from sympy.parsing.sympy_parser import (
    convert_xor,
    parse_expr,
    standard_transformations,
)
from sympy.printing.mathml import mathml

_NAMES = {name: getattr(sp, name) for name in (
    "sin", "cos", "tan", "atan", "atan2", "asin", "acos", "sinh", "cosh", "tanh", "sqrt",
    "exp", "log", "Abs", "sign", "floor", "ceiling", "Min", "Max", "pi", "I", "E", "oo",
    "Rational", "Integer", "Float")}
_IDENT = re.compile(r"[A-Za-z_][A-Za-z_0-9]*")
_OPERATOR = re.compile(r"[-+*/^(\[]")
_UNSAFE = re.compile(r"__|\.[A-Za-z_]|lambda")  # dunders, attribute access: never eval'd
_TRANSFORMS = (*standard_transformations, convert_xor)
MATHML_NS = "http://www.w3.org/1998/Math/MathML"


def parse_sympy(text: str) -> sp.Basic | None:
    """The expression a sympy string denotes, or ``None`` when ``text`` is not one (prose,
    a bare name or number, an unbalanced bracket, ...).

    Parameters
    ----------
    text
        For example ``"p1**2*r0**2 + r1**2"`` or ``"[[cos(theta), -xi*sin(theta)]]"``.
    """
    text = text.strip()
    if not text or not _OPERATOR.search(text) or len(text) > 2000 or _UNSAFE.search(text):
        return None
    local = {name: _NAMES.get(name, sp.Symbol(name)) for name in _IDENT.findall(text)}
    try:
        ast.parse(text.replace("^", "**"), mode="eval")  # refuse statements before eval
        value = parse_expr(text, local_dict=local, global_dict={"Symbol": sp.Symbol,
                           "Integer": sp.Integer, "Float": sp.Float, "Rational": sp.Rational,
                           **_NAMES}, transformations=_TRANSFORMS)
    except (SyntaxError, TypeError, ValueError, AttributeError, NameError, ZeroDivisionError,
            sp.SympifyError, RecursionError, IndexError, KeyError):
        return None
    if isinstance(value, tuple):
        return sp.Tuple(*value) if all(isinstance(v, sp.Basic) for v in value) else None
    if isinstance(value, list):
        try:
            rows = [list(r) if isinstance(r, list | tuple) else [r] for r in value]
            mat = sp.Matrix(rows)
        except (ValueError, TypeError, sp.SympifyError):
            return None
        return mat.T if all(len(r) == 1 for r in rows) and len(rows) > 1 else mat
    return value if isinstance(value, sp.Basic) else None


def to_mathml(expr: sp.Basic) -> str:
    """A complete inline ``<math>`` element for ``expr`` (presentation MathML; the HTML
    converter adds ``display="block"`` for display equations)."""
    body = mathml(expr, printer="presentation").replace("<mo>&InvisibleTimes;</mo>", "")
    return f'<math xmlns="{MATHML_NS}">{body}</math>'


def _key(latex: str) -> str:
    return " ".join(latex.split())


class MathSet:
    """The math spans of one section: LaTeX (as written in the Markdown) -> MathML."""

    def __init__(self) -> None:
        self.spans: dict[str, str] = {}

    def md(self, expr: sp.Basic | str, display: bool = False) -> str:
        """Markdown for ``expr`` (a sympy expression, or a sympy string): ``$latex$``, or
        ``$$latex$$`` on a line of its own for ``display``; records its MathML.

        Raises
        ------
        ValueError
            ``expr`` is a string that is not a sympy string.
        """
        if isinstance(expr, str):
            parsed = parse_sympy(expr)
            if parsed is None:
                raise ValueError(f"not a sympy expression: {expr!r}")
            expr = parsed
        latex = _key(sp.latex(expr))
        self.spans[latex] = to_mathml(expr)
        return f"$${latex}$$" if display else f"${latex}$"

    def value(self, value: Any) -> str | None:
        """Markdown math for ``value`` when it is a sympy string, else ``None``."""
        if isinstance(value, str) and (expr := parse_sympy(value)) is not None \
                and not isinstance(expr, sp.Symbol | sp.Number):
            return self.md(expr)
        return None
