"""Shared pieces of the SIL tests: short scenarios, the SIL's processes found by a marker
in their environment, and the command run as a child."""

from __future__ import annotations

import os
import subprocess
import sys
import time
import uuid
from pathlib import Path

import encircle_core as ec

ROOT = Path(__file__).resolve().parents[1]
MARKER = "ENCIRCLE_SIL_TEST_MARKER"


def three_robots(duration: float, events: list | None = None) -> ec.Scenario:
    """paper-fig4's first three robots (all robots with ``events``), ``duration`` s."""
    sc = ec.load_scenario("paper-fig4")
    if events is not None:
        return sc.replace(duration=duration, events=events)
    return sc.replace(duration=duration, events=[],
                      robots=[{"id": r.id, "pose": list(r.pose)} for r in sc.robots if r.active])


def env(marker: str | None = None) -> dict[str, str]:
    """This checkout first on PYTHONPATH, one BLAS thread, and the marker if given."""
    out = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
           "OPENBLAS_NUM_THREADS": "1"}
    if marker is not None:
        out[MARKER] = marker
    return out


def new_marker() -> str:
    return uuid.uuid4().hex


def marked_processes(marker: str) -> list[int]:
    """Pids of the live processes whose environment holds ``marker``."""
    out = []
    needle = f"{MARKER}={marker}".encode()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if needle in (entry / "environ").read_bytes().split(b"\0"):
                state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
                if state != "Z":
                    out.append(int(entry.name))
        except OSError:
            continue
    return out


def wait_for(predicate, timeout: float, every: float = 0.2) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(every)
    return predicate()


def sil_command(*args: str, marker: str | None = None, **kwargs) -> subprocess.Popen[str]:
    """``encircle sil ARGS`` as a child process (stdout and stderr piped)."""
    return subprocess.Popen([sys.executable, "-m", "analysis.cli", "sil", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env(marker), cwd=ROOT, **kwargs)
