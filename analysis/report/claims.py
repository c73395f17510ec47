"""Section 1: every claim of the paper, machine-checked (what ``encircle verify`` runs).

Writes ``claims.json`` into the report with :func:`analysis.commands.verify.write_claims`
and tabulates the verdicts; refuted and conditional claims get the paper's statement, the
exact condition and the re-runnable counterexample.
"""

from __future__ import annotations

import json
import re
from typing import Any

from analysis.report.base import (
    Context,
    SectionResult,
    code_block,
    code_span,
    details,
    escape_md,
    fmt,
    image,
    table,
)
from analysis.report.mathml import MathSet

TITLE = "1. The paper's claims, machine-checked"
_ORDER = ("refuted", "conditional", "open", "confirmed", "proved")
_MATHLIKE = re.compile(r"[*^_=()/<>`$\\]")
_MEANING = {
    "proved": "for every n, by a machine-checked general argument",
    "confirmed": "held in every case tried, no general proof",
    "conditional": "holds exactly under the stated condition, false outside it",
    "refuted": "false as stated",
    "open": "not settled",
}


def verdict_of(rec: dict[str, Any]) -> str:
    """The verdict shown: ``CRASHED`` for a check that raised."""
    return "CRASHED" if rec.get("status") == "crashed" else str(rec["verdict"])


def value_md(value: Any, math: MathSet) -> str:
    """One evidence value as Markdown: a sympy string as math, a number formatted, a
    math-like string or a structure as a code span (never raw text that Markdown could
    turn into markup), plain prose escaped."""
    if isinstance(value, bool) or value is None or isinstance(value, int | float):
        return fmt(value, 6)
    if isinstance(value, str):
        if (md := math.value(value)) is not None:
            return md
        return code_span(value) if _MATHLIKE.search(value) else escape_md(value)
    return code_span(json.dumps(value, separators=(", ", ": "), default=str))


def evidence_rows(ev: Any, prefix: str = "", depth: int = 0) -> list[tuple[str, Any]]:
    """``(key path, value)`` pairs of the evidence, nested dictionaries flattened two levels
    deep (``a / b``)."""
    if not isinstance(ev, dict):
        return [(prefix or "value", ev)]
    rows: list[tuple[str, Any]] = []
    for key, val in ev.items():
        path = f"{prefix} / {key}" if prefix else str(key)
        if isinstance(val, dict) and val and depth < 2:
            rows += evidence_rows(val, path, depth + 1)
        else:
            rows.append((path, val))
    return rows


def evidence_table(ev: Any, math: MathSet) -> str:
    """The evidence as a two-column table, expressions rendered as math."""
    rows = evidence_rows(ev)
    if not rows:
        return "(no evidence recorded)"
    return table(("entry", "value"), [(code_span(k), value_md(v, math)) for k, v in rows])


def paper_vs_ours(rec: dict[str, Any], math: MathSet | None = None) -> str:
    """What the claim's evidence says is right instead: a table of the paper's expressions
    beside ours when the evidence holds both (``paper`` and ``derived``), else its
    ``corrected`` entry, else nothing. Expressions are math where they parse."""
    math = MathSet() if math is None else math
    ev = rec.get("evidence") or {}
    paper, ours = ev.get("paper"), ev.get("derived")
    if isinstance(paper, dict) and isinstance(ours, dict):
        keys = list(dict.fromkeys([*paper, *ours]))
        return table(("quantity", "paper", "ours (derived)"),
                     [(code_span(k), value_md(paper.get(k, "-"), math),
                       value_md(ours.get(k, "-"), math)) for k in keys])
    for key in ("corrected", "matrix_correct_for_order"):
        if isinstance(ev.get(key), str):
            return f"**Correct ({key.replace('_', ' ')}):** {value_md(ev[key], math)}"
    return ""


def _counts(records: list[dict[str, Any]]) -> dict[str, int]:
    counts: dict[str, int] = {}
    for r in records:
        counts[verdict_of(r)] = counts.get(verdict_of(r), 0) + 1
    return counts


def _detail(rec: dict[str, Any], math: MathSet, figure: str | None) -> str:
    parts = [f"### {code_span(rec['id'])} — {verdict_of(rec)}",
             f"**Where in the paper:** {escape_md(rec['source'])}.",
             f"**The paper says:** {escape_md(rec['statement'])}"]
    if rec.get("condition"):
        parts.append(f"**It holds exactly when:** {escape_md(rec['condition'])}")
    if fix := paper_vs_ours(rec, math):
        parts.append(fix)
    if verdict_of(rec) == "refuted":
        parts.append("**Verdict: the paper is wrong here** — the statement is false as "
                     "printed; the counterexample below re-runs the failure.")
    elif verdict_of(rec) == "conditional":
        parts.append("**Verdict: true only under the condition above** — the paper states "
                     "it without that condition; the counterexample lies outside it.")
    if figure:
        parts.append(figure)
    if rec.get("counterexample") is not None:
        parts.append(details(f"Counterexample of {rec['id']} (JSON, re-runnable)",
                             code_block(rec["counterexample"])))
    parts.append(_evidence_details(rec, math))
    return "\n\n".join(parts)


def _evidence_details(rec: dict[str, Any], math: MathSet) -> str:
    entries = len(evidence_rows(rec.get("evidence", {})))
    return details(f"Evidence of {rec['id']} ({verdict_of(rec)}, {entries} entries)",
                   "Ours; where it quotes the paper, the paper's expression is shown beside "
                   "the derived one.\n\n" + evidence_table(rec.get("evidence", {}), math),
                   anchor_id=_evidence_id(rec))


def _evidence_id(rec: dict[str, Any]) -> str:
    from analysis.report.html import anchor

    return "evidence-" + anchor(rec["id"])


def _graph(ctx: Context, records: list[dict[str, Any]], files: list[str]) -> list[str]:
    """The dependency graph's heading, figure and caption (its file joins ``files``)."""
    from analysis.report.claim_graph import plot_dependencies

    path, alone = plot_dependencies(records, ctx.figure("claims-dependencies.png"))
    files.append(ctx.rel(path))
    return ["### What each verdict rests on",
            image(ctx, path, "dependency graph of the claims, coloured by verdict"),
            f"Each claim is at most as strong as the claims it rests on; {alone} claims "
            "neither rest on another nor support one and are not drawn."]


def build(ctx: Context) -> SectionResult:
    """Run every claim check, write ``claims.json``, and tabulate the verdicts.

    Parameters
    ----------
    ctx
        The report being built (quick mode runs every claim too: they are the report's
        core and take well under a minute).

    Returns
    -------
    The section's Markdown; ``claims.json`` is written next to ``index.md``.
    """
    from analysis.commands.verify import SIM_CLAIMS, jsonable, write_claims
    from proofs.record_cache import RecordCache
    from proofs.registry import mutation_score, run_claims

    # quick mode skips the mutants (they double the cost); the full report runs them.
    # Records of the very same code and libraries come from the cache (as in verify).
    cache = RecordCache()
    records = jsonable(run_claims(mutants=not ctx.quick, workers=None, extra=SIM_CLAIMS,
                                  cache=cache))
    write_claims(ctx.root / "claims.json", records)
    math = MathSet()
    counts = _counts(records)
    score = mutation_score(records)
    survivors = [f"{code_span(r['id'])}: {escape_md(m['change'])}" for r in records
                 for m in r.get("mutants", []) if not m["killed"]]
    wrong = [r for r in records if verdict_of(r) == "refuted"]
    cond = [r for r in records if verdict_of(r) == "conditional"]
    crashed = [r for r in records if verdict_of(r) == "CRASHED"]
    detailed = wrong + cond + crashed
    figures, files, errors = _ordering_figures(ctx, records)
    md = [f"## {TITLE}",
          f"{len(records)} claims checked by `encircle verify` (the same code; its file is "
          f"[claims.json](claims.json)): "
          + ", ".join(f"**{counts[v]} {v}**" for v in (*_ORDER, "CRASHED") if v in counts)
          + "." + (f" {cache.hits} of the records were computed earlier by the very same "
                   "code and library versions and reused (`proofs/record_cache.py`)."
                   if cache.hits else ""),
          "\n".join(f"- **{v}**: {m}" for v, m in _MEANING.items()),
          (f"**Mutation score: {score['killed']}/{score['mutants']} mutants killed** "
           f"({score['mutants'] / max(len(records), 1):.1f} per claim): each check was also run "
           "on changed statements (a flipped sign, a wrong factor or rate, a dropped condition, "
           "a wrong n-domain) and had to change its verdict."
           + ("" if not survivors else " Survivors: " + "; ".join(survivors) + ".")
           if score["mutants"] else "Mutants not run in quick mode (`encircle verify "
           "--mutants` runs them).")]
    proved = [r for r in records if verdict_of(r) == "proved"]
    enumerated = [r for r in records if r.get("enumerated_n")]

    def held(r: dict[str, Any]) -> list[int]:
        return sorted({k for v in r["enumerated_n"].values() for k in v})

    md.append(f"**No proof by samples:** every check that concluded `proved` ran again, "
              f"from cleared caches, under an audit that records any concrete team size n "
              f"its code held (`proofs/enumeration.py`); a `proved` verdict whose check held "
              f"one is lowered to `confirmed`. {len(proved)} claims "
              "are proved with no concrete n; "
              + ("lowered: " + ", ".join(f"{code_span(r['id'])} (held n = {held(r)})"
                                         for r in enumerated)
                 if enumerated else "none was lowered") + ".")
    if crashed:
        md.append(f"> **{len(crashed)} check(s) crashed** and have no verdict: "
                  + ", ".join(code_span(r["id"]) for r in crashed) + ".")
    md += ["### Where the paper is wrong",
           "The paper is **wrong as printed** in these statements (verdict `refuted`):",
           "\n".join(f"- {_link(r)} ({escape_md(r['source'])}): {escape_md(r['statement'])}"
                     for r in wrong) or "- none",
           "And these hold **only under a condition the paper does not state** "
           "(verdict `conditional`):",
           "\n".join(f"- {_link(r)} ({escape_md(r['source'])}): holds iff "
                     f"{escape_md(r['condition'])}" for r in cond) or "- none",
           "### All claims",
           "Each id links to the claim's detail (refuted and conditional claims) or to its "
           "folded evidence; the evidence of every claim is in [claims.json](claims.json). "
           "Scope: the team sizes n the verdict covers; rests on: the claims it depends on "
           "(a claim is at most as strong as those).",
           table(("id", "verdict", "statement", "condition", "scope (n)", "rests on",
                  "mutants killed", "source", "methods", "s"),
                 [(_link(r, code=True), verdict_of(r), escape_md(r["statement"]),
                   escape_md(r.get("condition") or "-"),
                   escape_md(r.get("scope", {}).get("n", "-")),
                   ", ".join(code_span(d) for d in r.get("depends_on", [])) or "-",
                   f"{sum(m['killed'] for m in r.get('mutants', []))}/"
                   f"{len(r.get('mutants', []))}",
                   escape_md(r["source"]),
                   escape_md(", ".join(r.get("methods", [])) or "-"),
                   float(r.get("seconds", 0.0)))
                  for r in sorted(records, key=lambda r: _rank(r))]),
           *_graph(ctx, records, files),
           "### Refuted and conditional claims in detail"]
    md += [_detail(r, math, "\n\n".join(figures.get(r["id"], [])) or None) for r in detailed]
    md += ["### Evidence of the proved and confirmed claims",
           "\n\n".join(_evidence_details(r, math) for r in records if r not in detailed)
           or "(none)"]
    return SectionResult("\n\n".join(md), figures=files,
                         errors=[f"claim {r['id']} crashed" for r in crashed] + errors,
                         math=math.spans)


def _ordering_figures(ctx: Context, records: list[dict[str, Any]]
                      ) -> tuple[dict[str, list[str]], list[str], list[str]]:
    """Phase-trajectory figures of every phase-ordering counterexample: their Markdown
    images by claim id, their files, and the crossings that the re-simulation does not
    reproduce."""
    from analysis.report.ordering_figures import (
        crossing_agrees,
        ordering_cases,
        plot_ordering_case,
    )

    out: dict[str, list[str]] = {}
    files: list[str] = []
    errors: list[str] = []
    for rec in records:
        for where, case in ordering_cases(rec):
            name = f"ordering-{rec['id']}" + ("" if where == "counterexample" else f"-{where}")
            label = f"{rec['id']} ({where.replace('_', ' ')})"
            path, t_new = plot_ordering_case(case, label, ctx.figure(_safe(name) + ".png"))
            t_rec = case.get("t_cross")
            agree = crossing_agrees(t_rec, t_new)
            if not agree:
                errors.append(f"claim {rec['id']}: {where} crossing not reproduced "
                              f"(recorded {t_rec}, re-simulated {t_new})")
            caption = (f"{label}: phases and gaps of the Appendix reference dynamics with "
                       f"fixed indexing, re-simulated exactly (matrix exponential) from the "
                       f"counterexample; a gap reaching 0 is two reference phases meeting. "
                       f"Recorded crossing t = {fmt(t_rec, 6)} s, re-simulated "
                       f"{fmt(t_new, 6)} s" + ("" if agree else " (**disagree**)"))
            out.setdefault(rec["id"], []).append(image(ctx, path, caption))
            files.append(ctx.rel(path))
    return out, files, errors


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", name)


def _link(rec: dict[str, Any], code: bool = False) -> str:
    """A link to the claim's detail below (the heading's anchor, see :mod:`.html`) for a
    refuted, conditional or crashed claim, else to its folded evidence."""
    from analysis.report.html import anchor

    target = (anchor(rec["id"] + " " + verdict_of(rec))
              if verdict_of(rec) in ("refuted", "conditional", "CRASHED") else _evidence_id(rec))
    return f"[{code_span(rec['id']) if code else escape_md(rec['id'])}](#{target})"


def _rank(rec: dict[str, Any]) -> int:
    v = verdict_of(rec)
    return -1 if v == "CRASHED" else _ORDER.index(v)
