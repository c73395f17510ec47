"""``encircle verify``: table width, claims file, exit codes."""

from __future__ import annotations

import json

import pytest

from analysis.cli import main
from proofs import registry
from proofs.registry import Claim, mutant


def test_verify_writes_claims_and_fits_100_columns(tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)  # a short path: the "wrote PATH" line carries it whole
    out = tmp_path / "claims.json"
    rc = main(["verify", "--only", "lemma", "eq2-radius", "order-v2", "--json", "claims.json"])
    assert rc == 0
    text = capsys.readouterr().out
    assert all(len(line) <= 100 for line in text.splitlines())
    assert "order-v2" in text and "conditional" in text
    data = json.loads(out.read_text())
    assert [c["id"] for c in data["claims"]] == ["eq2-radius", "order-v2", "lemma"] or \
        {c["id"] for c in data["claims"]} == {"lemma", "eq2-radius", "order-v2"}


def test_verify_unknown_id_is_a_config_error(tmp_path, capsys) -> None:
    rc = main(["verify", "--only", "no-such-claim", "--json", str(tmp_path / "c.json")])
    assert rc == 2
    assert "no-such-claim" in capsys.readouterr().err


def test_verify_crash_exits_1(tmp_path, monkeypatch, capsys) -> None:
    def boom(asserted) -> registry.Result:
        raise RuntimeError("deliberate")

    fake = [Claim("crashy", "test", "always crashes", boom, {"x": 1}, (mutant("x", x=2),),
                  {"n": "none", "gains": "none"})]
    monkeypatch.setattr(registry, "all_claims", lambda extra=(): fake)
    out = tmp_path / "c.json"
    rc = main(["verify", "--json", str(out)])
    assert rc == 1
    rec = json.loads(out.read_text())["claims"][0]
    assert rec["status"] == "crashed" and "deliberate" in rec["evidence"]["error"]
    assert "CRASHED" in capsys.readouterr().out


@pytest.mark.parametrize("width", [100])
def test_table_clips_long_evidence(width: int) -> None:
    from analysis.commands.verify import format_table

    rec = {"id": "x" * 60, "verdict": "refuted", "methods": ["m" * 40], "status": "ok",
           "evidence": {}, "counterexample": {"k": "v" * 500}}
    assert all(len(line) <= width for line in format_table([rec]).splitlines())
