"""The report's campaigns say where their time goes: each run's seconds, a run that two
campaigns share counted once (the campaign runner faked here)."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import pytest

import analysis.campaign
from analysis.report import campaigns


def _task(seed: int, level: float = 0.1) -> Any:
    return SimpleNamespace(base=BASE, fault="target-speed", level=level, seed=seed,
                           localization="laser", tol=0.1, hold=10.0, sweep_key=None,
                           sweep_value=None)


BASE: dict[str, Any] = {"duration": 200.0}


def test_each_run_is_timed_once_in_the_first_campaign_that_has_it(
        monkeypatch: pytest.MonkeyPatch) -> None:
    ran: list[Any] = []

    def fake(tasks: list[Any], executor: str = "processes") -> tuple[list[dict], dict]:
        ran.extend(tasks)
        return ([{"seed": t.seed, "level": t.level} for t in tasks],
                {"run_seconds": [float(t.seed) + t.level for t in tasks]})

    monkeypatch.setattr(analysis.campaign, "run_campaign", fake)
    campaign = [_task(1), _task(2)]
    curve = [_task(1), _task(2), _task(1, 0.5)]  # the curve repeats the default level
    rows, seconds = campaigns._run_all([campaign, curve], "processes")
    assert len(ran) == 3  # each distinct run once
    assert rows[1] == [{"seed": 1, "level": 0.1}, {"seed": 2, "level": 0.1},
                       {"seed": 1, "level": 0.5}]
    assert seconds == [[1.1, 2.1], [1.5]]
    text = campaigns.cost_table(["target-speed", "curve"], seconds)
    assert "| target-speed | 2 | 1.6 | 3.2 | 68.1% |" in text
    assert "| curve | 1 | 1.5 | 1.5 | 31.9% |" in text
