"""Gain design for the encirclement loop (docs/architecture.md): the closed loop of a
scenario's first stretch transcribed with casadi (:mod:`.model`), multiple shooting and
IPOPT (:mod:`.optimize`), settle times of simulated runs (:mod:`.settle`), gains files
(:mod:`.gainsfile`), validation by simulation (:mod:`.validate`), the linear analyses
with python-control (:mod:`.linear`) and the figures (:mod:`.figures`).

Names load on first use, so that ``import analysis.design`` does not import casadi.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS: dict[str, str] = {
    "DesignError": "analysis.design.optimize",
    "DesignOptions": "analysis.design.optimize",
    "DesignResult": "analysis.design.optimize",
    "design_gains": "analysis.design.optimize",
    "load_gains": "analysis.design.gainsfile",
    "save_gains": "analysis.design.gainsfile",
    "settle_time": "analysis.design.settle",
    "settle_times": "analysis.design.settle",
    "formation_errors": "analysis.design.settle",
    "peak_wheel_speed": "analysis.design.settle",
    "compare_gains": "analysis.design.validate",
    "validation_summary": "analysis.design.validate",
    "plot_formation_errors": "analysis.design.figures",
    "plot_wheel_speeds": "analysis.design.figures",
    "plot_pole_map": "analysis.design.figures",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'analysis.design' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value
