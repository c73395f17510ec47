"""The claim-record cache reuses a record only for the very same code and libraries."""

from __future__ import annotations

import pytest

from proofs.record_cache import RecordCache, code_digest, jsonable
from proofs.registry import run_claims


@pytest.mark.slow
def test_second_run_reuses_identical_records(tmp_path):
    cache = RecordCache(tmp_path)
    ids = ["prop1", "eq2-radius", "order-v3"]
    first = run_claims(ids, mutants=True, cache=cache)
    assert cache.hits == 0 and len(list((tmp_path / "claims").glob("*.json"))) == 3
    again = RecordCache(tmp_path)
    second = run_claims(ids, mutants=True, cache=again)
    assert again.hits == 3 and all(r["cached"] for r in second)
    strip = [{k: v for k, v in r.items() if k != "cached"} for r in second]
    assert strip == jsonable(first)  # the same records, as the claims file has them
    # records without mutants are other keys
    plain = RecordCache(tmp_path)
    run_claims(ids, cache=plain)
    assert plain.hits == 0


def test_key_changes_with_any_file_of_the_packages(tmp_path, monkeypatch):
    import importlib
    import sys
    import types

    pkg = tmp_path / "fakepkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("X = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    sys.modules.pop("fakepkg", None)
    importlib.invalidate_caches()
    assert isinstance(importlib.import_module("fakepkg"), types.ModuleType)
    before = code_digest(("fakepkg",))
    (pkg / "data.yaml").write_text("a: 1\n")
    after = code_digest(("fakepkg",))
    (pkg / "data.yaml").write_text("a: 2\n")
    assert len({before, after, code_digest(("fakepkg",))}) == 3
    a = RecordCache(tmp_path / "c", packages=("fakepkg",))
    (pkg / "__init__.py").write_text("X = 2\n")
    b = RecordCache(tmp_path / "c", packages=("fakepkg",))
    assert a.key("prop1", False) != b.key("prop1", False)


@pytest.mark.slow
def test_a_stale_or_corrupt_entry_is_recomputed(tmp_path):
    cache = RecordCache(tmp_path)
    cache.dir.mkdir(parents=True)
    (cache.dir / f"{cache.key('prop1', False)}.json").write_text("{not json")
    rec = run_claims(["prop1"], cache=cache)[0]
    assert cache.hits == 0 and "cached" not in rec and rec["verdict"] == "proved"
