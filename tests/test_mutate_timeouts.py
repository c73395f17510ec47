"""A wall-clock timeout is no verdict: a claim or a test run that overruns runs once more
with more time before it decides a mutant (the claim worker and pytest faked here)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from analysis.mutate import runner


class FakeWorker:
    """The claim worker: each claim needs ``need[cid]`` seconds and gives ``verdict``;
    it stops at the first claim that overruns or differs from ``expected``."""

    def __init__(self, need: dict[str, float], verdict: str = "proved") -> None:
        self.need, self.verdict = need, verdict
        self.calls: list[dict[str, float]] = []

    def __call__(self, timeouts: dict[str, float], hard: float, env: dict[str, str],
                 tmp: Path, expected: dict[str, str] | None = None
                 ) -> tuple[dict[str, Any] | None, str]:
        self.calls.append(dict(timeouts))
        out: dict[str, Any] = {}
        for cid, budget in timeouts.items():
            if self.need[cid] > budget:
                out[cid] = {"verdict": "open", "status": "timeout"}
                break
            out[cid] = {"verdict": self.verdict, "status": "ok"}
            if expected is not None and expected[cid] != self.verdict:
                break
        return out, ""


def _decide(monkeypatch: pytest.MonkeyPatch, worker: FakeWorker, ids: list[str],
            groups: dict[str, str | None]) -> dict[str, Any] | None:
    monkeypatch.setattr(runner, "_claims", worker)
    res, _ = runner.decide_claims(ids, dict.fromkeys(ids, 10.0), groups, {}, Path("."),
                                  dict.fromkeys(ids, "proved"))
    return res


def test_a_claim_slow_only_under_load_is_rerun_with_more_time_and_does_not_kill(
        monkeypatch: pytest.MonkeyPatch) -> None:
    worker = FakeWorker({"a": 1.0, "b": 25.0, "c": 1.0})
    res = _decide(monkeypatch, worker, ["a", "b", "c"], {})
    assert res is not None and list(res) == ["a", "b", "c"]
    assert all(row["status"] == "ok" for row in res.values())
    assert res["b"]["retried"] and "retried" not in res["a"]
    # the rerun starts at the late claim, with RETRY_FACTOR times its time only
    assert worker.calls[1] == {"b": 10.0 * runner.RETRY_FACTOR, "c": 10.0}


def test_a_claim_that_hangs_kills_after_one_rerun(monkeypatch: pytest.MonkeyPatch) -> None:
    worker = FakeWorker({"a": 1.0, "b": float("inf"), "c": 1.0})
    res = _decide(monkeypatch, worker, ["a", "b", "c"], {})
    assert res is not None and list(res) == ["a", "b"]
    assert res["b"]["status"] == "timeout" and len(worker.calls) == 2


def test_a_late_claim_of_a_group_reruns_its_whole_group_from_the_first(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # "b" reads the shared run "a" computes; alone it would compute it itself
    worker = FakeWorker({"x": 1.0, "a": 30.0, "b": 11.0, "c": 1.0})
    groups: dict[str, str | None] = {"a": "run", "b": "run"}
    res = _decide(monkeypatch, worker, ["x", "a", "b", "c"], groups)
    assert res is not None and all(row["status"] == "ok" for row in res.values())
    assert worker.calls[1] == {"a": 40.0, "b": 40.0, "c": 10.0}


def test_a_test_run_that_overruns_runs_once_more_with_more_time(
        monkeypatch: pytest.MonkeyPatch) -> None:
    budgets: list[float] = []

    def fake_tests(files: list[str], env: dict[str, str], timeout: float
                   ) -> tuple[list[str], bool]:
        budgets.append(timeout)
        return (["tests/test_x.py::test_y"], False) if timeout > 100 else ([], True)

    monkeypatch.setattr(runner, "_tests", fake_tests)
    site = runner.enumerate_sites((runner.ROOT / "proofs/ordering.py").read_text())[0]
    task = {"file": "proofs/ordering.py", "site": site.as_dict(), "claims": [],
            "tests": ["tests/test_x.py"], "numba": False, "test_timeout": 90.0,
            "baseline": {}}
    rec = runner.run_mutant(task)
    assert budgets == [90.0, 90.0 * runner.RETRY_FACTOR]
    assert rec["killed_by_tests"] == ["tests/test_x.py::test_y"]
    assert rec["tests_retried"] and "tests_timed_out" not in rec
