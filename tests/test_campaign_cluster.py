"""`encircle campaign --executor dask --scheduler ADDR` against a cluster started the way a
lab starts one on several machines: a `dask scheduler` and two `dask worker` processes,
each its own process (the README's commands, here on 127.0.0.1). The same results.csv as
local processes; a worker SIGKILLed mid-task is retried by the scheduler, same results; a
worker that cannot import the package is one line, not a hang. Every process started here
is torn down, its whole process group, whatever the test's outcome."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from distributed import Client

from analysis.cli import main

DASK = str(Path(sys.executable).with_name("dask"))
ARGS = ["campaign", "--fault", "radio-loss", "--seeds", "6", "--localization", "ideal",
        "--duration", "60"]
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start(cmd: list[str]) -> subprocess.Popen:
    return subprocess.Popen(cmd, env=ENV, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)


def stop(procs: list[subprocess.Popen]) -> None:
    """SIGTERM each process group, SIGKILL what is left after 15 s; wait for all."""
    for p in procs:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(p.pid, signal.SIGTERM)
    deadline = time.monotonic() + 15
    for p in procs:
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            pass
        with contextlib.suppress(ProcessLookupError):
            os.killpg(p.pid, signal.SIGKILL)
        p.wait(timeout=15)


@contextlib.contextmanager
def cluster(worker_cmds: list[list[str]]):
    """A scheduler on a free port and one process per worker command (each command is
    completed with the scheduler's address); yields the address once they are up."""
    port = free_port()
    addr = f"tcp://127.0.0.1:{port}"
    procs = [start([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                    "--dashboard-address", ":0"])]
    try:
        for cmd in worker_cmds:
            procs.append(start([*cmd, addr, "--nthreads", "1", "--dashboard-address", ":0",
                                "--death-timeout", "60"]))
        with Client(addr, timeout=60) as client:
            if worker_cmds:
                client.wait_for_workers(len(worker_cmds), timeout=120)
        yield addr
    finally:
        stop(procs)
        assert all(p.poll() is not None for p in procs)


WORKER = [DASK, "worker"]


@pytest.fixture(scope="module")
def lab():
    with cluster([WORKER, WORKER]) as addr:
        yield addr


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    out = tmp_path_factory.mktemp("local") / "camp"
    assert main([*ARGS, "--workers", "2", "--out", str(out)]) == 0
    return out


@pytest.mark.slow
def test_separate_scheduler_and_workers_give_the_local_results(lab, local, tmp_path):
    out = tmp_path / "lab"
    assert main([*ARGS, "--executor", "dask", "--scheduler", lab, "--out", str(out)]) == 0
    assert (out / "results.csv").read_bytes() == (local / "results.csv").read_bytes()
    assert (out / "summary.json").read_bytes() == (local / "summary.json").read_bytes()
    import json

    timings = json.loads((out / "timings.json").read_text())
    assert timings["scheduler"] == lab and timings["workers"] == 2


def _suspicious(key: str):
    def count(dask_scheduler) -> int | None:
        ts = dask_scheduler.tasks.get(key)
        return None if ts is None else ts.suspicious
    return count


@pytest.mark.slow
def test_worker_killed_mid_task_is_retried_with_the_same_results(lab, local, tmp_path):
    out = tmp_path / "killed"
    camp = subprocess.Popen([sys.executable, "-m", "analysis.cli", *ARGS, "--executor",
                             "dask", "--scheduler", lab, "--out", str(out)], env=ENV,
                            start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    killed = None
    try:
        with Client(lab, timeout=30) as client:
            deadline = time.monotonic() + 240
            while killed is None and time.monotonic() < deadline and camp.poll() is None:
                busy = [(w, k) for w, keys in client.processing().items() for k in keys]
                if not busy:
                    time.sleep(0.05)
                    continue
                worker, key = busy[0]
                pid = client.run(os.getpid, workers=[worker])[worker]
                os.kill(pid, signal.SIGKILL)
                for _ in range(200):  # the scheduler notices the death
                    n = client.run_on_scheduler(_suspicious(key))
                    if n is None or n >= 1:
                        break
                    time.sleep(0.05)
                if n is not None and n >= 1:  # else the task had just finished: again
                    killed = key
        _, err = camp.communicate(timeout=300)
    finally:
        if camp.poll() is None:
            os.killpg(camp.pid, signal.SIGKILL)
            camp.wait(timeout=30)
    assert killed is not None, "no worker was killed while it held a task"
    assert camp.returncode == 0, err.decode()[-2000:]
    assert (out / "results.csv").read_bytes() == (local / "results.csv").read_bytes()


BROKEN = [sys.executable, "-c",
          "import sys; sys.modules['analysis'] = None; "
          "sys.argv = ['dask worker', *sys.argv[1:]]; "
          "from distributed.cli.dask_worker import main; main()",
          "--no-nanny"]


@pytest.mark.slow
def test_a_worker_without_the_package_is_one_line_not_a_hang(tmp_path, capsys):
    with cluster([BROKEN]) as addr:
        out = tmp_path / "x"
        code = main([*ARGS, "--executor", "dask", "--scheduler", addr, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert "Dask worker tcp://127.0.0.1:" in err
    assert "cannot import the encircle packages" in err and "analysis" in err, err
    assert not out.exists()


@pytest.mark.slow
def test_a_scheduler_without_workers_is_one_line_after_the_wait(tmp_path, capsys,
                                                                monkeypatch):
    from analysis.campaign import executors

    monkeypatch.setattr(executors, "WORKER_TIMEOUT", 3.0)
    with cluster([]) as addr:
        out = tmp_path / "x"
        code = main([*ARGS, "--executor", "dask", "--scheduler", addr, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert f"no Dask worker joined the scheduler at {addr} within 3 s" in err, err
    assert not out.exists()
