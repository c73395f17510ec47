"""Gain design by direct multiple shooting of the transcribed loop, solved with IPOPT.

Problem (for the robots active at t = 0, from t = 0 up to the first event):

* **decision variables**: the gains ``K_rho, K_phi, Kp, Kd`` and the loop's state at the
  shooting nodes (every ``interval`` seconds); ``Omega`` (Version 1) or ``s``
  (Version 2) is the mission's angular speed and stays as the scenario sets it;
* **dynamics**: between nodes, ``interval / h`` periods of the loop of
  :mod:`analysis.design.model` (the implementation's own discrete map at ``h = dt``);
  continuity of the state at the nodes as equality constraints;
* **objective** (default ``"band"``): the time the formation spends outside the 2% band,
  smoothed, ``J = int sum_i sum_q e_q,i^2 / (e_q,i^2 + band^2) dt / (n T)``, over the
  relative errors ``e_q`` of the radius, the spacing, the phase gap to the successor
  and the angular speed (each against its expected value, so one relative band fits
  all). Each term is ~1 outside the band and ~0 well inside it, so ``J`` is a smooth
  count of the time outside the band: the settle time we want small, which itself is
  piecewise constant in the gains (no gradient). The alternative ``"itse"``,
  ``int t sum e^2 dt / (n T^2 / 2)``, is kept for comparison: on ``paper-fig4`` it
  trades phase speed for radius speed (the angular-speed error is large early and
  grows with K_phi) and settles about twice as late as ``"band"``;
* **constraints** at every period: both wheel speeds ``|v +- omega b / 2| <=
  max_wheel_speed``, the turn rate ``|omega| <= max_turn_rate`` (default pi rad/s, at
  most 18 deg between two 10 Hz laser scans: a choice, not a measured limit of the
  localizer; the hand-picked paper-fig4 gains peak at 3.0 rad/s, just inside it),
  ``xi >= xi_min`` (so neither the saturation nor the clamp acts: the model is exact);
  the sampled-data stability of the planner at the scenario's ``dt``,
  ``K_phi dt < a_max(n)`` (:func:`proofs.lyapunov.sampled.a_max_closed_form`, Version 1:
  ``2 / m_max``), for every team size the scenario goes through; Version 2 also
  ``K_phi s >= 1`` (phase order kept, claim ``order-v2``) and its lower stability bound;
  gain bounds.

Start: the scenario's own gains (or given ones, e.g. a quick design's) and the state they
produce (a feasible point when those gains respect the limits). ``encircle design``
without ``--quick`` solves the quick problem first and warm-starts the full one from it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from analysis.design.model import (
    DESIGN_GAINS,
    NERR,
    NPATH,
    LoopModel,
    build_model,
    data_rows,
    initial_state,
)
from encircle_core.errors import ConfigError
from encircle_core.sim.scenario import Scenario
from proofs.lyapunov.sampled import a_max_closed_form, a_min_closed_form

__all__ = ["DesignError", "DesignOptions", "DesignResult", "IterationMonitor", "design_gains",
           "team_sizes"]

#: ``extra(p) -> (objective term, [(constraint, low, high), ...])`` (:func:`design_gains`).
Extra = Callable[[ca.MX], tuple[Any, list[tuple[Any, float, float]]]]
#: ``progress(iteration, objective, constraint violation)``.
Progress = Callable[[int, float, float], None]

#: Default bounds of the decision variables (1/s, 1/s, 1/s^2, 1/s).
GAIN_BOUNDS: dict[str, tuple[float, float]] = {
    "K_rho": (0.01, 2.0), "K_phi": (0.01, 5.0), "Kp": (0.05, 25.0), "Kd": (0.1, 10.0)}
#: Statuses of IPOPT that count as converged.
CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


class DesignError(RuntimeError):
    """The optimizer did not converge (not bad input: the problem is well posed)."""


@dataclass(frozen=True)
class DesignOptions:
    """Settings of :func:`design_gains`.

    Parameters
    ----------
    h
        Period of the transcribed loop (s); default the scenario's ``dt`` (exact model).
    interval
        Shooting interval (s), a multiple of ``h``.
    horizon
        Length of the design horizon (s); default up to the first event (or the duration).
    max_turn_rate
        Turn-rate limit (rad/s).
    bounds
        Bounds of the gains, by name (default :data:`GAIN_BOUNDS`).
    objective
        ``"band"`` or ``"itse"`` (module notes).
    hessian
        IPOPT's ``hessian_approximation``: ``"exact"`` or ``"limited-memory"``.
    max_iter, tol
        IPOPT's iteration limit and tolerance.
    """

    h: float | None = None
    interval: float = 1.0
    horizon: float | None = None
    max_turn_rate: float = math.pi
    bounds: dict[str, tuple[float, float]] = field(default_factory=lambda: dict(GAIN_BOUNDS))
    objective: str = "band"
    max_iter: int = 300
    hessian: str = "exact"
    tol: float = 1e-8

    @classmethod
    def quick(cls, scenario: Scenario) -> DesignOptions:
        """A coarser grid: the loop at ``h = 4 dt`` (0.2 s for ``dt = 0.05``) over the
        first 60 s at most, shooting every 2 s.

        Why it is enough: the slowest closed-loop time constants of the designs are
        seconds (planner and DFL poles within about 1 1/s, so ``|lambda| h <= 0.2``), the
        limits bind at t = 0 where the commands do not depend on ``h``, and the designs
        settle well within 60 s. Measured on ``paper-fig4``: the quick design predicts
        a settle time of 14.8 s and the simulation at ``dt`` of its gains settles at
        14.8 s; the full design (at ``dt``, 200 s) reaches the same settle time.
        """
        return cls(h=4 * scenario.dt, interval=2.0, horizon=min(60.0, _first_event(scenario)))


@dataclass
class DesignResult:
    """Designed gains and what the optimizer said.

    Attributes
    ----------
    gains
        ``{"K_rho", "K_phi", "Kp", "Kd"}``: apply with ``scenario.with_gains(**gains)``.
    objective, objective_start
        ``J`` at the optimum and at the scenario's own gains.
    predicted
        ``{"settle_time": s or None, "band": 0.02, "peak_wheel_speed", "peak_turn_rate"}``
        from the model's trajectory at the optimum.
    solver
        ``{"name": "ipopt", "return_status", "success", "iterations", "time_s", ...}``.
    options
        The :class:`DesignOptions` used.
    """

    gains: dict[str, float]
    objective: float
    objective_start: float
    predicted: dict[str, Any]
    solver: dict[str, Any]
    options: DesignOptions

    def to_json(self) -> dict[str, Any]:
        """The content of ``gains.json``."""
        o = self.options
        return {"gains": self.gains, "objective": self.objective,
                "objective_start": self.objective_start, "predicted": self.predicted,
                "solver": self.solver,
                "problem": {"objective": o.objective, "h": o.h, "interval": o.interval,
                            "horizon": o.horizon, "max_turn_rate": o.max_turn_rate,
                            "bounds": {k: list(v) for k, v in o.bounds.items()}}}


class IterationMonitor(ca.Callback):
    """IPOPT's iteration callback: hands the iteration count, the objective and the largest
    constraint violation of each iterate to ``report`` (the CLI prints them every few
    seconds)."""

    def __init__(self, nx: int, low: NDArray[np.float64], high: NDArray[np.float64],
                 report: Progress) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng = int(nx), len(low)
        self.low, self.high, self.report = low, high, report
        self.iteration = 0
        self.construct("design_progress", {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg: list[Any]) -> list[Any]:
        g = np.array(arg[ca.nlpsol_out().index("g")]).ravel()
        f = float(arg[ca.nlpsol_out().index("f")])
        viol = float(np.max(np.concatenate([[0.0], self.low - g, g - self.high])))
        self.report(self.iteration, f, viol)
        self.iteration += 1
        return [0]


def _first_event(scenario: Scenario) -> float:
    times = [e.time for e in scenario.events if e.time > 0]
    return min([*times, scenario.duration])


def team_sizes(scenario: Scenario) -> list[int]:
    """Every number of active robots the scenario goes through (events in time order)."""
    n = sum(r.active for r in scenario.robots)
    out = {n}
    for ev in sorted(scenario.events, key=lambda e: e.time):
        n += 1 if ev.kind == "join" else -1
        out.add(n)
    return sorted(k for k in out if k >= 2)


def _kphi_bounds(scenario: Scenario, lo: float, hi: float) -> tuple[float, float, list[str]]:
    """Tighten the K_phi bounds by the sampled-data conditions (and order, Version 2)."""
    pl, dt = scenario.planner, scenario.dt
    b = dt / pl.s if pl.version == 2 else 0.0
    notes = []
    for n in team_sizes(scenario):
        a_max = a_max_closed_form(pl.version, n, b)
        hi = min(hi, a_max / dt * (1 - 1e-6))
        notes.append(f"K_phi dt < {a_max:.6g} (sampled-data stability, n={n})")
        a_min = a_min_closed_form(pl.version, n, b)
        if a_min > 0:
            lo = max(lo, a_min / dt * (1 + 1e-6))
            notes.append(f"K_phi dt > {a_min:.6g} (sampled-data stability, n={n})")
    if pl.version == 2:
        lo = max(lo, 1.0 / pl.s)
        notes.append("K_phi s >= 1 (phase order kept)")
    if lo >= hi:
        raise ConfigError(f"no admissible K_phi: the bounds and conditions leave [{lo:.4g}, "
                          f"{hi:.4g}]")
    return lo, hi, notes


def check_options(scenario: Scenario, o: DesignOptions) -> tuple[float, int, int]:
    """The period, the periods per shooting interval and the nodes of ``o`` for
    ``scenario``; ConfigError for options that do not fit it."""
    h = scenario.dt if o.h is None else o.h
    for name, val in (("h", h), ("interval", o.interval), ("max_turn_rate", o.max_turn_rate)):
        if not (isinstance(val, int | float) and math.isfinite(val) and val > 0):
            raise ConfigError(f"design {name} must be a positive number, not {val!r}")
    horizon = _first_event(scenario) if o.horizon is None else o.horizon
    if not (math.isfinite(horizon) and 0 < horizon <= _first_event(scenario) + 1e-9):
        raise ConfigError(f"design horizon must be in (0, {_first_event(scenario)}] s (up to "
                          f"the first event), not {horizon!r}")
    per = int(round(o.interval / h))
    if per < 1 or abs(per * h - o.interval) > 1e-9 * o.interval:
        raise ConfigError(f"design interval {o.interval} s is not a multiple of h = {h} s")
    nodes = int(round(horizon / o.interval))
    if nodes < 1:
        raise ConfigError(f"design horizon {horizon} s is shorter than one interval")
    unknown = set(o.bounds) - set(DESIGN_GAINS)
    if unknown:
        raise ConfigError(f"unknown design gain {sorted(unknown)[0]!r}; designed gains are "
                          f"{', '.join(DESIGN_GAINS)}")
    for name, (lo, hi) in o.bounds.items():
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
            raise ConfigError(f"design bounds of {name} must satisfy 0 < low < high, "
                              f"not ({lo!r}, {hi!r})")
    return h, per, nodes


def rollout(scenario: Scenario, model: LoopModel, gains: NDArray[np.float64],
            steps: int) -> dict[str, NDArray[np.float64]]:
    """The model's trajectory at fixed gains: ``x`` (6n, steps+1), ``path`` (4n, steps),
    ``errors`` (steps, 3, n), ``cost`` (steps,) and ``t`` (steps,)."""
    p = ca.DM(gains)
    x0 = initial_state(scenario, model, p)
    d = data_rows(scenario, model.h, steps)
    X, Y, L = model.step.mapaccum(steps)(x0, p, d)
    xs = np.hstack([np.array(ca.DM(x0)), np.array(X)])
    err = np.array(model.errors.map(steps)(xs[:, :-1], p, d)).reshape(NERR, steps, model.n)
    return {"x": xs, "path": np.array(Y), "cost": np.array(L).ravel(),
            "errors": err.transpose(1, 0, 2), "t": d[0]}


def _predicted(roll: dict[str, NDArray[np.float64]], n: int, band: float = 0.02
               ) -> dict[str, Any]:
    err = np.max(np.abs(roll["errors"]), axis=2)  # (steps, 3)
    worst = err.max(axis=1)
    out = np.flatnonzero(worst > band)
    t = roll["t"]
    if len(out) and out[-1] == len(t) - 1:
        settle = None
    else:
        settle = float(t[out[-1] + 1]) if len(out) else 0.0
    path = roll["path"].reshape(n, NPATH, -1)
    return {"settle_time": settle, "band": band,
            "peak_wheel_speed": float(np.abs(path[:, :2]).max()),
            "peak_turn_rate": float(np.abs(path[:, 2]).max()),
            "min_xi": float(path[:, 3].min())}


def design_gains(scenario: Scenario, options: DesignOptions | None = None, *,
                 start: dict[str, float] | None = None, extra: Extra | None = None,
                 progress: Progress | None = None) -> DesignResult:
    """Design ``K_rho, K_phi, Kp, Kd`` for the first stretch of ``scenario`` (module notes).

    Parameters
    ----------
    scenario
        Version 1 or 2; the robots active at t = 0 are the team; the scenario's own gains
        are the starting point.
    options
        Grid, horizon, limits and solver settings (default: the exact grid at ``dt``).
    start
        Initial gains by name (default the scenario's own), e.g. a quick design's result
        to warm-start the full one.
    extra
        ``extra(p) -> (J_extra, [(g, low, high), ...])`` on the gains ``p`` (casadi MX, in
        :data:`DESIGN_GAINS` order): a term added to the objective and constraints on the
        gains (the robust design's steady-state error, :mod:`analysis.design.robust`).
    progress
        ``progress(iteration, objective, violation)`` after every IPOPT iteration.

    Returns
    -------
    DesignResult

    Raises
    ------
    ConfigError
        For an unsupported scenario (Version 3, fewer than 2 robots) or bad options.
    DesignError
        When IPOPT does not converge (its status is in the message).
    """
    o = options or DesignOptions()
    h, per, nodes = check_options(scenario, o)
    o = replace(o, h=h, horizon=nodes * per * h)
    model = build_model(scenario, h, o.objective)
    n = model.n
    steps = nodes * per
    pl, tr, rb = scenario.planner, scenario.tracker, scenario.robot
    own = np.array([pl.K_rho, pl.K_phi, tr.Kp, tr.Kd], dtype=float)
    unknown = set(start or {}) - set(DESIGN_GAINS)
    if unknown:
        raise ConfigError(f"unknown design gain {sorted(unknown)[0]!r} in the start")
    first = {**dict(zip(DESIGN_GAINS, own, strict=True)), **(start or {})}
    x_start = np.array([first[g] for g in DESIGN_GAINS], dtype=float)
    lo = np.array([o.bounds.get(g, GAIN_BOUNDS[g])[0] for g in DESIGN_GAINS])
    hi = np.array([o.bounds.get(g, GAIN_BOUNDS[g])[1] for g in DESIGN_GAINS])
    lo[1], hi[1], notes = _kphi_bounds(scenario, lo[1], hi[1])
    x_start = np.clip(x_start, lo, hi)
    guess = rollout(scenario, model, x_start, steps)
    own_cost = rollout(scenario, model, own, steps)["cost"].sum()
    norm = 1.0 / (n * o.horizon**2 / 2) if o.objective == "itse" else 1.0 / (n * o.horizon)

    F = model.step.mapaccum(per).expand()  # one interval, as an SX function
    Fall = F.map(nodes)  # every interval at once: x (nx, nodes), data (5, nodes * per)
    data = data_rows(scenario, h, steps)
    nx = model.step.size1_in(0)
    p = ca.MX.sym("p", len(DESIGN_GAINS))
    Xn = ca.MX.sym("x", nx, nodes)  # state at nodes 1..nodes
    x0 = initial_state(scenario, model, ca.vertsplit(p))
    starts = ca.horzcat(x0, Xn[:, :-1])
    Xe, Y, L = Fall(starts, p, data)
    ends = Xe[:, per - 1::per]
    vmax, wmax = rb.max_wheel_speed * (1 - 1e-6), o.max_turn_rate * (1 - 1e-6)  # IPOPT relaxes
    plo = np.tile([-vmax, -vmax, -wmax, tr.xi_min], n * steps)
    phi_ = np.tile([vmax, vmax, wmax, np.inf], n * steps)
    # xi(0) = v^r(0) >= xi_min: the initial clamp does not act either
    g = [ca.vec(ends - Xn), ca.vec(Y), x0[3::6]]
    glo = [np.zeros(nx * nodes), plo, np.full(n, tr.xi_min)]
    ghi = [np.zeros(nx * nodes), phi_, np.full(n, np.inf)]
    J = ca.sum2(L) * norm
    if extra is not None:
        J_extra, rows = extra(p)
        J = J + J_extra
        for expr, low, high in rows:
            g.append(expr)
            glo.append(np.full(expr.shape[0], low, dtype=float).ravel())
            ghi.append(np.full(expr.shape[0], high, dtype=float).ravel())
    w = ca.vertcat(p, ca.vec(Xn))
    w0 = np.concatenate([x_start, guess["x"][:, per::per].T.ravel()])  # vec is column-major
    wlo = np.concatenate([lo, np.full(len(w0) - 4, -np.inf)])
    whi = np.concatenate([hi, np.full(len(w0) - 4, np.inf)])
    nlp = {"x": w, "f": J, "g": ca.vertcat(*g)}
    opts = {"ipopt": {"max_iter": o.max_iter, "tol": o.tol, "print_level": 0,
                      "acceptable_tol": 1e-6, "mu_strategy": "adaptive", "sb": "yes",
                      "hessian_approximation": o.hessian},
            "print_time": False}
    glo_all, ghi_all = np.concatenate(glo), np.concatenate(ghi)
    if progress is not None:
        monitor = IterationMonitor(w.shape[0], glo_all, ghi_all, progress)
        opts["iteration_callback"] = monitor
    solver = ca.nlpsol("design", "ipopt", nlp, opts)
    t0 = time.perf_counter()
    sol = solver(x0=w0, lbx=wlo, ubx=whi, lbg=glo_all, ubg=ghi_all)
    elapsed = time.perf_counter() - t0
    stats = solver.stats()
    status = str(stats.get("return_status"))
    info = {"name": "ipopt", "return_status": status, "success": status in CONVERGED,
            "iterations": int(stats.get("iter_count", -1)), "time_s": round(elapsed, 3),
            "variables": int(w.shape[0]), "constraints": int(sum(len(a) for a in glo)),
            "conditions": notes,
            "start": {g: float(v) for g, v in zip(DESIGN_GAINS, x_start, strict=True)}}
    if status not in CONVERGED:
        raise DesignError(f"IPOPT did not converge: {status} after {info['iterations']} "
                          f"iterations ({elapsed:.1f} s)")
    gains_v = np.clip(np.array(sol["x"][:4]).ravel(), lo, hi)
    best = rollout(scenario, model, gains_v, steps)
    pred = _predicted(best, n)
    pred["band_objective"] = float(best["cost"].sum() * norm)
    gains = {name: float(v) for name, v in zip(DESIGN_GAINS, gains_v, strict=True)}
    return DesignResult(gains, float(sol["f"]), float(own_cost * norm),
                        pred, info, o)
