"""Claims that need the full simulator (planner + flatness + DFL + unicycle, wheel
saturation, sampling at dt): checked on ``encircle_core`` runs.

``proofs`` may not import ``encircle_core``, so these claims live here and are added by
name to the registry (``run_claims(extra=("analysis.claims_sim",))``, which
``encircle verify`` and the report do); their checks consume an asserted statement and
carry mutants like every other claim.

Choices: the formation error is ``E(t) = max_i |d_i - 2 pi/n| / (2 pi/n)``, ``d_i`` the
gaps between the true robot phases about the target (robots sorted by phase); the "2%
band" is ``E <= 0.02`` for the rest of the event window. ``closed-loop-local`` fits the
radius, phase and tracker modes each above its noise floor (:mod:`analysis.formation_modes`)
and takes the slowest as the formation's rate. Runs: ``paper-fig4`` with
ideal localization for 420 s (the join at 200 s, n = 3 -> 4, and the kidnap at 310 s,
n = 4 -> 3), seed 0; mutants that break the assumption change ``K_phi``. Target speed:
``paper-fig6``'s gains with the target on a straight line at ``ratio R Omega``, 30 degrees
off the x axis (both of its coordinates move); "breaks down" means a radial error above
``tol R`` over the last 60 s of 200 s.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from proofs.registry import Claim, Result, mutant

DURATION = 420.0
#: the claims that use the paper-fig4 runs (ideal and the shared laser run) run in one worker
GROUP = "paper-fig4-420s"
WINDOWS = ((0.0, 200.0), (200.0, 310.0), (310.0, DURATION))


@lru_cache(maxsize=4)
def formation_error(K_phi: float | None = None, localization: str = "ideal"
                    ) -> dict[str, np.ndarray | float]:
    """``t``, ``E(t)``, ``n(t)`` of the ``paper-fig4`` run (``localization``: ideal or
    laser), optionally with another ``K_phi``; cached per process (the claims and their
    mutants share it; the laser run at the scenario's gains is the one the closed-loop
    claims share, :func:`analysis.closed_loop_sim.laser_run`)."""
    from encircle_core.sim.scenario import load_scenario, scenario_from_dict
    from encircle_core.sim.simulate import simulate

    sc = load_scenario("paper-fig4")
    if K_phi is not None:
        data = sc.model_dump()
        data["planner"]["K_phi"] = K_phi
        sc = scenario_from_dict(data)
    if localization == "laser" and K_phi is None:
        from analysis.closed_loop_sim import LASER_DURATION, laser_run

        if LASER_DURATION < DURATION:
            raise RuntimeError("the shared laser run is shorter than the claims' windows")
        run = laser_run()
    else:
        run = simulate(sc, localization=localization, duration=DURATION, seed=0)
    a = run.arrays
    keep = a["t"] <= DURATION + 1e-9
    t, pose, act, tg = a["t"][keep], a["pose"][keep], a["active"][keep], a["target"][keep]
    from analysis.formation_modes import mode_errors

    with np.errstate(invalid="ignore"):
        modes = mode_errors(t, pose, act, tg, a["ref"][keep], float(sc.planner.R))
    E, N = modes["phase"], act.sum(axis=1)
    return {"t": t, "E": E, "n": N, "dt": float(sc.dt), "K_phi": float(sc.planner.K_phi),
            "Kd": float(sc.tracker.Kd), "Kp": float(sc.tracker.Kp),
            "K_rho": float(sc.planner.K_rho), "modes": modes}


def _rate(expr: str, n: int, K_phi: float, dt: float, Kp: float, Kd: float,
          K_rho: float = 0.0) -> float:
    loc = {"n": sp.Integer(n), "K_phi": sp.Float(K_phi), "dt": sp.Float(dt),
           "K_p": sp.Float(Kp), "K_d": sp.Float(Kd), "K_rho": sp.Float(K_rho)}
    return float(sp.sympify(expr, locals=loc))


def _window(run: dict, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray, int]:
    sel = (run["t"] > lo) & (run["t"] < hi)
    return run["t"][sel], run["E"][sel], int(np.median(run["n"][sel]))


def _prompt(a: Mapping[str, Any]) -> Result:
    run = formation_error()
    band, lo_f, hi_f = float(a["band"]), float(a["ratio_min"]), float(a["ratio_max"])
    rows = []
    for t0, t1 in WINDOWS[1:]:
        t, E, n = _window(run, t0, t1)
        rate = _rate(a["rate"], n, run["K_phi"], run["dt"], run["Kp"], run["Kd"])
        E0 = float(E[0])
        outside = np.flatnonzero(~(E <= band))
        t_in = float(t[outside[-1] + 1] - t0) if outside.size and outside[-1] + 1 < t.size \
            else (0.0 if not outside.size else float("inf"))
        pred = float(np.log(E0 / band) / rate) if E0 > band else 0.0
        rows.append({"event_time": t0, "n": n, "E_after_event": E0, "rate_1/s": rate,
                     "predicted_s": pred, "measured_s": t_in,
                     "ratio": t_in / pred if pred > 0 else float("nan")})
    ev = {"band": band, "windows": rows, "prediction": "log(E(t_event+)/band)/rate, the slowest "
          "mode carrying the whole error", "scenario": "paper-fig4, ideal localization, seed 0"}
    ok = all(lo_f <= r["ratio"] <= hi_f for r in rows)
    if ok:
        return Result("confirmed", ("simulation", "closed-form"), ev)
    bad = next(r for r in rows if not lo_f <= r["ratio"] <= hi_f)
    return Result("refuted", ("simulation", "closed-form"), ev,
                  counterexample={"scenario": "paper-fig4", "localization": "ideal", "seed": 0,
                                  **bad})


def _decay_rows(run: dict, rates: Mapping[str, str]) -> list[dict[str, Any]]:
    """Per event window: every mode fitted above its noise floor
    (:mod:`analysis.formation_modes`), the formation rate (the slowest fitted mode) and the
    prediction: the least asserted rate among the modes excited in the window."""
    from analysis.formation_modes import MODES, fit_mode

    rows = []
    for t0, t1 in WINDOWS:
        sel = (run["t"] > t0) & (run["t"] < t1)
        t, n = run["t"][sel], int(np.median(run["n"][sel]))
        fits = {m: fit_mode(t, run["modes"][m][sel], m, t1) for m in MODES}
        for m, f in fits.items():
            if m in rates:
                f["predicted"] = _rate(rates[m], n, run["K_phi"], run["dt"], run["Kp"],
                                       run["Kd"], run["K_rho"])
        excited = [m for m in MODES if fits[m]["rate"] is not None]
        row: dict[str, Any] = {"event_time": t0, "n": n, "modes": fits, "excited": excited,
                               "measured": None}
        asserted = [fits[m]["predicted"] for m in excited if m in rates]
        if excited and asserted:
            slowest = min(excited, key=lambda m: fits[m]["rate"])
            row.update(slowest=slowest, measured=fits[slowest]["rate"],
                       predicted=min(asserted))
            row["ratio"] = row["measured"] / row["predicted"]
        rows.append(row)
    return rows


def _local(a: Mapping[str, Any]) -> Result:
    tol = float(a["tolerance"])
    ev: dict[str, Any] = {
        "prediction": "min over the modes excited in the window of radius K_rho, phase "
                      "-log|1 - dt K_phi (1 - cos 2 pi/n)|/dt (the sampled slowest planner "
                      "mode), tracker K_d/2; measured: the slowest fitted mode",
        "fit_bands": "radius, phase: one decade from 10 noise floors (median of the window's "
                     "last 30 s), capped at 0.1; tracker: from 2/3 of its post-event peak to "
                     "a tenth of it (analysis.formation_modes)",
        "scenario": "paper-fig4, seed 0"}

    def bad_row(rows: list[dict[str, Any]]) -> dict[str, Any] | None:
        return next((r for r in rows if r["measured"] is None or abs(r["ratio"] - 1) > tol),
                    None)

    failed: dict[str, dict[str, Any]] = {}
    for mode in ("ideal", "laser"):
        run = formation_error(a["K_phi"], mode)
        rows = _decay_rows(run, a["rates"])
        ev[f"{mode}_windows"] = rows
        ev["K_phi"], ev["K_rho"], ev["dt"] = run["K_phi"], run["K_rho"], run["dt"]
        bad = bad_row(rows)
        if bad is not None:
            failed[mode] = {"scenario": "paper-fig4", "localization": mode, "seed": 0,
                            "K_phi": run["K_phi"], **bad}
            if mode == "ideal":
                # the statement's own loop: no estimation can be blamed
                return Result("refuted", ("simulation", "closed-form"), ev,
                              counterexample=failed[mode])
    if "laser" in failed:
        # the rates hold with exact relative poses and not with the laser's estimates:
        # the statement holds under a condition it leaves out, shown by the laser window
        bad = failed["laser"]
        ratio = "none fitted" if bad["measured"] is None else f"{bad['ratio']:.3f}"
        return Result("conditional", ("simulation", "closed-form"), ev,
                      condition=f"exact relative poses (ideal localization); with the laser's "
                                f"estimates the window at {bad['event_time']:g} s decays at "
                                f"{ratio} of the predicted rate",
                      counterexample=bad)
    return Result("confirmed", ("simulation", "closed-form"), ev)


TARGET_HEADING = np.pi / 6  # rad: the target's straight path, 30 degrees off the x axis


@lru_cache(maxsize=16)
def target_speed_error(ratio: float, horizon: float = 200.0) -> float:
    """``max |rho - R| / R`` over the last 60 s of ``paper-fig6`` with the target walking a
    straight line (heading :data:`TARGET_HEADING`) at ``ratio`` times the robots'
    reference speed ``R Omega``."""
    from encircle_core.sim.scenario import load_scenario, scenario_from_dict
    from encircle_core.sim.simulate import simulate

    data = load_scenario("paper-fig6").model_dump()
    vt = ratio * data["planner"]["R"] * data["planner"]["Omega"]
    # a heading that moves both coordinates (and each by its own amount), so that a slip
    # in how the loop follows either coordinate of the target shows
    dx, dy = np.cos(TARGET_HEADING), np.sin(TARGET_HEADING)
    data["target"]["waypoints"] = [[0.0, 0.0, 0.0],
                                   [horizon, vt * horizon * dx, vt * horizon * dy]]
    data["duration"] = horizon
    run = simulate(scenario_from_dict(data), localization="ideal", seed=0)
    a = run.arrays
    sel = a["t"] > horizon - 60.0
    rel = a["pose"][sel, :, :2] - a["target"][sel, None, :]
    R = data["planner"]["R"]
    return float(np.nanmax(np.abs(np.hypot(rel[..., 0], rel[..., 1]) - R)) / R)


def _breakdown_ratio(tol: float, lo: float = 0.1, hi: float = 2.0) -> dict[str, Any]:
    """Root of ``error(ratio) = tol`` by regula falsi (Illinois) on the simulator, bracketed
    by ``[lo, hi]``."""
    flo, fhi = target_speed_error(lo) - tol, target_speed_error(hi) - tol
    steps = [(lo, flo + tol), (hi, fhi + tol)]
    if flo > 0 or fhi < 0:
        return {"ratio": None, "steps": steps}
    side = 0
    x = lo
    for _ in range(6):
        x = round(hi - fhi * (hi - lo) / (fhi - flo), 6)
        fx = target_speed_error(x) - tol
        steps.append((x, fx + tol))
        if abs(fx) < 0.02 * tol:
            break
        if fx < 0:
            lo, flo = x, fx
            fhi = fhi / 2 if side == -1 else fhi
            side = -1
        else:
            hi, fhi = x, fx
            flo = flo / 2 if side == 1 else flo
            side = 1
    return {"ratio": x, "steps": steps}


def _target_speed(a: Mapping[str, Any]) -> Result:
    from encircle_core.sim.scenario import load_scenario

    sc = load_scenario("paper-fig6")
    tol = float(a["tol"])
    found = _breakdown_ratio(tol)
    loc = {"tol": sp.Float(tol), "K_p": sp.Float(sc.tracker.Kp), "K_d": sp.Float(sc.tracker.Kd),
           "Omega": sp.Float(sc.planner.Omega)}
    predicted = float(sp.sympify(a["breakdown"], locals=loc))
    err_ok = target_speed_error(float(a["ratio_ok"]))
    ev = {"tol_of_R": tol, "search": [{"ratio": r, "max_rel_radial_error": e}
                                      for r, e in found["steps"]],
          "breakdown_ratio_simulated": found["ratio"], "breakdown_ratio_asserted": predicted,
          "error_at_ratio_ok": err_ok, "ratio_ok": float(a["ratio_ok"]),
          "mechanism": "the tracker has no target velocity: steady lag v_t K_d/K_p, i.e. a "
                       "radial error (K_d/K_p) v_t/R = (K_d Omega/K_p) ratio",
          "scenario": "paper-fig6 gains, straight target path, ideal localization, 200 s"}
    ok = (found["ratio"] is not None and abs(found["ratio"] / predicted - 1) <= 0.1
          and err_ok <= tol)
    if ok:
        return Result("confirmed", ("simulation", "regula-falsi"), ev)
    return Result("refuted", ("simulation", "regula-falsi"), ev,
                  counterexample={"scenario": "paper-fig6 (straight target path)", "seed": 0,
                                  "ratio_ok": float(a["ratio_ok"]), "error_at_ratio_ok": err_ok,
                                  "breakdown_simulated": found["ratio"],
                                  "breakdown_asserted": predicted})


_PLANNER = "K_phi*(1 - cos(2*pi/n))"
_LOCAL_RATES = {"radius": "K_rho", "phase": "-log(Abs(1 - dt*K_phi*(1 - cos(2*pi/n))))/dt",
                "tracker": "K_d/2"}
CLAIMS = (
    Claim("sec6-prompt-recovery", "Sec. 6, Figs. 4-5", "after a join or a kidnap the formation "
          "is promptly reached: the time to the 2% band is the slowest-mode prediction "
          "log(E0/0.02)/(K_phi (1 - cos(2 pi/n)))", _prompt,
          {"rate": _PLANNER, "band": 0.02, "ratio_min": 0.6, "ratio_max": 1.2},
          (mutant("rate doubled", rate="2*" + _PLANNER),
           mutant("rate with pi/n", rate="K_phi*(1 - cos(pi/n))")),
          {"n": "n = 4 (join), 3 (kidnap)", "gains": "paper-fig4: K_phi = 0.1, K_p = 1, K_d = 2"},
          ("prop1",), cost=0.7, group=GROUP),
    Claim("closed-loop-local", "Secs. 4 and 6 (the robots' full loop)", "the formation of the "
          "full loop (planner + flatness + DFL + unicycle, saturation, sampling at dt) is "
          "locally exponentially stable at min(K_rho, sampled slowest planner mode, K_d/2): "
          "radius, phase and tracker modes each decay at their rate, the formation at the "
          "slowest", _local,
          {"rates": _LOCAL_RATES, "tolerance": 0.05, "K_phi": None},
          (mutant("radius mode dropped (phase gaps only)",
                  rates={k: v for k, v in _LOCAL_RATES.items() if k != "radius"}),
           mutant("radius rate 2 K_rho", rates={**_LOCAL_RATES, "radius": "2*K_rho"}),
           mutant("phase rate of the unsampled mode doubled",
                  rates={**_LOCAL_RATES, "phase": "2*" + _PLANNER}),
           mutant("gain outside the sampled domain (K_phi dt = 2.25 > 2/m_max)", K_phi=45.0)),
          {"n": "n = 3, 4, 3 (paper-fig4 windows; ideal and laser loops)",
           "gains": "paper-fig4, dt = 0.05 s; "
           "assumption K_phi dt < 2/m_max (lyapunov-sampled-data)"},
          ("prop1", "lyapunov-tracker"), cost=6.5, group=GROUP),
    Claim("sec6-target-speed", "Sec. 6, Fig. 6", "encirclement is satisfactory (radial error "
          "within 10% of R) while the target is at most 1/10 as fast as the robots; it breaks "
          "down at the ratio tol K_p/(K_d Omega) (found by root search in simulation)",
          _target_speed, {"ratio_ok": 0.1, "tol": 0.1, "breakdown": "tol*K_p/(K_d*Omega)"},
          (mutant("breakdown without K_d", breakdown="tol*K_p/Omega"),
           mutant("satisfactory up to equal speeds", ratio_ok=1.0)),
          {"n": "n = 4 (paper-fig6)", "gains": "K_phi = 0.1, Omega = 0.1, K_p = 1, K_d = 2"},
          ("lyapunov-tracker",), cost=0.1),
)
