"""``encircle sil --lockstep``: the robots' software in OS processes over Zenoh gives the
numbers of the same loop in one process exactly, and that loop differs from
``ec.simulate`` only by what the wire rounds (float32 scan ranges, odometry as a twist)."""

from __future__ import annotations

import numpy as np
import pytest
from sil_support import three_robots

import encircle_core as ec
from analysis.sil import codec
from analysis.sil.reference import run_in_process
from analysis.sil.supervisor import run_sil

pytestmark = pytest.mark.slow
KEYS = ("pose", "active", "target", "est_polar", "ref", "cmd", "Omega_r", "hypotheses")


def _same(a: ec.Run, b: ec.Run) -> None:
    for k in KEYS:
        np.testing.assert_array_equal(a.arrays[k], b.arrays[k], err_msg=k)
    assert a.events == b.events


def test_lockstep_over_processes_equals_the_loop_in_one_process() -> None:
    sc = three_robots(3.0)
    run = run_sil(sc)
    assert np.isfinite(run.arrays["est_polar"]).any()  # the robots localized
    assert np.abs(run.arrays["cmd"][np.isfinite(run.arrays["cmd"])]).max() > 0.01  # and drove
    _same(run, run_in_process(sc))


def test_lockstep_with_a_join_and_a_kidnap_equals_the_loop_in_one_process() -> None:
    sc = three_robots(3.0, [{"time": 1.0, "kind": "join", "robot": 4},
                            {"time": 2.0, "kind": "kidnap", "robot": 1}])
    run = run_sil(sc)
    assert [e["kind"] for e in run.events] == ["join", "kidnap"]
    _same(run, run_in_process(sc))


def test_another_seed_gives_other_numbers() -> None:
    """The comparisons above can fail: the loop's numbers depend on the seed."""
    sc = three_robots(1.0)
    a, b = run_in_process(sc), run_in_process(sc.replace(seed=sc.seed + 1))
    assert np.nanmax(np.abs(a.arrays["est_polar"] - b.arrays["est_polar"])) > 1e-6


def test_the_loop_differs_from_simulate_by_the_wire_rounding_only(monkeypatch) -> None:
    sc = three_robots(2.0)
    truth = ec.simulate(sc)
    rounded = run_in_process(sc)
    gap = np.nanmax(np.abs(rounded.arrays["pose"] - truth.arrays["pose"]))
    assert 0 < gap < 1e-5  # float32 ranges: measured 8e-8 m over 3 s
    exact: dict[bytes, object] = {}
    encode_scan, encode_odometry = codec.encode_scan, codec.encode_odometry

    def keep_scan(k, dt_ns, cid, ranges, laser):
        data = encode_scan(k, dt_ns, cid, ranges, laser)
        exact[data] = (k, np.array(ranges, dtype=float))
        return data

    def keep_odometry(k, dt_ns, dt, cid, pose, step):
        data = encode_odometry(k, dt_ns, dt, cid, pose, step)
        exact[data] = (k, tuple(float(x) for x in step))
        return data

    monkeypatch.setattr(codec, "encode_scan", keep_scan)
    monkeypatch.setattr(codec, "encode_odometry", keep_odometry)
    monkeypatch.setattr(codec, "decode_scan", lambda data, *_: exact[data])
    monkeypatch.setattr(codec, "decode_odometry", lambda data, *_: exact[data])
    unrounded = run_in_process(sc)
    for k in KEYS:
        np.testing.assert_allclose(unrounded.arrays[k], truth.arrays[k], rtol=0, atol=1e-9,
                                   err_msg=k)
