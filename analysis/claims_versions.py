"""Planner Versions 2 and 3 in the robots' full loop, against what the derivation predicts.

Each claim runs its version through the implementation (``ec.simulate``: planner, flatness
map, DFL, unicycle, wheel saturation, sampling at dt), the ideal loop (the compiled
kernel) and, briefly, the laser loop run on the numpy control period (``backend=
"reference"``, with the real sensor), so that each implementation of the period is in a
loop, and
holds two measurements to predictions derived in the group ring (:mod:`proofs.groupring`)
from the version's asserted phase law:

* the slowest phase mode's eigenvalues (real and imaginary parts): the law's linear part
  ``c(P)`` on the state ``(phi, Omega^r)`` evaluated on DFT mode 1 and Euler-sampled at
  dt, against the poles fitted to mode 1 of the true robots' phase gaps (Prony's linear
  prediction, on the band above ten noise floors after the tracker's transient);
* the team's angular speed: ``1' phi' / n`` of the law (the wrap terms of the gaps give
  ``1' Delta = 2 pi``; ``1' Omega^r`` is conserved when ``1' Omega^r' = 0``), against the
  slope of the robots' mean unwrapped phase about the target. It holds at every instant,
  not only at the splay state, so the short laser run measures it too.

A slip in the implementation of either version (a sign of the Version 2 term, the
agreement gain) or in the stated law changes the verdict. Runs: ``paper-fig4``'s three
first robots, no events, seed 0.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from proofs import groupring as gr
from proofs.registry import Claim, Result, mutant

IDEAL_SECONDS = 150.0
LASER_SECONDS = 60.0
SPEED_WINDOW = 30.0  # s: the angular speed is the slope over the run's last 30 s
TRANSIENT = 20.0  # s: the tracker's transient (rate about K_d/2) is over by then
GAINS = {2: {"s": 20.0}, 3: {"K_Omega": 0.05, "forcing": {1: 0.06}}}


def _scenario(version: int) -> Any:
    import encircle_core as ec

    sc = ec.load_scenario("paper-fig4")
    return sc.replace(planner={"version": version, "Omega": None, **GAINS[version]},
                      events=[], robots=[r.model_dump() for r in sc.robots if r.active])


@lru_cache(maxsize=4)
def loop_run(version: int, localization: str) -> dict[str, Any]:
    """Phases about the target of one run (``t``, unwrapped ``phase`` in ring order at
    the run's middle) and the scenario's numbers the predictions need."""
    import encircle_core as ec

    sc = _scenario(version)
    seconds = IDEAL_SECONDS if localization == "ideal" else LASER_SECONDS
    backend = "compiled" if localization == "ideal" else "reference"
    a = ec.simulate(sc, localization=localization, duration=seconds, seed=0,
                    backend=backend).arrays
    rel = a["pose"][..., :2] - a["target"][:, None, :]
    ph = np.arctan2(rel[..., 1], rel[..., 0])
    order = np.argsort(np.mod(ph[len(ph) // 2], 2 * np.pi))
    p = sc.planner
    xi = [float(p.forcing.get(r.id, 0.0)) for r in sc.robots]
    return {"t": a["t"], "phase": np.unwrap(ph[:, order], axis=0), "dt": float(sc.dt),
            "gains": {"K_phi": p.K_phi, "s": p.s, "K_Omega": p.K_Omega}, "xi": xi,
            "seconds": seconds}


LOCALIZER_SECONDS = 10.0
LOCALIZER_TOLERANCE = 1e-9


@lru_cache(maxsize=4)
def localizer_agreement(version: int) -> dict[str, Any]:
    """The laser loop's first :data:`LOCALIZER_SECONDS` with the numpy localizer
    (``filter.backend: reference``: :class:`~encircle_core.localization.MultiEKF` and
    :func:`~encircle_core.localization.register`, filter by filter) against the compiled
    bank, which the laser runs use: the two differ only by round-off, so the largest
    difference of every float array (NaN where NaN) must stay within
    :data:`LOCALIZER_TOLERANCE` and every other array must be equal. This puts the numpy
    reference, which no other run uses, in a loop."""
    import encircle_core as ec

    sc = _scenario(version)
    runs = {b: ec.simulate(sc.replace(localization={"filter": {"backend": b}}),
                           localization="laser", duration=LOCALIZER_SECONDS, seed=0,
                           backend="reference").arrays for b in ("compiled", "reference")}
    worst, unequal = 0.0, []
    for key, want in runs["compiled"].items():
        got = runs["reference"].get(key)
        if got is None or got.shape != want.shape:
            unequal.append(key)
        elif want.dtype.kind == "f":
            if not np.array_equal(np.isnan(got), np.isnan(want)):
                unequal.append(key)
            else:
                worst = max(worst, float(np.max(np.abs(np.nan_to_num(got - want)),
                                                initial=0.0)))
        elif not np.array_equal(got, want):
            unequal.append(key)
    return {"seconds": LOCALIZER_SECONDS, "max_abs_difference": worst, "unequal": unequal,
            "ok": not unequal and worst <= LOCALIZER_TOLERANCE}


def _mode_one(phase: np.ndarray) -> np.ndarray:
    """DFT mode 1 of the gap errors ``d_j - 2 pi/n`` (``d_j = phi_{j+1} - phi_j``)."""
    n = phase.shape[1]
    gaps = np.mod(np.roll(phase, -1, axis=1) - phase, 2 * np.pi)
    return (gaps - 2 * np.pi / n) @ np.exp(-2j * np.pi * np.arange(n) / n)


def prony_poles(t: np.ndarray, c: np.ndarray, order: int) -> np.ndarray:
    """Continuous-time poles of ``c`` (uniform samples ``t``) as a sum of ``order``
    exponentials: least-squares linear prediction, then the log of the roots."""
    rows = np.column_stack([c[i:len(c) - order + i] for i in range(order)])
    coef = np.linalg.lstsq(rows, c[order:], rcond=None)[0]
    return np.log(np.roots(np.r_[1.0, -coef[::-1]]).astype(complex)) / (t[1] - t[0])


def _laws(a: Mapping[str, Any]) -> tuple[list[sp.Expr], dict[str, sp.Symbol]]:
    """The asserted laws ``phi'`` (and ``Omega^r'``) as group-ring expressions."""
    bar, delta = gr.neighbour_vectors(gr.Phi)
    sym = {k: sp.Symbol(k, positive=True) for k in ("K_phi", "s", "K_Omega")}
    names = {"phi": gr.Phi, "phi_bar": bar, "Delta": delta, "Omega_r": gr.Omega_v,
             "xi": gr.Xi, **sym}
    return [sp.expand(sp.sympify(a["laws"][k], locals=names))
            for k in ("phi", "Omega_r") if k in a["laws"]], sym


def predictions(a: Mapping[str, Any], n: int, dt: float, gains: Mapping[str, float],
                xi_sum: float) -> dict[str, Any]:
    """Mode 1's Euler-sampled eigenvalues and the team's angular speed from the laws."""
    laws, sym = _laws(a)
    state = [gr.Phi, gr.Omega_v][:len(laws)]
    vals = {sym[k]: sp.Float(v) for k, v in gains.items() if v is not None}
    w1 = sp.exp(2 * sp.pi * sp.I / n)
    block = sp.Matrix([[sp.expand(law).coeff(x).subs(gr.P, w1).subs(vals) for x in state]
                       for law in laws])
    M = np.array(block.evalf(), dtype=complex)
    mu = np.linalg.eigvals(np.eye(len(laws)) + dt * M)
    out: dict[str, Any] = {"mode1_block": str(block), "eigenvalues": np.log(mu) / dt}
    conserved = len(laws) < 2 or gr.ones_dot(laws[1], sp.Integer(n)) == 0
    total = gr.ones_dot(laws[0], sp.Integer(n)).subs(
        {gr.Phi.subs(gr.P, 1): 0, gr.Omega_v.subs(gr.P, 1): 0,
         gr.Xi.subs(gr.P, 1): xi_sum}).subs(vals)
    # 1' phi' / n: Phi's coefficient vanishes at P = 1 for a law of gaps; Omega^r's sum
    # starts at 0 and stays when 1' Omega^r' = 0
    out["speed"] = float(total) / n if conserved and total.is_number else None
    out["speed_derivation"] = {"1' phi'": str(total), "1' Omega_r' = 0": bool(conserved)}
    return out


def _measure(run: dict[str, Any], order: int) -> dict[str, Any]:
    t, ph = run["t"], run["phase"]
    late = t > run["seconds"] - SPEED_WINDOW
    out: dict[str, Any] = {"speed": float(np.polyfit(t[late], ph[late].mean(axis=1), 1)[0])}
    c = _mode_one(ph)
    floor = float(np.median(np.abs(c[late])))
    band = (t > TRANSIENT) & (np.abs(c) > 10.0 * floor)
    first_out = np.flatnonzero((t > TRANSIENT) & ~band)
    if first_out.size:
        band &= t < t[first_out[0]]
    out.update(noise_floor=floor, fit_points=int(band.sum()))
    if band.sum() >= 20 * order:
        out["eigenvalues"] = np.sort_complex(prony_poles(t[band], c[band], order))
        out["fit_s"] = [float(t[band][0]), float(t[band][-1])]
    return out


def _check(a: Mapping[str, Any]) -> Result:
    version, tol = int(a["version"]), float(a["tolerance"])
    ev: dict[str, Any] = {"scenario": "paper-fig4's robots 1-3, no events, seed 0",
                          "gains": {k: v for k, v in GAINS[version].items()}}
    bad: dict[str, Any] | None = None
    for loc, speed_tol in (("ideal", tol), ("laser", float(a["laser_speed_tolerance"]))):
        run = loop_run(version, loc)
        n = run["phase"].shape[1]
        pred = predictions(a, n, run["dt"], run["gains"], sum(run["xi"]))
        meas = _measure(run, len(a["laws"]))
        row: dict[str, Any] = {"n": n, "seconds": run["seconds"],
                               "speed_predicted": pred["speed"], "speed_measured": meas["speed"],
                               "speed_derivation": pred["speed_derivation"],
                               "noise_floor": meas["noise_floor"]}
        if pred["speed"] is None:
            return Result("open", ("simulation", "group-ring"), {**ev, loc: row})
        row["speed_rel_error"] = abs(meas["speed"] / pred["speed"] - 1)
        if row["speed_rel_error"] > speed_tol:
            bad = bad or {"localization": loc, "what": "angular speed", **row}
        if loc == "ideal":
            want = np.sort_complex(pred["eigenvalues"])
            row.update(mode1_block=pred["mode1_block"], eigenvalues_predicted=want.tolist())
            if "eigenvalues" not in meas:
                return Result("open", ("simulation", "group-ring"), {**ev, loc: row})
            got = meas["eigenvalues"]
            err = float(np.max(np.abs(got - want)) / np.max(np.abs(want)))
            row.update(eigenvalues_fitted=got.tolist(), fit_s=meas["fit_s"],
                       eigenvalue_rel_error=err)
            if err > tol:
                bad = bad or {"localization": loc, "what": "mode-1 eigenvalues", **row}
        ev[loc] = row
    methods = ("simulation", "group-ring", "prony")
    if version == 2:
        # the laser loop above ran the compiled localizer; its numpy reference must agree
        ev["localizer_reference_vs_compiled"] = localizer_agreement(version)
        if not ev["localizer_reference_vs_compiled"]["ok"]:
            return Result("open", methods, ev)
    if bad is not None:
        return Result("refuted", methods, ev, counterexample={
            "scenario": "paper-fig4 robots 1-3", "version": version, "seed": 0, **bad})
    return Result("confirmed", methods, ev)


_V2 = {"phi": "K_phi*(phi_bar - phi) + Delta/s"}
_V3 = {"phi": "Omega_r + K_phi*(phi_bar - phi) + xi", "Omega_r": "K_Omega*(phi_bar - phi)"}
_SCOPE = {"n": "n = 3 (paper-fig4's first window), ideal and laser loops",
          "gains": "paper-fig4 with Version 2 s = 20 s, Version 3 K_Omega = 0.05, "
                   "xi_1 = 0.06; dt = 0.05 s"}
CLAIMS = (
    Claim("v2-closed-loop", "Sec. 4, Eq. (4), in the robots' full loop",
          "Version 2 run by the robots (planner, flatness, DFL, unicycle): the phase gaps "
          "decay with the sampled eigenvalues of K_phi (C - I) + D/s and the team turns at "
          "2 pi/(n s)", _check,
          {"version": 2, "laws": _V2, "tolerance": 0.05, "laser_speed_tolerance": 0.1},
          (mutant("Version 2 term with the opposite sign",
                  laws={"phi": "K_phi*(phi_bar - phi) - Delta/s"}),
           mutant("Version 2 term without its 1/s", laws={"phi": "K_phi*(phi_bar - phi) "
                                                          "+ Delta"})),
          _SCOPE, ("prop2",), cost=3.5),
    Claim("v3-closed-loop", "Sec. 4, Eqs. (5)-(6), in the robots' full loop",
          "Version 3 run by the robots: mode 1 of the phase gaps decays with the sampled "
          "eigenvalues of the (phi, Omega^r) block [[K_phi (C - I), 1], [K_Omega (C - I), "
          "0]] and the team turns at mean(xi)", _check,
          {"version": 3, "laws": _V3, "tolerance": 0.05, "laser_speed_tolerance": 0.1},
          (mutant("agreement on Omega^r without its gain",
                  laws={**_V3, "Omega_r": "(phi_bar - phi)"}),
           mutant("forcing counted twice",
                  laws={**_V3, "phi": "Omega_r + K_phi*(phi_bar - phi) + 2*xi"})),
          _SCOPE, ("prop3",), cost=3.0),
)
