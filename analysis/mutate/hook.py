"""Serve a mutant's source for one module, in a fresh process, without touching the tree.

This file uses the standard library only: it is copied as ``sitecustomize.py`` into a
temporary folder put first on ``PYTHONPATH``, so every Python process of one mutant (the
claim worker, pytest and whatever a test starts) imports the mutated module and the
original of every other. The environment names the module and the mutated source:
``ENCIRCLE_MUTANT_MODULE`` (dotted name) and ``ENCIRCLE_MUTANT_SOURCE`` (a file). The
module keeps its ``__file__`` (files it reads beside itself are found); its code is
compiled from the mutated file, so tracebacks show the mutated lines.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import importlib.util
import os
import sys

MODULE_VAR = "ENCIRCLE_MUTANT_MODULE"
SOURCE_VAR = "ENCIRCLE_MUTANT_SOURCE"


class MutantLoader(importlib.abc.Loader):
    """Executes the mutated source in the module's namespace."""

    def __init__(self, source_path: str) -> None:
        self.source_path = source_path

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> None:
        return None

    def exec_module(self, module: object) -> None:
        with open(self.source_path, encoding="utf-8") as fh:
            code = compile(fh.read(), self.source_path, "exec", dont_inherit=True)
        exec(code, module.__dict__)  # noqa: S102 - the mutant under test


class MutantFinder(importlib.abc.MetaPathFinder):
    """Finds ``module`` (and nothing else) at its original place, loaded from ``source``."""

    def __init__(self, module: str, source: str) -> None:
        self.module, self.source = module, source

    def find_spec(self, fullname: str, path: object = None, target: object = None
                  ) -> importlib.machinery.ModuleSpec | None:
        if fullname != self.module:
            return None
        for finder in sys.meta_path:
            if finder is self or not hasattr(finder, "find_spec"):
                continue
            spec = finder.find_spec(fullname, path, target)
            if spec is not None and spec.origin:
                return importlib.util.spec_from_file_location(
                    fullname, spec.origin, loader=MutantLoader(self.source))
        return None


def install_from_environment() -> bool:
    """Install the finder named by the environment; returns whether one was installed."""
    module, source = os.environ.get(MODULE_VAR), os.environ.get(SOURCE_VAR)
    if not module or not source:
        return False
    if module in sys.modules:  # imported before us (cannot be, but never serve both)
        raise RuntimeError(f"mutant module {module} was imported before the hook")
    sys.meta_path.insert(0, MutantFinder(module, source))
    return True


if __name__ == "sitecustomize":
    install_from_environment()
