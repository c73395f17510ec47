"""Claim registry: every statement of the paper checked by code.

Each module of the package :mod:`proofs.claims` exports ``CLAIMS``, a tuple of
:class:`Claim`. A claim's ``check`` callable does the computation and returns a
:class:`Result`; the verdict is whatever that computation concludes, never a literal
attached to the claim. :func:`run_claims` runs them and produces the objects of
``claims.json`` (DESIGN.md section 5).
"""

from __future__ import annotations

import importlib
import pkgutil
import time
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

VERDICTS = ("proved", "confirmed", "conditional", "refuted", "open")


@dataclass(frozen=True)
class Result:
    """Outcome of one claim check.

    Parameters
    ----------
    verdict
        One of :data:`VERDICTS`, decided by the check's computation.
    methods
        Short names of the methods used (``"sympy"``, ``"fft"``, ``"sdp"``, ...).
    evidence
        JSON-serialisable numbers, sympy expressions as strings, solver figures.
    condition
        For ``conditional``: the exact condition under which the claim holds.
    counterexample
        For ``refuted`` and ``conditional``: data that re-runs the failure.
    """

    verdict: str
    methods: tuple[str, ...]
    evidence: dict[str, Any] = field(default_factory=dict)
    condition: str | None = None
    counterexample: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict {self.verdict!r} is not one of {VERDICTS}")
        if self.verdict in ("refuted", "conditional") and self.counterexample is None:
            raise ValueError(f"a {self.verdict} verdict needs a counterexample")
        if self.verdict == "conditional" and not self.condition:
            raise ValueError("a conditional verdict needs its condition")


@dataclass(frozen=True)
class Claim:
    """A statement of the paper and the computation that checks it."""

    id: str
    source: str
    statement: str
    check: Callable[[], Result]


def all_claims() -> list[Claim]:
    """Collect ``CLAIMS`` from every module of :mod:`proofs.claims`, in module order."""
    import proofs.claims as pkg

    claims: list[Claim] = []
    for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{pkg.__name__}.{info.name}")
        claims.extend(getattr(module, "CLAIMS", ()))
    ids = [c.id for c in claims]
    dup = {i for i in ids if ids.count(i) > 1}
    if dup:
        raise RuntimeError(f"duplicate claim ids: {sorted(dup)}")
    return claims


def run_claim(claim: Claim) -> dict[str, Any]:
    """Run one claim; a crash is recorded (``status: crashed``), not raised."""
    start = time.perf_counter()
    record: dict[str, Any] = {
        "id": claim.id,
        "source": claim.source,
        "statement": claim.statement,
    }
    try:
        res = claim.check()
    except Exception as exc:  # noqa: BLE001 - a crashing check is reported, not fatal
        record.update(
            verdict="open",
            methods=[],
            evidence={"error": f"{type(exc).__name__}: {exc}",
                      "traceback": traceback.format_exc(limit=5)},
            status="crashed",
        )
    else:
        record.update(verdict=res.verdict, methods=list(res.methods), evidence=res.evidence,
                      status="ok")
        if res.condition is not None:
            record["condition"] = res.condition
        if res.counterexample is not None:
            record["counterexample"] = res.counterexample
    record["seconds"] = round(time.perf_counter() - start, 3)
    return record


def run_claims(ids: Iterable[str] | None = None) -> list[dict[str, Any]]:
    """Run the selected claims (all by default) and return their records."""
    claims = all_claims()
    if ids is not None:
        wanted = set(ids)
        unknown = wanted - {c.id for c in claims}
        if unknown:
            raise KeyError(f"unknown claim id(s): {', '.join(sorted(unknown))}")
        claims = [c for c in claims if c.id in wanted]
    return [run_claim(c) for c in claims]
