"""Derivation meets implementation: each sympy-derived expression of :mod:`proofs`
evaluated against ``encircle_core``'s numeric code at seeded random points, as a claim.

``proofs`` may not import the runtime, so the claims that put a derivation beside the code
live here (like ``sec4-locality-code``). Each check draws its points from one seeded
generator, evaluates both sides and takes the worst difference: ``confirmed`` within the
stated tolerance (the code is sampled; the derivation is general), ``refuted`` with the
worst point as the counterexample otherwise. A slip on either side (``omega = phi' +
gamma'`` in the derived flatness map, the 1/2 dropped from the gap flow's K term, a sign in
the DFL inverse) flips the verdict.

Pairs: the polar kinematics (:func:`proofs.kinematics.polar_model_derived`) against the
exact unicycle step by central differences; the flatness map against
``control.flatness.flat_map``; the DFL inverse (:func:`proofs.dfl.cartesian_law_numeric`)
against ``control.dfl.dfl_control``; Eq. (2)'s closed form against the planner's radius
step; the gap flow's taps (:func:`proofs.ordering.gap_matrix_taps`) against the gap rates
of the planner's phase rates; the tracker's closed-loop matrix
(:func:`proofs.closed_loop.tracker_matrices`) against the error acceleration the DFL law
produces on the unicycle.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from proofs.registry import Claim, Result, mutant

SEED = 20100901
POINTS = 200


def _verdict(name: str, diffs: np.ndarray, points: np.ndarray, tol: float,
             evidence: dict[str, Any]) -> Result:
    """``confirmed`` when every difference is within ``tol``, else ``refuted`` at the worst."""
    worst = int(np.nanargmax(np.where(np.isfinite(diffs), diffs, np.inf)))
    err = float(diffs[worst]) if np.isfinite(diffs[worst]) else float("inf")
    ev = {**evidence, "points": int(len(diffs)), "seed": SEED, "worst_difference": err,
          "tolerance": tol}
    if err <= tol:
        return Result("confirmed", ("sympy", "numeric"), ev)
    return Result("refuted", ("sympy", "numeric"), ev,
                  counterexample={"pair": name, "point": np.asarray(points[worst]).tolist(),
                                  "difference": err})


@lru_cache(maxsize=1)
def _polar_derived() -> Callable[..., tuple[np.ndarray, ...]]:
    from proofs import kinematics as kin

    der = kin.polar_model_derived()
    return sp.lambdify((kin.rho, kin.gamma, kin.v, kin.omega),
                       (der["rho_dot"], der["gamma_dot"], der["phi_dot"]), "numpy")


def _polar(a: Mapping[str, Any]) -> Result:
    from encircle_core.control.geometry import polar_of_pose, wrap_angle
    from encircle_core.control.unicycle import unicycle_step

    rng = np.random.default_rng(SEED)
    pose = np.column_stack([rng.uniform(-2, 2, POINTS), rng.uniform(-2, 2, POINTS),
                            rng.uniform(-np.pi, np.pi, POINTS)])
    v, om, h = rng.uniform(0.05, 0.3, POINTS), rng.uniform(-1, 1, POINTS), 1e-5
    p0 = polar_of_pose(pose)
    fd = wrap_angle(polar_of_pose(unicycle_step(pose, v, om, h))
                    - polar_of_pose(unicycle_step(pose, v, om, -h))) / (2 * h)
    got = float(a["scale"]) * np.column_stack(np.broadcast_arrays(
        *_polar_derived()(p0[:, 0], p0[:, 1], v, om)))
    diffs = np.max(np.abs(fd - got), axis=1)
    return _verdict("polar kinematics", diffs, np.column_stack([p0[:, :2], v, om]),
                    float(a["tolerance"]),
                    {"derivation": "proofs.kinematics.polar_model_derived",
                     "implementation": "control.unicycle.unicycle_step (central differences "
                                       "of control.geometry.polar_of_pose, h = 1e-5 s)"})


def _flatness(a: Mapping[str, Any]) -> Result:
    from encircle_core.control.flatness import flat_map
    from encircle_core.control.geometry import wrap_angle
    from proofs import kinematics as kin

    rng = np.random.default_rng(SEED)
    r0 = rng.uniform(0.2, 3.0, POINTS)
    r1, r2, p1, p2 = (rng.uniform(-1, 1, POINTS) for _ in range(4))
    p0 = rng.uniform(-np.pi, np.pi, POINTS)
    g, v, om, th = (float(a["scale"]) * x for x in kin.flat_map_numeric()(r0, r1, r2, p0,
                                                                           p1, p2))
    ref = flat_map(r0, r1, r2, p0, p1, p2)
    diffs = np.max(np.abs(np.column_stack([v - ref.v, wrap_angle(g - ref.gamma),
                                           om - ref.omega, wrap_angle(th - ref.theta)])),
                   axis=1)
    return _verdict("flatness map", diffs, np.column_stack([r0, r1, r2, p0, p1, p2]),
                    float(a["tolerance"]),
                    {"derivation": "proofs.kinematics.flat_map_symbolic (v, gamma, omega, "
                                   "theta)", "implementation": "control.flatness.flat_map"})


def _dfl(a: Mapping[str, Any]) -> Result:
    from types import SimpleNamespace

    from encircle_core.control.dfl import TrackerGains, dfl_control
    from proofs import dfl

    rng = np.random.default_rng(SEED)
    th, xi = rng.uniform(-np.pi, np.pi, POINTS), rng.uniform(0.05, 0.5, POINTS)
    y, u = rng.uniform(-1, 1, (POINTS, 2)), rng.uniform(-1, 1, (POINTS, 2))
    vel = xi[:, None] * np.column_stack([np.cos(th), np.sin(th)])
    # on the reference (no tracking error) the virtual input is u = y_d''
    ref = SimpleNamespace(x=y[:, 0], y=y[:, 1], dx=vel[:, 0], dy=vel[:, 1], ddx=u[:, 0],
                          ddy=u[:, 1])
    acc, om = dfl_control(ref, y[:, 0], y[:, 1], th, xi, TrackerGains())
    acc_d, om_d = (float(a["scale"]) * x for x in dfl.cartesian_law_numeric(u, th, xi))
    diffs = np.maximum(np.abs(acc - acc_d), np.abs(om - om_d))
    return _verdict("DFL inverse", diffs, np.column_stack([th, xi, u]),
                    float(a["tolerance"]),
                    {"derivation": "proofs.dfl.cartesian_decoupling (the law (a, omega) "
                                   "from u)", "implementation": "control.dfl.dfl_control"})


def _radius(a: Mapping[str, Any]) -> Result:
    from encircle_core.control.exosystems import PlannerGains, radius_step
    from proofs import kinematics as kin

    sol = sp.lambdify((kin.t, kin.R, kin.K_rho, kin.rho0), kin.eq2_solution(), "numpy")
    rng = np.random.default_rng(SEED)
    R, K_rho = rng.uniform(0.2, 2.0, POINTS), rng.uniform(0.01, 2.0, POINTS)
    rho0, h = rng.uniform(0.05, 3.0, POINTS), rng.uniform(0.0, 10.0, POINTS)
    code = np.array([radius_step(np.array([r0]), PlannerGains(1, r, k, 1.0, Omega=0.06), dt)[0]
                     for r0, r, k, dt in zip(rho0, R, K_rho, h, strict=True)])
    diffs = np.abs(code - float(a["scale"]) * sol(h, R, K_rho, rho0))
    return _verdict("Eq. (2) flow", diffs, np.column_stack([h, R, K_rho, rho0]),
                    float(a["tolerance"]),
                    {"derivation": "proofs.kinematics.eq2_solution (dsolve)",
                     "implementation": "control.exosystems.radius_step"})


def _gap_flow(a: Mapping[str, Any]) -> Result:
    from encircle_core.control.exosystems import PlannerGains, phase_rates
    from encircle_core.control.ordering import ring_neighbours
    from proofs import ordering

    taps = ordering.gap_matrix_taps()
    rng = np.random.default_rng(SEED)
    rows, diffs = [], []
    for _ in range(POINTS // 10):
        size = int(rng.integers(3, 9))
        K, s = float(rng.uniform(0.05, 2.0)), float(rng.uniform(0.5, 20.0))
        gaps = rng.uniform(0.2, 1.0, size)
        gaps *= 2 * np.pi / gaps.sum()
        phases = np.concatenate([[0.0], np.cumsum(gaps)[:-1]])
        gains = PlannerGains(version=2, R=0.5, K_rho=0.1, K_phi=K, s=s)
        dphi, _ = phase_rates(ring_neighbours(phases), np.zeros(size), np.zeros(size), gains)
        code = np.roll(dphi, -1) - dphi  # d_i' = phi_{i+1}' - phi_i'
        vals = {ordering.K: K, ordering.f: 1.0 / s}
        c = [float(a["scale"]) * float(taps[k].subs(vals)) for k in ("pred", "self", "succ")]
        derived = c[0] * np.roll(gaps, 1) + c[1] * gaps + c[2] * np.roll(gaps, -1)
        diffs.append(float(np.max(np.abs(code - derived))))
        rows.append([size, K, s])
    return _verdict("gap flow", np.array(diffs), np.array(rows), float(a["tolerance"]),
                    {"derivation": "proofs.ordering.gap_matrix_taps (row of K (C - I) + f D "
                                   "on the gaps)", "implementation":
                     "control.exosystems.phase_rates on control.ordering.ring_neighbours "
                     "(Version 2), d_i' = phi_{i+1}' - phi_i'",
                     "taps": {k: str(v) for k, v in taps.items()}})


def _tracker_matrix(a: Mapping[str, Any]) -> Result:
    from types import SimpleNamespace

    from encircle_core.control.dfl import TrackerGains, dfl_control
    from proofs.closed_loop import tracker_matrices

    rng = np.random.default_rng(SEED)
    rows, diffs = [], []
    for _ in range(POINTS // 10):
        Kp, Kd = float(rng.uniform(0.1, 3.0)), float(rng.uniform(0.1, 4.0))
        A = float(a["scale"]) * tracker_matrices(Kp, Kd, 0.05)[0]
        th, xi = rng.uniform(-np.pi, np.pi, 10), rng.uniform(0.05, 0.5, 10)
        e, de = rng.uniform(-0.1, 0.1, (10, 2)), rng.uniform(-0.05, 0.05, (10, 2))
        ydd = rng.uniform(-1, 1, (10, 2))
        heading = np.column_stack([np.cos(th), np.sin(th)])
        vel = xi[:, None] * heading  # the robot's velocity, y'
        ref = SimpleNamespace(x=e[:, 0], y=e[:, 1], dx=vel[:, 0] + de[:, 0],
                              dy=vel[:, 1] + de[:, 1], ddx=ydd[:, 0], ddy=ydd[:, 1])
        acc, om = dfl_control(ref, np.zeros(10), np.zeros(10), th, xi, TrackerGains(Kp, Kd))
        normal = np.column_stack([-np.sin(th), np.cos(th)])
        robot_dd = acc[:, None] * heading + (xi * om)[:, None] * normal  # y'' of the unicycle
        e_dd = ydd - robot_dd  # e = y_d - y
        derived = np.einsum("ij,kjl->kil", A, np.stack([e, de], axis=1))[:, 1]
        diffs.append(float(np.max(np.abs(e_dd - derived))))
        rows.append([Kp, Kd])
    return _verdict("tracker matrix", np.array(diffs), np.array(rows), float(a["tolerance"]),
                    {"derivation": "proofs.closed_loop.tracker_matrices: e'' = -K_p e - K_d e'",
                     "implementation": "control.dfl.dfl_control on the unicycle "
                                       "(y'' = a (cos, sin) + xi omega (-sin, cos))"})


def _claim(cid: str, what: str, check: Callable[[Mapping[str, Any]], Result], tol: float,
           group: str | None = None) -> Claim:
    return Claim(cid, "derivation against implementation", f"the derived {what} is what "
                 "encircle_core computes, at seeded random points", check,
                 {"tolerance": tol, "scale": 1.0},
                 (mutant("the code computes twice the derived expression", scale=2.0),),
                 {"n": "any (sampled points; gap flow n = 3..8)", "gains": "sampled"},
                 cost=0.5, group=group)


CLAIMS = (
    _claim("kinematics-code", "polar kinematics (rho', gamma', phi')", _polar, 1e-6,
           group="polar-kinematics"),  # shares the cached derivation with kinematics-polar
    _claim("flatness-code", "flatness map (v, gamma, omega, theta)", _flatness, 1e-9),
    _claim("dfl-code", "DFL inverse (a, omega)", _dfl, 1e-9),
    _claim("eq2-code", "flow of Eq. (2)", _radius, 1e-12),
    _claim("gap-flow-code", "gap flow d' = (K (C - I) + f D) d", _gap_flow, 1e-12),
    _claim("tracker-matrix-code", "tracker error dynamics e'' = -K_p e - K_d e'",
           _tracker_matrix, 1e-12),
)
