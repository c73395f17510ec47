"""Claim registry: every statement of the paper checked by code, and mutation-tested.

Each module of the package :mod:`proofs.claims` exports ``CLAIMS``, a tuple of
:class:`Claim`. A claim carries its *asserted statement* as data (``asserted``: the formula,
rate, sign, factor, condition or n-domain the paper states) and a ``check`` callable that
consumes that statement and returns a :class:`Result`; the verdict is whatever that
computation concludes, never a literal attached to the claim.

Mutation testing. Each claim also lists :class:`Mutant` s: changed statements (a flipped
sign, a wrong factor or rate, a dropped or weakened condition, a wrong n-domain). Running
the check on a mutant must give a different verdict - otherwise the mutant *survived*
and the check could not have said otherwise. :func:`run_claim` records every mutant as
``{"change", "verdict", "killed"}``.

Dependencies. ``depends_on`` lists the claims a check rests on; :func:`cap_verdicts`
makes a claim at most as strong as what it rests on (strength: proved 3 > confirmed 2 >
conditional = refuted 1 > open 0). A claim above the weakest of its dependencies is
lowered to ``confirmed`` (when that dependency is confirmed) or ``open``, and the record
says why (``capped_by``). A ``refuted`` verdict is never lowered: its counterexample
re-runs on its own. Dependencies must be registered claims and the graph acyclic
(:func:`dependency_edges`, :func:`check_graph`).

Scope. ``scope = {"n": ..., "gains": ...}`` says for which team sizes and gains the verdict
is meant; a ``proved`` claim's ``scope["n"]`` must start with ``"all n"``, and its check may
not enumerate team sizes: when the original statement's check concludes ``proved``, it is
run again, from cleared caches, under :func:`proofs.enumeration.concrete_team_sizes`
(``audited: true`` in the record); a ``proved`` verdict whose audited run held a concrete
n is lowered to ``confirmed``, the record saying where (``enumerated_n``). Other verdicts
cannot be lowered by the audit, so their checks run untraced (tracing slows a check 2-4x).
"""

from __future__ import annotations

import importlib
import pkgutil
import time
import traceback
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

VERDICTS = ("proved", "confirmed", "conditional", "refuted", "open")
STRENGTH = {"proved": 3, "confirmed": 2, "conditional": 1, "refuted": 1, "open": 0}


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
class Mutant:
    """A changed statement: ``overrides`` replace entries of the claim's ``asserted``."""

    change: str
    overrides: Mapping[str, Any]


def mutant(change: str, **overrides: Any) -> Mutant:
    """Shorthand: ``mutant("flip the sign", sign=-1)``."""
    return Mutant(change, MappingProxyType(dict(overrides)))


@dataclass(frozen=True)
class Claim:
    """A statement of the paper, as data, and the computation that checks it.

    Parameters
    ----------
    id, source, statement
        Identifier, where in the paper, and the statement in words.
    check
        ``check(asserted) -> Result``: decides the verdict of the statement it is given.
    asserted
        The statement as data (formulas as sympy strings, rates, signs, conditions,
        domains); the original claim is ``check(asserted)``.
    mutants
        At least one changed statement whose verdict must differ.
    scope
        ``{"n": ..., "gains": ...}``: the team sizes and gains the verdict covers.
    depends_on
        Ids of the claims the check rests on.
    cost
        Rough seconds of one run of the check (with the audit's re-run of a proved one)
        on a 2-core machine, as measured: worker processes start the costliest groups
        and claims first, which shortens the parallel run; it never changes a result.
    group
        Claims of one group run one after the other in one worker process, so that what
        their checks cache (e.g. one long simulation) is computed once; None: alone.
    """

    id: str
    source: str
    statement: str
    check: Callable[[Mapping[str, Any]], Result]
    asserted: Mapping[str, Any]
    mutants: tuple[Mutant, ...]
    scope: Mapping[str, str]
    depends_on: tuple[str, ...] = ()
    cost: float = 0.2
    group: str | None = None

    def __post_init__(self) -> None:
        if not self.mutants:
            raise ValueError(f"claim {self.id}: at least one mutant is required")
        for m in self.mutants:
            unknown = set(m.overrides) - set(self.asserted)
            if unknown:
                raise ValueError(f"claim {self.id}: mutant {m.change!r} changes unknown "
                                 f"entries {sorted(unknown)}")
            if all(self.asserted[k] == v for k, v in m.overrides.items()):
                raise ValueError(f"claim {self.id}: mutant {m.change!r} changes nothing")
        if set(self.scope) != {"n", "gains"}:
            raise ValueError(f"claim {self.id}: scope needs exactly the keys n and gains")
        if self.id in self.depends_on:
            raise ValueError(f"claim {self.id} depends on itself")

    def statement_of(self, m: Mutant | None = None) -> dict[str, Any]:
        """The asserted statement, or the mutant's version of it."""
        out = dict(self.asserted)
        if m is not None:
            out.update(m.overrides)
        return out


def all_claims(extra: tuple[str, ...] = ()) -> list[Claim]:
    """Collect ``CLAIMS`` from every module of :mod:`proofs.claims`, in module order, then
    from the modules named in ``extra`` (dotted names, imported by name: this is how a
    caller adds claims that need code ``proofs`` must not import, e.g. the simulator)."""
    import proofs.claims as pkg

    claims: list[Claim] = []
    for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{pkg.__name__}.{info.name}")
        claims.extend(getattr(module, "CLAIMS", ()))
    for name in extra:
        claims.extend(importlib.import_module(name).CLAIMS)
    ids = [c.id for c in claims]
    dup = {i for i in ids if ids.count(i) > 1}
    if dup:
        raise RuntimeError(f"duplicate claim ids: {sorted(dup)}")
    return claims


def dependency_edges(claims: Iterable[Claim]) -> list[tuple[str, str]]:
    """Edges ``(claim, what it rests on)`` of the dependency graph."""
    return [(c.id, d) for c in claims for d in c.depends_on]


def check_graph(claims: Iterable[Claim]) -> None:
    """Raise ``ValueError`` for an unknown dependency or a cycle."""
    claims = list(claims)
    known = {c.id for c in claims}
    deps = {c.id: tuple(c.depends_on) for c in claims}
    for cid, ds in deps.items():
        missing = set(ds) - known
        if missing:
            raise ValueError(f"claim {cid} depends on unknown claim(s) {sorted(missing)}")
    state: dict[str, int] = {}

    def visit(cid: str, path: tuple[str, ...]) -> None:
        if state.get(cid) == 2:
            return
        if state.get(cid) == 1:
            raise ValueError("dependency cycle: " + " -> ".join((*path, cid)))
        state[cid] = 1
        for d in deps[cid]:
            visit(d, (*path, cid))
        state[cid] = 2

    for cid in deps:
        visit(cid, ())


def _run_check(claim: Claim, statement: Mapping[str, Any], audit: bool = False
               ) -> dict[str, Any]:
    """One run of the check; a crash is recorded (``status: crashed``), not raised. With
    ``audit``, a ``proved`` verdict whose check held a concrete team size is lowered."""
    from proofs.enumeration import concrete_team_sizes

    sizes: dict[str, list[int]] = {}
    try:
        if audit:
            res, sizes = concrete_team_sizes(claim.check, MappingProxyType(dict(statement)))
        else:
            res = claim.check(MappingProxyType(dict(statement)))
    except Exception as exc:  # noqa: BLE001 - a crashing check is reported, not fatal
        return {"verdict": "open", "methods": [], "status": "crashed",
                "evidence": {"error": f"{type(exc).__name__}: {exc}",
                             "traceback": traceback.format_exc(limit=5)}}
    out: dict[str, Any] = {"verdict": res.verdict, "methods": list(res.methods),
                           "evidence": res.evidence, "status": "ok"}
    if res.verdict == "proved" and sizes:
        out["verdict"] = "confirmed"
        out["unaudited_verdict"] = "proved"
        out["enumerated_n"] = sizes
    if res.condition is not None:
        out["condition"] = res.condition
    if res.counterexample is not None:
        out["counterexample"] = res.counterexample
    return out


def run_claim(claim: Claim, mutants: bool = False) -> dict[str, Any]:
    """Run one claim (and, with ``mutants``, each of its mutants) and return its record."""
    start = time.perf_counter()
    record: dict[str, Any] = {"id": claim.id, "source": claim.source,
                              "statement": claim.statement,
                              "asserted": dict(claim.asserted),
                              "scope": dict(claim.scope),
                              "depends_on": list(claim.depends_on)}
    first = _run_check(claim, claim.asserted)
    if first["verdict"] == "proved":
        # Only a proved verdict can be lowered by the audit, and tracing slows a check
        # 2-4x: so the audit re-runs just these checks, from cleared caches (a helper that
        # an earlier claim cached is recomputed and seen). The audited run's record stands.
        from proofs.enumeration import clear_caches

        clear_caches()
        first = _run_check(claim, claim.asserted, audit=True)
        first["audited"] = True
    record.update(first)
    if mutants:
        rows = []
        for m in claim.mutants:
            r = _run_check(claim, claim.statement_of(m))
            verdict = r["verdict"] if r["status"] == "ok" else "crashed"
            rows.append({"change": m.change, "verdict": verdict,
                         "killed": r["status"] == "ok" and verdict != record["verdict"]})
        record["mutants"] = rows
    record["seconds"] = round(time.perf_counter() - start, 3)
    return record


def cap_verdicts(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Make each claim at most as strong as what it rests on (in dependency order).

    Dependencies that were not run are ignored here (a partial run cannot judge them).
    """
    by_id = {r["id"]: r for r in records}
    done: set[str] = set()

    def settle(rec: dict[str, Any]) -> None:
        if rec["id"] in done:
            return
        done.add(rec["id"])
        deps = [by_id[d] for d in rec.get("depends_on", []) if d in by_id]
        for d in deps:
            settle(d)
        if rec["verdict"] == "refuted" or not deps:
            return
        weakest = min(deps, key=lambda d: STRENGTH[_effective(d)])
        cap = STRENGTH[_effective(weakest)]
        if STRENGTH[rec["verdict"]] > cap:
            rec["uncapped_verdict"] = rec["verdict"]
            rec["verdict"] = "confirmed" if cap >= 2 else "open"
            rec["capped_by"] = [d["id"] for d in deps if STRENGTH[_effective(d)] == cap]

    for rec in records:
        settle(rec)
    return records


def _effective(rec: dict[str, Any]) -> str:
    return "open" if rec.get("status") == "crashed" else rec["verdict"]


def _run_by_ids(args: tuple[tuple[str, ...], bool, tuple[str, ...]]) -> list[dict[str, Any]]:
    cids, mutants, extra = args
    by_id = {c.id: c for c in (all_claims(extra) if extra else all_claims())}
    return [run_claim(by_id[cid], mutants) for cid in cids]


def run_claims(ids: Iterable[str] | None = None, *, mutants: bool = False,
               workers: int | None = 1, extra: tuple[str, ...] = (),
               cache: Any = None) -> list[dict[str, Any]]:
    """Run the selected claims (all by default) and return their records, capped by their
    dependencies (:func:`cap_verdicts`), in registry order.

    Parameters
    ----------
    ids
        Claim ids to run (all when ``None``); an unknown id raises ``KeyError``.
    mutants
        Also run every claim's mutants (``record["mutants"]``).
    workers
        Worker processes (``1``: in this process; ``None``: the CPU count). The order of
        the records does not depend on it. Inside a daemonic process (a worker of another
        pool, e.g. the report's sections), which may not have children, the claims run in
        that process.
    extra
        Further claim modules (see :func:`all_claims`).
    cache
        A :class:`proofs.record_cache.RecordCache`: records of the very same code and
        libraries are taken from it (marked ``cached``), the others computed and stored.
        None (default): everything is computed.
    """
    claims = all_claims(extra) if extra else all_claims()
    check_graph(claims)
    if ids is not None:
        wanted = set(ids)
        unknown = wanted - {c.id for c in claims}
        if unknown:
            raise KeyError(f"unknown claim id(s): {', '.join(sorted(unknown))}")
        claims = [c for c in claims if c.id in wanted]
    import multiprocessing

    if multiprocessing.current_process().daemon:
        workers = 1
    records: list[dict[str, Any] | None] = [
        None if cache is None else cache.get(c.id, mutants) for c in claims]
    todo = [i for i, r in enumerate(records) if r is None]
    tasks: dict[str, list[int]] = {}  # one task per group (or lone claim), in registry order
    for i in todo:
        tasks.setdefault(claims[i].group or f"\0{claims[i].id}", []).append(i)
    if len(tasks) > 1 and (workers is None or workers > 1):
        from concurrent.futures import ProcessPoolExecutor

        order = sorted(tasks.values(), key=lambda t: -sum(claims[i].cost for i in t))
        with ProcessPoolExecutor(max_workers=workers) as pool:
            done = list(pool.map(_run_by_ids, [(tuple(claims[i].id for i in task), mutants,
                                                 extra) for task in order]))
        for task, recs in zip(order, done, strict=True):
            for i, rec in zip(task, recs, strict=True):
                records[i] = rec
    else:
        for i in todo:
            records[i] = run_claim(claims[i], mutants)
    if cache is not None:
        for i in todo:
            cache.put(records[i], mutants)  # stored (as plain JSON) before capping
    return cap_verdicts(records)


def mutation_score(records: Iterable[dict[str, Any]]) -> dict[str, int]:
    """``{"mutants": N, "killed": K}`` over the records that ran their mutants."""
    rows = [m for r in records for m in r.get("mutants", [])]
    return {"mutants": len(rows), "killed": sum(bool(m["killed"]) for m in rows)}
