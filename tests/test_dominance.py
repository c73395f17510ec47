"""The true-hypothesis fraction: dominance test, counting after the first fix, the log."""

from __future__ import annotations

import numpy as np

from encircle_core.localization import (
    DominanceLog,
    relative_pose,
    true_dominates,
    true_hypothesis_fraction,
)


def test_true_dominates_uses_both_tolerances_and_rejects_nan():
    truth = np.array([1.0, 0.0, np.pi - 0.01])
    est = np.array([[1.03, 0.0, np.pi - 0.01],  # 3 cm off: true
                    [1.06, 0.0, np.pi - 0.01],  # 6 cm: not
                    [1.0, 0.0, -np.pi + 0.05],  # 0.06 rad across the wrap: true
                    [1.0, 0.0, np.pi - 0.2],  # 0.19 rad: not
                    [np.nan, 0.0, 0.0]])
    assert true_dominates(est, truth).tolist() == [True, False, True, False, False]


def test_fraction_counts_the_steps_with_a_filter_after_the_first_fix():
    truth = np.zeros((6, 3, 3))
    est = np.full((6, 3, 3), np.nan)
    est[2:, 0] = 0.0  # pair 0: fixed at step 2, always true
    est[1:, 1] = 0.0
    est[3, 1] = [0.5, 0.0, 0.0]  # pair 1: one wrong step of five
    est[4, 1] = np.nan  # and one step without a filter (not counted)
    out = true_hypothesis_fraction(est, truth, [(1, -1), (2, -1), (3, -1)])
    rows = out["pairs"]
    assert [r["steps"] for r in rows] == [4, 4, 0]
    assert rows[0]["fraction"] == 1.0 and rows[1]["fraction"] == 0.75
    assert rows[2]["fraction"] is None and rows[2]["first_fix_step"] is None
    assert rows[0]["first_fix_step"] == 2 and rows[1]["first_fix_step"] == 1
    assert out["overall"] == 7 / 8 and out["steps"] == 8


def test_log_takes_the_truth_from_the_world_poses():
    world = np.array([[0.0, 0.0, 0.3], [1.0, 0.5, -2.0], [0.2, -0.4, 1.0]])
    carriers = [1, 2, -1]
    log = DominanceLog()
    good = relative_pose(world[0], world[2])
    log.record({(1, -1): good, (1, 2): relative_pose(world[0], world[2])}, carriers, world)
    log.record({(1, -1): good}, carriers, world)
    out = log.summary()
    assert [(r["observer"], r["carrier"]) for r in out["pairs"]] == [(1, -1), (1, 2)]
    assert [r["steps"] for r in out["pairs"]] == [2, 1] and log.steps == 2
    by = {(r["observer"], r["carrier"]): r for r in out["pairs"]}
    assert by[(1, -1)]["fraction"] == 1.0 and by[(1, 2)]["fraction"] == 0.0
    assert out["overall"] == 2 / 3
    only = log.summary(carrier=-1)
    assert [(r["observer"], r["carrier"]) for r in only["pairs"]] == [(1, -1)]
    assert only["overall"] == 1.0


def test_log_counts_match_the_fraction_of_the_whole_record():
    rng = np.random.default_rng(4)
    steps, carriers = 40, [1, 2, 3, -1]
    pairs = [(1, 2), (1, -1), (2, 3), (3, -1)]
    log = DominanceLog()
    est = np.full((steps, len(pairs), 3), np.nan)
    truth = np.full_like(est, np.nan)
    for n in range(steps):
        world = rng.normal(size=(len(carriers), 3))
        row = {c: k for k, c in enumerate(carriers)}
        dominants = {}
        for p, (i, j) in enumerate(pairs):
            if rng.random() < 0.2 or n < 3 * p:  # no filter yet, or none at this scan
                continue
            t = relative_pose(world[row[i]], world[row[j]])
            q = t + (rng.normal(scale=0.1, size=3) if rng.random() < 0.3 else 0.0)
            dominants[(i, j)] = q
            est[n, p], truth[n, p] = q, t
        log.record(dominants, carriers, world)
    expected = true_hypothesis_fraction(est, truth, pairs)
    got = log.summary()
    by = {(r["observer"], r["carrier"]): r for r in got["pairs"]}
    for row in expected["pairs"]:
        assert by[(row["observer"], row["carrier"])] == row
    assert got["overall"] == expected["overall"] and got["steps"] == expected["steps"]
