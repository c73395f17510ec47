"""Where campaign runs execute: local processes (``concurrent.futures``) or Dask.

``processes`` (the default) runs a :class:`~concurrent.futures.ProcessPoolExecutor` of
``workers`` processes (one task inline when there is one run or one worker). ``dask``
starts a ``distributed.LocalCluster`` of ``workers`` single-threaded worker processes
(default: the machine's cores), or attaches to the scheduler at ``scheduler``
(``tcp://host:port``) and uses its workers. Either way the results come back in task
order, whatever order they finish in, ``on_result(k, result)`` is called in this process
as each one arrives (the campaign writes it to disk then), and a tqdm bar (stderr) counts
finished runs.

Before the first task, every Dask worker is asked to import the package and to hash its
sources (:func:`check_workers`), with a time limit: a worker that cannot import it, or
runs other code than this process (whose runs would differ), is one line naming it, not
a hang or a traceback. A worker that dies mid-task is the scheduler's to handle: it
reruns the task elsewhere (up to ``distributed.scheduler.allowed-failures`` times), and
as a run depends on its task alone the result is the same. The cluster's own logs are
kept to CRITICAL: a task's error reaches this process through its future, and at shutdown
a worker's last heartbeat to the closed scheduler would otherwise print a traceback.
"""

from __future__ import annotations

import hashlib
import logging
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures import TimeoutError as FutureTimeout
from concurrent.futures import as_completed as cf_completed
from pathlib import Path
from typing import Any

from encircle_core.errors import ConfigError

EXECUTORS = ("processes", "dask")
PACKAGES = ("encircle_core", "analysis")
"""The packages a campaign run executes, hashed by :func:`source_fingerprint`."""
WORKER_TIMEOUT = 30.0
"""Seconds to wait for the scheduler's first worker, and for the workers' import check."""

OnResult = Callable[[int, Any], None]


def source_fingerprint() -> str:
    """SHA-256 of the ``.py`` sources of :data:`PACKAGES` as this process imports them
    (paths relative to each package, so two checkouts of one commit agree)."""
    import importlib

    h = hashlib.sha256()
    for name in PACKAGES:
        root = Path(importlib.import_module(name).__file__).parent
        for path in sorted(root.rglob("*.py")):
            h.update(f"{name}/{path.relative_to(root).as_posix()}\0".encode())
            h.update(path.read_bytes())
    return h.hexdigest()


def _worker_probe() -> Callable[[], str]:
    def probe() -> str:  # a closure: Dask ships it by value, so it runs without the package
        try:
            import importlib

            return importlib.import_module("analysis.campaign.executors").source_fingerprint()
        except Exception as exc:  # reported by the client, one line per worker
            return f"error: cannot import the encircle packages ({type(exc).__name__}: {exc})"
    return probe


def check_workers(client: Any, where: str, timeout: float | None = None) -> int:
    """Wait for a worker, then check that every worker imports the same code as this
    process; returns the number of workers. One-line ConfigError otherwise. ``timeout``
    [s] bounds each wait (default :data:`WORKER_TIMEOUT`)."""
    timeout = WORKER_TIMEOUT if timeout is None else timeout
    try:
        client.wait_for_workers(1, timeout=timeout)
    except TimeoutError:
        raise ConfigError(f"no Dask worker joined the scheduler at {where} within "
                          f"{timeout:g} s") from None
    pool = ThreadPoolExecutor(1)  # not a with-block: its exit would wait for a hung call
    fut = pool.submit(client.run, _worker_probe(), on_error="return")
    try:
        answers = fut.result(timeout=timeout)
    except FutureTimeout:
        raise ConfigError(f"the Dask workers at {where} did not answer an import check "
                          f"within {timeout:g} s") from None
    finally:
        pool.shutdown(wait=False)
    mine = source_fingerprint()
    for addr, ans in sorted(answers.items()):
        text = ans if isinstance(ans, str) else f"error: {type(ans).__name__}: {ans}"
        if text.startswith("error: "):
            raise ConfigError(f"Dask worker {addr}: {' '.join(text[7:].split())}")
        if text != mine:
            raise ConfigError(f"Dask worker {addr} runs other encircle sources than this "
                              "machine (its runs would differ): install the same version on "
                              "every worker")
    return len(answers)


def default_workers() -> int:
    """The cores of this machine (at least 1)."""
    return max(1, os.cpu_count() or 1)


def map_tasks(fn: Callable[[Any], Any], tasks: Sequence[Any], *, executor: str = "processes",
              workers: int | None = None, scheduler: str | None = None,
              progress: bool = False, desc: str = "runs", on_result: OnResult | None = None
              ) -> tuple[list[Any], dict[str, Any]]:
    """``[fn(t) for t in tasks]`` on ``executor``; returns the results and a description
    of where they ran (executor, workers, scheduler address). ``on_result(k, result)``
    sees each result as it arrives."""
    if executor not in EXECUTORS:
        raise ConfigError(f"unknown executor {executor!r} (choose from {', '.join(EXECUTORS)})")
    if scheduler is not None and executor != "dask":
        raise ConfigError("a scheduler address applies to the dask executor only")
    if workers is not None and workers < 1:
        raise ConfigError(f"workers must be at least 1, not {workers}")
    workers = default_workers() if workers is None else workers
    from tqdm import tqdm

    def bar() -> Any:  # started once the workers are there (no bar before an error)
        return tqdm(total=len(tasks), desc=desc, unit="run", disable=not progress)

    seen = on_result or (lambda k, r: None)
    if executor == "dask":
        return _dask(fn, tasks, workers, scheduler, bar, seen)
    return (_processes(fn, tasks, workers, bar, seen),
            {"executor": "processes", "workers": workers})


def _processes(fn: Callable[[Any], Any], tasks: Sequence[Any], workers: int,
               bar: Callable[[], Any], seen: OnResult) -> list[Any]:
    results: list[Any] = [None] * len(tasks)
    if workers == 1 or len(tasks) <= 1:
        with bar() as b:
            for k, t in enumerate(tasks):
                results[k] = fn(t)
                seen(k, results[k])
                b.update()
        return results
    with ProcessPoolExecutor(max_workers=min(workers, len(tasks))) as pool, bar() as b:
        futures = {pool.submit(fn, t): k for k, t in enumerate(tasks)}
        for fut in cf_completed(futures):
            k = futures[fut]
            results[k] = fut.result()
            seen(k, results[k])
            b.update()
    return results


def _dask(fn: Callable[[Any], Any], tasks: Sequence[Any], workers: int, scheduler: str | None,
          bar: Callable[[], Any], seen: OnResult) -> tuple[list[Any], dict[str, Any]]:
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    try:
        if scheduler is None:
            cluster = LocalCluster(n_workers=min(workers, max(len(tasks), 1)), processes=True,
                                   threads_per_worker=1, dashboard_address=":0",
                                   silence_logs=logging.CRITICAL)
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout=10)
            except (OSError, TimeoutError, ValueError) as exc:
                msg = " ".join(str(exc).split())
                raise ConfigError(f"cannot reach the Dask scheduler at {scheduler!r}: "
                                  f"{msg}") from None
        with client:
            n_workers = check_workers(client, scheduler or "LocalCluster")
            with bar() as b:
                futures = client.map(fn, list(tasks), pure=False)
                index = {f.key: k for k, f in enumerate(futures)}
                results: list[Any] = [None] * len(tasks)
                for fut in as_completed(futures):
                    k = index[fut.key]
                    results[k] = fut.result()
                    seen(k, results[k])
                    b.update()
            info = {"executor": "dask", "workers": n_workers,
                    "scheduler": scheduler or "LocalCluster"}
    finally:
        if cluster is not None:
            cluster.close()
    return results, info
