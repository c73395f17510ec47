"""Laser benchmarks: ray casting and detection for 5 robots x 683 beams.

Scene: five robots on a 0.5 m circle round a marker-carrying target, in a 4 m x 4 m arena
with four marker-size posts (52 segments). Rates are robot-scans per second; baselines
are simpler implementations of the same work timed in the same run.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from analysis.bench import best_time, record
from encircle_core.sensing import (
    DetectorParams,
    LaserParams,
    MarkerParams,
    add_noise,
    box_walls,
    cast_rays_bruteforce,
    cast_rays_reference,
    detect,
    scan,
    scene_segments,
)

NAME = "laser"
N_ROBOTS = 5


def _setup() -> tuple[np.ndarray, Any, LaserParams]:
    phase = np.linspace(0.0, 2 * np.pi, N_ROBOTS, endpoint=False)
    poses = np.column_stack([0.5 * np.cos(phase), 0.5 * np.sin(phase), phase + np.pi / 2])
    carriers = np.vstack([poses, [[0.0, 0.0, 0.3]]])
    posts = np.array([[1.2, 1.1], [-1.3, 0.9], [-1.1, -1.4], [1.4, -1.2]])
    scene = scene_segments(carriers, MarkerParams(), walls=box_walls(-2, -2, 2, 2),
                           posts=posts)
    return poses, scene, LaserParams()


def run(quick: bool) -> list[dict[str, Any]]:
    """Time the fast scan, the brute-force caster, the reference loop and the detector."""
    poses, scene, laser = _setup()
    rng = np.random.default_rng(0)
    excl = np.arange(N_ROBOTS)
    repeat = 2 if quick else 5
    slow_repeat = 1 if quick else 3

    def fast() -> None:
        scan(poses, scene, laser, rng)

    def brute() -> None:
        add_noise(cast_rays_bruteforce(poses[:, :2], poses[:, 2], laser.beam_angles,
                                       scene.segments, laser.max_range, owner=scene.owner,
                                       exclude=excl), laser, rng)

    def reference() -> None:
        strict, _ = cast_rays_reference(poses[:, :2], poses[:, 2], laser.beam_angles,
                                        scene.segments, laser.max_range,
                                        owner=scene.owner, exclude=excl)
        add_noise(strict, laser, rng)

    t_fast = best_time(fast, repeat=repeat)
    t_brute = best_time(brute, repeat=repeat)
    t_ref = best_time(reference, repeat=slow_repeat, min_time=0.0)
    ref_rate = N_ROBOTS / t_ref
    ranges = scan(poses, scene, laser, rng)
    det = DetectorParams()
    t_det = best_time(lambda: detect(ranges, laser, det), repeat=repeat)
    t_det_loop = best_time(lambda: [detect(r[None], laser, det) for r in ranges],
                           repeat=repeat)
    unit = "robot-scans/s"
    return [
        record("laser_scan_5robots_683beams", N_ROBOTS / t_fast, unit, ref_rate),
        record("laser_scan_bruteforce_5robots_683beams", N_ROBOTS / t_brute, unit, ref_rate),
        record("detect_5robots_683beams", N_ROBOTS / t_det, unit, N_ROBOTS / t_det_loop),
    ]
