"""sec3-target-identification on the laser loop: with the target the only silent
robot-like object every robot finds it and the robots' frames agree; a robot that fell
silent in front of robot 1 is taken for the target (the counterexample re-runs)."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.claims_identification import CLAIMS, identification
from proofs.registry import run_claim


@pytest.fixture(scope="module")
def record():
    return run_claim(CLAIMS[0], mutants=True)


def test_verdict_is_confirmed_under_the_papers_single_silent_candidate(record):
    assert record["verdict"] == "confirmed", record["evidence"]
    ev = record["evidence"]["with_1_silent_candidates"]
    assert ev["max_position_error_m"] < 0.03 and ev["max_phase_difference_error_rad"] < 0.05
    assert ev["pairs_without_estimate"] == 0


def test_every_mutant_is_killed(record):
    assert record["mutants"] and all(m["killed"] for m in record["mutants"]), record["mutants"]


def test_second_silent_robot_is_the_stated_limit_and_reruns(record):
    ev = record["evidence"]
    assert "counterexample" not in record and "fail" in ev["limit"]
    limit = ev["with_2_silent_candidates"]
    again = identification(len(limit["candidates"]) - 1, 40.0)
    np.testing.assert_allclose(max(again["position_error_m"]), limit["max_position_error_m"])
    assert max(again["position_error_m"]) > 0.3  # a robot encircles the silent robot


@pytest.mark.slow
def test_verdict_flips_when_the_frame_rotations_are_broken(monkeypatch):
    from encircle_core.sim import strategies

    good = strategies.LaserLocalization.phase_rotations

    def skewed(self, cols):
        rot = good(self, cols)
        return None if rot is None else rot + 0.2

    monkeypatch.setattr(strategies.LaserLocalization, "phase_rotations", skewed)
    identification.cache_clear()
    try:
        assert run_claim(CLAIMS[0])["verdict"] == "refuted"
    finally:
        identification.cache_clear()
