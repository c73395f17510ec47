"""``cores``: how much of each CPU this machine gives, alone and all at once.

Every other figure here is wall-clock on "2 cores"; on a virtual machine a core can run
at a fraction of another's speed (the host's other guests), and the guest counts that
time as its own CPU time, with no steal time to show it. This group times one fixed
pure-Python workload (:func:`spin`) in a fresh process pinned to each CPU alone, then in
one process per CPU at once (the best of three such rounds), so that a report or a
benchmark run states what the machine delivered while it ran.

Records: ``core<k>_alone`` (seconds of the workload pinned to CPU ``k``; baseline the
fastest CPU's seconds, so ``ratio`` 1 is the fastest and 3 a CPU at a third of its speed)
and ``cores_at_once_throughput`` (workloads per second with one process per CPU at once;
baseline one process on the fastest CPU alone, so ``ratio`` is the speed-up the CPUs give
together: the number of CPUs when each runs at full speed).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from typing import Any

from analysis.bench import record

NAME = "cores"
ITERATIONS = {True: 3_000_000, False: 20_000_000}
#: rounds (each CPU alone, then all at once), the best of each kept: the host's share of
#: a CPU changes from second to second
ROUNDS = {True: 1, False: 3}


def spin(iterations: int) -> float:
    """Seconds of ``iterations`` integer multiply-adds in plain Python in this process."""
    t0 = time.perf_counter()
    total = 0
    for i in range(iterations):
        total += i * i
    return time.perf_counter() - t0


def _start(cpu: int, iterations: int) -> subprocess.Popen[str]:
    code = (f"import os; os.sched_setaffinity(0, {{{cpu}}}); "
            f"from analysis.bench.cores import spin; print(spin({iterations}))")
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})


def _seconds(proc: subprocess.Popen[str]) -> float:
    out, _ = proc.communicate(timeout=600)
    if proc.returncode != 0:
        raise RuntimeError(f"the workload process exited with status {proc.returncode}")
    return float(out.strip())


def run(quick: bool) -> list[dict[str, Any]]:
    """The records of this group (module notes); ``quick``: a shorter workload."""
    cpus = sorted(os.sched_getaffinity(0))
    n = ITERATIONS[quick]
    alone = dict.fromkeys(cpus, float("inf"))
    wall = float("inf")
    for _ in range(ROUNDS[quick]):
        for cpu in cpus:
            alone[cpu] = min(alone[cpu], _seconds(_start(cpu, n)))
        together = [_start(cpu, n) for cpu in cpus]
        t0 = time.perf_counter()
        for proc in together:
            _seconds(proc)
        wall = min(wall, time.perf_counter() - t0)
    fastest = min(alone.values())
    out = [record(f"core{cpu}_alone", seconds, "s", fastest) for cpu, seconds in alone.items()]
    out.append(record("cores_at_once_throughput", len(cpus) / wall, "workloads/s",
                      1.0 / fastest))
    return out
