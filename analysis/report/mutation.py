"""The report's section on mutation testing of the code (``encircle mutate``).

The run takes long (docs/architecture.md, "Mutation testing of the code"), so the report
does not make it: it shows the ``mutation.json`` that ``encircle mutate --out mutation``
wrote (``$ENCIRCLE_MUTATION`` names another file), copied into the report, with the scores
per module and every survivor; without the file it says the run was not made.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

from analysis.report.base import Context, SectionResult, code_span, fmt, missing_note, table

TITLE = "Mutation testing of the code"
DEFAULT = Path("mutation") / "mutation.json"


def source() -> Path:
    """Where the section reads the mutation run: ``$ENCIRCLE_MUTATION`` or
    ``mutation/mutation.json`` in the working folder."""
    return Path(os.environ.get("ENCIRCLE_MUTATION") or DEFAULT)


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def build(ctx: Context) -> SectionResult:
    """Scores per module and the survivors of the last mutation run, or a note that no
    run was made (or that its file is unreadable)."""
    head = f"## {TITLE}\n\n"
    path = source()
    try:
        doc = json.loads(path.read_text())
        per, survivors = doc["per_module"], doc["survivors"]
    except FileNotFoundError:
        return SectionResult(head + missing_note(
            "the mutation run was not made",
            f"`encircle mutate --out {path.parent}` writes {code_span(path)}; the report "
            "shows it when it is there.") + "\n", missing=["mutation run"])
    except (OSError, ValueError, KeyError) as exc:
        return SectionResult(head + missing_note(
            f"the mutation file {path} is unreadable", f"{type(exc).__name__}: {exc}") + "\n",
            missing=["mutation run"])
    shutil.copy(path, ctx.root / "mutation.json")
    run = doc.get("run", {})
    rows = [(code_span(rel), m["mutants"], m["equivalent"], _pct(m["score_claims"]),
             _pct(m["score_all"])) for rel, m in per.items()]
    rows.append(("all", len(doc["mutants"]), sum(m["equivalent"] for m in per.values()),
                 _pct(doc["score_claims"]), _pct(doc["score_all"])))
    text = [head,
            f"{len(doc['mutants'])} code mutants ({'quick' if run.get('quick') else 'full'} "
            f"run, {run.get('executor', '?')} x {run.get('workers', '?')}, "
            f"{fmt(run.get('seconds', float('nan')), 3)} s): each faces the claims that can "
            "reach its module (*verify*) and, with them, the tests that "
            "import it (*all*); scores over non-equivalent mutants. The file: "
            "[mutation.json](mutation.json).\n",
            table(("module", "mutants", "equivalent", "verify", "all"), rows), "\n"]
    if survivors:
        text.append(f"\n**Survivors ({len(survivors)})**, killed by no claim and no test:\n")
        text.extend(f"- {code_span(s['file'])}:{s['line']} {s['operator']}: "
                    f"{code_span(s['original'])} -> {code_span(s['replacement'])}"
                    for s in survivors)
        text.append("")
    else:
        text.append("\nNo survivor.\n")
    return SectionResult("\n".join(text) + "\n")
