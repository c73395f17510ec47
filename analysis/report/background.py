"""Run one function in a child process (``spawn``) and collect its result, with an
optional time limit; the child is terminated (by its handle) when it is not wanted any more.

The report builder uses it to run the claim checks beside the other sections (two cores)
and to bound the time of a benchmark group.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable
from typing import Any


class ChildError(Exception):
    """The function raised in the child; the message is ``Type: message``."""


def _child(fn: Callable[..., Any], args: tuple[Any, ...], conn: Any) -> None:
    try:
        result = fn(*args)
    except BaseException as exc:  # noqa: BLE001 - sent to the parent as one line
        conn.send(("err", f"{type(exc).__name__}: {exc}"))
    else:
        conn.send(("ok", result))
    finally:
        conn.close()


class Background:
    """``fn(*args)`` running in a child process.

    Parameters
    ----------
    fn
        A module-level function (it is pickled by name); its result must pickle.
    args
        Its arguments (they must pickle).
    """

    def __init__(self, fn: Callable[..., Any], *args: Any) -> None:
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe(duplex=False)
        self._proc = ctx.Process(target=_child, args=(fn, args, child), daemon=True)
        self._proc.start()
        child.close()

    def result(self, timeout: float | None = None) -> Any:
        """The function's result.

        Raises
        ------
        TimeoutError
            Not done within ``timeout`` seconds (the child is terminated).
        ChildError
            The function raised, or the child died without an answer.
        """
        try:
            if not self._conn.poll(timeout):
                raise TimeoutError(f"not done within {timeout:g} s")
            status, value = self._conn.recv()
        except EOFError:
            raise ChildError(f"the child process died (exit code {self._proc.exitcode})") \
                from None
        finally:
            self.stop()
        if status == "err":
            raise ChildError(value)
        return value

    def stop(self) -> None:
        """Terminate the child if it still runs and reap it."""
        if self._proc.is_alive():
            self._proc.terminate()
        self._proc.join(timeout=10)
        self._conn.close()
