"""A finished run: the arrays of ``run.npz`` and the facts of ``run.json``
(docs/architecture.md, "Run files"), with saving and loading."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from encircle_core.errors import ConfigError
from encircle_core.sim import runfile
from encircle_core.sim.run_record import RunRecord
from encircle_core.sim.scenario import scenario_from_dict

__all__ = ["Run", "load_run"]


class Run(RunRecord):
    """A finished run: the data of :class:`~encircle_core.sim.run_record.RunRecord`
    (scenario as run, seed, localization, ids, forcing, arrays, events, metrics, verdict),
    judged, saved and printed."""

    def judge(self, tolerances: dict[str, float] | None = None) -> dict[str, Any]:
        """Set and return :attr:`verdict` with ``tolerances`` (relative, by quantity)
        replacing the localization mode's defaults."""
        from encircle_core.sim.metrics_verdict import run_verdict

        self.verdict = run_verdict(self, tolerances)
        return self.verdict

    def __repr__(self) -> str:
        """Two lines: what was run, and the arrays' shapes (not their values)."""
        sc = self.scenario
        shapes = ", ".join(f"{k} {v.shape}" for k, v in self.arrays.items())
        ids = f" {self.ids}" if len(self.ids) <= 10 else ""
        return (f"Run({sc.name!r}: {len(self.ids)} robots{ids}, {sc.duration:g} s, "
                f"localization {self.localization!r}, seed {self.seed}, {len(self.events)} "
                f"events, {len(self.metrics.get('windows', []))} steady windows)\n"
                f"  arrays: {shapes}")

    def save(self, out_dir: str | Path) -> tuple[Path, Path]:
        """Write ``out_dir/run.npz`` and ``out_dir/run.json`` atomically; return the paths."""
        return runfile.save_run(self, out_dir)

    def to_json(self) -> dict[str, Any]:
        """The content of ``run.json``."""
        return runfile.run_json(self)


def load_run(run_dir: str | Path) -> Run:
    """Read a run written by :meth:`Run.save` (or ``encircle simulate``) back.

    Raises
    ------
    ConfigError
        When ``run_dir`` holds no ``run.npz`` and ``run.json``, or they do not describe a run.
    """
    d = Path(run_dir)
    if not (d / "run.npz").is_file() or not (d / "run.json").is_file():
        raise ConfigError(f"{str(d)!r} holds no run.npz and run.json")
    arrays, info = runfile.read_run(d)
    try:
        scenario = scenario_from_dict(info["scenario"], origin=f"{d}/run.json")
        ids = [int(i) for i in info["robot_ids"]]
        forcing = np.array([scenario.planner.forcing.get(i, 0.0) for i in ids], dtype=float)
        return Run(scenario, int(info["seed"]), str(info["localization"]), ids, forcing,
                   arrays, list(info.get("events", [])), dict(info.get("metrics", {})),
                   dict(info.get("verdict", {})))
    except KeyError as exc:
        raise ConfigError(f"{d}/run.json lacks the key {exc.args[0]!r}") from None
