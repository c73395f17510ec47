"""Run code mutants against the claims and the tests that rest on their modules.

Per mutant, in a temporary folder: the mutated source and a ``sitecustomize.py`` (the
hook of :mod:`analysis.mutate.hook`) put first on ``PYTHONPATH``; then two fresh
processes: the claim worker (:mod:`analysis.mutate.worker`, the claims that can reach the
module, :mod:`analysis.mutate.mapping`) and pytest on the test files that import it
(``-x``: the first failure kills). The working tree is never written. A claim kills the
mutant when its verdict differs from the baseline's, or its check crashes or overruns
its timeout (five times its baseline seconds plus 5 s, at least 10 s; 180 s more when
the kernels recompile) twice: an overrun is run again once with four times the time, as
is a test run that overruns; the claims run cheapest first (a group together, as in the
baseline) and the first kill ends them, and
the tests run only on a mutant no claim killed (either decides both scores). A test
kills it when it fails (a failing test is re-run once on the
unmutated code, and does not count if it fails there too). Mutants run on local
processes or on Dask (:func:`analysis.campaign.executors.map_tasks`); each is
independent, so the records do not depend on the executor (timeouts are wall-clock).
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from analysis.mutate import coverage_map, mapping
from analysis.mutate.equivalent import why_equivalent
from analysis.mutate.hook import MODULE_VAR, SOURCE_VAR
from analysis.mutate.operators import Site, enumerate_sites, mutate_source

ROOT = mapping.ROOT
HOOK = Path(__file__).with_name("hook.py")
#: quick mode: mutants per target file (two in the derivation modules of ``proofs``)
QUICK_PER_FILE = 1
QUICK_EXTRA = ("proofs/kinematics.py", "proofs/dfl.py", "proofs/ordering.py",
               "proofs/circulant.py")
FULL_PER_FILE = 11
#: seconds a claim may take on top of its timeout when the kernels recompile
NUMBA_COMPILE_ALLOWANCE = 180.0
#: a claim or a test run that overruns its time runs once more with this many times it
RETRY_FACTOR = 4.0
_FAILED = re.compile(r"^(?:FAILED|ERROR) (.+?)(?: - .*)?$", re.MULTILINE)


@dataclass(frozen=True)
class Options:
    """What ``encircle mutate`` runs (see :mod:`analysis.commands.mutate`)."""

    quick: bool = False
    executor: str = "processes"
    workers: int | None = None
    files: tuple[str, ...] = ()
    per_file: int | None = None
    test_timeout: float | None = None
    claims: tuple[str, ...] = ()


def select_sites(files: Iterable[str], per_file: int, extra: Sequence[str] = ()
                 ) -> list[tuple[str, Site]]:
    """``per_file`` mutants of each file (one more in ``extra``), spread evenly over the
    file in source order, so that every part of a module is sampled."""
    out = []
    for rel in files:
        sites = sorted(enumerate_sites((ROOT / rel).read_text()),
                       key=lambda s: (s.line, s.col, s.operator, s.variant))
        k = min(len(sites), per_file + (1 if rel in extra else 0))
        out.extend((rel, sites[int((j + 0.5) * len(sites) / k)]) for j in range(k))
    return out


def code_key() -> str:
    """Digest of the code the claims can reach (this package excluded) and of Python."""
    h = hashlib.sha256(platform.python_version().encode())
    for pkg in ("encircle_core", "proofs", "analysis"):
        for path in sorted((ROOT / pkg).rglob("*")):
            rel = path.relative_to(ROOT).as_posix()
            if path.is_file() and "__pycache__" not in rel and \
                    not rel.startswith("analysis/mutate/"):
                h.update(rel.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def _env(extra: dict[str, str] | None = None, pythonpath: Sequence[str] = ()) -> dict[str, str]:
    env = dict(os.environ)
    env.pop(MODULE_VAR, None)
    env.pop(SOURCE_VAR, None)
    env["PYTHONPATH"] = os.pathsep.join([*pythonpath, str(ROOT)])
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    env.setdefault("OMP_NUM_THREADS", "1")
    env.update(extra or {})
    return env


def _run(cmd: list[str], env: dict[str, str], timeout: float) -> tuple[int | None, str]:
    """Run ``cmd`` in its own session; on timeout kill the whole group: ``(None, out)``."""
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=timeout)
        return proc.returncode, out
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        return None, out


def _claims(timeouts: dict[str, float], hard: float, env: dict[str, str], tmp: Path,
            expected: dict[str, str] | None = None) -> tuple[dict[str, Any] | None, str]:
    spec, out = tmp / "claims-spec.json", tmp / "claims-out.json"
    out.unlink(missing_ok=True)
    doc: dict[str, Any] = {"claims": list(timeouts), "timeouts": timeouts}
    if expected is not None:
        doc["expected"] = expected
    spec.write_text(json.dumps(doc))
    rc, text = _run([sys.executable, "-m", "analysis.mutate.worker", str(spec), str(out)],
                    env, hard)
    if rc == 0 and out.is_file():
        return json.loads(out.read_text()), text
    return None, text


def decide_claims(ids: list[str], per_claim: dict[str, float], groups: dict[str, str | None],
                  env: dict[str, str], tmp: Path, expected: dict[str, str]
                  ) -> tuple[dict[str, Any] | None, str]:
    """The claim worker on ``ids`` (stopping at the first kill), where a claim that
    overruns its timeout does not kill yet: its unit (its group's claims from the first,
    which computes the shared run) runs again from there with ``RETRY_FACTOR`` times the
    time, once. A wall-clock timeout on a loaded machine is no verdict; a second overrun
    (a mutant that hangs or slows the check that much) kills. Outcomes of a rerun carry
    ``retried``."""
    res, text = _claims({cid: per_claim[cid] for cid in ids}, sum(per_claim[c] for c in ids)
                        + 30.0, env, tmp, expected)
    if res is None:
        return None, text
    retried: set[str] = set()
    while True:
        late = next((cid for cid in res if res[cid]["status"] == "timeout"), None)
        if late is None:
            return res, text
        unit = groups.get(late)
        start = next(k for k, cid in enumerate(ids)
                     if cid == late or (unit is not None and groups.get(cid) == unit))
        if ids[start] in retried:
            return res, text
        rest = ids[start:]
        budget = {cid: per_claim[cid] * (RETRY_FACTOR if unit is not None and
                                         groups.get(cid) == unit or cid == late else 1.0)
                  for cid in rest}
        again, text = _claims(budget, sum(budget.values()) + 30.0, env, tmp, expected)
        if again is None:
            return None, text
        retried.add(ids[start])
        res = {cid: res[cid] for cid in ids[:start]}
        res.update({cid: {**row, "retried": True} for cid, row in again.items()})


def baseline(workers: int = 1, root: Path | None = None, only: Sequence[str] = ()
             ) -> dict[str, Any]:
    """Every claim (or those in ``only``) on the unmutated code, each check once as a
    mutant's will run: ``{id: {"verdict", "status", "seconds"}}``; cached under the record
    cache's folder for this code. An unknown id in ``only`` raises ``KeyError``."""
    from analysis.campaign.executors import map_tasks
    from analysis.commands.verify import SIM_CLAIMS
    from proofs.record_cache import default_root
    from proofs.registry import all_claims

    claims = all_claims(SIM_CLAIMS)
    unknown = set(only) - {c.id for c in claims}
    if unknown:
        raise KeyError(f"unknown claim id(s): {', '.join(sorted(unknown))}")
    if only:
        claims = [c for c in claims if c.id in set(only)]
    key = hashlib.sha256((code_key() + "\0" + " ".join(sorted(only))).encode()).hexdigest()
    path = (root or default_root()) / "mutate" / f"baseline-{key[:20]}.json"
    if path.is_file():
        return json.loads(path.read_text())
    chunks: list[list[str]] = [[] for _ in range(max(1, workers))]
    cost = [0.0] * len(chunks)
    groups: dict[str, list[Any]] = {}
    for c in claims:
        groups.setdefault(c.group or c.id, []).append(c)
    for group in sorted(groups.values(), key=lambda g: -sum(c.cost for c in g)):
        k = cost.index(min(cost))
        chunks[k].extend(c.id for c in group)
        cost[k] += sum(c.cost for c in group)
    results, _ = map_tasks(_baseline_chunk, [c for c in chunks if c], workers=workers)
    merged: dict[str, Any] = {}
    for part in results:
        merged.update(part)
    order = [c.id for c in claims]
    merged = {cid: merged[cid] for cid in order}
    from encircle_core.io import write_json_atomic

    write_json_atomic(path, merged)
    return merged


def _baseline_chunk(ids: list[str]) -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="encircle-mutate-") as tmp:
        res, text = _claims(dict.fromkeys(ids, 600.0), 3600.0, _env(), Path(tmp))
    if res is None:
        raise RuntimeError("the baseline claim run failed:\n" + text[-2000:])
    return res


def _tests(files: list[str], env: dict[str, str], timeout: float) -> tuple[list[str], bool]:
    """Failing node ids of pytest on ``files`` (``-x``) and whether it timed out."""
    if not files:
        return [], False
    rc, text = _run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
                     "-m", "not slow", "-rfE", "--no-header", *files], env, timeout)
    if rc is None:
        return [], True
    if rc in (0, 5):
        return [], False
    failed = sorted(set(_FAILED.findall(text)))
    return failed or [f"pytest exit status {rc}"], False


def seed_numba_cache(cache_dir: Path, files: Iterable[str]) -> int:
    """Copy the shared cache's compiled kernels of ``files`` (those a mutant cannot reach,
    :func:`~analysis.mutate.mapping.numba_reusable`) into ``cache_dir``, where numba
    looks when ``NUMBA_CACHE_DIR`` names it, so that only the kernels holding the
    mutated code compile; returns how many files were copied."""
    from numba.core.caching import _CacheLocator

    import encircle_core.kernel  # noqa: F401 - its import clears a shared cache gone stale

    count = 0
    for rel in files:
        source = ROOT / rel
        dest = cache_dir / _CacheLocator.get_suitable_cache_subpath(str(source))
        for path in sorted((source.parent / "__pycache__").glob(f"{source.stem}.*.nb[ic]")):
            dest.mkdir(parents=True, exist_ok=True)
            shutil.copy2(path, dest / path.name)
            count += 1
    return count


def run_mutant(task: dict[str, Any]) -> dict[str, Any]:
    """Run one mutant (``task``: file, site, claims with their baseline, test files,
    timeouts) and return its record (without the baseline re-check of failing tests)."""
    start = time.perf_counter()
    rel, site = task["file"], Site(**task["site"])
    source = task.get("source") or mutate_source((ROOT / rel).read_text(), site.index,
                                                  site.operator, site.variant)
    module = mapping.module_name(rel)
    rec: dict[str, Any] = {"file": rel, "line": site.line, "operator": site.operator,
                           "original": site.original, "replacement": site.replacement,
                           "killed_by_claims": [], "killed_by_tests": [],
                           "equivalent": None, "claims_run": list(task["claims"]),
                           "tests_run": list(task["tests"]),
                           "tests_by": task.get("tests_by", "imports")}
    with tempfile.TemporaryDirectory(prefix="encircle-mutant-") as tmpdir:
        tmp = Path(tmpdir)
        shutil.copy(HOOK, tmp / "sitecustomize.py")
        src = tmp / f"mutant_{module.replace('.', '_')}.py"
        src.write_text(source)
        # caches and example databases of the mutant's processes stay in its folder
        extra = {MODULE_VAR: module, SOURCE_VAR: str(src),
                 "ENCIRCLE_CACHE": str(tmp / "record-cache"),
                 "HYPOTHESIS_STORAGE_DIRECTORY": str(tmp / "hypothesis")}
        if task["numba"]:
            extra["NUMBA_CACHE_DIR"] = str(tmp / "numba-cache")
            seed_numba_cache(tmp / "numba-cache", task.get("numba_reusable", ()))
        env = _env(extra, [str(tmp)])
        base = task["baseline"]
        ids = list(task["claims"])  # in the order given (cheapest_first)
        claims_start = time.perf_counter()
        if ids:
            # a fresh numba cache recompiles the kernels holding the mutated code (about
            # 35 s) in whichever claim first runs one: each may take that long on top
            compile_s = NUMBA_COMPILE_ALLOWANCE if task["numba"] else 0.0
            per_claim = {cid: max(10.0, 5.0 * base[cid]["seconds"] + 5.0) + compile_s
                         for cid in ids}
            res, text = decide_claims(ids, per_claim, task.get("groups", {}), env, tmp,
                                      {cid: base[cid]["verdict"] for cid in ids})
            if res is None:
                rec["killed_by_claims"] = ids
                rec["claims_note"] = "the claim worker died or overran: " + \
                    " ".join(text.split()[-30:])
            else:
                rec["claims_run"] = [cid for cid in ids if cid in res]
                rec["killed_by_claims"] = [
                    cid for cid in rec["claims_run"] if res[cid]["status"] != "ok"
                    or res[cid]["verdict"] != base[cid]["verdict"]]
                rec["claim_outcomes"] = {cid: f"{base[cid]['verdict']} -> " + (
                    res[cid]["verdict"] if res[cid]["status"] == "ok" else res[cid]["status"])
                    for cid in rec["killed_by_claims"]}
                retried = [cid for cid in rec["claims_run"] if res[cid].get("retried")]
                if retried:
                    rec["claims_retried"] = retried
        rec["claims_seconds"] = round(time.perf_counter() - claims_start, 1)
        tests_start = time.perf_counter()
        if rec["killed_by_claims"] and not task.get("tests_after_kill", False):
            # a claim decided the mutant; the tests would not change either score
            rec["tests_run"] = []
        else:
            failed, timed_out = _tests(list(task["tests"]), env, task["test_timeout"])
            if timed_out:  # a loaded machine, or a mutant that hangs: once more, longer
                failed, timed_out = _tests(list(task["tests"]), env,
                                           RETRY_FACTOR * task["test_timeout"])
                rec["tests_retried"] = True
            rec["killed_by_tests"] = failed
            if timed_out:
                rec["tests_timed_out"] = True
        rec["tests_seconds"] = round(time.perf_counter() - tests_start, 1)
    rec["seconds"] = round(time.perf_counter() - start, 1)
    return rec


def cheapest_first(ids: Sequence[str], groups: dict[str, str | None],
                   base: dict[str, Any]) -> list[str]:
    """``ids`` ordered for a mutant's claim worker, which stops at the first kill: lone
    claims and groups by their baseline seconds, cheapest first, each group's claims
    together in registry order (``ids``' order), as the baseline ran them, so that the
    claim computing a group's shared run (and its timeout) is the same one."""
    units: dict[str, list[str]] = {}
    for cid in ids:
        units.setdefault(groups.get(cid) or "\0" + cid, []).append(cid)
    ordered = sorted(units.values(), key=lambda u: sum(base[c]["seconds"] for c in u))
    return [cid for unit in ordered for cid in unit]


def _unrun(task: dict[str, Any]) -> dict[str, Any]:
    """The record of a mutant left unrun (recorded equivalent, ``--quick``)."""
    site = Site(**task["site"])
    return {"file": task["file"], "line": site.line, "operator": site.operator,
            "original": site.original, "replacement": site.replacement,
            "killed_by_claims": [], "killed_by_tests": [], "equivalent": None,
            "claims_run": [], "tests_run": [], "seconds": 0.0, "not_run": True}


def rank_on_line(rel: str, site: Site) -> int:
    """How many mutants of ``site``'s operator and texts stand left of it on its line."""
    return sum(1 for s in enumerate_sites((ROOT / rel).read_text())
               if (s.line, s.operator, s.original, s.replacement)
               == (site.line, site.operator, site.original, site.replacement)
               and s.col < site.col)


def planted(rel: str, original: str, replacement: str, line_contains: str
            ) -> tuple[Site, str]:
    """A slip no operator makes (e.g. a whole term negated), planted by hand: the one
    occurrence of ``original`` on the one line containing ``line_contains`` replaced.
    Returns its site (operator ``planted``) and the mutated source, which
    :func:`run_mutant` serves when the task carries it as ``source``.

    Raises ``LookupError`` unless exactly one line holds both texts."""
    lines = (ROOT / rel).read_text().splitlines(keepends=True)
    hits = [i for i, text in enumerate(lines) if line_contains in text and original in text]
    if len(hits) != 1 or lines[hits[0]].count(original) != 1:
        raise LookupError(f"{rel}: {len(hits)} lines hold {original!r} with {line_contains!r}")
    i = hits[0]
    col = lines[i].index(original)
    lines[i] = lines[i].replace(original, replacement)
    return Site(i + 1, col, -1, "planted", 0, original, replacement), "".join(lines)


def run_against_claims(rel: str, site: Site, claim_ids: Sequence[str],
                       source: str | None = None) -> dict[str, Any]:
    """One mutant of ``rel`` (``site``, or a :func:`planted` ``source``) against the
    claims ``claim_ids`` only, run as ``encircle mutate`` runs it (fresh processes, the
    import hook, an empty numba cache for kernel code), the unmutated verdicts computed
    here first. Returns its record (``claim_outcomes``: ``"before -> after"``)."""
    from analysis.commands.verify import SIM_CLAIMS
    from proofs.registry import _run_check, all_claims

    by_id = {c.id: c for c in all_claims(SIM_CLAIMS)}
    base = {cid: {"verdict": _run_check(by_id[cid], by_id[cid].asserted)["verdict"],
                  "seconds": 20.0} for cid in claim_ids}
    task = {"file": rel, "site": site.as_dict(), "claims": list(claim_ids), "tests": [],
            "numba": mapping.numba_sensitive(rel), "test_timeout": 60.0, "baseline": base,
            "numba_reusable": mapping.numba_reusable(rel)}
    if source is not None:
        task["source"] = source
    return run_mutant(task)


def _passes_unmutated(nodeid: str) -> bool:
    rc, _ = _run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                  "--no-header", nodeid], _env(), 900.0)
    return rc == 0


def plan(options: Options) -> list[tuple[str, Site]]:
    """The mutants an ``encircle mutate`` run applies."""
    files = mapping.target_files()
    if options.files:
        files = [f for f in files if mapping.matches(f, options.files)]
    per_file = options.per_file or (QUICK_PER_FILE if options.quick else FULL_PER_FILE)
    return select_sites(files, per_file, QUICK_EXTRA if options.quick else ())


def mutant_name(rel: str, site: Site) -> str:
    """The file stem of a mutant's record in a run's folder (its file, node and change)."""
    return f"{rel.replace('/', '.')}-{site.line}-{site.col}-{site.index}-{site.operator}-" \
           f"{site.variant}"


def store_for(out: Path, options: Options, chosen: Sequence[tuple[str, Site]]) -> Any:
    """The record files of a run in ``out`` (:class:`analysis.result_store.ResultStore`):
    ``run.json`` holds what makes two runs the same one (the code the claims reach, the
    options that change a record, the mutants chosen), ``mutants/`` one record per
    finished mutant. The executor and the workers are not part of it: a record does not
    depend on them, so a run started on processes may resume on Dask."""
    from analysis.result_store import ResultStore

    identity = {"code": code_key(), "quick": options.quick,
                "per_file": options.per_file or (QUICK_PER_FILE if options.quick
                                                 else FULL_PER_FILE),
                "files": sorted(options.files), "claims": sorted(options.claims),
                "test_timeout": options.test_timeout, "mutants": len(chosen),
                "tests": "direct importers" if options.quick
                else f"coverage ({coverage_map.ATTRIBUTION})"}

    def describe(key: str, value: Any) -> str:
        return ("other sources" if value else "none") if key == "code" else json.dumps(value)

    return ResultStore(out, identity, [mutant_name(rel, site) for rel, site in chosen],
                       manifest="run.json", folder="mutants", what="mutation run",
                       unit="mutants", describe=describe)


def run(options: Options, progress: bool = False, out: Path | None = None,
        resume: bool = False) -> dict[str, Any]:
    """The whole mutation run: the ``mutation.json`` document (docs/architecture.md,
    "Mutation testing of the code"). With ``out``, each mutant's record is written to
    ``out/mutants/`` as it arrives (:func:`store_for`); ``resume`` takes the records
    already there instead of running their mutants again (ConfigError, before anything
    runs, for a fresh start into a run's folder or a resume into another run's)."""
    from analysis.campaign.executors import default_workers, map_tasks

    start = time.perf_counter()
    workers = options.workers or default_workers()
    chosen = plan(options)
    store = None if out is None else store_for(out, options, chosen)
    if store is not None:
        store.check(resume)
    saved = {} if store is None else store.done()
    base = baseline(workers, only=options.claims)
    from analysis.commands.verify import SIM_CLAIMS
    from proofs.registry import all_claims

    claims = [c for c in all_claims(SIM_CLAIMS) if c.id in base]
    files_by_claim = mapping.claim_files(claims)
    groups = {c.id: c.group for c in claims}
    test_timeout = options.test_timeout or (90.0 if options.quick else 600.0)
    # the full run's tests: those that ran the mutated line (coverage_map), else the
    # import map's; --quick: the test files importing the module
    covered = {} if options.quick else coverage_map.line_map(
        sorted({rel for rel, _ in chosen}), code_key())
    tasks, records = [], []
    for rel, site in chosen:
        line = (ROOT / rel).read_text().splitlines()[site.line - 1]
        why = why_equivalent(rel, line, site.operator, site.original, site.replacement,
                             rank_on_line(rel, site))
        ran_it = covered.get(rel, {}).get(site.line, [])
        task = {"file": rel, "site": site.as_dict(),
                "claims": cheapest_first(mapping.claims_for(rel, files_by_claim), groups,
                                         base),
                "tests": ran_it or mapping.tests_for(rel, direct_only=options.quick),
                "tests_by": "coverage" if ran_it else "imports",
                "numba": mapping.numba_sensitive(rel), "test_timeout": test_timeout,
                "numba_reusable": mapping.numba_reusable(rel)}
        task["baseline"] = {cid: base[cid] for cid in task["claims"]}
        task["groups"] = {cid: groups[cid] for cid in task["claims"] if groups[cid]}
        tasks.append((task, why))
    # --quick leaves the recorded equivalent mutants unrun (they leave the scores either
    # way); the full run runs them, so that a kill shows an argument wrong
    run_now = [k for k, (_task, why) in enumerate(tasks)
               if not (options.quick and why) and k not in saved]

    def arrived(j: int, rec: dict[str, Any]) -> None:
        if store is not None:
            store.save(run_now[j], rec)

    computed, where = map_tasks(run_mutant, [tasks[k][0] for k in run_now],
                                executor=options.executor, workers=workers,
                                progress=progress, desc="mutants", on_result=arrived) \
        if run_now else ([], {"executor": options.executor, "workers": workers})
    fresh = dict(zip(run_now, computed, strict=True))
    results = [saved[k] if k in saved else fresh[k] if k in fresh else _unrun(task)
               for k, (task, _why) in enumerate(tasks)]
    verdict_of: dict[str, bool] = {}
    broken: set[str] = set()
    for (_task, why), rec in zip(tasks, results, strict=True):
        kept = []
        for nodeid in rec["killed_by_tests"]:
            if "::" in nodeid or nodeid.endswith(".py"):
                if nodeid not in verdict_of:
                    verdict_of[nodeid] = _passes_unmutated(nodeid)
                if not verdict_of[nodeid]:
                    broken.add(nodeid)
                    continue
            kept.append(nodeid)
        rec["killed_by_tests"] = kept
        rec["equivalent"] = why
        records.append(rec)
    doc = document(records)
    doc["run"] = {"quick": options.quick, **where, "seconds": round(time.perf_counter() - start, 1),
                  "tests_failing_unmutated": sorted(broken),
                  "baseline_claims": len(base), "resumed": len(saved),
                  "computed": len(run_now)}
    return doc


def document(records: list[dict[str, Any]]) -> dict[str, Any]:
    """``{"mutants", "score_claims", "score_all", "per_module", "survivors"}`` from the
    mutant records; scores over non-equivalent mutants (None when there are none)."""
    per: dict[str, dict[str, int]] = {}
    survivors = []
    for r in records:
        m = per.setdefault(r["file"], {"mutants": 0, "equivalent": 0, "killed_by_claims": 0,
                                       "killed": 0})
        m["mutants"] += 1
        if r["equivalent"]:
            m["equivalent"] += 1
            continue
        m["killed_by_claims"] += bool(r["killed_by_claims"])
        killed = bool(r["killed_by_claims"] or r["killed_by_tests"])
        m["killed"] += killed
        if not killed:
            survivors.append({k: r[k] for k in ("file", "line", "operator", "original",
                                                "replacement")})

    def score(num: int, den: int) -> float | None:
        return round(num / den, 4) if den else None

    for m in per.values():
        live = m["mutants"] - m["equivalent"]
        m["score_claims"] = score(m["killed_by_claims"], live)
        m["score_all"] = score(m["killed"], live)
    live = sum(m["mutants"] - m["equivalent"] for m in per.values())
    return {"mutants": records,
            "score_claims": score(sum(m["killed_by_claims"] for m in per.values()), live),
            "score_all": score(sum(m["killed"] for m in per.values()), live),
            "per_module": dict(sorted(per.items())), "survivors": survivors}
