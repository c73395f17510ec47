"""The report's mutation section: scores per module and survivors from mutation.json, or a
note that the run was not made (never silently absent)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from analysis.mutate.runner import document
from analysis.report import mutation
from analysis.report.base import Context


def _record(file: str, killed: bool) -> dict:
    return {"file": file, "line": 7, "operator": "constant", "original": "2",
            "replacement": "1", "killed_by_claims": ["order-v2"] if killed else [],
            "killed_by_tests": [], "equivalent": None}


def test_section_shows_scores_per_module_and_every_survivor(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    doc = document([_record("proofs/ordering.py", True), _record("proofs/dfl.py", False)])
    doc["run"] = {"quick": True, "executor": "processes", "workers": 1, "seconds": 12.0}
    src = tmp_path / "m" / "mutation.json"
    src.parent.mkdir()
    src.write_text(json.dumps(doc))
    monkeypatch.setenv("ENCIRCLE_MUTATION", str(src))
    root = tmp_path / "report"
    root.mkdir()
    res = mutation.build(Context(root=root, quick=True))
    assert res.markdown.startswith(f"## {mutation.TITLE}")
    assert "| `proofs/ordering.py` | 1 | 0 | 100.0% | 100.0% |" in res.markdown
    assert "| all | 2 | 0 | 50.0% | 50.0% |" in res.markdown
    assert "Survivors (1)" in res.markdown and "`proofs/dfl.py`:7" in res.markdown
    assert json.loads((root / "mutation.json").read_text()) == doc
    assert not res.missing


def test_section_says_when_no_mutation_run_was_made(tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ENCIRCLE_MUTATION", str(tmp_path / "absent" / "mutation.json"))
    res = mutation.build(Context(root=tmp_path, quick=True))
    assert "the mutation run was not made" in res.markdown
    assert res.missing == ["mutation run"]
