"""The fast ray caster against an obviously-correct reference, on random scenes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from encircle_core.sensing import (
    LaserParams,
    MarkerParams,
    box_walls,
    cast_rays,
    cast_rays_bruteforce,
    cast_rays_reference,
    scene_segments,
    true_ranges,
)

TOL = 1e-9
coord = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)


@st.composite
def scenes(draw, max_robots=3, max_segments=8, max_beams=40):
    n_r = draw(st.integers(1, max_robots))
    n_s = draw(st.integers(0, max_segments))
    n_b = draw(st.integers(1, max_beams))
    origins = np.array(draw(st.lists(st.tuples(coord, coord), min_size=n_r, max_size=n_r)))
    headings = np.array(draw(st.lists(st.floats(-4.0, 4.0), min_size=n_r, max_size=n_r)))
    segs = np.array(draw(st.lists(st.tuples(coord, coord, coord, coord), min_size=n_s,
                                  max_size=n_s))).reshape(-1, 2, 2)
    owner = np.array(draw(st.lists(st.integers(-1, n_r - 1), min_size=n_s, max_size=n_s)),
                     dtype=np.int64)
    half = draw(st.floats(0.1, np.pi))
    beams = np.linspace(-half, half, n_b) if n_b > 1 else np.array([0.0])
    max_range = draw(st.floats(0.5, 6.0))
    return origins, headings, beams, segs, owner, max_range


def _agree(fast, strict, lenient):
    """fast within [lenient, strict] up to TOL; equal to the reference when unambiguous."""
    both_inf = np.isinf(fast) & np.isinf(strict)
    lo_ok = np.isinf(lenient) & np.isinf(fast) | (fast >= lenient - TOL)
    hi_ok = both_inf | np.isinf(strict) | (fast <= strict + TOL)
    clear = strict == lenient
    with np.errstate(invalid="ignore"):
        eq = both_inf | (np.abs(np.where(both_inf, 0.0, fast - strict)) <= TOL)
    return bool(np.all(lo_ok & hi_ok) and np.all(eq[clear]))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
@pytest.mark.slow
def test_cast_rays_matches_reference_on_random_scenes(scene):
    o, h, a, s, own, rmax = scene
    exclude = np.arange(o.shape[0])
    fast = cast_rays(o, h, a, s, rmax, owner=own, exclude=exclude)
    strict, lenient = cast_rays_reference(o, h, a, s, rmax, owner=own, exclude=exclude,
                                          tol=1e-9)
    assert fast.shape == (o.shape[0], a.shape[0])
    assert _agree(fast, strict, lenient)


@settings(max_examples=40, deadline=None)
@given(scenes(max_robots=2, max_segments=4, max_beams=12))
def test_cast_rays_matches_exact_rational_reference(scene):
    o, h, a, s, own, rmax = scene
    fast = cast_rays(o, h, a, s, rmax)
    strict, lenient = cast_rays_reference(o, h, a, s, rmax, exact=True, tol=1e-9)
    assert _agree(fast, strict, lenient)


@settings(max_examples=60, deadline=None)
@given(scenes())
def test_bruteforce_matches_fast(scene):
    o, h, a, s, own, rmax = scene
    ex = np.arange(o.shape[0])
    fast = cast_rays(o, h, a, s, rmax, owner=own, exclude=ex)
    brute = cast_rays_bruteforce(o, h, a, s, rmax, owner=own, exclude=ex)
    same_inf = np.isinf(fast) == np.isinf(brute)
    assert np.all(same_inf)
    assert np.allclose(fast[np.isfinite(fast)], brute[np.isfinite(brute)], atol=TOL, rtol=0)


def test_full_laser_scene_matches_reference(rng):
    """683 beams, 5 robots, markers, walls and posts: the real configuration."""
    laser = LaserParams()
    poses = np.column_stack([rng.uniform(-1, 1, (6, 2)), rng.uniform(-np.pi, np.pi, 6)])
    scene = scene_segments(poses, MarkerParams(), walls=box_walls(-1.5, -1.5, 1.5, 1.5),
                           posts=rng.uniform(-1.5, 1.5, (3, 2)))
    fast = true_ranges(poses[:2], scene, laser)
    strict, lenient = cast_rays_reference(poses[:2, :2], poses[:2, 2], laser.beam_angles,
                                          scene.segments, laser.max_range,
                                          owner=scene.owner, exclude=[0, 1], tol=1e-9)
    assert _agree(fast, strict, lenient)
    assert np.isfinite(fast).mean() > 0.3  # the walls are within 2 m of many beams


def test_wall_ahead_gives_d_over_cos():
    d = 1.2
    wall = np.array([[[d, -5.0], [d, 5.0]]])
    a = np.linspace(-1.0, 1.0, 21)
    r = cast_rays(np.zeros((1, 2)), np.zeros(1), a, wall, 10.0)
    np.testing.assert_allclose(r[0], d / np.cos(a), rtol=0, atol=1e-12)


def test_occlusion_and_index():
    near = [[1.0, -0.1], [1.0, 0.1]]
    far = [[2.0, -1.0], [2.0, 1.0]]
    r, idx = cast_rays(np.zeros((1, 2)), np.zeros(1), np.array([0.0, 0.3]),
                       np.array([near, far]), 5.0, return_index=True)
    assert r[0, 0] == 1.0 and idx[0, 0] == 0  # the near segment hides the far one
    assert abs(r[0, 1] - 2.0 / np.cos(0.3)) < 1e-12 and idx[0, 1] == 1


def test_self_exclusion_and_max_range():
    seg = np.array([[[1.0, -1.0], [1.0, 1.0]]])
    own = cast_rays(np.zeros((2, 2)), np.zeros(2), np.zeros(1), seg, 5.0,
                    owner=[0], exclude=[0, 1])
    assert np.isinf(own[0, 0]) and own[1, 0] == 1.0
    assert np.isinf(cast_rays(np.zeros((1, 2)), np.zeros(1), np.zeros(1), seg, 0.99))[0, 0]


def test_behind_and_parallel_beams_miss():
    seg = np.array([[[1.0, 0.0], [2.0, 0.0]]])  # collinear with the beam
    r = cast_rays(np.zeros((1, 2)), np.array([np.pi]), np.zeros(1), seg, 5.0)
    assert np.isinf(r[0, 0])  # behind
    r = cast_rays(np.array([[0.0, 0.0]]), np.zeros(1), np.zeros(1), seg, 5.0)
    assert np.isinf(r[0, 0])  # exactly parallel: zero-thickness segment is not hit
