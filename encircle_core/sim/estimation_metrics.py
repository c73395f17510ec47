"""Estimation metrics of a run: how far each robot's own estimate of its polar state about
the target (``est_polar``) is from the truth, per steady-state window and over the run."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.geometry import polar_of_pose, wrap_angle

if TYPE_CHECKING:
    from encircle_core.sim.run import Run

__all__ = ["estimation_errors", "localization_metrics"]


def estimation_errors(arrays: dict[str, NDArray[Any]]
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Errors ``(T, N)`` of ``est_polar``'s rho [m] and phi [rad, wrapped] against the truth.

    NaN where a robot is absent or has no estimate. The truth is the polar state about the
    target in the world frame, which is the target frame (the target's heading is 0, see
    :mod:`encircle_core.sim.agent`).
    """
    truth = polar_of_pose(arrays["pose"], arrays["target"][:, None, :])
    est = arrays["est_polar"]
    return est[..., 0] - truth[..., 0], wrap_angle(est[..., 2] - truth[..., 2])


def localization_metrics(run: Run, window: float = 30.0) -> dict[str, Any]:
    """Estimation errors of rho and phi per steady-state window and over the whole run.

    Parameters
    ----------
    run
        A :class:`~encircle_core.sim.run.Run` whose ``metrics["windows"]`` are set.
    window
        Window length [s] (as in :func:`~encircle_core.sim.metrics.run_metrics`).

    Returns
    -------
    ``{"mode", "windows": [{"start", "end", "rho_max_abs_err", "rho_rms_err",
    "phi_max_abs_err", "phi_rms_err"}], "whole_run": {...}, "first_estimate_time":
    {robot id: s or None}}``; errors in m and rad over the samples with an estimate.
    """
    a = run.arrays
    t = a["t"]
    e_rho, e_phi = estimation_errors(a)

    def stats(sel: NDArray[np.bool_]) -> dict[str, float | None]:
        r, p = e_rho[sel], e_phi[sel]
        ok = np.isfinite(r) & np.isfinite(p)
        if not ok.any():
            return {"rho_max_abs_err": None, "rho_rms_err": None,
                    "phi_max_abs_err": None, "phi_rms_err": None}
        r, p = r[ok], p[ok]
        return {"rho_max_abs_err": float(np.max(np.abs(r))),
                "rho_rms_err": float(np.sqrt(np.mean(r**2))),
                "phi_max_abs_err": float(np.max(np.abs(p))),
                "phi_rms_err": float(np.sqrt(np.mean(p**2)))}

    windows = []
    for w in run.metrics.get("windows", []):
        sel = (t >= w["start"]) & (t <= w["end"])
        windows.append({"start": w["start"], "end": w["end"], **stats(sel)})
    has = np.isfinite(a["est_polar"][..., 0])
    first = {}
    for c, rid in enumerate(run.ids):
        k = np.flatnonzero(has[:, c])
        first[str(rid)] = float(t[k[0]]) if len(k) else None
    return {"mode": run.localization, "window_seconds": window, "windows": windows,
            "whole_run": stats(np.ones(len(t), dtype=bool)), "first_estimate_time": first}
