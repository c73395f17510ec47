"""The ring from the radio without the n x n hearing matrix (numpy:
``radio_ideal.radio_neighbours``; numba: ``kernel.ring.radio_ring``) against the hearing-
matrix reference ``heard_neighbours(phases, hearing_matrix(...))``, on random layouts:
clusters, links at exactly the range, equal phases, with and without multihop."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from encircle_core.control.ordering import (
    component_rings,
    heard_neighbours,
    pair_neighbours,
    ring_neighbours,
)
from encircle_core.kernel.ring import radio_ring
from encircle_core.sim.radio_ideal import hearing_matrix, radio_neighbours

TIES = [0.0, 1.0, 2.5, -3.0, 2 * np.pi, 10.0]
phase = st.one_of(st.sampled_from(TIES), st.floats(-20, 20, allow_nan=False))
# integer grid points: many distances equal the range exactly
coord = st.one_of(st.integers(-4, 4).map(float), st.floats(-6, 6, allow_nan=False))


@st.composite
def layouts(draw):
    n = draw(st.integers(1, 70))
    xy = np.array(draw(st.lists(st.tuples(coord, coord), min_size=n, max_size=n)))
    ph = np.array(draw(st.lists(phase, min_size=n, max_size=n)))
    r = draw(st.sampled_from([0.5, 1.0, 2.0, 3.0, 25.0]) | st.floats(0.1, 8.0))
    return xy, ph, r, draw(st.booleans())


def compiled_ring(xy, ph, r, multihop):
    n = len(ph)
    out = [np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n), np.empty(n)]
    radio_ring(xy[:, 0].copy(), xy[:, 1].copy(), ph, r, multihop, *out)
    return out


def distinguishable(ph) -> bool:
    """Whether all distinct wrapped phases are more than 1e-9 apart (else a neighbour's
    index may legitimately differ between two phases the gap's rounding cannot tell
    apart; the gaps still agree)."""
    w = np.unique(np.mod(ph, 2 * np.pi))
    return len(w) < 2 or np.min(np.diff(np.append(w, w[0] + 2 * np.pi))) > 1e-9


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(layouts())
def test_fast_rings_equal_the_hearing_matrix_ring(layout):
    xy, ph, r, multihop = layout
    want = heard_neighbours(ph, hearing_matrix(xy, r, multihop))
    for got in (radio_neighbours(ph, xy, r, multihop), compiled_ring(xy, ph, r, multihop)):
        assert np.array_equal(got[2], want.gap_ahead)
        assert np.array_equal(got[3], want.gap_behind)
        if distinguishable(ph):
            assert np.array_equal(got[0], want.succ) and np.array_equal(got[1], want.pred)


def test_links_at_exactly_the_range_are_heard():
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [3.0, 4.0]])  # 1, 2 and 4 m apart
    ph = np.array([0.0, 1.0, 2.0, 3.0])
    for multihop in (True, False):
        fast = radio_neighbours(ph, xy, 1.0, multihop)
        assert fast.succ[0] == 1 and fast.succ[2] == 2 and fast.succ[3] == 3
        assert np.array_equal(compiled_ring(xy, ph, 1.0, multihop)[0], fast.succ)
    chain = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])  # 0 hears 2 only by relaying
    ph3 = np.array([0.0, 2.0, 1.0])
    assert radio_neighbours(ph3, chain, 1.0, True).succ[0] == 2
    assert radio_neighbours(ph3, chain, 1.0, False).succ[0] == 1


def test_component_rings_and_pair_neighbours_against_the_matrix(rng):
    ph = rng.uniform(-7, 7, 30)
    labels = rng.integers(0, 4, 30)
    hears = labels[:, None] == labels[None, :]
    want = heard_neighbours(ph, hears)
    for got in (component_rings(ph, labels),
                pair_neighbours(ph, *np.nonzero(hears & ~np.eye(30, dtype=bool)))):
        for a, b in zip(got, want, strict=True):
            assert np.array_equal(a, b)
    assert all(np.array_equal(a, b) for a, b in zip(component_rings(ph, np.zeros(30, int)),
                                                    ring_neighbours(ph), strict=True))


@pytest.mark.slow
def test_large_team_numpy_and_compiled_agree(rng):
    xy = rng.uniform(-20, 20, (2000, 2))
    ph = rng.uniform(-np.pi, np.pi, 2000)
    xy[:300] = rng.normal(0.0, 0.3, (300, 2))  # a dense cluster among sparse robots
    for r, multihop in ((0.3, True), (1.0, True), (3.0, True), (1.0, False), (3.0, False),
                        (100.0, False)):
        fast = radio_neighbours(ph, xy, r, multihop)
        comp = compiled_ring(xy, ph, r, multihop)
        for a, b in zip(fast, comp, strict=True):
            assert np.array_equal(a, b)
    want = heard_neighbours(ph, hearing_matrix(xy, 1.0, False))  # the reference, once
    assert np.array_equal(radio_neighbours(ph, xy, 1.0, False).succ, want.succ)
