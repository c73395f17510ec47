"""What a campaign keeps on disk as it goes, so that an interrupted one resumes.

``DIR/campaign.json`` holds the campaign's identity (:func:`identity`: the fault, the base
scenario's digest, levels, swept values, seeds, localization, tolerance and hold) and
``DIR/seeds/`` one small JSON per finished run (its ``results.csv`` row and wall-clock
seconds), each written atomically by the parent process as the run's result arrives. A
run killed at any moment therefore leaves only whole files. ``--resume`` reads them back
(:meth:`SeedStore.done`) and runs only the rest; the rows are the same Python values they
were (JSON keeps floats exactly), so ``results.csv`` comes out byte-identical to an
uninterrupted campaign's. The store itself is :class:`analysis.result_store.ResultStore`.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from analysis.campaign.runner import Task
from analysis.result_store import ResultStore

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


class SeedStore(ResultStore):
    """The per-run result files of one campaign in ``out`` (module notes): each a run's
    ``(row, seconds)``."""

    def __init__(self, out: Path, tasks: Sequence[Task]) -> None:
        self.tasks = list(tasks)
        super().__init__(out, identity(self.tasks), [task_name(t) for t in self.tasks],
                         manifest=MANIFEST, folder=SEEDS, what="campaign", unit="runs",
                         describe=_describe)

    @property
    def seeds_dir(self) -> Path:
        return self.results_dir

    def done(self) -> dict[int, tuple[dict[str, Any], float]]:
        """Task index -> (row, seconds) of every run already on disk."""
        return {k: (rec["row"], float(rec["seconds"])) for k, rec in super().done().items()}

    def save(self, k: int, result: tuple[dict[str, Any], float]) -> None:
        """Write task ``k``'s result (the manifest first, once)."""
        row, seconds = result
        super().save(k, {"row": row, "seconds": seconds})
