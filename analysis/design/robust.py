"""Robust gain design: the transient of the nominal loop (multiple shooting, IPOPT,
:mod:`analysis.design.optimize`) weighed against the steady-state formation error that the
localization error and the radio's delay leave (docs/architecture.md, "Robust gain design").

Steady-state error model (relative, per quantity, a bound; ``W_p`` [m] and ``W_theta``
[rad] the sizes of :mod:`analysis.design.noise`, ``W_v = R |Omega| W_theta`` the velocity
error a heading error makes at the reference speed):

* the DFL tracker, sampled at ``dt`` (one axis, ``z = (e, e')``, ``z_{k+1} = F z_k + b u_k``,
  ``F = [[1, dt], [-dt Kp, 1 - dt Kd]]``), hears its own position ``p + n_p`` and velocity
  ``v + n_v``; the peak-to-peak gains ``G[y, c] = sum_k |C_y F^k b_c|`` (``b_p = (0, dt Kp)``,
  ``b_v = (0, dt Kd)``) take the error sizes to the position error ``e`` and the velocity
  error ``e'`` (the ISS gains of :mod:`proofs.closed_loop_iss`, tracker channel);
* radius: ``(G[e,p] W_p + G[e,v] W_v) / R``; spacing: twice that over ``2 R sin(pi/n)``
  times R (two robots' errors add); angular speed: ``(G[e',p] W_p + G[e',v] W_v) / (R
  |Omega|)`` plus the delay's slowdown ``K_phi d / (1 + K_phi d)`` (Version 1 turns at
  ``Omega / (1 + K_phi d)``, :func:`analysis.design.noise.delay_slowdown`), returned apart
  as ``delay_bias`` too.

The design minimizes ``J = J_band + weight * mean_q(ss_q / ss_q,hand)`` (the steady-state
index: 1 for the hand-picked gains, whatever the scale of the bound) under the wheel and
turn-rate limits, the sampled-data bound on ``K_phi dt``, the tracker's sampled stability
at ``dt`` (Jury: ``dt Kp < Kd`` and ``4 - 2 dt Kd + dt^2 Kp > 0``), a tracker that does not
overshoot (``Kd^2 >= 4 Kp``, damping at least 1: the position channel's gain is then
exactly 1, and its sum has no kink for IPOPT to stall on) and ``ss_q <= 1.05 ss_q,hand``
for the radius and the noise part of the angular speed (the spacing's bound is the radius'
times a constant; no worse than the hand-picked gains by the model, within
:data:`NO_WORSE_SLACK`), and, with a delay, the exact delay bias no larger than the
hand-picked gains' (so ``K_phi`` at most theirs): the bias is exact and the noise part a
conservative bound, and a sum of the two let the design trade a real bias for a bound's
reduction. Hand-picked gains that respect these are a feasible point. Without a given start the
design is solved from each of :data:`STARTS` and the best optimum kept.
``--pareto K`` sweeps ``weight`` over K values: the front of the time outside the band
against the steady-state index.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from analysis.design.model import DESIGN_GAINS
from analysis.design.noise import NoiseModel, delay_slowdown
from analysis.design.optimize import DesignError, DesignOptions, DesignResult, design_gains
from encircle_core.errors import ConfigError
from encircle_core.sim.scenario import Scenario

__all__ = ["STARTS", "STEADY_QUANTITIES", "RobustDesign", "pareto_weights", "robust_design",
           "steady_errors", "tracker_noise_gains"]

#: The steady-state quantities, as the run's windows name them.
STEADY_QUANTITIES = ("radius", "spacing", "angular_speed")
#: Horizon of the peak-to-peak sums [s] (the tail is checked by :func:`tracker_noise_gains`).
GAIN_HORIZON = 150.0
#: Lower bound of Kd in the robust design [1/s]: keeps the truncated sums' tail negligible.
KD_MIN = 0.3
#: The designed gains' predicted steady-state errors may exceed the hand-picked ones' by
#: this fraction (far below the seed-to-seed spread of the laser loop's, about 30%).
NO_WORSE_SLACK = 0.05
#: ``|x|`` as ``sqrt(x^2 + eps^2) - eps`` in the optimizer: at most eps off per term.
SMOOTH_ABS = 1e-9
#: Starts of a design without a given one, as factors of the hand-picked gains: those
#: gains; the tracker's natural frequency halved (Kp / 4, Kd / 2: the damping kept); that
#: and K_rho x 3, K_phi x 2. The best converged optimum is kept: from any one start IPOPT
#: can end in a worse basin (K_rho at its bound, K_phi about 0.5) when the noise changes
#: in its fourth digit (docs/architecture.md, "Robust gain design").
STARTS: tuple[dict[str, float], ...] = (
    {"K_rho": 1.0, "K_phi": 1.0, "Kp": 1.0, "Kd": 1.0},
    {"K_rho": 1.0, "K_phi": 1.0, "Kp": 0.25, "Kd": 0.5},
    {"K_rho": 3.0, "K_phi": 2.0, "Kp": 0.25, "Kd": 0.5},
)


def tracker_noise_gains(Kp: Any, Kd: Any, h: float, steps: int | None = None
                        ) -> dict[str, Any]:
    """Peak-to-peak gains ``G[e,p], G[e,v], G[v,p], G[v,v]`` of the sampled tracker (module
    notes), summed over ``steps`` periods (default :data:`GAIN_HORIZON`).

    With floats: numpy, with the tail after ``steps`` bounded by ``|z_K| rho / (1 - rho)``
    (``rho`` the spectral radius, assumed < 1) returned as ``"tail"``. With casadi symbols:
    the same sums as expressions (a smooth ``|x|``), for the optimizer.
    """
    steps = int(round(GAIN_HORIZON / h)) if steps is None else steps
    symbolic = isinstance(Kp, ca.MX | ca.SX) or isinstance(Kd, ca.MX | ca.SX)
    if symbolic:
        ep, ev, vp, vv = _symbolic_gains(h, steps)(Kp, Kd)
        return {"ep": ep, "ev": ev, "vp": vp, "vv": vv}
    F = np.array([[1.0, h], [-h * Kp, 1.0 - h * Kd]])
    rho = float(np.max(np.abs(np.linalg.eigvals(F))))
    out = {"rho": rho}
    tail = 0.0
    for c, gain in (("p", Kp), ("v", Kd)):
        z = np.array([0.0, h * gain])
        acc = np.zeros(2)
        for _ in range(steps):
            acc += np.abs(z)
            z = F @ z
        out[f"e{c}"], out[f"v{c}"] = float(acc[0]), float(acc[1])
        tail = max(tail, float(np.linalg.norm(z)) * (math.inf if rho >= 1 else 1 / (1 - rho)))
    out["tail"] = tail
    return out


@lru_cache(maxsize=8)
def _symbolic_gains(h: float, steps: int) -> ca.Function:
    """``(Kp, Kd) -> (G[e,p], G[e,v], G[v,p], G[v,v])`` as one SX function."""
    Kp, Kd = ca.SX.sym("Kp"), ca.SX.sym("Kd")
    F = ca.vertcat(ca.horzcat(1.0, h), ca.horzcat(-h * Kp, 1.0 - h * Kd))
    sums = {}
    for c, gain in (("p", Kp), ("v", Kd)):
        z = ca.vertcat(0.0, h * gain)
        se, sv = 0, 0
        for _ in range(steps):
            se = se + ca.sqrt(z[0] ** 2 + SMOOTH_ABS**2) - SMOOTH_ABS
            sv = sv + ca.sqrt(z[1] ** 2 + SMOOTH_ABS**2) - SMOOTH_ABS
            z = ca.mtimes(F, z)
        sums[c] = (se, sv)
    return ca.Function("tracker_noise_gains", [Kp, Kd],
                       [sums["p"][0], sums["v"][0], sums["p"][1], sums["v"][1]])


def steady_errors(scenario: Scenario, noise: NoiseModel, gains: dict[str, Any],
                  steps: int | None = None) -> dict[str, Any]:
    """Predicted steady-state relative errors (module notes) of ``radius``, ``spacing`` and
    ``angular_speed`` for ``gains`` (floats or casadi symbols, by :data:`DESIGN_GAINS`),
    and ``delay_bias``, the angular speed's exact part."""
    pl = scenario.planner
    n = sum(r.active for r in scenario.robots)
    R = pl.R
    rate = float(pl.Omega) if pl.version == 1 else 2 * math.pi / (n * pl.s)
    G = tracker_noise_gains(gains["Kp"], gains["Kd"], scenario.dt, steps)
    W_p, W_v = noise.position, R * abs(rate) * noise.heading
    pos = G["ep"] * W_p + G["ev"] * W_v
    vel = G["vp"] * W_p + G["vv"] * W_v
    chord = 2 * R * math.sin(math.pi / n)
    delay_bias = delay_slowdown(gains["K_phi"], noise.delay) if pl.version == 1 else 0.0
    return {"radius": pos / R, "spacing": 2 * pos / chord,
            "angular_speed": vel / (R * abs(rate)) + delay_bias, "delay_bias": delay_bias}


def _hand_picked(scenario: Scenario) -> dict[str, float]:
    pl, tr = scenario.planner, scenario.tracker
    return {"K_rho": pl.K_rho, "K_phi": pl.K_phi, "Kp": tr.Kp, "Kd": tr.Kd}


@dataclass
class RobustDesign:
    """One robust design: the optimizer's result and its predicted steady state.

    Attributes
    ----------
    result
        The :class:`~analysis.design.optimize.DesignResult` (gains, solver, transient).
    weight
        The weight of the steady-state term.
    steady, steady_hand_picked
        Predicted steady-state relative errors of the designed and the hand-picked gains.
    """

    result: DesignResult
    weight: float
    steady: dict[str, float]
    steady_hand_picked: dict[str, float]

    @property
    def steady_index(self) -> float:
        """The objective's steady-state term without its weight: the mean over
        :data:`STEADY_QUANTITIES` of the predicted error over the hand-picked gains' (1:
        as the hand-picked gains)."""
        return float(np.mean([self.steady[q] / self.steady_hand_picked[q]
                              for q in STEADY_QUANTITIES]))

    def to_json(self) -> dict[str, Any]:
        """The design file's content (the optimizer's and the robust terms)."""
        return {**self.result.to_json(), "weight": self.weight, "steady": self.steady,
                "steady_index": self.steady_index,
                "steady_hand_picked": self.steady_hand_picked}


def robust_design(scenario: Scenario, noise: NoiseModel, options: DesignOptions, *,
                  weight: float = 1.0, band: float = 0.02, start: dict[str, float] | None = None,
                  progress: Callable[[int, float, float], None] | None = None,
                  refuse_worse: bool = True) -> RobustDesign:
    """Design the gains against ``noise`` (module notes); ``weight`` >= 0 prices the
    steady-state term against the time outside the band; ``start``: the initial gains
    (default: the best of the :data:`STARTS`); ``refuse_worse``: an optimum above the
    hand-picked gains' objective is an error (the Pareto sweep's forward pass keeps it,
    for its backward pass to replace).

    Raises
    ------
    ConfigError
        For a negative weight, or hand-picked gains outside the tracker's sampled
        stability (no finite steady-state bound to be no worse than).
    DesignError
        When IPOPT converges from no start, or (``refuse_worse``) its best optimum is
        above the hand-picked gains' objective (a feasible point).
    """
    if not (math.isfinite(weight) and weight >= 0):
        raise ConfigError(f"design weight must be a non-negative number, not {weight!r}")
    hand = _hand_picked(scenario)
    g_hand = tracker_noise_gains(hand["Kp"], hand["Kd"], scenario.dt)
    if not g_hand["rho"] < 1:
        raise ConfigError("the scenario's own tracker gains are unstable at its dt: no "
                          "steady-state bound to design against")
    ss_hand = {q: float(v) for q, v in steady_errors(scenario, noise, hand).items()}
    dt = scenario.dt

    def extra(p: ca.MX) -> tuple[Any, list[tuple[Any, float, float]]]:
        sym = dict(zip(DESIGN_GAINS, ca.vertsplit(p), strict=True))
        ss = steady_errors(scenario, noise, sym)
        term = weight * sum(ss[q] / ss_hand[q] for q in STEADY_QUANTITIES) / len(
            STEADY_QUANTITIES)
        # the spacing's bound is the radius' times a constant: one constraint for both
        # (two identical rows break IPOPT's constraint qualification: it did not converge)
        rows = [(ss["radius"] - (1 + NO_WORSE_SLACK) * ss_hand["radius"], -math.inf, 0.0),
                (ss["angular_speed"] - ss["delay_bias"] - (1 + NO_WORSE_SLACK) * (
                    ss_hand["angular_speed"] - ss_hand["delay_bias"]), -math.inf, 0.0)]
        if ss_hand["delay_bias"] > 0:  # exact: no allowance
            rows.append((ss["delay_bias"] - ss_hand["delay_bias"], -math.inf, 0.0))
        rows.append((sym["Kd"] ** 2 - 4 * sym["Kp"], 0.0, math.inf))  # damping >= 1
        rows.append((sym["Kd"] - dt * sym["Kp"], 1e-6, math.inf))
        rows.append((4 - 2 * dt * sym["Kd"] + dt * dt * sym["Kp"], 1e-6, math.inf))
        return term, rows

    lo_kd, hi_kd = options.bounds.get("Kd", (KD_MIN, 10.0))
    bounds = {**options.bounds, "Kd": (max(lo_kd, KD_MIN), hi_kd)}
    starts = [start] if start is not None else [
        {g: hand[g] * f[g] for g in DESIGN_GAINS} for f in STARTS]
    res = _best_of(scenario, replace(options, bounds=bounds), starts, extra, progress)
    # the hand-picked gains are feasible, with steady-state index 1: an optimum above
    # them is a worse basin IPOPT wandered into from every start (from the hand-picked
    # gains alone: noncooperating, noise 2.104 mm and 3.531 mrad, 3.137 against 2.887),
    # not a design
    at_hand = res.objective_start + weight
    if refuse_worse and res.objective > at_hand + 1e-6 * max(1.0, abs(at_hand)) + options.tol:
        raise DesignError(f"IPOPT ended at objective {res.objective:.4g}, above the "
                          f"hand-picked gains' {at_hand:.4g} (a feasible point): a local "
                          f"optimum worse than the start, not a design")
    steady = {q: float(v) for q, v in steady_errors(scenario, noise, res.gains).items()}
    return RobustDesign(res, float(weight), steady, ss_hand)


def _best_of(scenario: Scenario, options: DesignOptions, starts: list[dict[str, float]],
             extra: Any, progress: Any) -> DesignResult:
    """The lowest converged optimum of :func:`design_gains` over ``starts`` (the first on a
    tie); every start's status and objective in ``solver["starts"]``. DesignError (the
    first start's) when none converged."""
    best, first_error, tried = None, None, []
    for st in starts:
        try:
            res = design_gains(scenario, options, start=st, extra=extra, progress=progress)
        except DesignError as exc:
            first_error = first_error or exc
            tried.append({"start": st, "objective": None, "error": str(exc)})
            continue
        tried.append({"start": st, "objective": res.objective})
        if best is None or res.objective < best.objective:
            best = res
    if best is None:
        assert first_error is not None
        raise first_error
    best.solver = {**best.solver, "starts": tried}
    return best


def pareto_weights(k: int) -> list[float]:
    """``k`` >= 2 weights of the steady-state term, from 0 (the transient alone, under the
    no-worse constraints) then geometric from 0.03 to 30."""
    if not (isinstance(k, int) and k >= 2):
        raise ConfigError(f"--pareto must be an integer of at least 2, not {k!r}")
    return [0.0, *np.geomspace(0.03, 30.0, k - 1).tolist()]


class ProgressPrinter:
    """Prints ``iteration, objective, constraint violation`` to ``stream`` at most every
    ``every`` seconds (and the first iteration), prefixed by ``label``."""

    def __init__(self, stream: Any, label: str = "", every: float = 3.0) -> None:
        self.stream, self.label, self.every = stream, label, every
        self.last = -math.inf

    def __call__(self, iteration: int, objective: float, violation: float) -> None:
        now = time.monotonic()
        if now - self.last >= self.every:
            self.last = now
            print(f"design{self.label}: iteration {iteration}, objective {objective:.5g}, "
                  f"constraint violation {violation:.2e}", file=self.stream, flush=True)
