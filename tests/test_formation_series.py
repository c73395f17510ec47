"""The Fig. 5 series of a run, all samples at once, against the sample-by-sample
definition: each active robot's distance to its successor in the cyclic phase order."""

from __future__ import annotations

import numpy as np

from encircle_core.control.geometry import TWO_PI
from encircle_core.sim.metrics import formation_series


def gaps_one_sample_at_a_time(pose, active, target):
    gap = np.full(active.shape, np.nan)
    for k in range(len(pose)):
        idx = np.flatnonzero(active[k])
        if len(idx) < 2:
            continue
        rel = pose[k, idx, :2] - target[k]
        order = idx[np.argsort(np.mod(np.arctan2(rel[:, 1], rel[:, 0]), TWO_PI),
                               kind="stable")]
        nxt = np.roll(order, -1)
        gap[k, order] = np.linalg.norm(pose[k, nxt, :2] - pose[k, order, :2], axis=-1)
    return gap


def test_gap_distances_match_the_per_sample_definition(rng):
    T, N = 80, 7
    pose = rng.uniform(-1, 1, (T, N, 3))
    active = rng.random((T, N)) < 0.6
    active[:5] = False  # samples with nobody, then
    active[5:10, 1:] = False  # one robot only: no gaps
    pose[:, 3, :2] = 2 * pose[:, 2, :2]  # robots 2 and 3 on one phase: a tie
    pose[~active] = np.nan
    target = rng.uniform(-0.1, 0.1, (T, 2))
    got = formation_series(np.arange(T) * 0.1, pose, active, target)["gap_dist"]
    want = gaps_one_sample_at_a_time(pose, active, target)
    assert np.array_equal(got, want, equal_nan=True)
    team = active.sum(axis=1) >= 2
    assert team.sum() > 30 and np.isfinite(got[team][active[team]]).all()
    assert np.isnan(got[:10]).all()
