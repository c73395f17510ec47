"""What a campaign keeps on disk as it goes, so that an interrupted one resumes.

``DIR/campaign.json`` holds the campaign's identity (:func:`identity`: the fault, the base
scenario's digest, levels, swept values, seeds, localization, tolerance and hold) and
``DIR/seeds/`` one small JSON per finished run (its ``results.csv`` row and wall-clock
seconds), each written atomically by the parent process as the run's result arrives. A
run killed at any moment therefore leaves only whole files. ``--resume`` reads them back
(:meth:`SeedStore.done`) and runs only the rest; the rows are the same Python values they
were (JSON keeps floats exactly), so ``results.csv`` comes out byte-identical to an
uninterrupted campaign's.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from analysis.campaign.runner import Task
from encircle_core.errors import ConfigError
from encircle_core.io import write_atomic, write_json_atomic

MANIFEST = "campaign.json"
SEEDS = "seeds"


def task_name(task: Task) -> str:
    """The file stem of ``task``'s result: level, swept value and seed (``repr`` of the
    floats, so that two different values never share a name)."""
    value = "" if task.sweep_value is None else f"_value{task.sweep_value!r}"
    return f"level{task.level!r}{value}_seed{task.seed}"


def identity(tasks: Sequence[Task]) -> dict[str, Any]:
    """What makes two campaigns the same one (every task field, the base by digest)."""
    t0 = tasks[0]
    base = json.dumps(t0.base, sort_keys=True, separators=(",", ":"))
    return {"fault": t0.fault, "base_sha256": hashlib.sha256(base.encode()).hexdigest(),
            "scenario": t0.base.get("name"), "duration_s": t0.base.get("duration"),
            "localization": t0.localization, "tol": t0.tol, "hold_s": t0.hold,
            "sweep_key": t0.sweep_key,
            "levels": sorted({t.level for t in tasks}),
            "sweep_values": sorted({t.sweep_value for t in tasks if t.sweep_value is not None}),
            "seeds": sorted({t.seed for t in tasks})}


def _describe(key: str, value: Any) -> str:
    if key == "seeds" and isinstance(value, list) and value == list(range(len(value))):
        return f"{len(value)} (0-{len(value) - 1})" if value else "none"
    if key == "base_sha256":
        return "another" if value else "none"
    return json.dumps(value)


class SeedStore:
    """The per-run result files of one campaign in ``out`` (module notes)."""

    def __init__(self, out: Path, tasks: Sequence[Task]) -> None:
        self.out, self.tasks = Path(out), list(tasks)
        self.identity = identity(self.tasks)
        self._manifest_written = False

    @property
    def seeds_dir(self) -> Path:
        return self.out / SEEDS

    def earlier(self) -> dict[str, Any] | None:
        """The identity recorded in ``out`` by an earlier start, if any."""
        path = self.out / MANIFEST
        if not path.is_file():
            return None
        try:
            return json.loads(path.read_text())["identity"]
        except (ValueError, KeyError, TypeError):
            raise ConfigError(f"{path} is not a campaign file (it has no readable "
                              "identity)") from None

    def check(self, resume: bool) -> None:
        """Refuse, in one line, to mix two campaigns in ``out``: ``--resume`` into a folder
        made with other arguments, or a fresh start into a folder that holds results."""
        old = self.earlier()
        if old is None:
            return
        if not resume:
            n = len(list(self.seeds_dir.glob("*.json"))) if self.seeds_dir.is_dir() else 0
            raise ConfigError(f"{self.out} already holds a campaign ({n} of its runs done): "
                              "--resume continues it, or choose another --out")
        diff = [k for k in self.identity if old.get(k) != self.identity[k]]
        if diff:
            what = "; ".join(f"{k} {_describe(k, old.get(k))} there, "
                             f"{_describe(k, self.identity[k])} here" for k in diff)
            raise ConfigError(f"--resume: {self.out} was made by a different campaign "
                              f"({what})")
        self._manifest_written = True

    def done(self) -> dict[int, tuple[dict[str, Any], float]]:
        """Task index -> (row, seconds) of every run already on disk."""
        out = {}
        for k, t in enumerate(self.tasks):
            path = self.seeds_dir / f"{task_name(t)}.json"
            if path.is_file():
                rec = json.loads(path.read_text())
                out[k] = (rec["row"], float(rec["seconds"]))
        return out

    def save(self, k: int, result: tuple[dict[str, Any], float]) -> None:
        """Write task ``k``'s result (the manifest first, once)."""
        if not self._manifest_written:
            write_json_atomic(self.out / MANIFEST, {"identity": self.identity})
            self._manifest_written = True
        row, seconds = result
        text = json.dumps({"row": row, "seconds": seconds}, allow_nan=True) + "\n"
        write_atomic(self.seeds_dir / f"{task_name(self.tasks[k])}.json",
                     lambda fh: fh.write(text.encode()))
