"""Timing ``encircle simulate`` of this checkout against an earlier git revision.

The earlier code is checked out into a temporary worktree of this repository and run in a
subprocess of the same interpreter (its ``PYTHONPATH`` the worktree), as a user runs the
command; so is this checkout. Each tree runs once first (its numba caches), then the two
alternate and the best wall time of each counts.
"""

from __future__ import annotations

import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from encircle_core.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]


def _git(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True)


def resolve(revision: str) -> str:
    """The commit ``revision`` names in this checkout (ConfigError in one line otherwise)."""
    if shutil.which("git") is None or _git("rev-parse", "--git-dir").returncode != 0:
        raise ConfigError(f"--against needs a git checkout of encircle ({ROOT} is not one)")
    done = _git("rev-parse", "--verify", "--quiet", f"{revision}^{{commit}}")
    if done.returncode != 0:
        raise ConfigError(f"--against: unknown revision {revision!r} in {ROOT}")
    return done.stdout.strip()


@contextmanager
def checkout(commit: str) -> Iterator[Path]:
    """A temporary worktree at ``commit``, removed afterwards."""
    parent = Path(tempfile.mkdtemp(prefix="encircle-bench-"))
    tree = parent / "tree"
    done = _git("worktree", "add", "--detach", "--quiet", str(tree), commit)
    if done.returncode != 0:
        shutil.rmtree(parent, ignore_errors=True)
        raise ConfigError(f"--against: git worktree add failed: {done.stderr.strip()}")
    try:
        yield tree
    finally:
        _git("worktree", "remove", "--force", str(tree))
        shutil.rmtree(parent, ignore_errors=True)


def simulate_seconds(tree: Path, scenario: str, duration: float) -> tuple[float, float]:
    """Wall and CPU seconds of ``encircle simulate SCENARIO --duration D`` run from
    ``tree`` in a subprocess (output into a temporary folder)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    with tempfile.TemporaryDirectory() as out:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "analysis.cli", "simulate", scenario,
                               "--duration", f"{duration:g}", "--out", out],
                              cwd=tree, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise ConfigError(f"--against: encircle simulate failed in {tree}: {last}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def compare(revision: str, scenario: str, duration: float, repeat: int
            ) -> dict[str, float | str]:
    """Best wall and CPU seconds of this checkout's and ``revision``'s ``encircle
    simulate``, alternated ``repeat`` times after one warm-up run each."""
    commit = resolve(revision)
    with checkout(commit) as old_tree:
        for tree in (ROOT, old_tree):
            simulate_seconds(tree, scenario, 1.0)
        new, old = [], []
        for _ in range(repeat):
            new.append(simulate_seconds(ROOT, scenario, duration))
            old.append(simulate_seconds(old_tree, scenario, duration))
    return {"commit": commit[:10], "wall": min(w for w, _ in new),
            "cpu": min(c for _, c in new), "old_wall": min(w for w, _ in old),
            "old_cpu": min(c for _, c in old)}
