"""The full mutation run's test selection: per line of a target, the tests that ran it
(their setup, call and teardown under their node ids), none for a line run only at
import."""

from __future__ import annotations

from pathlib import Path

import pytest

from analysis.mutate import coverage_map
from analysis.mutate.runner import ROOT

TARGET = "proofs/ordering.py"
TESTS = "tests/test_order_counterexamples.py"


def line_of(rel: str, text: str) -> int:
    lines = (ROOT / rel).read_text().splitlines()
    hits = [k + 1 for k, line in enumerate(lines) if text in line]
    assert len(hits) == 1, hits
    return hits[0]


def test_contexts_name_the_tests_by_their_node_ids() -> None:
    node = "tests/test_kernel.py::test_paper_fig4_whole_run_agrees"
    assert coverage_map.test_id(node) == node
    assert coverage_map.test_id("tests/test_kernel.py::TestRing::test_x[3]") == \
        "tests/test_kernel.py::TestRing::test_x[3]"
    assert coverage_map.test_id("") is None
    assert coverage_map.test_id("tests/no_such_file.py::test_x") is None
    assert coverage_map.test_id("numpy/linalg.py::solve") is None


@pytest.mark.slow
def test_a_line_maps_to_the_tests_that_ran_it_and_an_import_time_line_to_none() -> None:
    found = coverage_map.collect([TARGET], [TESTS])[TARGET]
    body = line_of(TARGET, "return kphi * (C - np.eye(n)) + fval * D")
    assert found[body] and all(t.startswith(f"{TESTS}::") for t in found[body])
    # the claim's counterexamples are rebuilt through the gap-flow matrix
    assert f"{TESTS}::test_claim_counterexamples_are_the_resimulated_ones" in found[body]
    assert line_of(TARGET, "def gap_matrix_numeric(") not in found  # run at import only
    assert all(Path(ROOT / t.split("::")[0]).is_file() for ids in found.values() for t in ids)
