"""``run.npz`` and ``run.json`` (docs/architecture.md, "Run files"), written atomically."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from encircle_core.io import write_atomic, write_json_atomic

if TYPE_CHECKING:
    from encircle_core.sim.run_record import RunRecord


#: The unit of every ``run.npz`` array (of each component, for the last axis of
#: ``pose``, ``est_polar``, ``ref`` and ``cmd``); ``run.json`` carries it as ``units``.
ARRAY_UNITS = {
    "t": "s",
    "pose": "m, m, rad",
    "active": "bool",
    "target": "m, m",
    "est_polar": "m, rad, rad",
    "ref": "m, rad",
    "cmd": "m/s, rad/s",
    "Omega_r": "rad/s",
    "hypotheses": "count",
}


def array_units(arrays: dict[str, NDArray[Any]]) -> dict[str, str]:
    """``{array: unit}`` for every array of a run.

    Raises
    ------
    KeyError
        Naming the arrays :data:`ARRAY_UNITS` has no unit for (a new array needs one).
    """
    missing = sorted(set(arrays) - set(ARRAY_UNITS))
    if missing:
        raise KeyError(f"no unit for the run array(s) {', '.join(missing)}: add them to "
                       "encircle_core.sim.runfile.ARRAY_UNITS")
    return {k: ARRAY_UNITS[k] for k in arrays}


def run_json(run: RunRecord) -> dict[str, Any]:
    """The facts of a run: scenario as run, seed, localization, robot ids, events, metrics,
    the verdict (:func:`encircle_core.sim.metrics_verdict.run_verdict`) and the arrays'
    shapes and units."""
    return {
        "scenario": run.scenario.model_dump(mode="json"),
        "seed": run.seed,
        "localization": run.localization,
        "robot_ids": run.ids,
        "duration": float(run.arrays["t"][-1]),
        "events": run.events,
        "metrics": run.metrics,
        "verdict": run.verdict,
        "arrays": {k: list(v.shape) for k, v in run.arrays.items()},
        "units": array_units(run.arrays),
    }


def save_run(run: RunRecord, out_dir: str | Path) -> tuple[Path, Path]:
    """Write ``out_dir/run.npz`` and ``out_dir/run.json``; returns their paths."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        from encircle_core.errors import ConfigError

        raise ConfigError(f"output folder {str(out)!r} exists and is not a directory")
    npz = write_atomic(out / "run.npz", lambda fh: np.savez_compressed(fh, **run.arrays))
    js = write_json_atomic(out / "run.json", run_json(run))
    return npz, js


def read_run(run_dir: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read back ``run.npz`` arrays and ``run.json`` (see
    :func:`encircle_core.sim.run.load_run` for a :class:`Run`)."""
    d = Path(run_dir)
    with np.load(d / "run.npz") as z:
        arrays = {k: z[k] for k in z.files}
    return arrays, json.loads((d / "run.json").read_text())


def empty_arrays(steps: int, every: int, dt: float, N: int) -> dict[str, NDArray[Any]]:
    """The arrays of ``run.npz`` before a run of ``steps`` control periods of ``dt``
    recording every ``every``-th (docs/architecture.md, "Run files"): NaN where a robot is
    absent or has no estimate, ``active`` False."""
    rec = np.arange(0, steps + 1, every)
    Tn = len(rec)
    return {
        "t": rec * dt,
        "pose": np.full((Tn, N, 3), np.nan),
        "active": np.zeros((Tn, N), dtype=bool),
        "target": np.zeros((Tn, 2)),
        "est_polar": np.full((Tn, N, 3), np.nan),
        "ref": np.full((Tn, N, 2), np.nan),
        "cmd": np.full((Tn, N, 2), np.nan),
        "Omega_r": np.full((Tn, N), np.nan),
        "hypotheses": np.full((Tn, N), np.nan),
    }

