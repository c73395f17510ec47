"""``encircle sil --speed X``: the world steps on the wall clock, the robots act on the
newest messages they hold, and paper-fig4's formation still meets its windows."""

from __future__ import annotations

import pytest
from sil_support import three_robots

from analysis.sil.supervisor import run_sil

pytestmark = pytest.mark.slow


def test_real_time_paper_fig4_meets_its_windows() -> None:
    run = run_sil(three_robots(90.0), speed=1.0)
    sil = run.metrics["sil"]
    assert sil["speed"] == 1.0 and sil["steps"] == 1801
    assert run.verdict["windows"], run.verdict
    assert run.verdict["pass"], run.verdict
