"""Mechanical audit: does a check enumerate team sizes?

A ``proved`` verdict claims a statement *for every n* of its domain (``scope["n"]`` starts
with ``"all n"``, :mod:`proofs.registry`). A check that computes the statement for
n = 3, 4, ..., 10 and concludes "proved" has only sampled its domain. Reading the code
cannot be left to trust, so :func:`concrete_team_sizes` watches the check run.

How. The check runs under a trace hook (:func:`sys.settrace`, which sees every call of a
Python function; a frame it returns a local tracer for also reports its return, and its
line events are switched off). For every frame of code in the :mod:`proofs` package, at
its call and at its return (when loop variables hold their last value), the hook reads
the locals named in :data:`SIZE_NAMES` and records each that is a concrete integer:
a Python ``int``, a numpy integer, or a sympy ``Integer``. A symbolic ``n`` (a sympy
``Symbol``) is what a general-n argument carries and is not recorded; neither are the
mode index ``m`` nor other integers, which a symbolic argument may well use.

Choices the check could hide behind, and what is done about them:
    * the size is passed under another name (``size``, ``team``): the names of
      :data:`SIZE_NAMES` are those the package uses for team sizes; a test plants an
      enumerating check under each and sees it caught;
    * the size is an integer inside a sympy expression (``n.subs(...)``): substitution
      returns a sympy ``Integer``, recorded when bound to such a name;
    * code outside :mod:`proofs` (numpy, sympy, cvxpy) is not inspected: it receives sizes
      from proofs code, where they are seen first.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from types import CodeType, FrameType
from typing import Any

import numpy as np
import sympy as sp

__all__ = ["SIZE_NAMES", "clear_caches", "concrete_team_sizes"]

SIZE_NAMES = ("n", "N", "n_robots", "size", "team")
_ROOT = os.path.dirname(os.path.abspath(__file__)) + os.sep
_SELF = os.path.abspath(__file__)


def _concrete(value: Any) -> int | None:
    if isinstance(value, bool):
        return None
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, sp.Integer):
        return int(value)
    return None


def concrete_team_sizes(fn: Callable[..., Any], *args: Any,
                        roots: tuple[str, ...] = (), **kwargs: Any
                        ) -> tuple[Any, dict[str, list[int]]]:
    """Run ``fn(*args, **kwargs)`` and return ``(its result, sizes)``.

    ``sizes`` maps ``"file:function"`` of each frame of :mod:`proofs` (and of the folders
    in ``roots``) that held a concrete team size to the sorted sizes it held (empty when
    the run never held one). Results cached by an earlier call are not recomputed, so a
    cached helper is not seen: :func:`clear_caches` first, for an audit.
    """
    seen: dict[str, set[int]] = {}
    prefixes = (_ROOT, *(os.path.abspath(r) + os.sep for r in roots))
    watched: dict[CodeType, tuple[str, ...]] = {}  # per code object: the size names it has

    def names_of(code: CodeType) -> tuple[str, ...]:
        names = watched.get(code)
        if names is None:
            path = code.co_filename
            names = () if not path.startswith(prefixes) or path == _SELF else tuple(
                v for v in SIZE_NAMES if v in code.co_varnames or v in code.co_cellvars)
            watched[code] = names
        return names

    def record(frame: FrameType, names: tuple[str, ...]) -> None:
        loc = frame.f_locals
        for name in names:
            k = _concrete(loc.get(name))
            if k is not None:
                code = frame.f_code
                where = f"{os.path.basename(code.co_filename)}:{code.co_name}"
                seen.setdefault(where, set()).add(k)

    def on_return(frame: FrameType, event: str, _arg: Any) -> Any:
        if event == "return":
            record(frame, watched[frame.f_code])
        return on_return

    def on_call(frame: FrameType, event: str, _arg: Any) -> Any:
        names = names_of(frame.f_code)
        if not names:
            return None  # no tracing inside this frame
        record(frame, names)
        frame.f_trace_lines = False  # only its return is wanted
        return on_return

    old = sys.gettrace()
    sys.settrace(on_call)
    try:
        result = fn(*args, **kwargs)
    finally:
        sys.settrace(old)
    return result, {k: sorted(v) for k, v in sorted(seen.items())}


def clear_caches() -> int:
    """Clear the ``functools`` caches of every loaded :mod:`proofs` module (so that a
    traced check recomputes what an earlier check cached); returns how many."""
    count = 0
    for name, module in list(sys.modules.items()):
        if not (name == "proofs" or name.startswith("proofs.")) or module is None:
            continue
        for obj in list(vars(module).values()):
            if callable(getattr(obj, "cache_clear", None)) and \
                    getattr(obj, "__module__", None) == name:
                obj.cache_clear()
                count += 1
    return count
