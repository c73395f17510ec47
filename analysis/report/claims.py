"""Section 1: every claim of the paper, machine-checked (what ``encircle verify`` runs).

Writes ``claims.json`` into the report with :func:`analysis.commands.verify.write_claims`
and tabulates the verdicts; refuted and conditional claims get the paper's statement, the
exact condition and the re-runnable counterexample.
"""

from __future__ import annotations

import json
from typing import Any

from analysis.report.base import Context, SectionResult, cell, code_block, table

TITLE = "1. The paper's claims, machine-checked"
_ORDER = ("refuted", "conditional", "open", "confirmed", "proved")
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


def evidence_line(rec: dict[str, Any], width: int = 140) -> str:
    """One line of evidence: the first scalar entry, else compact JSON, clipped."""
    ev = rec.get("evidence") or {}
    if rec.get("status") == "crashed":
        text = "check crashed: " + str(ev.get("error", ""))
    else:
        scalars = [(k, v) for k, v in ev.items() if isinstance(v, str | int | float)
                   and not isinstance(v, bool)]
        if scalars:
            text = f"{scalars[0][0]}: {scalars[0][1]}"
        else:
            text = json.dumps(ev, separators=(",", ":"), default=str)
    text = " ".join(text.split())
    return text if len(text) <= width else text[: width - 3] + "..."


def paper_vs_ours(rec: dict[str, Any]) -> str:
    """What the claim's evidence says is right instead: a table of the paper's expressions
    beside ours when the evidence holds both (``paper`` and ``derived``), else its
    ``corrected`` entry, else nothing."""
    ev = rec.get("evidence") or {}
    paper, ours = ev.get("paper"), ev.get("derived")
    if isinstance(paper, dict) and isinstance(ours, dict):
        keys = list(dict.fromkeys([*paper, *ours]))
        return table(("quantity", "paper", "ours (derived)"),
                     [(k, f"`{paper.get(k, '-')}`", f"`{ours.get(k, '-')}`") for k in keys])
    for key in ("corrected", "matrix_correct_for_order"):
        if isinstance(ev.get(key), str):
            return f"**Correct ({key.replace('_', ' ')}):** {ev[key]}"
    return ""


def _counts(records: list[dict[str, Any]]) -> dict[str, int]:
    counts: dict[str, int] = {}
    for r in records:
        counts[verdict_of(r)] = counts.get(verdict_of(r), 0) + 1
    return counts


def _detail(rec: dict[str, Any]) -> str:
    parts = [f"### `{rec['id']}` — {verdict_of(rec)}",
             f"**Where in the paper:** {rec['source']}.",
             f"**The paper says:** {rec['statement']}"]
    if rec.get("condition"):
        parts.append(f"**It holds exactly when:** {rec['condition']}")
    if fix := paper_vs_ours(rec):
        parts.append(fix)
    if verdict_of(rec) == "refuted":
        parts.append("**Verdict: the paper is wrong here** — the statement is false as "
                     "printed; the counterexample below re-runs the failure.")
    elif verdict_of(rec) == "conditional":
        parts.append("**Verdict: true only under the condition above** — the paper states "
                     "it without that condition; the counterexample lies outside it.")
    if rec.get("counterexample") is not None:
        parts += ["Counterexample:", code_block(rec["counterexample"])]
    parts += ["Evidence (ours; where it quotes the paper, the paper's expression is shown "
              "beside the derived one):", code_block(rec.get("evidence", {}))]
    return "\n\n".join(parts)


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
    from proofs.registry import mutation_score, run_claims

    # quick mode skips the mutants (they double the cost); the full report runs them
    records = jsonable(run_claims(mutants=not ctx.quick, workers=None, extra=SIM_CLAIMS))
    write_claims(ctx.root / "claims.json", records)
    counts = _counts(records)
    score = mutation_score(records)
    survivors = [f"`{r['id']}`: {m['change']}" for r in records for m in r.get("mutants", [])
                 if not m["killed"]]
    wrong = [r for r in records if verdict_of(r) == "refuted"]
    cond = [r for r in records if verdict_of(r) == "conditional"]
    crashed = [r for r in records if verdict_of(r) == "CRASHED"]
    md = [f"## {TITLE}",
          f"{len(records)} claims checked by `encircle verify` (the same code; its file is "
          f"[claims.json](claims.json)): "
          + ", ".join(f"**{counts[v]} {v}**" for v in (*_ORDER, "CRASHED") if v in counts)
          + ".",
          "\n".join(f"- **{v}**: {m}" for v, m in _MEANING.items()),
          (f"**Mutation score: {score['killed']}/{score['mutants']} mutants killed** "
           f"({score['mutants'] / max(len(records), 1):.1f} per claim): each check was also run "
           "on changed statements (a flipped sign, a wrong factor or rate, a dropped condition, "
           "a wrong n-domain) and had to change its verdict."
           + ("" if not survivors else " Survivors: " + "; ".join(survivors) + ".")
           if score["mutants"] else "Mutants not run in quick mode (`encircle verify "
           "--mutants` runs them).")]
    if crashed:
        md.append(f"> **{len(crashed)} check(s) crashed** and have no verdict: "
                  + ", ".join(f"`{r['id']}`" for r in crashed) + ".")
    md += ["### Where the paper is wrong",
           "The paper is **wrong as printed** in these statements (verdict `refuted`):",
           "\n".join(f"- {_link(r)} ({r['source']}): {cell(r['statement'])}"
                     for r in wrong) or "- none",
           "And these hold **only under a condition the paper does not state** "
           "(verdict `conditional`):",
           "\n".join(f"- {_link(r)} ({r['source']}): holds iff {cell(r['condition'])}"
                     for r in cond) or "- none",
           "### All claims",
           table(("id", "source", "verdict", "scope (n)", "rests on", "mutants killed",
                  "methods", "evidence (one line)", "s"),
                 [(f"`{r['id']}`", r["source"], verdict_of(r), r.get("scope", {}).get("n", "-"),
                   ", ".join(f"`{d}`" for d in r.get("depends_on", [])) or "-",
                   f"{sum(m['killed'] for m in r.get('mutants', []))}/"
                   f"{len(r.get('mutants', []))}",
                   ", ".join(r.get("methods", [])) or "-", evidence_line(r),
                   float(r.get("seconds", 0.0)))
                  for r in sorted(records, key=lambda r: _rank(r))]),
           "### Refuted and conditional claims in detail"]
    md += [_detail(r) for r in wrong + cond + crashed]
    return SectionResult("\n\n".join(md), errors=[f"claim {r['id']} crashed" for r in crashed])


def _link(rec: dict[str, Any]) -> str:
    """A link to the claim's detail below (the heading's anchor, see :mod:`.html`)."""
    from analysis.report.html import anchor

    return f"[{rec['id']}](#{anchor(rec['id'] + ' ' + verdict_of(rec))})"


def _rank(rec: dict[str, Any]) -> int:
    v = verdict_of(rec)
    return -1 if v == "CRASHED" else _ORDER.index(v)
