"""Where campaign runs execute: local processes (``concurrent.futures``) or Dask.

``processes`` (the default) runs a :class:`~concurrent.futures.ProcessPoolExecutor` of
``workers`` processes (one task inline when there is one run or one worker). ``dask``
starts a ``distributed.LocalCluster`` of ``workers`` single-threaded worker processes
(default: the machine's cores), or attaches to the scheduler at ``scheduler``
(``tcp://host:port``) and uses its workers. Either way the results come back in task
order, whatever order they finish in, and a tqdm bar (stderr) counts finished runs.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures import as_completed as cf_completed
from typing import Any

from encircle_core.errors import ConfigError

EXECUTORS = ("processes", "dask")


def default_workers() -> int:
    """The cores of this machine (at least 1)."""
    return max(1, os.cpu_count() or 1)


def map_tasks(fn: Callable[[Any], Any], tasks: Sequence[Any], *, executor: str = "processes",
              workers: int | None = None, scheduler: str | None = None,
              progress: bool = False, desc: str = "runs") -> tuple[list[Any], dict[str, Any]]:
    """``[fn(t) for t in tasks]`` on ``executor``; returns the results and a description
    of where they ran (executor, workers, scheduler address)."""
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

    if executor == "dask":
        return _dask(fn, tasks, workers, scheduler, bar)
    return _processes(fn, tasks, workers, bar), {"executor": "processes", "workers": workers}


def _processes(fn: Callable[[Any], Any], tasks: Sequence[Any], workers: int,
               bar: Callable[[], Any]) -> list[Any]:
    if workers == 1 or len(tasks) == 1:
        out = []
        with bar() as b:
            for t in tasks:
                out.append(fn(t))
                b.update()
        return out
    results: list[Any] = [None] * len(tasks)
    with ProcessPoolExecutor(max_workers=min(workers, len(tasks))) as pool, bar() as b:
        futures = {pool.submit(fn, t): k for k, t in enumerate(tasks)}
        for fut in cf_completed(futures):
            results[futures[fut]] = fut.result()
            b.update()
    return results


def _dask(fn: Callable[[Any], Any], tasks: Sequence[Any], workers: int, scheduler: str | None,
          bar: Callable[[], Any]) -> tuple[list[Any], dict[str, Any]]:
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    try:
        if scheduler is None:
            cluster = LocalCluster(n_workers=min(workers, max(len(tasks), 1)), processes=True,
                                   threads_per_worker=1, dashboard_address=":0",
                                   silence_logs=logging.ERROR)
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout=10)
            except (OSError, TimeoutError, ValueError) as exc:
                msg = " ".join(str(exc).split())
                raise ConfigError(f"cannot reach the Dask scheduler at {scheduler!r}: "
                                  f"{msg}") from None
        with client, bar() as b:
            n_workers = len(client.scheduler_info().get("workers", {}))
            futures = client.map(fn, list(tasks), pure=False)
            index = {f.key: k for k, f in enumerate(futures)}
            results: list[Any] = [None] * len(tasks)
            for fut in as_completed(futures):
                results[index[fut.key]] = fut.result()
                b.update()
            info = {"executor": "dask", "workers": n_workers,
                    "scheduler": scheduler or "LocalCluster"}
    finally:
        if cluster is not None:
            cluster.close()
    return results, info
