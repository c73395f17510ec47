"""The laser-loop benchmark returns well-formed records (no timing asserted), against this
checkout's reference and, with ``--against REV``, against an earlier revision."""

from __future__ import annotations

import math

import pytest

from analysis.bench import available


def test_laser_loop_record_is_well_formed_and_says_how_it_was_scaled():
    module = available()["laser_loop"]
    rec = module.measure(2.0, 1.0, quick=True)
    assert set(rec) == {"name", "value", "unit", "baseline", "ratio", "note"}
    assert rec["name"] == "sim_fig4_laser_700s" and rec["unit"] == "s"
    assert rec["value"] > 0 and rec["baseline"] > 0
    assert math.isclose(rec["ratio"], rec["baseline"] / rec["value"])
    assert "over 2 s scaled to 700 s" in rec["note"] and "over 1 s scaled" in rec["note"]
    assert "quick mode" in rec["note"] and "CPU " in rec["note"]
    # the baseline is this checkout's reference on-board code: the note says what it shares
    assert "sharing the loop" in rec["note"] and "not a figure against earlier code" in \
        rec["note"]


def test_the_backend_is_chosen_by_the_scenario():
    from encircle_core.sim.scenario import load_scenario
    from encircle_core.sim.sensing_config import agent_params

    module = available()["laser_loop"]
    sc = load_scenario("paper-fig4")
    ref = module.with_backend(sc, "reference")
    assert agent_params(ref.localization).backend == "reference"
    assert agent_params(sc.localization).backend == "compiled"
    assert sc.localization is None or sc.localization.filter.backend is None


@pytest.mark.slow
def test_against_a_revision_times_both_trees_and_removes_the_worktree(monkeypatch):
    from analysis.bench import _revision

    monkeypatch.setenv("NUMBA_DISABLE_JIT", "1")  # a 1 s reference run, no compilation
    before = _revision._git("worktree", "list").stdout
    got = _revision.compare("HEAD", "paper-fig3", 1.0, 1)
    assert got["wall"] > 0 and got["old_wall"] > 0 and got["cpu"] > 0 and got["old_cpu"] > 0
    assert got["commit"] == _revision.resolve("HEAD")[:10]
    assert _revision._git("worktree", "list").stdout == before


def test_against_refuses_a_bad_revision_and_other_benchmarks_in_one_line(capsys):
    from analysis.cli import main

    assert main(["bench", "--only", "laser_loop", "--against", "no-such-rev"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "unknown revision 'no-such-rev'" in err
    assert main(["bench", "--only", "cli", "--against", "HEAD"]) == 2
    assert "--only laser_loop" in capsys.readouterr().err
