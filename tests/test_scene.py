"""Scene geometry: markers, walls, posts as segments."""

from __future__ import annotations

import numpy as np
import pytest

from encircle_core.control.geometry import wrap_angle
from encircle_core.errors import ConfigError
from encircle_core.sensing import LaserParams, MarkerParams, box_walls, rectangles, scene_segments
from encircle_core.sensing.scene import ENVIRONMENT, KIND_MARKER, KIND_POST, KIND_WALL


def test_rectangles_are_closed_outlines_of_the_right_size():
    segs = rectangles([[1.0, 2.0], [0.0, 0.0]], [0.5, 0.1], [0.25, 0.2], [0.3, -1.0])
    assert segs.shape == (8, 2, 2)
    for k in range(2):
        box = segs[4 * k:4 * k + 4]
        np.testing.assert_array_equal(box[:, 1], np.roll(box[:, 0], -1, axis=0))
    lengths = np.hypot(*(segs[:4, 1] - segs[:4, 0]).T)
    np.testing.assert_allclose(np.sort(lengths), [0.5, 0.5, 1.0, 1.0])


def test_scene_labels_and_marker_centres(rng):
    poses = np.column_stack([rng.normal(size=(3, 2)), rng.uniform(-3, 3, 3)])
    m = MarkerParams()
    sc = scene_segments(poses, m, walls=box_walls(-3, -3, 3, 3), posts=[[1.0, 1.0]])
    assert sc.segments.shape == (12 + 4 + 4, 2, 2)
    np.testing.assert_array_equal(sc.owner[:12], np.repeat([0, 1, 2], 4))
    assert np.all(sc.owner[12:] == ENVIRONMENT)
    assert np.all(sc.kind[:12] == KIND_MARKER) and np.all(sc.kind[12:16] == KIND_WALL)
    assert np.all(sc.kind[16:] == KIND_POST)
    expected = poses[:, :2] + m.offset * np.column_stack([np.cos(poses[:, 2]),
                                                          np.sin(poses[:, 2])])
    np.testing.assert_allclose(sc.marker_centres, expected)
    # each marker outline is centred on its marker centre
    np.testing.assert_allclose(sc.segments[:12, 0].reshape(3, 4, 2).mean(axis=1), expected)


def test_own_marker_lies_in_own_blind_zone(rng):
    """With the defaults the marker is behind the laser, outside its 240 deg sector."""
    m, laser = MarkerParams(), LaserParams()
    poses = np.column_stack([rng.normal(size=(20, 2)), rng.uniform(-np.pi, np.pi, 20)])
    sc = scene_segments(poses, m)
    corners = sc.segments[:, 0].reshape(20, 4, 2) - poses[:, None, :2]
    bearing = wrap_angle(np.arctan2(corners[..., 1], corners[..., 0]) - poses[:, None, 2])
    assert np.all(np.abs(bearing) > laser.fov / 2)
    assert not laser.perception_set().contains(np.zeros((1, 2)) + [m.offset, 0.0]).any()


@pytest.mark.parametrize("kw", [{"width": 0.0}, {"thickness": -1.0}, {"offset": np.nan}])
def test_bad_marker_raises_config_error(kw):
    with pytest.raises(ConfigError, match=next(iter(kw))):
        MarkerParams(**kw)


def test_bad_arena_raises():
    with pytest.raises(ConfigError, match="arena"):
        box_walls(1, 0, 0, 1)


def test_few_carriers_path_builds_the_same_scene_as_the_array_path():
    """scene_segments takes a scalar path for a few carriers: identical segments, owners,
    kinds and centres (bit for bit) to the array path used for many."""
    from encircle_core.sensing import scene as scene_module

    g = np.random.default_rng(5)
    for n in (1, 3, 5, 16):
        poses = np.column_stack([g.uniform(-3, 3, (n, 2)), g.uniform(-7, 7, n)])
        for marker in (MarkerParams(), MarkerParams(yaw=0.4, offset=0.03, width=0.1)):
            fast = scene_segments(poses, marker, walls=box_walls(-4, -4, 4, 4))
            few = scene_module._FEW
            try:
                scene_module._FEW = 0
                slow = scene_segments(poses, marker, walls=box_walls(-4, -4, 4, 4))
            finally:
                scene_module._FEW = few
            assert np.array_equal(fast.segments, slow.segments)
            assert np.array_equal(fast.marker_centres, slow.marker_centres)
            assert np.array_equal(fast.owner, slow.owner) and np.array_equal(fast.kind, slow.kind)
