"""Laser figures: one scan with its detections; detection statistics (Pd, NEES).

Both functions write a PNG with the Agg backend and return the numbers they plot, so that
the report can quote them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Ellipse  # noqa: E402
from scipy.stats import chi2  # noqa: E402

from encircle_core.sensing import (  # noqa: E402
    LaserParams,
    MarkerParams,
    add_noise,
    box_walls,
    detect,
    marker_trials,
    nees_test,
    rate_by_bin,
    scene_segments,
    true_ranges,
)
from encircle_core.sensing.scene import KIND_MARKER, KIND_POST  # noqa: E402


def _example_scene() -> tuple[np.ndarray, Any]:
    phase = np.deg2rad([200.0, 275.0, 350.0, 60.0, 130.0])
    poses = np.column_stack([0.5 * np.cos(phase), 0.5 * np.sin(phase), phase + np.pi / 2])
    carriers = np.vstack([poses, [[0.0, 0.0, 0.4]]])  # the target carries a marker too
    posts = np.array([[0.9, 0.55], [-1.1, -0.6], [0.3, 1.35]])
    scene = scene_segments(carriers, MarkerParams(), walls=box_walls(-1.6, -1.3, 1.8, 1.6),
                           posts=posts, post_side=np.array([0.08, 0.05, 0.3]))
    return poses, scene


def _ellipse(ax: Any, centre: np.ndarray, cov: np.ndarray, scale: float, **kw: Any) -> None:
    w, v = np.linalg.eigh(cov)
    ang = np.degrees(np.arctan2(v[1, 1], v[0, 1]))
    ax.add_patch(Ellipse(centre, 2 * scale * np.sqrt(w[1]), 2 * scale * np.sqrt(w[0]),
                         angle=ang, **kw))


def plot_scan(path: str | Path, rng: np.random.Generator | None = None,
              robot: int = 0) -> dict[str, Any]:
    """Figure of one robot's scan in a scene with robots, target, posts and walls.

    Parameters
    ----------
    path
        PNG to write.
    rng
        Random generator (default seeded 0).
    robot
        Which of the five robots scans.

    Returns
    -------
    ``{"n_detections", "n_markers_in_view", "points", "covs"}`` (points in world frame).
    """
    rng = rng if rng is not None else np.random.default_rng(0)
    laser = LaserParams()
    poses, scene = _example_scene()
    pose = poses[robot:robot + 1]
    ranges = add_noise(true_ranges(pose, scene, laser, owners=[robot]), laser, rng)[0]
    det = detect(ranges[None], laser)[0]
    c, s = np.cos(pose[0, 2]), np.sin(pose[0, 2])
    rot = np.array([[c, -s], [s, c]])
    world_pts = det.points @ rot.T + pose[0, :2]
    world_covs = rot @ det.covs @ rot.T
    ok = np.isfinite(ranges)
    ang = pose[0, 2] + laser.beam_angles
    hits = pose[0, :2] + ranges[ok, None] * np.column_stack([np.cos(ang[ok]), np.sin(ang[ok])])

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 5.6),
                                  gridspec_kw={"width_ratios": [1.15, 1]})
    for seg, kind in zip(scene.segments, scene.kind, strict=True):
        col = "tab:blue" if kind == KIND_MARKER else ("tab:brown" if kind == KIND_POST
                                                      else "0.4")
        ax.plot(seg[:, 0], seg[:, 1], color=col, lw=2.0 if kind != 1 else 1.2)
    fov = np.linspace(-laser.fov / 2, laser.fov / 2, 100) + pose[0, 2]
    ax.fill(np.r_[pose[0, 0], pose[0, 0] + laser.max_range * np.cos(fov)],
            np.r_[pose[0, 1], pose[0, 1] + laser.max_range * np.sin(fov)],
            color="gold", alpha=0.08, label="D_p (2 m, 240 deg)")
    ax.plot(hits[:, 0], hits[:, 1], ".", ms=1.5, color="tab:red", label="laser returns")
    for j, p in enumerate(poses):
        ax.add_patch(plt.Circle(p[:2], 0.065, fill=False, color="tab:green", lw=1,
                                ls="-" if j == robot else "--"))
        ax.annotate("", p[:2] + 0.12 * np.array([np.cos(p[2]), np.sin(p[2])]), p[:2],
                    arrowprops={"arrowstyle": "->", "color": "tab:green"})
        ax.text(p[0] + 0.07, p[1] + 0.07, f"R{j}", fontsize=8, color="tab:green")
    ax.plot(0.0, 0.0, "k*", ms=8, label="target (same marker)")
    ax.plot(world_pts[:, 0], world_pts[:, 1], "o", mfc="none", mec="k", ms=9,
            label=f"detections ({len(world_pts)}, anonymous)")
    for p, cv in zip(world_pts, world_covs, strict=True):
        _ellipse(ax, p, cv, 3.0 * 10, fill=False, color="k", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlim(-1.75, 1.95)
    ax.set_ylim(-1.45, 1.75)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"Scan of robot R{robot}: markers blue, posts brown\n"
                 "(ellipses: 3 sigma, drawn 10x enlarged)", fontsize=10)
    ax.legend(loc="lower left", fontsize=7, framealpha=0.9)

    deg = np.rad2deg(laser.beam_angles)
    ax2.plot(deg, np.where(np.isfinite(ranges), ranges, np.nan), ".", ms=2, color="tab:red",
             label="range")
    ax2.plot(deg[np.isposinf(ranges)], np.full(np.isposinf(ranges).sum(), laser.max_range),
             "|", ms=3, color="0.6", label="no return (inf)")
    ax2.plot(deg[np.isnan(ranges)], np.zeros(np.isnan(ranges).sum()) + 0.05, "x", ms=3,
             color="tab:purple", label="dropout (nan)")
    db = np.rad2deg(np.arctan2(det.points[:, 1], det.points[:, 0]))
    ax2.plot(db, np.hypot(det.points[:, 0], det.points[:, 1]), "o", mfc="none", mec="k",
             ms=9, label="detections")
    ax2.set_xlabel("beam angle in robot frame [deg]")
    ax2.set_ylabel("range [m]")
    ax2.set_ylim(0, laser.max_range + 0.15)
    ax2.set_xlim(-125, 125)
    ax2.set_title("Same scan, range vs beam angle (683 beams)", fontsize=10)
    ax2.legend(loc="lower right", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)
    in_view = laser.perception_set().contains(
        (scene.marker_centres - pose[0, :2]) @ rot)
    in_view[robot] = False
    return {"n_detections": int(len(world_pts)), "n_markers_in_view": int(in_view.sum()),
            "points": world_pts, "covs": world_covs}


def detection_statistics_figure(path: str | Path, rng: np.random.Generator,
                                n: int = 6000) -> dict[str, Any]:
    """Pd vs range, Pd vs viewing angle, and the NEES of the reported covariances.

    Parameters
    ----------
    path
        PNG to write.
    rng
        Random generator.
    n
        Number of single-marker trials (uniform range 0.1-2.2 m, viewing angle 0-90 deg,
        bearing within the field of view).

    Returns
    -------
    Dict with the binned Pd's, ``nees_all`` and ``nees_80`` (:class:`NeesResult` as dicts,
    over all detections and over viewing angles up to 80 deg) and along/across errors.
    """
    rho = rng.uniform(0.1, 2.2, n)
    psi = rng.uniform(0.0, np.pi / 2, n)
    bearing = rng.uniform(-2.05, 2.05, n)
    res = marker_trials(rho, psi, bearing, rng)
    r_edges = np.arange(0.1, 2.21, 0.1)
    a_edges = np.deg2rad(np.arange(0, 91, 5))
    inner = rho <= 1.8
    pd_r, n_r = rate_by_bin(rho, res.detected, r_edges)
    pd_a, n_a = rate_by_bin(psi[inner], res.detected[inner], a_edges)
    nees_all = nees_test(res.errors, res.covs)
    m80 = psi <= np.deg2rad(80)
    nees_80 = nees_test(res.errors[m80], res.covs[m80])
    ok = res.detected
    e, c = res.errors[ok], res.covs[ok]
    nees = np.einsum("ki,ki->k", e, np.linalg.solve(c, e[..., None])[..., 0])
    u = res.truth[ok] / np.hypot(*res.truth[ok].T)[:, None]
    v = np.column_stack([-u[:, 1], u[:, 0]])
    along, across = np.einsum("ki,ki->k", e, u), np.einsum("ki,ki->k", e, v)

    fig, axs = plt.subplots(1, 3, figsize=(14, 4.2))
    mid_r = 0.5 * (r_edges[1:] + r_edges[:-1])
    axs[0].plot(mid_r, pd_r, "o-")
    axs[0].axvline(2.0, color="0.5", ls=":", label="max range 2 m")
    axs[0].set_xlabel("marker range [m]")
    axs[0].set_ylabel("probability of detection")
    axs[0].set_title("Pd vs range (viewing angle uniform 0-90 deg)", fontsize=10)
    axs[0].set_ylim(-0.02, 1.02)
    axs[0].legend(fontsize=8)
    mid_a = np.rad2deg(0.5 * (a_edges[1:] + a_edges[:-1]))
    axs[1].plot(mid_a, pd_a, "o-")
    axs[1].axvline(80, color="0.5", ls=":", label="max incidence 80 deg")
    axs[1].set_xlabel("viewing angle (0 = face-on) [deg]")
    axs[1].set_ylabel("probability of detection")
    axs[1].set_title("Pd vs viewing angle (range 0.1-1.8 m)", fontsize=10)
    axs[1].set_ylim(-0.02, 1.02)
    axs[1].legend(fontsize=8)
    x = np.linspace(0, 14, 200)
    axs[2].hist(np.clip(nees, 0, 14), bins=56, range=(0, 14), density=True, alpha=0.6,
                label="NEES of detections")
    axs[2].plot(x, chi2.pdf(x, 2), "k", label="chi-square, 2 dof")
    axs[2].set_yscale("log")
    axs[2].set_xlabel("NEES (clipped at 14)")
    axs[2].set_title(f"NEES mean {nees_all.mean:.3f} (all), {nees_80.mean:.3f} (<= 80 deg)\n"
                     f"95% bounds [{nees_80.lower:.3f}, {nees_80.upper:.3f}], "
                     f"n = {nees_80.n}", fontsize=10)
    axs[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return {"range_edges": r_edges, "pd_range": pd_r, "n_range": n_r,
            "angle_edges_deg": np.rad2deg(a_edges), "pd_angle": pd_a, "n_angle": n_a,
            "nees_all": nees_all._asdict(), "nees_80": nees_80._asdict(),
            "along_std": float(np.std(along)), "across_std": float(np.std(across)),
            "false_positives": int(res.n_false.sum())}
