"""SE(2) on tuples of floats gives the array path's numbers, bit for bit (the batched
agents keep poses as tuples and must reproduce the reference on-board code)."""

from __future__ import annotations

import numpy as np

from encircle_core.localization.se2 import (
    compose,
    compose3,
    inverse,
    inverse3,
    relative_pose,
    relative_pose_rows,
)


def _poses(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    p = rng.normal(scale=3.0, size=(n, 3))
    p[:, 2] = rng.uniform(-4 * np.pi, 4 * np.pi, n)
    p[:8, 2] = [np.pi, -np.pi, 0.0, -0.0, 2 * np.pi, np.pi / 2, -np.pi / 2, 3 * np.pi]
    return p


def test_tuple_compose_and_inverse_equal_the_array_path_bit_for_bit() -> None:
    a, b = _poses(2000, 0), _poses(2000, 1)
    pairs = zip(a.tolist(), b.tolist(), strict=True)
    np.testing.assert_array_equal(np.array([compose3(tuple(x), tuple(y)) for x, y in pairs]),
                                  compose(a, b))
    np.testing.assert_array_equal(np.array([inverse3(tuple(x)) for x in a.tolist()]),
                                  inverse(a))


def test_relative_pose_rows_equals_relative_pose_bit_for_bit() -> None:
    a, b = _poses(500, 2), _poses(500, 3)
    np.testing.assert_array_equal(relative_pose_rows(a, b), relative_pose(a, b))
    assert relative_pose_rows(np.zeros((0, 3)), np.zeros((0, 3))).shape == (0, 3)
    assert not np.array_equal(relative_pose_rows(a, b), relative_pose(b, a))


def test_relative_pose_rows_reads_lists_of_rows_as_it_reads_arrays() -> None:
    a, b = _poses(200, 4), _poses(200, 5)
    np.testing.assert_array_equal(relative_pose_rows(a.tolist(), b.tolist()),
                                  relative_pose(a, b))
    assert relative_pose_rows([], []).shape == (0, 3)
