"""``encircle sil``: start and stop are one command and leave no process behind (after a
run, after SIGTERM or SIGINT to the command), a process that never appears is one line
after a timeout, and bad input is one line per problem with exit status 2."""

from __future__ import annotations

import signal
import sys
from pathlib import Path

import pytest
from sil_support import (
    marked_processes,
    new_marker,
    sil_command,
    three_robots,
    wait_for,
)

import encircle_core as ec
from analysis.sil.supervisor import SilError, run_sil

pytestmark = pytest.mark.slow


def test_a_run_is_one_command_and_leaves_no_process_behind(tmp_path: Path) -> None:
    marker = new_marker()
    proc = sil_command("paper-fig4", "--lockstep", "--duration", "1", "--out",
                       str(tmp_path / "run"), marker=marker)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert "wrote" in out and (tmp_path / "run" / "run.npz").is_file()
    run = ec.load_run(tmp_path / "run")
    assert run.scenario.duration == 1.0 and run.arrays["pose"].shape[1] == 4
    assert marked_processes(marker) == []


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_to_the_command_stops_every_process(sig, tmp_path: Path) -> None:
    marker = new_marker()
    proc = sil_command("paper-fig4", "--lockstep", "--duration", "600", "--out",
                       str(tmp_path / "run"), marker=marker)
    # the command and its five carriers (four robots, the target) are up
    assert wait_for(lambda: len(marked_processes(marker)) >= 6, 120), proc.stderr
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0
    assert "Traceback" not in err, err
    assert wait_for(lambda: marked_processes(marker) == [], 20), marked_processes(marker)
    assert not (tmp_path / "run").exists()  # nothing half-written


def test_a_process_that_never_appears_is_one_line_after_the_timeout() -> None:
    sc = three_robots(1.0)
    marker = new_marker()

    def launch(cid, scenario_file, port):
        if cid == 2:  # a robot whose software hangs before it ever talks
            return [sys.executable, "-c", "import time; time.sleep(600)"]
        return [sys.executable, "-m", "analysis.sil.agent_process", "--scenario",
                str(scenario_file), "--carrier", str(cid), "--connect", str(port)]

    import os

    os.environ["ENCIRCLE_SIL_TEST_MARKER"] = marker
    try:
        with pytest.raises(SilError) as info:
            run_sil(sc, start_timeout=20.0, launch=launch)
    finally:
        del os.environ["ENCIRCLE_SIL_TEST_MARKER"]
    assert str(info.value) == "no hello within 20 s from robot_2"
    assert wait_for(lambda: marked_processes(marker) == [], 20)


@pytest.mark.parametrize("args,lines", [
    (["paper-fg4", "--lockstep"], ["unknown scenario 'paper-fg4'"]),
    (["paper-fig4", "--lockstep", "--duration", "0", "--seed", "-1"],
     ["--duration must be a positive number of seconds, not 0.0",
      "--seed must be a non-negative integer, not -1"]),
    (["paper-fig4", "--speed", "0"], ["--speed must be a positive number, not 0.0"]),
    (["paper-fig4", "--lockstep", "--speed", "2"], ["--speed is for the real-time mode"]),
    (["noncooperating", "--lockstep", "--step-timeout", "-1"],
     ["--step-timeout must be a positive", "sil does not model a silent target"]),
], ids=["unknown-scenario", "duration-and-seed", "speed-zero", "speed-in-lockstep",
        "silent-target"])
def test_bad_input_is_one_line_per_problem_and_exit_2(args, lines, tmp_path: Path) -> None:
    proc = sil_command(*args, "--out", str(tmp_path / "run"))
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2
    got = err.strip().splitlines()
    assert len(got) == len(lines), got
    for line, want in zip(got, lines, strict=True):
        assert line.startswith("encircle sil: error: ") and want in line, got
    assert not (tmp_path / "run").exists()

