"""Cyclic phase ordering and the neighbour quantities phi_bar_i and Delta_i."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from encircle_core.control.ordering import heard_neighbours, ring_neighbours

phases = st.lists(st.floats(-20, 20, allow_nan=False), min_size=1, max_size=40)


def appendix_errors(phi_sorted):
    """Appendix: e_phi = (C - I) phi + b, Delta = D phi + g, entries that land on one
    column adding up (n = 1, 2)."""
    n = len(phi_sorted)
    C = np.zeros((n, n))
    D = np.zeros((n, n))
    for i in range(n):
        C[i, (i + 1) % n] += 0.5
        C[i, (i - 1) % n] += 0.5
        D[i, (i + 1) % n] += 0.5
        D[i, (i - 1) % n] -= 0.5
    b = np.zeros(n)
    g = np.zeros(n)
    b[0] -= np.pi
    b[-1] += np.pi
    g[0] += np.pi
    g[-1] += np.pi
    return (C - np.eye(n)) @ phi_sorted + b, D @ phi_sorted + g


@given(phases)
def test_gaps_partition_the_circle(ph):
    nb = ring_neighbours(ph)
    n = len(ph)
    assert np.all(nb.gap_ahead > -1e-12)
    assert np.isclose(nb.gap_ahead.sum(), 2 * np.pi)
    assert np.array_equal(nb.pred[nb.succ], np.arange(n))
    assert np.allclose(nb.gap_behind[nb.succ], nb.gap_ahead)


@given(st.lists(st.floats(0, 2 * np.pi, exclude_max=True), min_size=1, max_size=30,
                unique=True))
def test_matches_appendix_matrices(ph):
    phi = np.sort(np.array(ph))
    nb = ring_neighbours(phi)
    e, delta = appendix_errors(phi)
    assert np.allclose(nb.phase_error, e, atol=1e-9)
    assert np.allclose(nb.delta, delta, atol=1e-9)


def test_small_teams():
    one = ring_neighbours([0.3])
    assert one.phase_error[0] == 0.0 and one.delta[0] == pytest.approx(2 * np.pi)
    two = ring_neighbours([0.0, 1.0])
    assert np.allclose(two.phase_error, [1.0 - np.pi, np.pi - 1.0])
    assert np.allclose(two.delta, [np.pi, np.pi])
    assert list(two.succ) == [1, 0] and list(two.pred) == [1, 0]


@given(phases)
def test_heard_equals_ring_when_everyone_hears(ph):
    n = len(ph)
    a = ring_neighbours(ph)
    b = heard_neighbours(ph, np.ones((n, n), bool))
    assert np.allclose(a.phase_error, b.phase_error, atol=1e-9)
    assert np.allclose(a.delta, b.delta, atol=1e-9)
    w = np.sort(np.mod(ph, 2 * np.pi))
    if n == 1 or np.min(np.diff(np.append(w, w[0] + 2 * np.pi))) > 1e-9:
        # indices are only meaningful where the phases are told apart
        assert np.array_equal(a.succ, b.succ) and np.array_equal(a.pred, b.pred)


def test_equal_phases_ordered_by_index():
    nb = ring_neighbours([1.0, 1.0, 3.0])
    assert list(nb.succ) == [1, 2, 0]
    assert nb.gap_ahead[0] == 0.0


def test_hearing_rewires_the_ring():
    ph = np.array([0.0, 1.0, 2.0, 3.0])
    hears = np.ones((4, 4), bool)
    hears[0, 1] = False  # robot 0 does not hear robot 1: its successor becomes 2
    nb = heard_neighbours(ph, hears)
    assert nb.succ[0] == 2 and nb.gap_ahead[0] == pytest.approx(2.0)
    alone = heard_neighbours(ph, np.zeros((4, 4), bool))
    assert np.all(alone.phase_error == 0) and np.allclose(alone.delta, 2 * np.pi)


@given(st.integers(1, 9), st.integers(0, 2**32 - 1))
def test_heard_neighbours_of_per_robot_views_equals_one_call_per_robot(n, seed):
    """Phases as each robot holds them (rows, e.g. rotated into its frame; ties and zeros
    included), in one call, against one call per robot keeping that robot's neighbours."""
    rng = np.random.default_rng(seed)
    P = rng.choice([0.0, 1.0, 2.5, -3.0, 7.0], size=(n, n)) + \
        rng.integers(0, 2, (n, n)) * rng.normal(0, 3, (n, n))
    hears = rng.random((n, n)) < 0.7
    got = heard_neighbours(P, hears)
    for a in range(n):
        one = heard_neighbours(P[a], hears[a][None, :].repeat(n, 0))
        assert got.succ[a] == one.succ[a] and got.pred[a] == one.pred[a]
        assert got.gap_ahead[a] == one.gap_ahead[a]
        assert got.gap_behind[a] == one.gap_behind[a]
