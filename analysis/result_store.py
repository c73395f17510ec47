"""What a long run keeps on disk as it goes, so that an interrupted one resumes.

A run of many independent tasks (a campaign's seeds, a mutation run's mutants) writes
``DIR/<manifest>`` once, with the run's identity (what makes two runs the same one), and
one small JSON file per finished task in ``DIR/<folder>/``, each written atomically by
the parent process as the task's result arrives: a run killed at any moment leaves only
whole files. A resumed run reads them back (:meth:`ResultStore.done`) and runs only the
rest; JSON keeps floats exactly, so what it writes at the end is what an uninterrupted
run writes. A fresh start into a folder that holds results, or a resume into the folder
of a run with another identity, is refused in one line.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from encircle_core.errors import ConfigError
from encircle_core.io import write_atomic, write_json_atomic

__all__ = ["ResultStore"]


class ResultStore:
    """The per-task result files of one run in ``out``.

    Parameters
    ----------
    out
        The run's folder.
    identity
        What makes two runs the same one (JSON values).
    names
        The file stem of each task's result, in task order (distinct).
    manifest, folder
        The identity's file name and the results' folder name, in ``out``.
    what, unit
        Words for the messages: the kind of run ("campaign") and of task ("runs").
    describe
        ``describe(key, value)``: how a differing identity entry reads in a message.
    """

    def __init__(self, out: Path, identity: dict[str, Any], names: Sequence[str], *,
                 manifest: str, folder: str, what: str, unit: str,
                 describe: Callable[[str, Any], str] | None = None) -> None:
        if len(set(names)) != len(names):
            raise ValueError("two tasks share a result file name")
        self.out, self.identity, self.names = Path(out), identity, list(names)
        self.manifest, self.folder, self.what, self.unit = manifest, folder, what, unit
        self.describe = describe or (lambda _key, value: json.dumps(value))
        self._manifest_written = False

    @property
    def results_dir(self) -> Path:
        return self.out / self.folder

    def earlier(self) -> dict[str, Any] | None:
        """The identity recorded in ``out`` by an earlier start, if any."""
        path = self.out / self.manifest
        if not path.is_file():
            return None
        try:
            return json.loads(path.read_text())["identity"]
        except (ValueError, KeyError, TypeError):
            raise ConfigError(f"{path} is not a {self.what} file (it has no readable "
                              "identity)") from None

    def check(self, resume: bool) -> None:
        """Refuse, in one line, to mix two runs in ``out``: ``--resume`` into a folder
        made with other arguments, or a fresh start into a folder that holds results."""
        old = self.earlier()
        if old is None:
            return
        if not resume:
            n = len(list(self.results_dir.glob("*.json"))) if self.results_dir.is_dir() else 0
            raise ConfigError(f"{self.out} already holds a {self.what} ({n} of its "
                              f"{self.unit} done): --resume continues it, or choose another "
                              "--out")
        diff = [k for k in self.identity if old.get(k) != self.identity[k]]
        if diff:
            what = "; ".join(f"{k} {self.describe(k, old.get(k))} there, "
                             f"{self.describe(k, self.identity[k])} here" for k in diff)
            raise ConfigError(f"--resume: {self.out} was made by a different {self.what} "
                              f"({what})")
        self._manifest_written = True

    def done(self) -> dict[int, Any]:
        """Task index -> the value saved for it, for every task already on disk."""
        out = {}
        for k, name in enumerate(self.names):
            path = self.results_dir / f"{name}.json"
            if path.is_file():
                out[k] = json.loads(path.read_text())
        return out

    def save(self, k: int, value: Any) -> None:
        """Write task ``k``'s value (the manifest first, once)."""
        if not self._manifest_written:
            write_json_atomic(self.out / self.manifest, {"identity": self.identity})
            self._manifest_written = True
        text = json.dumps(value, allow_nan=True) + "\n"
        write_atomic(self.results_dir / f"{self.names[k]}.json",
                     lambda fh: fh.write(text.encode()))
