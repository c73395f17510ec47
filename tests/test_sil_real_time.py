"""``encircle sil --speed X``: the world steps on the wall clock, the robots act on the
newest messages they hold, and paper-fig4's formation still meets its windows."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from sil_support import three_robots

from analysis.sil.supervisor import run_sil

pytestmark = pytest.mark.slow

HERE = Path(__file__).resolve().parent


def test_real_time_paper_fig4_meets_its_windows() -> None:
    run = run_sil(three_robots(90.0), speed=1.0)
    sil = run.metrics["sil"]
    assert sil["speed"] == 1.0 and sil["steps"] == 1801
    assert run.verdict["windows"], run.verdict
    assert run.verdict["pass"], run.verdict


def test_a_robot_behind_the_world_still_localizes_the_target() -> None:
    """Robot 2, starved (0.13 s of sleep per 0.1 s step), is behind all run long; it
    must still register the target from the messages of the steps it processes (with a
    teammate's newest message of a later step it never did)."""

    def launch(cid, scenario_file, port):
        args = ["--scenario", str(scenario_file), "--carrier", str(cid), "--connect", str(port)]
        if cid == 2:
            return [sys.executable, str(HERE / "sil_slow_robot.py"), "0.13", *args]
        return [sys.executable, "-m", "analysis.sil.agent_process", *args]

    run = run_sil(three_robots(20.0), speed=1.0, launch=launch)
    column = run.ids.index(2)
    assert run.metrics["sil"]["late_reports"]["2"] > 150
    assert np.isfinite(run.arrays["est_polar"][:, column, 0]).any(), \
        "robot 2 never had an estimate of the target"
