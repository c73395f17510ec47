"""Gain design for the encirclement loop (docs/architecture.md): the closed loop of a
scenario's first stretch transcribed with casadi (:mod:`.model`), multiple shooting and
IPOPT (:mod:`.optimize`), settle times of simulated runs (:mod:`.settle`), gains files
(:mod:`.gainsfile`), validation by simulation (:mod:`.validate`), the linear analyses
with python-control (:mod:`.linear`) and the figures (:mod:`.figures`).

Example (what ``encircle design paper-fig4 --quick`` and a notebook do)::

    import encircle_core as ec
    from analysis.design import (DesignOptions, compare_gains, design_gains,
                                 plot_formation_errors, validation_summary)
    sc = ec.load_scenario("paper-fig4")
    res = design_gains(sc, DesignOptions.quick(sc))   # res.gains, res.solver, res.predicted
    runs = compare_gains(sc, res.gains)                # ideal, up to the first event
    validation_summary(runs)["designed"]["settle_time"]
    plot_formation_errors(runs, "out/design-errors.png")

Names load on first use, so that ``import analysis.design`` does not import casadi.
"""

from __future__ import annotations

from encircle_core.lazy import lazy_exports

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

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
