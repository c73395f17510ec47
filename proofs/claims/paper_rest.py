"""The rest of the paper, verdicted: Secs. 2, 4, 5 and 6 side statements.

Choices the paper leaves open, stated here:

* ``sec2-graphs``: the communication set of robot i is a disc of radius ``r_i`` about it
  (a radio); the paper's "undirected" needs ``j in D_c(i) <=> i in D_c(j)``.
* ``sec4-locality``: "needed" means the robot's reference rates, as functions of all
  phases, have nonzero partial derivatives only for the listed ring offsets.
* ``sec4-ties``: a tie is a zero initial gap between two robots (same phase, e.g. at
  different radii); it is resolved if every gap is positive for every t > 0.
* ``sec5-subnets-merge``: subnets are the weakly connected components of the robot
  detection graph (the target excluded); each converges to its own regular polygon on the
  circle of radius R rotating at Omega (Prop. 1 applied to the subnet), so Version 1
  subnets keep their relative phases and merge iff some robot then sees one of another
  subnet ahead of it within the detector's radius.
* ``sec6-laser-geometry``: the laser is a frontal sector (aperture centred on the heading)
  with the range limit of Sec. 6; the condition is Sec. 5's at the splay state.
* ``v3-sampled-limit-cycle``: the sorted Version 3 planner of :func:`proofs.reference.
  sorted_flow` (explicit Euler at step h); "limit cycle" means the phase-gap error stays
  bounded away from 0 without diverging.
* ``sec4-transient``: the reference starts at the robot's position but with the flat map's
  heading and speed; the robot's xi starts at the reference speed (DFL), so the initial
  velocity error is that of the heading mismatch.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from proofs import groupring as gr
from proofs.reference import Case, sorted_flow
from proofs.registry import Claim, Result, mutant


# ---------------------------------------------------------------------------- sec2-graphs
def _graphs(a: Mapping[str, Any]) -> Result:
    ri, rj = sp.symbols("r_i r_j", positive=True)
    same = a["radii"] == "equal"
    rj_ = ri if same else rj
    # undirected: {d <= r_i} == {d <= r_j} for every distance d >= 0 iff r_i = r_j
    undirected = sp.simplify(ri - rj_) == 0
    contained = a["D_p_in_D_c"]  # j in D_p(i) (d <= r_p <= r_i) and i in D_c(j) (d <= r_j)
    ev = {"undirected_iff": "r_i = r_j (the sets {d <= r_i} and {d <= r_j} coincide)",
          "contains": "i detects j => d <= r_p <= r_i and, with r_i = r_j, d <= r_j: a "
                      "communication edge both ways",
          "asserted": dict(a), "exception": "the target and its in-arcs (it does not talk)"}
    if undirected and contained:
        return Result("proved", ("sympy", "metric-symmetry"), ev)
    if not contained:
        cx = {"r_radio": 1.0, "r_detect": 2.0, "distance": 1.5,
              "detects": True, "communicates": False}
        return Result("refuted", ("sympy",), ev, counterexample=cx)
    cx = {"r_i": 2.0, "r_j": 1.0, "distance": 1.5, "i_reaches_j": 1.5 <= 2.0,
          "j_reaches_i": 1.5 <= 1.0, "i_detects_j_with_r_p = r_i": True}
    return Result("conditional", ("sympy", "metric-symmetry"), ev,
                  condition="every robot's D_c is a disc of the same radius about it (a "
                            "symmetric relation), with D_p inside it", counterexample=cx)


# ------------------------------------------------------------------------- sec4-locality
def _locality(a: Mapping[str, Any]) -> Result:
    K, KO, f = sp.symbols("K_phi K_Omega f", positive=True)
    E, Dl = gr.neighbour_operators()  # from the gaps ahead and behind, not from C and D
    ops = {1: {"phi'": K * E}, 2: {"phi'": K * E + f * Dl},
           3: {"phi'": K * E, "Omega'": KO * E}}
    support: dict[str, list[int]] = {}
    for v in a["versions"]:
        for name, op in ops[v].items():
            terms = sp.Add.make_args(sp.expand(op))
            support[f"v{v} {name}"] = sorted({int(t.as_coeff_exponent(gr.P)[1]) for t in terms})
    allowed = set(a["support"])
    bad = {k: s for k, s in support.items() if not set(s) <= allowed}
    ev = {"support_of_phase_operators": support,
          "derived_from_gaps": {"phi_bar - phi": str(E), "Delta": str(Dl),
                                "equal_to_appendix_C_minus_1_and_D":
                                    sp.expand(E - (gr.C - 1)) == 0 and sp.expand(Dl - gr.D) == 0},
          "own_state": "Version 3 also uses the robot's own Omega_i^r and xi_i",
          "meaning": "(P^k phi)_i = phi_{i+k}: exponent -1 = predecessor, +1 = successor"}
    if not bad:
        return Result("proved", ("sympy", "group-ring"), ev)
    key = next(iter(bad))
    k = next(x for x in bad[key] if x not in allowed)
    n = 5
    M = gr.to_matrix(ops[int(key[1])][key.split()[1]].subs({K: 1.0, KO: 0.5, f: 0.3}), n)
    cx = {"version": int(key[1]), "n": n, "rate": key.split()[1], "robot": 0,
          "depends_on_robot": k % n, "partial_derivative": float(M[0, k % n])}
    return Result("refuted", ("sympy", "group-ring"), ev, counterexample=cx)


# ----------------------------------------------------------------------------- sec4-ties
def _ties(a: Mapping[str, Any]) -> Result:
    from proofs.claims.ordering import _nonnegative, _taps

    version = int(a["version"])
    taps = _taps(version)
    strict = _strict_positive(taps["succ"], a["K_phi"])
    pred_ok = _nonnegative(taps["pred"], a["K_phi"], a["condition"])
    ev = {"taps": {k: str(v) for k, v in taps.items()},
          "argument": "G + c I >= 0 with the successor taps > 0 is irreducible (the directed "
                      "ring), so exp(G t) > 0 entrywise for t > 0: from gaps d(0) >= 0 with "
                      "zeros and sum 2 pi, every gap is > 0 for all t > 0",
          "successor_tap_positive": bool(strict), "predecessor_tap_nonnegative": bool(pred_ok)}
    if strict and pred_ok:
        return Result("proved", ("sympy", "metzler", "irreducible"), ev)
    if version == 2 and not pred_ok:
        c = Case(2, (0.0, 0.0, 2.0), K_phi=0.5, s=0.5)
    else:
        c = Case(version, (0.0, 0.0, 2.0), K_phi=0.0, Omega=0.3)
    from proofs.reference import gaps, trajectory

    _, z = trajectory(c, 5.0, 51)
    mg = gaps(z[:, :3]).min(axis=1)
    cx = {**c.as_dict(), "min_gap_over_t_in_(0,5]": float(mg[1:].min())}
    cond = "K_phi > 0" if version == 1 else "K_phi >= 1/s (K_phi s >= 1)"
    return Result("conditional", ("sympy", "expm"), ev, condition=cond, counterexample=cx)


def _strict_positive(expr: sp.Expr, domain: str) -> bool:
    K = gr.gain_symbol("K_phi", domain)
    e = expr.subs({sp.Symbol("K_phi", real=True): K, sp.Symbol("s", real=True):
                   sp.Symbol("s", positive=True)})
    return bool(sp.simplify(e).is_positive)


# -------------------------------------------------------------------- sec5-subnets-merge
def _merge(a: Mapping[str, Any]) -> Result:
    n, nA, nB, R, k = sp.symbols("n n_A n_B R k", positive=True)
    u = sp.Symbol("u", nonnegative=True)
    radius = sp.sympify(a["radius"], locals={"n": n, "R": R})
    # two subnets on the circle, B the larger (n_B >= n_A): an A robot splits a B gap of
    # 2 pi/n_B, so some switch gap (A -> B or B -> A) is <= pi/n_B <= 2 pi/n
    pigeon = sp.factor(sp.simplify((2 * sp.pi / (nA + nB) - sp.pi / nB).subs(nB, nA + u)))
    # the robot behind sees the one ahead at bearing g/2 (< pi/2 for g < pi), distance
    # 2R sin(g/2); worst g = 2 pi/n (interleaved equal subnets, n even)
    need_even = sp.simplify(radius.subs(n, 2 * k) - 2 * R * sp.sin(sp.pi / (2 * k)))
    need_odd = sp.simplify(radius.subs(n, 2 * k + 1) - 2 * R * sp.sin(sp.pi / (2 * k + 2)))
    ok_even = need_even == 0 or need_even.is_nonnegative
    ok_odd = ok_even and _sin_arg_dominates(radius, n, R, k)
    occluded = _occluded_team_sizes(n, R)
    n_min = int(sp.sympify(a["n_domain"], locals={"n": n}).rhs)
    ev = {"pigeonhole_2pi/n - pi/n_B (n_B = n_A + u)": str(pigeon),
          "worst_switch_gap": "2 pi/n for n even (interleaved equal subnets), 2 pi/(n+1) odd",
          "radius_minus_worst_chord_even_n=2k": str(need_even),
          "radius_minus_bound_odd_n=2k+1": str(need_odd),
          "occlusion": "at the splay state a robot sees its ring neighbour pi/2 - pi/n away "
                       "from the target's bearing (acos of sin(pi/n)); at 0 the neighbour is "
                       "behind the target (distance 2R sin(pi/n) > R) and never detected "
                       f"(sec5-sensing): team sizes {sorted(occluded)}",
          "drift": "Version 1 subnets rotate at the same Omega: relative phases are frozen"}
    methods = ("sympy", "pigeonhole")
    pig_ok = sp.simplify(pigeon).is_nonnegative
    if not (ok_even and ok_odd and pig_ok):
        kk = 2
        chord = float(2 * 0.5 * np.sin(np.pi / (2 * kk)))
        cx = {"version": 1, "R": 0.5, "subnet_A_phases": [0.0, float(np.pi)],
              "subnet_B_phases": [float(np.pi / 2), float(3 * np.pi / 2)],
              "nearest_chord": chord, "radius": float(radius.subs({n: 2 * kk, R: 0.5})),
              "why": "interleaved regular subnets at the steady state: every robot's nearest "
                     "robot of the other subnet is beyond the radius, forever"}
        return Result("refuted", methods, ev, counterexample=cx)
    bad = sorted(m for m in occluded if m >= n_min)
    if not bad:
        return Result("proved", methods, ev)
    m = bad[0]
    phases = [float(2 * np.pi * j / m) for j in range(m)]
    cx = {"n": m, "R": 0.5, "phases": phases,
          "distance": float(2 * 0.5 * np.sin(np.pi / m)),
          "angle_between_target_and_neighbour": float(np.pi / 2 - np.pi / m),
          "why": "the neighbour is behind the target, on the same bearing"}
    return Result("conditional", methods, ev, condition=f"n >= {max(occluded) + 1} (and the "
                  "sector of Sec. 5 with radius >= 2R sin(pi/n); Version 1 subnets keep their "
                  "relative phases)", counterexample=cx)


def _occluded_team_sizes(n: sp.Symbol, R: sp.Symbol) -> set[int]:
    """Team sizes whose splay state hides each robot's ring neighbour behind the target.

    Robot at ``p = (R, 0)``, its neighbour at ``q = R (cos x, sin x)``, ``x = 2 pi/n``: the
    bearings of the target (``-p``) and of the neighbour (``q - p``) coincide where
    ``(-p).(q - p) > 0`` and ``((-p).(q - p))^2 = |p|^2 |q - p|^2`` (Cauchy-Schwarz with
    equality), ``q != p``; solved for x in ``(0, 2 pi]``, then ``n = 2 pi/x``.
    """
    x = sp.Symbol("x", real=True)
    p = sp.Matrix([R, 0])
    q = R * sp.Matrix([sp.cos(x), sp.sin(x)])
    dot, norm2 = sp.expand((-p).dot(q - p)), sp.expand((q - p).dot(q - p))
    eq = sp.simplify((dot**2 - p.dot(p) * norm2) / R**4)
    roots = sp.solveset(eq, x, sp.Interval.Lopen(0, 2 * sp.pi))
    out = set()
    for r in roots:
        if sp.simplify(norm2.subs(x, r)).is_positive and sp.simplify(dot.subs(x, r)).is_positive:
            size = sp.simplify(2 * sp.pi / r)
            if size.is_integer:
                out.add(int(size))
    return out


def _sin_arg_dominates(radius: sp.Expr, n: sp.Symbol, R: sp.Symbol, k: sp.Symbol) -> bool:
    """``radius(2k+1) >= 2R sin(pi/(2k+2))`` when ``radius = 2R sin(g(n))`` with
    ``g(2k+1) >= pi/(2k+2)`` and both in ``(0, pi/2]`` (sin increasing there)."""
    w = sp.Wild("w")
    match = (radius / (2 * R)).match(sp.sin(w))
    if not match:
        return False
    arg = match[w].subs(n, 2 * k + 1)
    diff = sp.simplify(arg - sp.pi / (2 * k + 2))
    return bool(diff == 0 or diff.is_nonnegative) and bool(
        sp.simplify(sp.pi / 2 - arg.subs(k, 1)).is_nonnegative)


# ------------------------------------------------------------------- sec6-laser-geometry
def _laser(a: Mapping[str, Any]) -> Result:
    from proofs.claims.section5 import splay_bearings

    half = np.radians(float(a["aperture_deg"])) / 2
    rng_, R = float(a["range"]), float(a["R"])
    rows, fails = {}, []
    for n in range(int(a["n_min"]), int(a["n_max"]) + 1):
        b = splay_bearings(n, 0.06, R)
        ahead = "succ" if abs(b["succ_bearing"]) < abs(b["pred_bearing"]) else "pred"
        t_ok = abs(b["target_bearing"]) < half and b["target_dist"] <= rng_
        a_ok = abs(b[f"{ahead}_bearing"]) < half and b[f"{ahead}_dist"] <= rng_
        occl = abs(b[f"{ahead}_bearing"] - b["target_bearing"]) < 1e-9
        rows[str(n)] = {"target": bool(t_ok), "robot_ahead": bool(a_ok), "occluded": bool(occl),
                        "needed_radius": float(max(R, 2 * R * np.sin(np.pi / n)))}
        if not (t_ok and a_ok) or occl:
            fails.append(n)
    ev = {"half_aperture_rad": half, "range_m": rng_, "R_m": R, "per_n": rows,
          "strict": "the target is at bearing exactly pi/2: the aperture must exceed pi"}
    if not fails:
        return Result("proved", ("closed-form", "flatness-map"), ev)
    cx = {"n": fails[0], "aperture_deg": float(a["aperture_deg"]), "range": rng_, "R": R,
          **splay_bearings(fails[0], 0.06, R)}
    if fails == [2]:
        return Result("conditional", ("closed-form", "flatness-map"), ev,
                      condition="n >= 3 (the n = 2 dipole: the other robot is behind the "
                                "target)", counterexample=cx)
    return Result("refuted", ("closed-form", "flatness-map"), ev, counterexample=cx)


# ---------------------------------------------------------------- v3-sampled-limit-cycle
@lru_cache(maxsize=16)
def _v3_run(n: int, kphi_h: float, h: float, kom: float) -> dict[str, float]:
    phi0 = tuple(2 * np.pi * np.arange(n) / n + 0.05 * np.sin(1.7 * np.arange(n)))
    c = Case(3, phi0, K_phi=kphi_h / h, K_Omega=kom, xi=(0.0,) * n)
    r = sorted_flow(c, 400 * h, h)
    return {"final_max_gap_error": float(r["final_max_gap_error"]),
            "smallest_gap": float(r["smallest_gap"])}


#: the cases tried: team sizes, K_Omega values and factors on the asserted threshold (3% on
#: either side of the boundary the statement draws), at one step h
LIMIT_CYCLE_CASES = {"n": tuple(range(3, 9)), "K_Omega": (0.1, 0.4), "factors": (0.97, 1.03),
                     "h": 0.5}


def _limit_cycle(a: Mapping[str, Any]) -> Result:
    """Every case of :data:`LIMIT_CYCLE_CASES` must converge just below the asserted threshold
    and oscillate boundedly just above it; the first case that does not is the
    counterexample. No general proof of the limit cycle: ``confirmed`` at best."""
    cases = LIMIT_CYCLE_CASES
    h, lo, hi = cases["h"], *cases["factors"]
    rows, wrong = {}, []
    for kom in cases["K_Omega"]:
        for n in cases["n"]:
            m_max = 2.0 if n % 2 == 0 else 1.0 + float(np.cos(np.pi / n))
            thr = float(sp.sympify(a["threshold"], locals={"m_max": m_max, "K_Omega": kom,
                                                           "h": h}))
            below, above = _v3_run(n, lo * thr, h, kom), _v3_run(n, hi * thr, h, kom)
            conv = below["final_max_gap_error"] < 1e-6
            cyc = 1e-3 < above["final_max_gap_error"] < 2 * np.pi
            key = f"n={n}, K_Omega={kom}"
            rows[key] = {"threshold_K_phi_h": thr, f"at_{lo}": below, f"at_{hi}": above,
                         "converges_below": conv, "bounded_oscillation_above": cyc}
            if not (conv and cyc):
                wrong.append((n, kom, key))
    ev = {"h": h, "xi": 0, "runs": 2 * len(rows), "per_case": rows,
          "mechanism": "above the Jury bound the fixed-index Euler map is unstable "
                       "(lyapunov-sampled-data); the growing gaps reach 0, the sort re-wires "
                       "the neighbours and the error stays bounded: a limit cycle"}
    if wrong:
        n, kom, key = wrong[0]
        row = rows[key]
        side = lo if not row["converges_below"] else hi
        return Result("refuted", ("sorted-planner", "jury"), ev,
                      counterexample={"version": 3, "n": n, "h": h, "K_Omega": kom,
                                      "K_phi_h": side * row["threshold_K_phi_h"],
                                      **row[f"at_{side}"]})
    return Result("confirmed", ("sorted-planner", "jury"), ev)


# --------------------------------------------------------------------------- sec4-transient
def _transient(a: Mapping[str, Any]) -> Result:
    v, t = sp.symbols("v t", positive=True)
    th_r, th0 = sp.symbols("theta_r theta_0", real=True)
    Kp, Kd = sp.Rational(str(a["K_p"])), sp.Rational(str(a["K_d"]))
    # e'(0) = y_d'(0) - y'(0), both at speed v (xi(0) = v^r(0)), headings theta_r, theta_0
    de0 = sp.Matrix([v * sp.cos(th_r) - v * sp.cos(th0), v * sp.sin(th_r) - v * sp.sin(th0)])
    de0_norm2 = sp.simplify(sp.expand_trig(de0.dot(de0)))
    asserted = sp.sympify(a["e_dot0"], locals={"v": v, "dth": th_r - th0})
    ok_de0 = sp.simplify(sp.expand_trig(de0_norm2 - asserted**2)) == 0
    # e'' + K_d e' + K_p e = 0, e(0) = 0, e'(0) = 1: the impulse response g(t)
    g = sp.Function("g")
    sol = sp.dsolve(g(t).diff(t, 2) + Kd * g(t).diff(t) + Kp * g(t), g(t),
                    ics={g(0): 0, g(t).diff(t).subs(t, 0): 1}).rhs
    crit = sp.solve(sp.diff(sol, t), t)
    peak = sp.simplify(max((sol.subs(t, c) for c in crit if c.is_positive), key=float))
    ok_peak = sp.simplify(peak - sp.sympify(a["peak_factor"])) == 0
    rate = sp.Rational(1, 1) * min(-sp.re(r) for r in sp.Poly(
        sp.Symbol("s")**2 + Kd * sp.Symbol("s") + Kp).all_roots())
    ev = {"|e'(0)|^2": str(de0_norm2), "impulse_response": str(sol), "peak_time": str(crit),
          "peak_over_|e'(0)|": str(peak), "tracker_rate_1/s": str(rate),
          "formation_rate_paper-fig4": "K_phi (1 - cos(2 pi/3)) = 0.15 1/s: the transient "
                                       f"decays {float(rate) / 0.15:.1f} times faster",
          "initialisation": "rho^r(0), phi^r(0) at the robot (sec4-init-typo): e(0) = 0, only "
                            "the heading mismatch acts"}
    if ok_de0 and ok_peak:
        from proofs.dfl import reversal_singularity

        # the condition is needed only if the singular transient is real: the peak turn
        # rate must blow up as the lateral offset shrinks (each tenfold step > 5x)
        sing = reversal_singularity()
        peaks = [sing["peaks"][k]["max_abs_omega"]
                 for k in sorted(sing["peaks"], key=float, reverse=True)]
        ev["reversal_peak_omega_by_shrinking_offset"] = peaks
        if not all(b > 5 * x for x, b in zip(peaks, peaks[1:], strict=False)):
            return Result("open", ("sympy",), ev)
        return Result("conditional", ("sympy",), ev, counterexample=sing,
                      condition="xi(t) != 0 along the transient (the DFL law is exact only "
                                "there, see dfl): a reversed initial heading with xi(0) = v^r(0) "
                                "drives xi through 0")
    vals = {v: sp.Rational(1, 10), th_r: sp.pi / 2, th0: -sp.pi / 2}
    cx = {"v_r0": 0.1, "theta_r0": float(sp.pi / 2), "theta_0": float(-sp.pi / 2),
          "|e'(0)|": float(sp.sqrt(de0_norm2.subs(vals))),
          "asserted_|e'(0)|": float(asserted.subs(vals)),
          "peak_position_error": float(peak * sp.sqrt(de0_norm2.subs(vals))),
          "asserted_peak": float(sp.sympify(a["peak_factor"]) * asserted.subs(vals))}
    return Result("refuted", ("sympy",), ev, counterexample=cx)


_ONE = "all n >= 1 (a pairwise / per-robot statement)"
CLAIMS = (
    Claim("sec2-graphs", "Sec. 2", "the communication graph is undirected and contains the "
          "detection graph (except the target and its in-arcs)", _graphs,
          {"radii": "per-robot", "D_p_in_D_c": True},
          (mutant("equal radio ranges", radii="equal"),
           mutant("equal ranges, D_p not inside D_c", radii="equal", D_p_in_D_c=False)),
          {"n": "all n >= 2 (pairwise)", "gains": "any radio ranges r_i, detector radius"}),
    Claim("sec4-locality", "Sec. 4 (Eqs. (3)-(6))", "each robot needs only its neighbours' "
          "broadcast phases (and its own state)", _locality,
          {"versions": (1, 2, 3), "support": (-1, 0, 1)},
          (mutant("successor only", support=(0, 1)), mutant("predecessor only", support=(-1, 0))),
          {"n": "all n >= 1 (group ring)", "gains": "any"}),
    Claim("sec4-ties", "Sec. 4 (initial phases)", "ties in the initial phases (robots at the "
          "same phase) are resolved at once and the phases then keep their order", _ties,
          {"version": 1, "K_phi": "positive", "condition": None},
          (mutant("Version 2, no condition", version=2),
           mutant("K_phi >= 0", K_phi="nonnegative")),
          {"n": "all n >= 2 (circulant taps)", "gains": "K_phi > 0"}, ("order-v1",)),
    Claim("sec5-subnets-merge", "Sec. 5, second condition", "all the subnets merge into a single "
          "connected component; with the sensing condition this suffices for the task", _merge,
          {"radius": "2*R*sin(pi/n)", "n_domain": "n >= 2"},
          (mutant("n >= 3", n_domain="n >= 3"), mutant("radius R", radius="R"),
           mutant("radius 2R sin(pi/(2n))", radius="2*R*sin(pi/(2*n))")),
          {"n": "all n >= 2 (symbolic, subnets of sizes n_A <= n_B)", "gains": "Version 1"},
          ("prop1", "eq2-radius")),
    Claim("sec6-laser-geometry", "Sec. 6", "the 240 deg / 2 m laser meets Sec. 5's sensing "
          "condition for R = 0.5 m and n <= 5", _laser,
          {"aperture_deg": 240.0, "range": 2.0, "R": 0.5, "n_min": 2, "n_max": 5},
          (mutant("n from 3", n_min=3), mutant("range 0.4 m", range=0.4),
           mutant("aperture 180 deg", aperture_deg=180.0)),
          {"n": "all n in 2..5 (the experiments)", "gains": "R = 0.5 m, Omega = 0.06 rad/s"}),
    Claim("v3-sampled-limit-cycle", "Version 3 as implemented (earlier work's notes)",
          "the sorted Version 3 planner at large steps falls into a limit cycle; exactly when "
          "K_phi h > 2/m_max + K_Omega h^2/2", _limit_cycle,
          {"threshold": "2/m_max + K_Omega*h**2/2"},
          (mutant("threshold 1/m_max", threshold="1/m_max"),
           mutant("threshold 4/m_max", threshold="4/m_max")),
          {"n": "n = 3..8", "gains": "h = 0.5 s, K_Omega = 0.1 and 0.4, K_phi h at 0.97 and "
                                      "1.03 times the threshold, xi = 0"}),
    Claim("sec4-transient", "Sec. 4", "with rho^r, phi^r initialised at the robot the transient "
          "is extremely fast: |e'(0)| = 2 v^r(0) |sin(dtheta/2)| from the heading mismatch, "
          "peak position error |e'(0)|/e (K_p = 1, K_d = 2)", _transient,
          {"e_dot0": "2*v*Abs(sin(dth/2))", "peak_factor": "exp(-1)", "K_p": 1, "K_d": 2},
          (mutant("no initial velocity error", e_dot0="0"),
           mutant("peak factor 1", peak_factor="1"),
           mutant("speed mismatch counted twice", e_dot0="4*v*Abs(sin(dth/2))")),
          {"n": _ONE, "gains": "K_p = 1, K_d = 2"}, ("dfl",), cost=0.6),
)
