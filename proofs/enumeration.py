"""Mechanical audit: does a check enumerate team sizes?

A ``proved`` verdict claims a statement *for every n* of its domain (``scope["n"]`` starts
with ``"all n"``, :mod:`proofs.registry`). A check that computes the statement for
n = 3, 4, ..., 10 and concludes "proved" has only sampled its domain. Reading the code
cannot be left to trust, so :func:`concrete_team_sizes` watches the check run.

How. The check runs under a trace hook (:func:`sys.settrace`, which sees every call of a
Python function; a frame it returns a local tracer for also reports its return, and its
line events are switched off). For every frame of code in :mod:`proofs`, ``encircle_core``
or ``analysis`` (every package a check can call into; the folders are matched by path,
nothing is imported), at its call and at its return (when loop variables hold their last
value), the hook records:

* a concrete team size bound to a name of :data:`SIZE_NAMES` (``k`` and ``s`` included,
  the loop variables a check may use): an integer (Python, numpy, sympy), an integral
  float (``n = 5.0``) or a 0-d numpy array (``np.array(6)``);
* a gain of :data:`GAIN_NAMES` bound to a number (``for K_phi in (0.1, 1, 10)``): a proof
  for all gains holds them as symbols;
* at return, under any name, a concrete square numeric matrix of size >= 3 (numpy or
  sympy): a team written out inline.

A symbolic ``n`` (a sympy ``Symbol``) is what a general-n argument carries and is not
recorded; neither is the mode index ``m``. Code outside the three packages (numpy, sympy,
cvxpy) is not inspected: it receives its sizes from code that is. Each evasion is planted
by a test and seen (``tests/test_claims_enumeration.py``); the registered proved claims
hold none of them. Not seen: a size under another name that builds no square matrix and
calls no watched function with it.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from types import CodeType, FrameType
from typing import Any

import numpy as np
import sympy as sp

__all__ = ["GAIN_NAMES", "SIZE_NAMES", "clear_caches", "concrete_team_sizes"]

SIZE_NAMES = ("n", "N", "n_robots", "size", "team", "k", "s")
#: names the packages give gains: a proof for all gains holds them as symbols
GAIN_NAMES = ("K", "K_phi", "K_rho", "K_Omega", "KO", "Kp", "Kd", "K_p", "K_d", "kphi",
              "kom", "gain", "gains", "f", "Omega")
MIN_MATRIX = 3  # a concrete square matrix this large is a team of that size written out
_HERE = os.path.dirname(os.path.abspath(__file__))
_ROOT = _HERE + os.sep
_SELF = os.path.abspath(__file__)
#: the packages a check may call into, all watched (proofs, the simulator, analysis)
_PACKAGES = tuple(os.path.join(os.path.dirname(_HERE), name) + os.sep
                  for name in ("encircle_core", "analysis"))


def _integral(value: float) -> int | None:
    return int(value) if np.isfinite(value) and value >= 1 and value == int(value) else None


def _concrete(value: Any) -> int | None:
    """A concrete team size: an integer (Python, numpy, sympy), an integral float
    (``n = 5.0``) or a 0-d numpy array of either (``np.array(6)``)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value.item()
    if isinstance(value, int | np.integer | sp.Integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return _integral(float(value))
    if isinstance(value, sp.Float):
        return _integral(float(value))
    return None


def _gain(value: Any) -> float | None:
    """A concrete gain: a real number (not a symbol, not a bool)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int | float | np.integer | np.floating):
        return float(value)
    if isinstance(value, sp.Number) and value.is_real:
        return float(value)
    return None


def _matrix_size(value: Any) -> int | None:
    """``k`` for a concrete ``k x k`` numeric matrix (numpy or sympy), ``k >= MIN_MATRIX``."""
    if isinstance(value, np.ndarray):
        if value.ndim == 2 and value.shape[0] == value.shape[1] >= MIN_MATRIX and \
                value.dtype.kind in "iufc":
            return int(value.shape[0])
        return None
    if isinstance(value, sp.MatrixBase) and value.rows == value.cols >= MIN_MATRIX and \
            all(e.is_number for e in value):
        return int(value.rows)
    return None


def concrete_team_sizes(fn: Callable[..., Any], *args: Any,
                        roots: tuple[str, ...] = (), **kwargs: Any
                        ) -> tuple[Any, dict[str, list[float]]]:
    """Run ``fn(*args, **kwargs)`` and return ``(its result, what it held concretely)``.

    Keys are ``"file:function"`` of each frame of :mod:`proofs`, ``encircle_core``,
    ``analysis`` (and the folders in ``roots``) that held a concrete team size (values:
    the sorted sizes); ``"file:function (k x k matrix)"`` for a concrete square numeric
    matrix of size ``k >= MIN_MATRIX`` (any name); ``"file:function (gain NAME)"`` for a
    gain name bound to a number (values: the numbers). Empty when the run held none.
    Results cached by an earlier call are not recomputed, so a cached helper is not seen:
    :func:`clear_caches` first, for an audit.
    """
    seen: dict[str, set[float]] = {}
    prefixes = (_ROOT, *_PACKAGES, *(os.path.abspath(r) + os.sep for r in roots))
    watched: dict[CodeType, tuple[tuple[str, ...], tuple[str, ...]]] = {}

    def names_of(code: CodeType) -> tuple[tuple[str, ...], tuple[str, ...]]:
        names = watched.get(code)
        if names is None:
            path = code.co_filename
            if not path.startswith(prefixes) or path == _SELF:
                names = ((), ())
            else:
                local = (*code.co_varnames, *code.co_cellvars)
                names = (tuple(v for v in SIZE_NAMES if v in local),
                         tuple(v for v in GAIN_NAMES if v in local))
            watched[code] = names
        return names

    def where(frame: FrameType) -> str:
        code = frame.f_code
        return f"{os.path.basename(code.co_filename)}:{code.co_name}"

    def record(frame: FrameType, names: tuple[tuple[str, ...], tuple[str, ...]],
               returning: bool) -> None:
        loc = frame.f_locals
        sizes, gains = names
        for name in sizes:
            k = _concrete(loc.get(name))
            if k is not None:
                seen.setdefault(where(frame), set()).add(k)
        for name in gains:
            g = _gain(loc.get(name))
            if g is not None:
                seen.setdefault(f"{where(frame)} (gain {name})", set()).add(g)
        if returning:  # every local, whatever its name: a team written out as a matrix
            for value in loc.values():
                k = _matrix_size(value)
                if k is not None:
                    seen.setdefault(f"{where(frame)} ({k} x {k} matrix)", set()).add(k)

    def on_return(frame: FrameType, event: str, _arg: Any) -> Any:
        if event == "return":
            record(frame, watched[frame.f_code], True)
        return on_return

    def on_call(frame: FrameType, event: str, _arg: Any) -> Any:
        names = names_of(frame.f_code)
        if names == ((), ()) and not frame.f_code.co_filename.startswith(prefixes):
            return None  # no tracing inside this frame
        if frame.f_code.co_filename == _SELF:
            return None
        record(frame, names, False)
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
