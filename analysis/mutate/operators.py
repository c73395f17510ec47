"""Mutation operators on Python source: one small change of the code per mutant.

A mutant is located by the module's file, the position of its node in the parse tree (the
node's index in :func:`ast.walk` order, which the same source always gives again) and the
operator's variant. :func:`enumerate_sites` lists every mutant of a source text;
:func:`mutate_source` applies one and returns the mutated source (``ast.unparse``), which
the worker serves for that one module (:mod:`analysis.mutate.hook`).

Operators (docs/architecture.md, "Mutation testing of the code"):
    * ``arithmetic``: ``+`` <-> ``-``, ``*`` <-> ``/``, ``**`` -> ``*``, ``//`` -> ``/``;
    * ``sign``: a unary minus dropped (``-x`` -> ``x``), a subtracted term added;
    * ``constant``: ``2 -> 1``, ``1 -> 2``, ``0.5 -> 1.0``, ``0 -> 1``, other numbers
      doubled (so ``1/2 -> 1/1``, ``2 * pi -> 1 * pi``); tolerances (``|c| < 1e-3``) are left
      alone: moving a tolerance is not a slip of the mathematics;
    * ``comparison``: ``<`` <-> ``>=``, ``>`` <-> ``<=``, ``==`` <-> ``!=``;
    * ``index``: an integer or name subscript off by one (``x[i]`` -> ``x[i + 1]``,
      ``x[0]`` -> ``x[1]``, ``x[-1]`` -> ``x[-2]``, each element of a tuple subscript);
    * ``swap_args``: the first two positional arguments of a call exchanged.
Docstrings, annotations, decorators and string constants are never mutated.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from typing import Any

OPERATORS = ("arithmetic", "sign", "constant", "comparison", "index", "swap_args")

_ARITH = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult,
          ast.Pow: ast.Mult, ast.FloorDiv: ast.Div}
_COMPARE = {ast.Lt: ast.GtE, ast.GtE: ast.Lt, ast.Gt: ast.LtE, ast.LtE: ast.Gt,
            ast.Eq: ast.NotEq, ast.NotEq: ast.Eq}
_TOLERANCE = 1e-3


@dataclass(frozen=True)
class Site:
    """One mutant of one source file.

    ``index`` is the node's position in :func:`ast.walk` order; ``variant`` tells apart
    several mutants of one node (the element of a tuple subscript).
    """

    line: int
    col: int
    index: int
    operator: str
    variant: int
    original: str
    replacement: str

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _skipped_nodes(tree: ast.AST) -> set[int]:
    """ids of nodes never mutated: docstrings, annotations, decorators and what they hold."""
    skip: list[ast.AST] = []
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) and \
                isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
            skip.append(body[0])
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            skip.extend(node.decorator_list)
            if node.returns is not None:
                skip.append(node.returns)
            for arg in (*node.args.args, *node.args.kwonlyargs, *node.args.posonlyargs,
                        node.args.vararg, node.args.kwarg):
                if arg is not None and arg.annotation is not None:
                    skip.append(arg.annotation)
        if isinstance(node, ast.ClassDef):
            skip.extend(node.decorator_list)
        if isinstance(node, ast.AnnAssign):
            skip.append(node.annotation)
        if isinstance(node, ast.JoinedStr):
            skip.append(node)
    return {id(n) for s in skip for n in ast.walk(s)}


def _number(node: ast.AST) -> bool:
    return isinstance(node, ast.Constant) and type(node.value) in (int, float)


def _new_constant(value: int | float) -> int | float | None:
    if isinstance(value, float) and 0 < abs(value) < _TOLERANCE:
        return None
    table = {2: 1, 1: 2, 0.5: 1.0, 0: 1}
    if value in table:
        new = table[value]
        return float(new) if isinstance(value, float) else int(new)
    return value * 2


def _index_targets(sl: ast.AST) -> list[ast.AST]:
    elts = sl.elts if isinstance(sl, ast.Tuple) else [sl]
    out = []
    for e in elts:
        if isinstance(e, ast.Name) or (_number(e) and isinstance(e.value, int)) or (
                isinstance(e, ast.UnaryOp) and isinstance(e.op, ast.USub) and _number(e.operand)
                and isinstance(e.operand.value, int)):
            out.append(e)
    return out


def _off_by_one(e: ast.AST) -> ast.AST:
    if isinstance(e, ast.Constant):
        return ast.Constant(e.value + 1)
    if isinstance(e, ast.UnaryOp):  # x[-k] -> x[-(k + 1)]
        return ast.UnaryOp(ast.USub(), ast.Constant(e.operand.value + 1))
    return ast.BinOp(e, ast.Add(), ast.Constant(1))


def _variants(node: ast.AST) -> Iterator[tuple[str, int, ast.AST]]:
    """``(operator, variant, replacement node)`` for every mutant of ``node``."""
    if isinstance(node, ast.BinOp) and type(node.op) in _ARITH:
        op = "sign" if isinstance(node.op, ast.Sub) else "arithmetic"
        yield op, 0, ast.BinOp(node.left, _ARITH[type(node.op)](), node.right)
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        yield "sign", 0, node.operand
    elif _number(node) and not isinstance(node.value, bool):
        new = _new_constant(node.value)
        if new is not None and new != node.value:
            yield "constant", 0, ast.Constant(new)
    elif isinstance(node, ast.Compare) and type(node.ops[0]) in _COMPARE:
        yield "comparison", 0, ast.Compare(node.left, [_COMPARE[type(node.ops[0])](),
                                                       *node.ops[1:]], node.comparators)
    elif isinstance(node, ast.Subscript) and isinstance(node.ctx, ast.Load):
        for k, target in enumerate(_index_targets(node.slice)):
            if isinstance(node.slice, ast.Tuple):
                elts = [(_off_by_one(e) if e is target else e) for e in node.slice.elts]
                sl: ast.AST = ast.Tuple(elts, ast.Load())
            else:
                sl = _off_by_one(target)
            yield "index", k, ast.Subscript(node.value, sl, node.ctx)
    elif isinstance(node, ast.Call) and len(node.args) >= 2 and not any(
            isinstance(a, ast.Starred) for a in node.args[:2]):
        a, b = node.args[0], node.args[1]
        if ast.dump(a) != ast.dump(b):
            yield "swap_args", 0, ast.Call(node.func, [b, a, *node.args[2:]], node.keywords)


def _walk(tree: ast.AST) -> list[ast.AST]:
    return list(ast.walk(tree))


def enumerate_sites(source: str) -> list[Site]:
    """Every mutant of ``source``, in a fixed order (the tree's walk order)."""
    tree = ast.parse(source)
    skip = _skipped_nodes(tree)
    lines = source.splitlines(keepends=True)
    sites = []
    for index, node in enumerate(_walk(tree)):
        if id(node) in skip or not hasattr(node, "lineno"):
            continue
        variants = list(_variants(node))
        if not variants:
            continue
        original = " ".join(_segment(lines, node).split())
        for operator, variant, new in variants:
            sites.append(Site(node.lineno, node.col_offset, index, operator, variant,
                              original, ast.unparse(new)))
    return sites


def _segment(lines: list[str], node: ast.AST) -> str:
    """The node's source text (``ast.get_source_segment`` re-splits the file per call)."""
    first, last = node.lineno - 1, node.end_lineno - 1
    if first == last:
        return lines[first].encode()[node.col_offset:node.end_col_offset].decode()
    head = lines[first].encode()[node.col_offset:].decode()
    tail = lines[last].encode()[:node.end_col_offset].decode()
    return head + "".join(lines[first + 1:last]) + tail


class _Replace(ast.NodeTransformer):
    def __init__(self, target: ast.AST, new: ast.AST) -> None:
        self.target, self.new = target, new

    def generic_visit(self, node: ast.AST) -> ast.AST:
        if node is self.target:
            return ast.copy_location(self.new, node)
        return super().generic_visit(node)


def mutate_source(source: str, index: int, operator: str, variant: int) -> str:
    """The source with the mutant ``(index, operator, variant)`` applied.

    Raises ``ValueError`` when the source has no such mutant (it changed since listing).
    """
    tree = ast.parse(source)
    nodes = _walk(tree)
    if index >= len(nodes):
        raise ValueError(f"no node {index} in the source")
    node = nodes[index]
    for op, var, new in _variants(node):
        if op == operator and var == variant:
            ast.fix_missing_locations(_Replace(node, new).visit(tree))
            return ast.unparse(tree)
    raise ValueError(f"node {index} has no {operator} mutant {variant}")


def find_site(source: str, operator: str, original: str, replacement: str,
              line_contains: str | None = None, nth: int | None = None) -> Site:
    """The one mutant of ``source`` with these texts (on a line containing
    ``line_contains``, when given; the ``nth`` of several in source order, when given);
    ``LookupError`` when there is none, or several and no ``nth``."""
    lines = source.splitlines()
    found = sorted((s for s in enumerate_sites(source)
                    if (s.operator, s.original, s.replacement) == (operator, original,
                                                                   replacement)
                    and (line_contains is None or line_contains in lines[s.line - 1])),
                   key=lambda s: (s.line, s.col))
    if nth is not None and 0 <= nth < len(found):
        return found[nth]
    if len(found) != 1 or nth is not None:
        raise LookupError(f"{len(found)} {operator} mutants {original!r} -> {replacement!r}")
    return found[0]
