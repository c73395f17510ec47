"""Fig. 4-5: `encircle simulate paper-fig4 --localization ideal` reaches the paper's
steady states over the last 30 s before each event and at the end."""

import json

import numpy as np
import pytest

from analysis.cli import main
from encircle_core.sim.runfile import read_run


@pytest.fixture(scope="module")
def fig4_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("fig4")
    assert main(["simulate", "paper-fig4", "--localization", "ideal", "--out", str(out),
                 "--plot"]) == 0
    return out


def test_windows_match_paper_steady_states(fig4_run):
    info = json.loads((fig4_run / "run.json").read_text())
    windows = info["metrics"]["windows"]
    assert [w["n"] for w in windows] == [3, 4, 3, 2]
    assert [round(w["end"]) for w in windows] == [200, 310, 600, 700]
    R = 0.5
    for w in windows:
        n = w["n"]
        assert w["consecutive_distance_expected"] == pytest.approx(2 * R * np.sin(np.pi / n))
        assert w["consecutive_distance_max_rel_err"] < 0.02
        assert w["target_distance_max_rel_err"] < 0.02
        assert w["angular_speed_expected"] == pytest.approx(0.06)
        assert w["angular_speed_max_rel_err"] < 0.05
    # the dipole at the end is 1 m wide, as in the paper
    assert windows[-1]["consecutive_distance_expected"] == pytest.approx(1.0)


def test_run_files_follow_the_contract(fig4_run):
    arrays, info = read_run(fig4_run)
    T, N = arrays["t"].shape[0], 4
    shapes = {"pose": (T, N, 3), "active": (T, N), "target": (T, 2),
              "est_polar": (T, N, 3), "ref": (T, N, 2), "cmd": (T, N, 2)}
    for key, shape in shapes.items():
        assert arrays[key].shape == shape, key
    active = arrays["active"]
    assert np.isnan(arrays["pose"][~active]).all()
    assert np.isfinite(arrays["pose"][active]).all()
    assert np.isnan(arrays["est_polar"][~active]).all()
    # robot 4 joins at 200 s; robots 2 and 3 are kidnapped at 310 s and 600 s
    t = arrays["t"]
    col = {rid: k for k, rid in enumerate(info["robot_ids"])}
    assert not active[t < 199.99, col[4]].any() and active[t > 200.01, col[4]].all()
    assert not active[t > 310.01, col[2]].any() and not active[t > 600.01, col[3]].any()
    assert [(e["kind"], e["robot"]) for e in info["events"]] == [
        ("join", 4), ("kidnap", 2), ("kidnap", 3)]
    assert info["localization"] == "ideal" and info["seed"] == 0
    # the wheel-speed limit holds: |v| + |omega| b / 2 <= 0.3 m/s
    v, w = arrays["cmd"][..., 0], arrays["cmd"][..., 1]
    wheel = np.abs(v) + np.abs(w) * 0.089 / 2
    assert np.nanmax(wheel) <= 0.3 + 1e-9
    # ideal localization: the estimate is the truth
    from encircle_core.control.geometry import polar_of_pose

    truth = polar_of_pose(arrays["pose"], arrays["target"][:, None, :])
    assert np.allclose(arrays["est_polar"][active], truth[active])


def test_plots_written(fig4_run):
    for name in ("trajectories.png", "fig5.png"):
        data = (fig4_run / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
