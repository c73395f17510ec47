"""Shared piece of the resume tests: a command killed with SIGKILL once it has written
some of its per-task files."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path


def sigkill_after(args: list[str], results: Path, count: int, timeout: float = 300.0) -> None:
    """Run ``python -m analysis.cli *args`` in its own process group and SIGKILL the group
    once ``results`` holds ``count`` ``*.json`` files (failing if the command ends first
    or none comes within ``timeout`` seconds)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, "-m", "analysis.cli", *args], env=env,
                            start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + timeout
        while len(list(results.glob("*.json"))) < count:
            assert proc.poll() is None, "the command ended before the kill"
            assert time.monotonic() < deadline, f"{count} results not written in {timeout} s"
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
