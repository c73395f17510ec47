"""Steady-state metrics of a run (Fig. 5): consecutive distances, distance to the target
and angular speed about it, over the last ``window`` seconds before each event and at the
end, against the values the paper expects for the n robots then active."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.geometry import TWO_PI

if TYPE_CHECKING:
    from encircle_core.sim.run_record import RunRecord

__all__ = ["expected_angular_speed", "formation_series", "run_metrics", "steady_windows"]


def formation_series(
    t: NDArray[np.float64], pose: NDArray[np.float64], active: NDArray[np.bool_],
    target: NDArray[np.float64],
) -> dict[str, NDArray[np.float64]]:
    """Per-sample Fig. 5 quantities, NaN where a robot is absent.

    Returns ``rho`` (T, N) distance to the target, ``phase_rate`` (T, N) angular speed
    about the target (central differences of the unwrapped phase), and ``gap_dist``
    (T, N) the distance from each robot to its successor in the cyclic phase order.
    """
    rel = pose[..., :2] - target[:, None, :]
    rho = np.hypot(rel[..., 0], rel[..., 1])
    phase = np.arctan2(rel[..., 1], rel[..., 0])
    rate = np.full(rho.shape, np.nan)
    both = active[2:] & active[:-2] & active[1:-1]
    dphi = np.angle(np.exp(1j * (phase[2:] - phase[:-2])))
    rate[1:-1] = np.where(both, dphi / (t[2:] - t[:-2])[:, None], np.nan)
    # every sample at once: the active robots sorted by phase (stably, so by index on a
    # tie) fill the first n_k columns of ``order``; each one's successor is the next column
    n_on = active.sum(axis=1)
    order = np.argsort(np.where(active, np.mod(phase, TWO_PI), np.inf), axis=1, kind="stable")
    col = np.arange(active.shape[1])
    nxt = np.take_along_axis(order, (col + 1) % np.maximum(n_on, 1)[:, None], axis=1)
    xy = pose[..., :2]
    d = np.linalg.norm(np.take_along_axis(xy, nxt[..., None], axis=1)
                       - np.take_along_axis(xy, order[..., None], axis=1), axis=-1)
    keep = (col < n_on[:, None]) & (n_on >= 2)[:, None]
    gap = np.full(rho.shape, np.nan)
    rows = np.broadcast_to(np.arange(len(t))[:, None], order.shape)
    gap[rows[keep], order[keep]] = d[keep]
    return {"rho": rho, "phase_rate": rate, "gap_dist": gap}


def expected_angular_speed(run: RunRecord, n: int, k: int) -> float:
    """The angular speed the paper predicts for the n robots active at sample k.

    Version 1: Omega. Version 2: 2 pi / (n s). Version 3: the average of Omega_i^r + xi_i,
    which the flow keeps constant between events (it is xi_bar when all Omega_i^r start at
    0 together, as in Prop. 3).
    """
    p = run.scenario.planner
    if p.version == 1:
        return float(p.Omega)
    if p.version == 2:
        return TWO_PI / (n * p.s)
    a = run.arrays
    on = a["active"][k]
    return float(np.mean(a["Omega_r"][k, on] + run.forcing[on]))


def steady_windows(t: NDArray[np.float64], event_times: list[float],
                   window: float) -> list[NDArray[np.int64]]:
    """Sample indices of the steady-state windows: the last ``window`` seconds of each
    stretch between events, and of the stretch after the last one.

    A window never straddles an event: it holds only samples strictly after the previous
    event and strictly before the next one (the last stretch includes the final sample).
    A stretch shorter than ``window`` is not at a steady state and gives no window; so a
    run that stops at an event reports nothing after it.
    """
    cuts = sorted({float(e) for e in event_times if t[0] < e <= t[-1]})
    starts = [float(t[0]), *cuts]
    ends = [*cuts, float(t[-1])]
    out = []
    for i, (start, end) in enumerate(zip(starts, ends, strict=True)):
        if end - start < window - 1e-9:
            continue
        after = t >= start if i == 0 else t > start + 1e-9
        before = t <= end if i == len(cuts) else t < end - 1e-9
        sel = after & before & (t >= end - window)
        ks = np.flatnonzero(sel)
        if len(ks) >= 3:
            out.append(ks)
    return out


def run_metrics(run: RunRecord, window: float = 30.0) -> dict[str, Any]:
    """Relative errors of the Fig. 5 quantities in each steady-state window
    (:func:`steady_windows`)."""
    a = run.arrays
    series = formation_series(a["t"], a["pose"], a["active"], a["target"])
    R = run.scenario.planner.R
    t = a["t"]
    windows = []
    for ks in steady_windows(t, [e["time"] for e in run.events], window):
        k_last = ks[-1]
        n = int(a["active"][k_last].sum())
        entry: dict[str, Any] = {"start": float(t[ks[0]]), "end": float(t[k_last]), "n": n}
        rho = series["rho"][ks][:, a["active"][k_last]]
        entry["target_distance_expected"] = R
        entry["target_distance_max_rel_err"] = float(np.nanmax(np.abs(rho - R)) / R)
        if n >= 2:
            want = 2 * R * np.sin(np.pi / n)
            gap = series["gap_dist"][ks][:, a["active"][k_last]]
            entry["consecutive_distance_expected"] = want
            entry["consecutive_distance_max_rel_err"] = float(
                np.nanmax(np.abs(gap - want)) / want)
        rate = series["phase_rate"][ks][:, a["active"][k_last]]
        want_w = expected_angular_speed(run, n, k_last)
        entry["angular_speed_expected"] = want_w
        entry["angular_speed_max_rel_err"] = float(np.nanmax(np.abs(rate - want_w))
                                                   / abs(want_w))
        windows.append(entry)
    return {"window_seconds": window, "windows": windows}
