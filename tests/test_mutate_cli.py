"""``encircle mutate``: bad input is refused in one line per problem; a small run writes
``mutation.json`` in the documented form."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from analysis.cli import main


def test_bad_arguments_are_one_line_each_exit_2_nothing_written(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "m"
    rc = main(["mutate", "--executor", "threads", "--workers", "0", "--per-file", "0",
               "--only", "nowhere/*.py", "--claims", "no-such-claim", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and not out.exists()
    assert len(err) == 5 and all(line.startswith("encircle mutate: error: ") for line in err)
    for word in ("threads", "--workers", "--per-file", "nowhere", "no-such-claim"):
        assert any(word in line for line in err), word
    assert main(["mutate"]) == 2
    assert "--out DIR is required" in capsys.readouterr().err


@pytest.mark.slow
def test_a_small_run_writes_the_documented_file(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["mutate", "--quick", "--only", "proofs/ordering.py", "--per-file", "1",
               "--claims", "order-v2", "order-v1", "--workers", "1", "--out", str(tmp_path)])
    assert rc == 0
    doc = json.loads((tmp_path / "mutation.json").read_text())
    assert {"mutants", "score_claims", "score_all", "per_module", "survivors"} <= set(doc)
    assert len(doc["mutants"]) == 2  # --quick: one more in the derivation modules
    for m in doc["mutants"]:
        assert {"file", "line", "operator", "original", "replacement", "killed_by_claims",
                "killed_by_tests", "equivalent"} <= set(m)
        assert m["file"] == "proofs/ordering.py"
        if m["equivalent"]:  # --quick does not run a recorded equivalent mutant
            assert m["not_run"] and not m["claims_run"] and not m["tests_run"]
            continue
        # cheapest first, ended by the first kill; the tests only when no claim killed
        assert set(m["claims_run"]) <= {"order-v1", "order-v2"}
        assert m["claims_run"] and (m["killed_by_claims"] == m["claims_run"][-1:] or
                                    set(m["claims_run"]) == {"order-v1", "order-v2"})
        assert not (m["killed_by_claims"] and m["tests_run"])
    live = [m for m in doc["mutants"] if not m["equivalent"]]
    killed = [m for m in live if m["killed_by_claims"] or m["killed_by_tests"]]
    assert doc["score_all"] == (round(len(killed) / len(live), 4) if live else None)
    assert len(doc["survivors"]) == len(live) - len(killed)
    assert "proofs/ordering.py" in capsys.readouterr().out


@pytest.mark.slow
def test_the_claim_worker_stops_at_the_first_kill() -> None:
    from analysis.mutate.worker import run_spec

    ids = ["eq2-radius", "prop1"]
    same = run_spec({"claims": ids})
    assert list(same) == ids and all(r["status"] == "ok" for r in same.values())
    expected = {cid: same[cid]["verdict"] for cid in ids}
    assert list(run_spec({"claims": ids, "expected": expected})) == ids
    # the first verdict differing from the expected one decides: prop1 is not run
    wrong = {**expected, "eq2-radius": "refuted"}
    assert list(run_spec({"claims": ids, "expected": wrong})) == ["eq2-radius"]
