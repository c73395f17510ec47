"""Figures of a run: trajectories with snapshots (Figs. 3, 4, 6) and the Fig. 5 panels."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402

from encircle_core.errors import ConfigError  # noqa: E402
from encircle_core.io import write_atomic  # noqa: E402
from encircle_core.sim.metrics import formation_series  # noqa: E402
from encircle_core.sim.run import Run  # noqa: E402
from encircle_core.sim.runfile import read_run  # noqa: E402


def _robot_marker(ax: Any, x: float, y: float, th: float, size: float, color: Any) -> None:
    pts = np.array([[1.0, 0.0], [-0.6, 0.55], [-0.6, -0.55]]) * size
    c, s = np.cos(th), np.sin(th)
    rot = pts @ np.array([[c, s], [-s, c]])
    ax.add_patch(Polygon(rot + [x, y], closed=True, fc=color, ec="k", lw=0.5, zorder=3))


def snapshot_times(t: np.ndarray, events: list[dict[str, Any]], count: int = 6) -> list[float]:
    """Snapshot instants: just before each event and at the end, or ``count`` equispaced
    instants for a run without events (Fig. 3)."""
    if not events:
        return list(np.linspace(t[0], t[-1], count))
    times = [t[0]] + [e["time"] - (t[1] - t[0]) for e in events if e["time"] > t[0]]
    return sorted(set(times + [float(t[-1])]))


def plot_trajectories(arrays: dict[str, np.ndarray], info: dict[str, Any], path: Path,
                      dpi: int = 120) -> Path:
    """Trajectories of every robot, the target, the circle of radius R, and numbered
    snapshots of the robots' poses (a PNG of 6.4 x 6 inches at ``dpi``)."""
    t, pose, active, target = arrays["t"], arrays["pose"], arrays["active"], arrays["target"]
    R = info["scenario"]["planner"]["R"]
    ids = info["robot_ids"]
    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    colors = plt.cm.tab10(np.arange(len(ids)) % 10)
    for j, rid in enumerate(ids):
        ax.plot(pose[:, j, 0], pose[:, j, 1], "-", color=colors[j], lw=1.0,
                label=f"robot {rid}")
    ax.plot(target[:, 0], target[:, 1], "-", color="red", lw=1.0, alpha=0.6)
    span = np.nanmax(np.abs(pose[..., :2] - target[:, None, :])) if np.any(active) else 1.0
    size = 0.04 * max(span, R)
    for num, ts in enumerate(snapshot_times(t, info["events"]), start=1):
        k = int(np.argmin(np.abs(t - ts)))
        for j in np.flatnonzero(active[k]):
            x, y, th = pose[k, j]
            _robot_marker(ax, x, y, th, size, colors[j])
            ax.annotate(str(num), (x, y), xytext=(4, 4), textcoords="offset points",
                        fontsize=7)
        ax.add_patch(Circle(target[k], 0.3 * size, color="red", zorder=4))
    ax.add_patch(Circle(target[-1], R, fill=False, ls="--", color="0.5", lw=0.8))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{info['scenario']['name']}: trajectories, snapshots 1..N")
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3)
    return _save(fig, path, dpi)


def plot_fig5(arrays: dict[str, np.ndarray], info: dict[str, Any], path: Path) -> Path:
    """Fig. 5: distances between consecutive robots, distances to the target, angular
    speeds, with the expected values of the current team size dashed."""
    t = arrays["t"]
    s = formation_series(t, arrays["pose"], arrays["active"], arrays["target"])
    planner = info["scenario"]["planner"]
    R = planner["R"]
    n = arrays["active"].sum(axis=1)
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 7.5), sharex=True)
    for j in range(arrays["pose"].shape[1]):
        axes[0].plot(t, s["gap_dist"][:, j], lw=0.9)
        axes[1].plot(t, s["rho"][:, j], lw=0.9)
        axes[2].plot(t, s["phase_rate"][:, j], lw=0.9)
    with np.errstate(divide="ignore", invalid="ignore"):
        want_gap = np.where(n >= 2, 2 * R * np.sin(np.pi / np.maximum(n, 1)), np.nan)
    axes[0].plot(t, want_gap, "k--", lw=0.8, label="2R sin(pi/n)")
    axes[1].axhline(R, color="k", ls="--", lw=0.8, label="R")
    if planner["version"] == 1:
        axes[2].axhline(planner["Omega"], color="k", ls="--", lw=0.8, label="Omega")
    elif planner["version"] == 2:
        axes[2].plot(t, 2 * np.pi / (np.maximum(n, 1) * planner["s"]), "k--", lw=0.8,
                     label="2 pi/(n s)")
    for ev in info["events"]:
        for ax in axes:
            ax.axvline(ev["time"], color="0.6", lw=0.6, ls=":")
    axes[0].set_ylabel("consecutive [m]")
    axes[1].set_ylabel("to target [m]")
    axes[2].set_ylabel("angular speed [rad/s]")
    axes[2].set_xlabel("t [s]")
    w = arrays["phase_rate"] if "phase_rate" in arrays else s["phase_rate"]
    finite = w[np.isfinite(w)]
    if finite.size:
        lo, hi = np.percentile(finite, [1, 99])
        pad = 0.2 * (hi - lo + 1e-3)
        axes[2].set_ylim(lo - pad, hi + pad)
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    fig.suptitle(f"{info['scenario']['name']}: Fig. 5 quantities")
    return _save(fig, path)


def _save(fig: Any, path: Path, dpi: int = 120) -> Path:
    fig.tight_layout()
    write_atomic(path, lambda fh: fig.savefig(fh, format="png", dpi=dpi))
    plt.close(fig)
    return path


def plot_estimation(arrays: dict[str, np.ndarray], info: dict[str, Any], path: Path) -> Path:
    """The on-board estimates against the truth, per robot: the errors of rho [cm], gamma
    [deg] and of the phase difference to the successor in the ring [deg] (what the planner
    acts on), NaN before a robot's first fix (marked by a triangle at the time to it); and
    how many hypotheses its multi-EKFs hold in all (``hypotheses`` of the run, when
    recorded); events dotted."""
    from encircle_core.control.geometry import polar_of_pose, wrap_angle

    t = arrays["t"]
    truth = polar_of_pose(arrays["pose"], arrays["target"][:, None, :])
    est = arrays["est_polar"]
    e_rho = 100 * (est[..., 0] - truth[..., 0])
    e_gamma = np.degrees(wrap_angle(est[..., 1] - truth[..., 1]))
    e_gap = np.full_like(e_rho, np.nan)
    for k in range(len(t)):
        on = np.flatnonzero(arrays["active"][k] & np.isfinite(est[k, :, 2]))
        if len(on) < 2:
            continue
        order = on[np.argsort(np.mod(truth[k, on, 2], 2 * np.pi), kind="stable")]
        nxt = np.roll(order, -1)
        d_est = wrap_angle(est[k, nxt, 2] - est[k, order, 2])
        d_true = wrap_angle(truth[k, nxt, 2] - truth[k, order, 2])
        e_gap[k, order] = np.degrees(wrap_angle(d_est - d_true))
    hyps = arrays.get("hypotheses")
    series = [e_rho, e_gamma, e_gap]
    labels = ["rho error [cm]", "gamma error [deg]", "phase-difference error [deg]"]
    if hyps is not None and np.isfinite(hyps).any():
        series.append(hyps)
        labels.append("hypotheses held")
    fig, axes = plt.subplots(len(series), 1, figsize=(7.0, 2.3 * len(series)), sharex=True)
    ids = info.get("robot_ids", list(range(arrays["pose"].shape[1])))
    first = info.get("metrics", {}).get("localization", {}).get("first_estimate_time", {})
    for j in range(arrays["pose"].shape[1]):
        lines = [ax.plot(t, e[:, j], lw=0.7, label=f"robot {ids[j]}")[0]
                 for ax, e in zip(axes, series, strict=True)]
        t_fix = first.get(str(ids[j]))
        if t_fix is not None:
            axes[0].plot([t_fix], [0.0], marker="v", ms=6, color=lines[0].get_color(),
                         ls="none")
    for ev in info["events"]:
        for ax in axes:
            ax.axvline(ev["time"], color="0.6", lw=0.6, ls=":")
    for k, (ax, label) in enumerate(zip(axes, labels, strict=True)):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if k < 3:
            ax.set_yscale("symlog", linthresh=0.1)
    axes[0].legend(fontsize=7, loc="upper right", ncol=2)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{info['scenario']['name']}: on-board estimates against the truth "
                 f"({info.get('localization', '')}; triangle: first fix)")
    return _save(fig, path)


def plot_run(run: Run | str | Path, out: str | Path | None = None) -> list[Path]:
    """Write ``trajectories.png`` and ``fig5.png`` of a run.

    Parameters
    ----------
    run
        A :class:`encircle_core.Run`, or a folder written by ``Run.save`` /
        ``encircle simulate``.
    out
        Folder for the figures; by default the run's folder (required for a ``Run``).

    Returns
    -------
    list of Path
        The figures written.
    """
    if isinstance(run, Run):
        if out is None:
            raise ConfigError("plot_run needs an output folder for a Run held in memory")
        arrays, info = run.arrays, run.to_json()
    else:
        arrays, info = read_run(run)
        out = out or run
    out = Path(out)
    return [plot_trajectories(arrays, info, out / "trajectories.png"),
            plot_fig5(arrays, info, out / "fig5.png")]
