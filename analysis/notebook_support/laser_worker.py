"""Laser runs for the tuning notebook in a worker process, so that the kernel stays free
for the sliders and a newer request cancels an older run (docs/architecture.md, "Live
tuning").

Choices:

* **One worker process** (``spawn``), started on the first request and kept warm: a
  laser run is the simulation loop of :func:`encircle_core.simulate` run through
  :func:`encircle_core.sim.simulate.run_strategy` with the same generator and strategy,
  so its numbers are those of ``simulate(..., localization="laser")``.
* **Cancellation token**: every request gets an increasing id; the shared value
  ``latest`` holds the id still wanted. The strategy is wrapped so that before each
  control step the worker reports its progress and stops (:class:`Cancelled`) when
  ``latest`` moved on; the loop itself has no hook and is not changed.
* **Progress** goes back on the results queue at most once per percent.
* **No stray process**: the worker exits when it is told to, when its parent is gone
  (checked while idle and at every step), and :meth:`LaserWorker.close` terminates it
  by its handle when it does not stop within a few seconds.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import threading
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["Cancelled", "LaserWorker", "run_watched"]


class Cancelled(Exception):
    """The run is no longer wanted (a newer request came)."""


class _Watched:
    """A localization strategy that calls ``report(k)`` before sensing step ``k``."""

    def __init__(self, inner: Any, report: Callable[[int], None]) -> None:
        self._inner, self._report = inner, report

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)

    def sense(self, k: int, world: Any) -> None:
        self._report(k)
        self._inner.sense(k, world)


def run_watched(scenario: Any, report: Callable[[float], None],
                localization: str = "laser") -> Any:
    """``simulate(scenario, localization=localization)`` (its duration and seed), with
    ``report(fraction)`` called before every control step; ``report`` may raise
    :class:`Cancelled` to stop the run."""
    from encircle_core.sim.simulate import run_strategy
    from encircle_core.sim.strategies import make_localization

    rng = np.random.default_rng(scenario.seed)
    ids = [r.id for r in scenario.robots]
    steps = max(int(round(scenario.duration / scenario.dt)), 1)
    strategy = make_localization(localization, scenario, ids, rng)
    return run_strategy(scenario, _Watched(strategy, lambda k: report(k / steps)), rng)


def _serve(jobs: Any, results: Any, latest: Any, parent: int) -> None:
    """The worker's loop: run each wanted job, answer ``(id, kind, payload)``."""
    from encircle_core.errors import ConfigError, SimulationError

    while True:
        try:
            job = jobs.get(timeout=0.5)
        except queue.Empty:
            if os.getppid() != parent:
                return
            continue
        if job is None:
            return
        job_id, scenario = job
        shown = [-1]

        def report(fraction: float, job_id: int = job_id, shown: list[int] = shown) -> None:
            if latest.value != job_id or os.getppid() != parent:
                raise Cancelled
            percent = int(100 * fraction)
            if percent > shown[0]:
                shown[0] = percent
                results.put((job_id, "progress", fraction))

        try:
            run = run_watched(scenario, report)
        except Cancelled:
            results.put((job_id, "cancelled", None))
        except (ConfigError, SimulationError) as exc:
            results.put((job_id, "error", " ".join(str(exc).split())))
        except Exception as exc:  # noqa: BLE001 - reported to the notebook as one line
            results.put((job_id, "error", f"{type(exc).__name__}: {exc}"))
        else:
            results.put((job_id, "done", run))


class LaserWorker:
    """Laser runs in one worker process; the newest request wins.

    Parameters
    ----------
    on_progress
        ``on_progress(job_id, fraction)`` while the wanted run goes on.
    on_done
        ``on_done(job_id, run)`` when the wanted run finished.
    on_error
        ``on_error(job_id, message)`` (one line) when it failed.

    The callbacks run in a listener thread of this process, only for the request still
    wanted (:attr:`latest`).
    """

    def __init__(self, on_progress: Callable[[int, float], None],
                 on_done: Callable[[int, Any], None],
                 on_error: Callable[[int, str], None]) -> None:
        self._callbacks = {"progress": on_progress, "done": on_done, "error": on_error}
        self._ctx = mp.get_context("spawn")
        self._latest = self._ctx.Value("q", 0, lock=False)
        self._next = 0
        self._proc: Any = None
        self._jobs: Any = None
        self._results: Any = None
        self._listener: threading.Thread | None = None
        self._stop = threading.Event()

    @property
    def latest(self) -> int:
        """The id of the request still wanted (0: none)."""
        return int(self._latest.value)

    @property
    def pid(self) -> int | None:
        """The worker's process id, ``None`` before the first request or after close."""
        return self._proc.pid if self._proc is not None else None

    def submit(self, scenario: Any) -> int:
        """Ask for a laser run of ``scenario`` (its duration and seed); cancels the run
        under way. Returns the request's id."""
        if self._proc is None or not self._proc.is_alive():
            self._start()
        self._next += 1
        self._latest.value = self._next
        self._jobs.put((self._next, scenario))
        return self._next

    def cancel(self) -> None:
        """Stop wanting any run (the one under way stops at its next control step)."""
        self._latest.value = 0

    def _start(self) -> None:
        self._jobs, self._results = self._ctx.Queue(), self._ctx.Queue()
        self._proc = self._ctx.Process(target=_serve, name="encircle-laser-worker",
                                       args=(self._jobs, self._results, self._latest,
                                             os.getpid()), daemon=True)
        self._proc.start()
        self._stop.clear()
        self._listener = threading.Thread(target=self._listen, args=(self._results,),
                                          daemon=True)
        self._listener.start()

    def _listen(self, results: Any) -> None:
        while not self._stop.is_set():
            try:
                job_id, kind, payload = results.get(timeout=0.2)
            except queue.Empty:
                continue
            except (EOFError, OSError):
                return
            if job_id == self.latest and kind in self._callbacks:
                self._callbacks[kind](job_id, payload)

    def close(self, timeout: float = 5.0) -> None:
        """Cancel, stop the worker (terminated by its handle if it does not exit within
        ``timeout`` s) and the listener thread, and close the queues."""
        self.cancel()
        self._stop.set()
        if self._listener is not None:
            self._listener.join(timeout)
            self._listener = None
        if self._proc is not None:
            try:
                self._jobs.put(None)
            except (OSError, ValueError):
                pass
            self._proc.join(timeout)
            if self._proc.is_alive():
                self._proc.terminate()
                self._proc.join(timeout)
            self._proc = None
            for q in (self._jobs, self._results):
                q.close()
                q.cancel_join_thread()
