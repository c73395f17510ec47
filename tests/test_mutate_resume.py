"""An interrupted mutation run resumes: ``encircle mutate`` killed with SIGKILL mid-run
leaves each finished mutant's record on disk, ``--resume`` runs only the others and
writes the same ``mutation.json`` as an whole_run run (timings aside); a fresh start
into a run's folder, or a resume with other options, is refused in one line."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from kill_support import sigkill_after

from analysis.cli import main

ARGS = ["mutate", "--quick", "--only", "proofs/ordering.py", "--per-file", "3",
        "--claims", "order-v1", "order-v2", "--workers", "1"]
TIMINGS = ("seconds", "claims_seconds", "tests_seconds")


def records(out: Path) -> dict[str, tuple[int, bytes]]:
    return {p.name: (p.stat().st_mtime_ns, p.read_bytes())
            for p in sorted((out / "mutants").glob("*.json"))}


def without_timings(doc: dict[str, Any]) -> dict[str, Any]:
    mutants = [{k: v for k, v in m.items() if k not in TIMINGS} for m in doc["mutants"]]
    return {**{k: v for k, v in doc.items() if k != "run"}, "mutants": mutants}


@pytest.fixture(scope="module")
def whole_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("whole") / "mut"
    assert main([*ARGS, "--out", str(out)]) == 0
    return out


def kill_after_first_record(out: Path) -> dict[str, tuple[int, bytes]]:
    """Start the run in its own process group and SIGKILL the group once a mutant's
    record is on disk; returns the records the kill left."""
    sigkill_after([*ARGS, "--out", str(out)], out / "mutants", 1, timeout=600.0)
    return records(out)


@pytest.mark.slow
def test_sigkilled_run_resumes_without_rerunning_a_finished_mutant(
        whole_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    whole = json.loads((whole_run / "mutation.json").read_text())
    ran = whole["run"]["computed"]
    assert ran >= 2 and whole["run"]["resumed"] == 0
    assert len(records(whole_run)) == ran
    out = tmp_path / "mut"
    left = kill_after_first_record(out)
    assert not (out / "mutation.json").exists()
    assert 1 <= len(left) < ran, left.keys()
    assert not list((out / "mutants").glob(".*"))  # no half-written file left as a record
    assert main([*ARGS, "--resume", "--out", str(out)]) == 0
    assert f"{len(left)} taken from" in capsys.readouterr().out
    doc = json.loads((out / "mutation.json").read_text())
    assert doc["run"]["resumed"] == len(left) and doc["run"]["computed"] == ran - len(left)
    now = records(out)
    for name, before in left.items():  # the finished mutants were not run, nor rewritten
        assert now[name] == before, name
    assert without_timings(doc) == without_timings(whole)


def test_a_fresh_start_into_a_runs_folder_is_refused(
        whole_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = records(whole_run)
    assert main([*ARGS, "--out", str(whole_run)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert f"already holds a mutation run ({len(before)} of its mutants done)" in err
    assert "--resume continues it" in err
    assert records(whole_run) == before


def test_resume_with_other_options_is_refused(
        whole_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = records(whole_run)
    args = list(ARGS)
    args[args.index("--per-file") + 1] = "2"
    assert main([*args, "--resume", "--out", str(whole_run)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "was made by a different mutation run" in err and "per_file 3 there, 2 here" in err
    assert records(whole_run) == before
