"""The ``front-door`` directive: autodoc entries for every name of a package's
``__all__`` (``.. front-door:: encircle_core``), so the API reference lists exactly the
public names, whatever is added to them later."""

from __future__ import annotations

import importlib
import inspect
from typing import Any

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.application import Sphinx
from sphinx.util.docutils import SphinxDirective


def data_doc(package: Any, name: str) -> list[str]:
    """The ``#:`` comment above a datum in the module that defines it (the package's lazy
    ``_EXPORTS`` say which), or nothing."""
    from sphinx.pycode import ModuleAnalyzer

    source = getattr(package, "_EXPORTS", {}).get(name)
    if source is None:
        return []
    return list(ModuleAnalyzer.for_module(source).find_attr_docs().get(("", name), []))


def entries_rst(package: str) -> list[str]:
    """One autodoc directive per public name: a class, a function or a datum (with its
    value when short)."""
    module = importlib.import_module(package)
    lines: list[str] = []
    for name in module.__all__:
        obj = getattr(module, name)
        if inspect.isclass(obj):
            lines += [f".. autoclass:: {package}.{name}", "   :members:", ""]
        elif callable(obj):
            lines += [f".. autofunction:: {package}.{name}", ""]
        else:
            value = repr(obj)
            lines += [f".. py:data:: {package}.{name}",
                      *([f"   :value: {value}"] if len(value) <= 60 else []), "",
                      *(f"   {line}" for line in data_doc(module, name)), ""]
    return lines


class FrontDoor(SphinxDirective):
    """``.. front-door:: PACKAGE``: :func:`entries_rst` of ``PACKAGE``."""

    required_arguments = 1

    def run(self) -> list[nodes.Node]:
        container = nodes.section()
        container.document = self.state.document
        self.state.nested_parse(StringList(entries_rst(self.arguments[0]), "front-door"),
                                self.content_offset, container)
        return list(container.children)


def setup(app: Sphinx) -> dict[str, Any]:
    app.add_directive("front-door", FrontDoor)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
