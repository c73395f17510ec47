"""The closed loop certified (issue 10, item 3): ``closed-loop-roa`` and ``closed-loop-iss``.

Both claims are about ``paper-fig4``'s gains (Version 1; K_p = 1, K_d = 2, xi_min = 0.005,
wheel base 0.089 m, wheels at 0.3 m/s, dt = 0.05 s). The mathematics is in
:mod:`proofs.closed_loop`; this module builds the statements, runs the simulator and
compares. Like :mod:`analysis.claims_sim` it is added to the registry by name.

``closed-loop-roa`` (choices). The reference class: ``|rho^r - R| <= 0.05 m`` and
``|e_phi,i| <= 0.1 rad`` (the planner keeps it, :mod:`proofs.closed_loop`); every
``paper-fig4`` robot is in it some 30 s after its start. The statement is a recipe for the
level ``c`` of ``S_c = {z'(P (x) I)z <= c}`` (``P`` from the SDP, rounded to rationals):
the largest level meeting the speed, wheel and sampled-invariance conditions, times
``level_factor``; its flags say which conditions the recipe honours and which lower bound
of the reference speed it uses. Whatever the recipe, the check certifies the result
against the true conditions: the Lyapunov inequalities exactly (rationals), the level
conditions with interval arithmetic. Simulation: the controller, planner and unicycle of
``encircle_core`` (not the scenario loop, which cannot start a robot at a given tracking
error) for 3 robots, 4 trials of 3 robots each, from 12 deterministic directions on the
boundary of ``S_c``, 20 s; the measured ``V`` must stay in ``S_c``, under the certified
envelope ``s_{k+1} = sqrt(lam) s_k + D(s_k^2)``, with no wheel saturation and no ``xi``
clamp.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np

from proofs import closed_loop as cl
from proofs.registry import Claim, Result, mutant

SCENARIO = "paper-fig4"
EPS_RHO, EPS_PHI = 0.05, 0.1
ROA_SECONDS = 20.0
N_TRIALS, N_ROBOTS = 4, 3


@lru_cache(maxsize=2)
def _scenario(name: str = SCENARIO) -> Any:
    from encircle_core.sim.scenario import load_scenario

    return load_scenario(name)


def loop_params(sc: Any = None, **over: float) -> cl.LoopParams:
    """:class:`proofs.closed_loop.LoopParams` of a scenario (default ``paper-fig4``) and the
    reference class of the module notes; ``over`` replaces fields."""
    sc = _scenario() if sc is None else sc
    pl, tr, rb = sc.planner, sc.tracker, sc.robot
    base = {"Kp": tr.Kp, "Kd": tr.Kd, "xi_min": tr.xi_min, "wheel_base": rb.wheel_base,
            "v_max": rb.max_wheel_speed, "R": pl.R, "K_rho": pl.K_rho, "K_phi": pl.K_phi,
            "Omega": pl.Omega, "eps_rho": EPS_RHO, "eps_phi": EPS_PHI, "h": sc.dt}
    base.update(over)
    return cl.LoopParams(**base)


@lru_cache(maxsize=8)
def shape(Kd_model: float) -> dict[str, Any] | None:
    """The SDP's ``S_1`` for the model with ``K_d = Kd_model`` (cached), rounded ``P``."""
    best = cl.sdp_shape(loop_params(), Kd_model)
    if best is None:
        return None
    Pf, P = cl.rational_P(best["Q"])
    return {**best, "P_fraction": Pf, "P": P}


@lru_cache(maxsize=4)
def _rb(p: cl.LoopParams) -> cl.RefBounds:
    return cl.reference_bounds(p)


def envelope(P: np.ndarray, c: float, steps: int, p: cl.LoopParams, rb: cl.RefBounds
             ) -> np.ndarray:
    """Certified bound on ``sqrt V_k`` from ``S_c``: ``s_0 = sqrt c``, ``s_{k+1} =
    sqrt(lam) s_k + D(s_k^2)`` (``D`` of :func:`proofs.closed_loop.level_conditions`,
    non-decreasing in the level, so ``z_k in S_{s_k^2}`` at every step)."""
    s = np.empty(steps + 1)
    s[0] = np.sqrt(c)
    sl = np.sqrt(p.lam)
    for k in range(steps):
        D = cl.level_conditions(P, s[k] ** 2, p, rb)["D"]
        s[k + 1] = min(s[k], sl * s[k] + D)
    return s


def boundary_states(P: np.ndarray, c: float, count: int) -> np.ndarray:
    """``count`` deterministic tracking errors ``(e_x, e_y, e'_x, e'_y)`` with ``V = c``:
    angle ``beta`` in the plane whitened by ``P`` (position vs velocity), the position and
    velocity errors along spatial directions that turn with the index."""
    L = np.linalg.cholesky(np.linalg.inv(P))
    out = np.empty((count, 4))
    for j in range(count):
        beta = np.pi * j / count * 2.0
        pq = L @ np.array([np.cos(beta), np.sin(beta)])
        psi = 2.0 * np.pi * 5 * j / count
        psi_v = psi + (0.5 * np.pi if j % 2 else 0.0)
        z = np.array([pq[0] * np.cos(psi), pq[0] * np.sin(psi),
                      pq[1] * np.cos(psi_v), pq[1] * np.sin(psi_v)])
        out[j] = z * np.sqrt(c / quad(P, z[None])[0])
    return out


def quad(P: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``V = z'(P (x) I_2) z`` for rows ``z = (e_x, e_y, e'_x, e'_y)``."""
    e, d = z[..., :2], z[..., 2:]
    return (P[0, 0] * np.sum(e * e, -1) + 2 * P[0, 1] * np.sum(e * d, -1)
            + P[1, 1] * np.sum(d * d, -1))


def tracker_trial(z0: np.ndarray, seconds: float = ROA_SECONDS, *, v_max: float | None = None,
                  Kd: float | None = None) -> dict[str, np.ndarray]:
    """Run ``encircle_core``'s controller (planner, flatness, DFL, saturation) and unicycle
    for ``len(z0)`` robots whose tracking errors start at ``z0`` (rows ``(e, e')``), the
    reference at the edge of the class: ``rho^r = R + 0.9 eps_rho``, phases off the splay
    state by ``0.1 eps_phi`` per robot. ``v_max``/``Kd`` replace the robot's wheel limit or
    the tracker gain (to break an assumption). Returns the errors ``z`` (steps+1, n, 4),
    whether a wheel saturated or ``xi`` was clamped at each step, and the peak wheel speed.
    """
    from encircle_core.control.controller import ControllerState, control_step
    from encircle_core.control.dfl import TrackerGains
    from encircle_core.control.exosystems import planner_rates
    from encircle_core.control.flatness import cartesian_reference
    from encircle_core.control.ordering import ring_neighbours
    from encircle_core.control.unicycle import RobotParams, unicycle_step

    sc = _scenario()
    gains = sc.planner.gains()
    tr = sc.tracker.gains() if Kd is None else TrackerGains(sc.tracker.Kp, Kd, sc.tracker.xi_min)
    rp = sc.robot.params()
    robot = rp if v_max is None else RobotParams(rp.wheel_base, v_max, rp.body_diameter)
    n, h = len(z0), sc.dt
    steps = int(round(seconds / h))
    rho = np.full(n, gains.R + 0.9 * EPS_RHO)
    phi = 2 * np.pi * np.arange(n) / n + 0.1 * EPS_PHI * (np.arange(n) % 3 - 1)
    Om, forcing = np.zeros(n), np.zeros(n)

    def reference(rho: np.ndarray, phi: np.ndarray) -> tuple[Any, Any]:
        nb = ring_neighbours(phi)
        r = planner_rates(rho, nb, Om, forcing, gains)
        return nb, cartesian_reference(rho, r.drho, r.ddrho, phi, r.dphi, r.ddphi)

    nb, ref = reference(rho, phi)
    y = np.stack([ref.x, ref.y], -1) + z0[:, :2]
    w = np.stack([ref.dx, ref.dy], -1) + z0[:, 2:]
    pose = np.column_stack([y, np.arctan2(w[:, 1], w[:, 0])])
    state = ControllerState(rho, phi, Om, np.hypot(w[:, 0], w[:, 1]))
    z = np.empty((steps + 1, n, 4))
    sat = np.zeros((steps + 1, n), dtype=bool)
    clamp = np.zeros_like(sat)
    peak = np.zeros((steps + 1, n))
    for k in range(steps + 1):
        nb, ref = reference(state.rho_r, state.phi_r)
        th = pose[:, 2]
        z[k] = np.column_stack([pose[:, 0] - ref.x, pose[:, 1] - ref.y,
                                state.xi * np.cos(th) - ref.dx, state.xi * np.sin(th) - ref.dy])
        if k == steps:
            break
        out = control_step(state, pose, nb, forcing, gains, tr, robot, h)
        sat[k] = out.v < state.xi * (1 - 1e-12)
        clamp[k] = out.next_state.xi <= tr.xi_min
        scale = np.where(out.v > 0, state.xi / np.maximum(out.v, 1e-300), 1.0)
        peak[k] = state.xi + np.abs(out.omega) * scale * 0.5 * robot.wheel_base
        pose = unicycle_step(pose, out.v, out.omega, h)
        state = out.next_state
    return {"z": z, "saturated": sat, "clamped": clamp, "peak_wheel": peak}


@lru_cache(maxsize=4)
def roa_simulation(c: float, Kd_model: float = 2.0) -> dict[str, Any]:
    """The boundary trials of the module notes at level ``c`` (cached: the mutants that
    certify nothing do not simulate)."""
    sh = shape(Kd_model)
    P = sh["P"]
    p = loop_params()
    rb = _rb(p)
    z0 = boundary_states(P, c, N_TRIALS * N_ROBOTS)
    runs = [tracker_trial(z0[i * N_ROBOTS:(i + 1) * N_ROBOTS]) for i in range(N_TRIALS)]
    V = np.concatenate([quad(P, r["z"]) for r in runs], axis=1)
    env = envelope(P, c, V.shape[0] - 1, p, rb)
    return {"V_over_c_max": float(V.max() / c),
            "sqrtV_over_envelope_max": float(np.max(np.sqrt(V) / env[:, None])),
            "sqrtV_end_over_sqrt_c": float(np.sqrt(V[-1].max() / c)),
            "envelope_end_over_sqrt_c": float(env[-1] / np.sqrt(c)),
            "saturated_steps": int(sum(r["saturated"].sum() for r in runs)),
            "clamped_steps": int(sum(r["clamped"].sum() for r in runs)),
            "peak_wheel_max": float(max(r["peak_wheel"].max() for r in runs)),
            "starts": z0.tolist()}


def _roa(a: Mapping[str, Any]) -> Result:
    p = loop_params()
    rb = _rb(p)
    sh = shape(float(a["Kd_sign"]) * p.Kd)
    methods = ("sdp", "exact-rational", "interval", "simulation")
    if sh is None:
        return Result("open", methods, {"sdp": "no quadratic certificate for the asserted "
                                               "error model (K_d sign {})".format(a["Kd_sign"])})
    P = sh["P"]
    rb_recipe = rb if a["reference_speed_floor"] == "class" else \
        cl.RefBounds(p.R * p.Omega, rb.v_hi, rb.a_hi, rb.g2, rb.G2)
    c = float(a["level_factor"]) * cl.largest_level(
        P, p, rb_recipe, speed_floor=bool(a["speed_positivity"]), sampled=bool(a["sampled"]))
    exact = cl.lyapunov_exact(sh["P_fraction"], p.Kp, p.Kd, p.h, p.alpha, p.lam)
    cond = cl.level_conditions(P, c, p, rb)
    Q = np.linalg.inv(P)
    ev = {"P": [[str(sh["P_fraction"][0]), str(sh["P_fraction"][1])],
                [str(sh["P_fraction"][1]), str(sh["P_fraction"][2])]],
          "level_c": c, "alpha_1/s": p.alpha, "lambda_per_step": p.lam,
          "max_position_error_m": float(np.sqrt(c * Q[0, 0])),
          "max_velocity_error_m/s": float(np.sqrt(c * Q[1, 1])),
          "reference_bounds": rb.__dict__, "exact": exact,
          "conditions": {k: v for k, v in cond.items()},
          "reference_class": {"eps_rho_m": EPS_RHO, "eps_phi_rad": EPS_PHI}}
    failed = [k for k, v in exact.items() if not v] + \
        [k for k in ("speed", "wheels", "sampled") if not cond[k][0]]
    if failed:
        z0 = boundary_states(P, c, N_TRIALS * N_ROBOTS)[:N_ROBOTS]
        return Result("refuted", methods, ev, counterexample={
            "failed_conditions": failed, "level_c": c, "P": ev["P"],
            "rerun": "analysis.claims_closed_loop.tracker_trial(z0)", "z0": z0.tolist()})
    sim = roa_simulation(c, float(a["Kd_sign"]) * p.Kd)
    ev["simulation"] = {k: v for k, v in sim.items() if k != "starts"}
    ok = (sim["V_over_c_max"] <= 1 + 1e-9 and sim["sqrtV_over_envelope_max"] <= 1 + 1e-9
          and sim["saturated_steps"] == 0 and sim["clamped_steps"] == 0)
    if not ok:
        return Result("refuted", methods, ev, counterexample={
            "rerun": "analysis.claims_closed_loop.roa_simulation(c)", "level_c": c,
            "starts": sim["starts"]})
    return Result("proved", methods, ev)


_ROA_STATEMENT = {"level_factor": 1.0, "speed_positivity": True, "sampled": True,
                  "Kd_sign": 1, "reference_speed_floor": "class"}

CLAIMS = (
    Claim("closed-loop-roa", "Secs. 4 and 6 (DFL tracker with wheel saturation, sampled)",
          "the tracking error of every robot of the full loop, started in S_c = {z'(P (x) I)z "
          "<= c} while its reference is in the class (|rho^r - R| <= 0.05 m, |e_phi| <= 0.1 "
          "rad), stays in S_c with no wheel saturating and the DFL speed positive, and "
          "decays under the certified envelope: S_c is inside the region of attraction",
          _roa, _ROA_STATEMENT,
          (mutant("level 4x larger", level_factor=4.0),
           mutant("speed positivity dropped (the DFL speed taken as the reference's)",
                  speed_positivity=False),
           mutant("sampling ignored (the continuous tracker's level)", sampled=False),
           mutant("wrong K_d sign in the error model", Kd_sign=-1),
           mutant("reference speed floor R Omega (the splay state's) instead of the class's",
                  reference_speed_floor="splay")),
          {"n": "all n >= 1 (the tracking error of each robot does not depend on n)",
           "gains": "paper-fig4: K_p = 1, K_d = 2, xi_min = 0.005 m/s, b = 0.089 m, wheels "
                    "0.3 m/s, dt = 0.05 s; references with |rho^r - R| <= 0.05 m, |e_phi| <= "
                    "0.1 rad (R = 0.5 m, K_rho = K_phi = 0.1, Omega = 0.06)"},
          ("lyapunov-tracker", "lyapunov-sampled-data"), cost=3.0),
)
