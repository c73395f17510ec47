"""The laser-loop benchmark returns a well-formed record (no timing asserted)."""

from __future__ import annotations

import math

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
