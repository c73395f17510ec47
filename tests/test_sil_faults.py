"""Faults in ``encircle sil``: a peer publishing malformed payloads or claiming another
robot's id is logged and ignored (the run's numbers do not change), and a robot whose
process is killed with SIGKILL is a kidnap for the others."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from sil_support import env, three_robots

from analysis.sil.reference import run_in_process
from analysis.sil.supervisor import run_sil

pytestmark = pytest.mark.slow
HERE = Path(__file__).parent
KEYS = ("pose", "active", "target", "est_polar", "ref", "cmd", "Omega_r", "hypotheses")


def _agent(cid, scenario_file, port):
    return [sys.executable, "-m", "analysis.sil.agent_process", "--scenario",
            str(scenario_file), "--carrier", str(cid), "--connect", str(port)]


def test_a_rogue_publisher_is_logged_and_ignored(capfd) -> None:
    sc = three_robots(2.0)
    rogues = []

    def launch(cid, scenario_file, port):
        if not rogues:
            rogues.append(subprocess.Popen([sys.executable, str(HERE / "sil_rogue.py"),
                                            str(port), "60"], env=env()))
        return _agent(cid, scenario_file, port)

    try:
        run = run_sil(sc, launch=launch)
    finally:
        for r in rogues:
            r.kill()
            r.wait()
    err = capfd.readouterr().err
    ref = run_in_process(sc)
    for k in KEYS:
        np.testing.assert_array_equal(run.arrays[k], ref.arrays[k], err_msg=k)
    assert "ignored a message on robot_1/radio/broadcast: not a encircle_msgs" in err
    assert "the payload claims sender 3, the key is robot_2's" in err
    assert "ignored a message on robot_1/agent_state" in err


def test_a_robot_killed_with_sigkill_is_a_kidnap_for_the_others() -> None:
    sc = three_robots(3.0)
    kill_step = 30

    def launch(cid, scenario_file, port):
        if cid == 1:
            return [sys.executable, str(HERE / "sil_kill_at.py"), str(kill_step),
                    "--scenario", str(scenario_file), "--carrier", "1", "--connect", str(port)]
        return _agent(cid, scenario_file, port)

    run = run_sil(sc, launch=launch)
    t = (kill_step + 1) * sc.dt
    assert run.events == [{"time": t, "kind": "kidnap", "robot": 1, "scheduled": None,
                           "cause": "software lost"}]
    # the others go on as if robot 1 had been kidnapped at the next step
    ref = run_in_process(sc.replace(events=[{"time": t, "kind": "kidnap", "robot": 1}]))
    others = [c for c, rid in enumerate(run.ids) if rid != 1]
    for k in KEYS:
        a, b = run.arrays[k], ref.arrays[k]
        if k != "target":  # (T, N, ...): the other robots' columns
            a, b = a[:, others], b[:, others]
        np.testing.assert_array_equal(a, b, err_msg=k)
    gone = run.arrays["t"] > t - 1e-9
    assert not run.arrays["active"][gone, run.ids.index(1)].any()


def test_a_killed_robot_restarted_rejoins() -> None:
    sc = three_robots(25.0)  # long enough for a new process to start (measured: ~10 s)

    def launch(cid, scenario_file, port):
        if cid != 1:
            return _agent(cid, scenario_file, port)
        rest = f"--scenario {scenario_file} --carrier 1 --connect {port}"
        # killed at step 20, then started again (as a robot's own supervisor would)
        return ["sh", "-c", f"{sys.executable} {HERE / 'sil_kill_at.py'} 20 {rest}; "
                            f"exec {sys.executable} -m analysis.sil.agent_process {rest}"]

    run = run_sil(sc, launch=launch)
    assert [(e["kind"], e["robot"], e["cause"]) for e in run.events] == [
        ("kidnap", 1, "software lost"), ("join", 1, "software restarted")]
    back = run.events[1]["time"]
    col = run.ids.index(1)
    after = run.arrays["t"] >= back - 1e-9
    assert run.arrays["active"][after, col].all()
    assert np.isfinite(run.arrays["cmd"][after, col]).all()  # it reports again
    assert not run.arrays["active"][(run.arrays["t"] > 1.05) & ~after, col].any()
