"""The SIL's middleware: Zenoh peers on localhost with no router and no multicast, the
world listening on a free port, every other process connecting to it, and each hearing
every other (directly, as gossip through the listener introduces them)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from analysis.sil.transport import free_port

PEER = Path(__file__).with_name("sil_peer.py")


def _env() -> dict[str, str]:
    root = str(Path(__file__).resolve().parents[1])
    return {**os.environ, "PYTHONPATH": root + os.pathsep + os.environ.get("PYTHONPATH", "")}


@pytest.mark.slow
def test_three_processes_hear_each_other_through_one_listener() -> None:
    port = free_port()
    procs = [subprocess.Popen([sys.executable, str(PEER), "listen", str(port)],
                              stdout=subprocess.PIPE, text=True, env=_env())]
    procs += [subprocess.Popen([sys.executable, str(PEER), "connect", str(port), name],
                               stdout=subprocess.PIPE, text=True, env=_env())
              for name in ("a", "b")]
    heard = [p.communicate(timeout=60)[0].split() for p in procs]
    assert [p.returncode for p in procs] == [0, 0, 0]
    for got in heard:
        assert set(got) == {"world", "a", "b"}, heard


@pytest.mark.slow
def test_a_peer_with_nothing_to_connect_to_hears_only_itself() -> None:
    """The check above can fail: without the listener, nobody is introduced."""
    port = free_port()
    p = subprocess.run([sys.executable, str(PEER), "connect", str(port), "a"],
                       capture_output=True, text=True, timeout=60, env=_env())
    assert p.stdout.split() == ["a"]
