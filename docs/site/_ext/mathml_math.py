"""Sphinx's HTML math renderer ``mathml``: LaTeX as MathML, which browsers lay out
natively, so that no page loads MathJax from the network (the report does the same,
``analysis/report/notebooks.py``). A formula the converter refuses stays LaTeX, in a
``<code>`` span."""

from __future__ import annotations

import html
from typing import Any

from docutils import nodes
from sphinx.application import Sphinx


def _mathml(latex: str, display: bool) -> str:
    from analysis.report.notebooks import latex_to_mathml

    got = latex_to_mathml(latex, display)
    return got if got is not None else f"<code>{html.escape(latex)}</code>"


def visit_inline(self: Any, node: nodes.Element) -> None:
    self.body.append(_mathml(node.astext(), display=False))
    raise nodes.SkipNode


def visit_block(self: Any, node: nodes.Element) -> None:
    self.body.append(f'<div class="math">{_mathml(node.astext(), display=True)}</div>')
    raise nodes.SkipNode


def setup(app: Sphinx) -> dict[str, Any]:
    app.add_html_math_renderer("mathml", (visit_inline, None), (visit_block, None))
    return {"parallel_read_safe": True, "parallel_write_safe": True}
