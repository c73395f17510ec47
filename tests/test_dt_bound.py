"""The sampled-data bound on dt that `encircle simulate` refuses beyond: computed from the
eigenvalues of the Euler-stepped ring and tracker, and checked here against the proofs'
closed forms and their Euler maps."""

import numpy as np
import pytest

import encircle_core as ec
from analysis.dt_bound import (
    block_eigenvalues,
    dt_bound,
    euler_dt_max,
    max_team_size,
    ring_eigenvalues,
    tracker_eigenvalues,
    unstable_dt_message,
)
from analysis.studies.spectra import spectrum_map
from proofs.closed_loop import tracker_matrices
from proofs.lyapunov import ring, sampled


@pytest.mark.parametrize("version", [1, 2, 3])
def test_block_eigenvalues_are_numpys(version):
    blocks = ring.mode_blocks(version, 9, ring.Gains(K_phi=0.3, s=2.0, K_Omega=0.4))
    ours = np.sort_complex(block_eigenvalues(blocks))
    assert np.allclose(ours, np.sort_complex(np.linalg.eigvals(blocks).ravel()))


@pytest.mark.parametrize("n", range(2, 10))
def test_version1_bound_is_the_closed_form_of_the_proofs(n):
    g = ring.Gains(K_phi=0.3)
    h = euler_dt_max(ring_eigenvalues(1, n, g))
    assert h * g.K_phi == pytest.approx(sampled.a_max_closed_form(1, n))


@pytest.mark.parametrize(("version", "n", "gains"), [
    (1, 5, ring.Gains(K_phi=0.4)),
    (2, 6, ring.Gains(K_phi=0.5, s=3.0)),
    (2, 7, ring.Gains(K_phi=0.05, s=0.4)),
    (3, 5, ring.Gains(K_phi=0.6, K_Omega=0.05)),
])
def test_the_sampled_planner_is_stable_just_below_the_bound_and_not_above(version, n, gains):
    h = euler_dt_max(ring_eigenvalues(version, n, gains))
    assert spectrum_map(version, n, gains, h * (1 - 1e-6)).sampled_stable
    assert not spectrum_map(version, n, gains, h * (1 + 1e-6)).sampled_stable


@pytest.mark.parametrize(("Kp", "Kd"), [(1.0, 2.0), (4.0, 1.0), (0.5, 3.0)])
def test_tracker_bound_is_where_the_proofs_euler_map_leaves_the_unit_circle(Kp, Kd):
    h = euler_dt_max(tracker_eigenvalues(Kp, Kd))
    below = np.abs(np.linalg.eigvals(tracker_matrices(Kp, Kd, h * (1 - 1e-6))[1])).max()
    above = np.abs(np.linalg.eigvals(tracker_matrices(Kp, Kd, h * (1 + 1e-6))[1])).max()
    assert below < 1 < above


def test_paper_fig4_is_bounded_by_its_tracker_and_fig3_by_its_ring():
    fig4 = ec.load_scenario("paper-fig4")
    assert max_team_size(fig4) == 4
    b = dt_bound(fig4)
    assert b.dt_max == pytest.approx(2.0) and "DFL tracker" in b.limited_by
    assert unstable_dt_message(fig4) is None
    fig3 = ec.load_scenario("paper-fig3")  # reference_only: no tracker in the loop
    b3 = dt_bound(fig3)
    assert "phase exosystem" in b3.limited_by  # every team size 2..6 the ring can have
    assert b3.dt_max == pytest.approx(min(sampled.a_max_closed_form(1, n) for n in range(2, 7))
                                      / 0.4)


def test_a_dt_beyond_the_bound_gets_one_line_naming_the_map():
    msg = unstable_dt_message(ec.load_scenario("paper-fig4").replace(dt=5.0))
    assert msg is not None and "\n" not in msg
    assert "dt = 5 s" in msg and "dt < 2 s" in msg and "spectral radius 4" in msg


def test_a_robot_with_its_own_faster_phase_gain_lowers_the_bound():
    sc = ec.load_scenario("paper-fig3")
    data = sc.model_dump(mode="json")
    data["robots"][0]["planner"] = {"K_phi": 0.8}
    fast = ec.Scenario.model_validate(data)
    assert dt_bound(fast).dt_max == pytest.approx(dt_bound(sc).dt_max / 2)
    assert "K_phi = 0.8" in dt_bound(fast).limited_by
