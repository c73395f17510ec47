"""Claims ``lyapunov-*``: Lyapunov certificates for Props. 1-3 (Appendix), the sampled-data
planner, the noise gain, the DFL tracker and the python-control cross-checks.
Every verdict is computed from the certificates and their independent re-checks, against
the asserted tolerance, rate, threshold or method (mutation-tested)."""

from __future__ import annotations

import time
from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from proofs.registry import Claim, Result, mutant

GAINS = {"K_phi": 1.0, "Omega": 0.06, "s": 10.0, "K_Omega": 0.25}
H = 0.1  # control period: 10 Hz scans


def _gains():
    from proofs.lyapunov.ring import Gains

    return Gains(**GAINS)


def _version_check(version: int, a: Mapping[str, Any]) -> Result:
    ev, ratios, ok = _version_certificates(version)
    lo, lo_n = 1.0 - float(a["within"]), 1.0 - float(a["within_alln"])
    within = all(lo <= r <= 1.0 for r in ratios[:2]) and \
        all(lo_n <= r <= 1.0 for r in ratios[2:])
    ev = {**ev, "asserted": dict(a), "ratios_full_reduced_alln": ratios}
    return Result("confirmed" if ok and within else "open", ("sdp", "clarabel", "sos", "numpy",
                  "fractions", "fft"), ev)


@lru_cache(maxsize=3)
def _version_certificates(version: int) -> tuple[dict[str, Any], list[float], bool]:
    """Full (n = 5), reduced (n = 300) and all-n (fixed gains) certificates with their
    independent re-checks; cached so that mutants re-use them."""
    from proofs.lyapunov import alln, check, sdp

    g = _gains()
    ratios: list[float] = []
    ev: dict[str, object] = {"gains": GAINS}
    ok = True
    t0 = time.perf_counter()
    full = sdp.full_certificate(version, 5, g)
    dense = check.check_dense(full.A, full.P, full.alpha, version, 5)
    exact = check.check_exact(full.A, full.P, full.alpha, version, 5)
    ev["full_n5"] = {"alpha": full.alpha, "exact_rate": full.exact, "ratio": full.ratio,
                     "numpy": dense, "rational": exact,
                     "seconds": round(time.perf_counter() - t0, 3)}
    ok &= bool(dense["ok"] and exact["ok"])
    ratios.append(full.ratio)
    red = sdp.reduced_certificate(version, 300, g)
    rd = check.check_dense(red.A, red.P, red.alpha, version, 300)
    rb = check.check_blocks(red.A_blocks, red.P_blocks, red.alpha, version, 300, g)
    # the normalisation the block LMIs state (Q_k >= I, P_k = T_k Q_k T_k with the
    # balancing T_k): it fixes the scale the LMI margin eps is measured against
    _, T, _ = sdp.balance(red.A_blocks)
    Q = red.P_blocks / (T[:, :, None] * T[:, None, :])
    q_min = float(np.min(np.linalg.eigvalsh(Q)))
    ev["reduced_n300"] = {"alpha": red.alpha, "exact_rate": red.exact, "ratio": red.ratio,
                          "numpy": rd, "blocks": rb, "normalised_blocks_min_eig": q_min,
                          "seconds": round(red.seconds, 3)}
    ok &= bool(rd["ok"] and rb["ok"] and q_min >= 1 - 1e-6)
    ratios.append(red.ratio)
    from proofs.lyapunov import exact as exact_family

    fam = alln.family(version, g)
    # the family's LMIs proved for every mode sigma of its cover, in exact arithmetic
    # (Bernstein), not only on the sampled team sizes below
    family_proof = exact_family.prove_family(fam)
    ok &= bool(family_proof["ok"])
    inst = {}
    for n in (3, 7, 1000, 10**5):
        c = alln.instantiate(fam, n, dense=False)
        cb = check.check_blocks(c.A_blocks, c.P_blocks, c.alpha, version, n, g)
        inst[str(n)] = {"alpha": c.alpha, "exact_rate": c.exact, "ratio": c.ratio,
                        "lmi_max_rel": cb["lmi_max_rel"], "ok": cb["ok"]}
        ok &= bool(cb["ok"])
        ratios.append(c.ratio)
    ev["all_n"] = {"pieces": [{"sigma": [p.lo, p.hi], "rate": "c*sigma^2" if p.quadratic
                               else "c", "c": p.c} for p in fam.pieces],
                   "family_seconds": round(fam.seconds, 3), "instances": inst,
                   "exact_proof": family_proof}
    if version == 2:
        from proofs.lyapunov import ring

        n = 6
        C, D = ring.circulant_C(n), ring.circulant_D(n)
        b = np.zeros(n)
        b[0], b[-1] = -np.pi, np.pi
        gv = np.zeros(n)
        gv[0], gv[-1] = np.pi, np.pi
        ev["D_sign"] = {
            "note": "D with Delta = D phi + g has first row (0 1/2 0 .. 0 -1/2); the "
                    "paper prints (0 -1/2 .. 1/2) = -D. The decay rate is the same.",
            "identity_residual_derived_D": float(np.abs((C - np.eye(n)) @ gv - D @ b).max()),
            "identity_residual_printed_D": float(np.abs((C - np.eye(n)) @ gv + D @ b).max()),
        }
    return ev, ratios, bool(ok)


def _alln_proof(a: Mapping[str, Any]) -> Result:
    """Per-mode certificates as explicit functions of the gains and the mode parameter m,
    valid on the whole gain domain (:mod:`proofs.lyapunov.symbolic`)."""
    from proofs.lyapunov import symbolic

    dom = {"K_phi": a["K_phi"], "K_Omega": a["K_Omega"]}
    ev: dict[str, Any] = {"certificate_v3": symbolic.explicit_certificate(),
                          "certificate_v12": "P_k = I: A_k'P + PA_k + 2 alpha P = "
                                             "2 (alpha - K_phi m) I (the f D part is skew)"}
    res = {v: symbolic.prove_rate(v, a[f"rate_v{3 if v == 3 else 12}"], dom)
           for v in (1, 2, 3)}
    for v, r in res.items():
        ev[f"v{v}"] = r
    # (the sharper SOS family at the default gains, proved exactly for every mode, is the
    # evidence of lyapunov-v1..v3: how close a fixed-gain certificate gets)
    # no team size is instantiated here (a proved check may not enumerate n,
    # proofs/enumeration.py); tests/test_lyapunov_claims.py compares alpha(m_1(n)) with the
    # exact spectral rate at n = 3, 50, 10^4
    methods = ("sympy", "explicit-certificate", "case-split")
    if all(r["proved"] for r in res.values()):
        return Result("proved", methods, ev)
    bad = next(v for v, r in res.items() if not r["proved"])
    cx = res[bad].get("counterexample")
    if cx is not None:
        cx = {"version": bad, **cx}
        if all(r["proved_on_positive_gains"] for r in res.values()):
            return Result("conditional", methods, ev, condition="K_phi > 0 and K_Omega > 0",
                          counterexample=cx)
        return Result("refuted", methods, ev, counterexample=cx)
    return Result("open", methods, ev)


def _v1_threshold(expr: str, n: int) -> float:
    """The asserted largest stable ``K_phi h`` of Version 1 at team size n."""
    m_max = 2.0 if n % 2 == 0 else 1.0 + float(np.cos(np.pi / n))
    return float(sp.sympify(expr, locals={"m_max": sp.Float(m_max)}))


@lru_cache(maxsize=1)
def _sampled_data() -> tuple[dict[str, Any], bool]:
    from proofs.lyapunov import ring, sampled

    g = _gains()
    ev: dict[str, object] = {"h": H}
    ok = True
    for version in (1, 2, 3):
        b = {1: 0.0, 2: H / g.s, 3: g.K_Omega * H * H}[version]
        for n in (5, 6):
            a_cert, _ = sampled.certified_a_max(version, n, b)
            a_cf = sampled.a_max_closed_form(version, n, b)
            sims = {}
            for fac in (0.99, 1.01):
                gg = ring.Gains(K_phi=fac * a_cert / H, Omega=g.Omega, s=g.s,
                                K_Omega=g.K_Omega)
                with np.errstate(over="ignore", invalid="ignore"):  # the unstable run grows
                    e = sampled.simulate_phases(version, n, gg, H, 4000,
                                                np.random.default_rng(7))
                sims[str(fac)] = float(e[-1] / e[0])
            good = (0.999 * a_cf <= a_cert <= a_cf and sims["0.99"] < 1e-2
                    and sims["1.01"] > 1e2)
            ok &= good
            ev[f"v{version}_n{n}"] = {"b": b, "K_phi_h_certified": a_cert,
                                      "K_phi_h_closed_form": a_cf,
                                      "K_phi_h_min": sampled.a_min_closed_form(version, n, b),
                                      "growth_at_0.99": sims["0.99"],
                                      "growth_at_1.01": sims["1.01"]}
    for h in (0.05, 0.1):  # encircle_core's default control period, and the scan period
        ev[f"K_phi_max_per_s_at_h_{h}"] = {
            f"v{v}_n{n}": sampled.a_max_closed_form(
                v, n, {1: 0.0, 2: h / g.s, 3: g.K_Omega * h * h}[v]) / h
            for v in (1, 2, 3) for n in (5, 6)}
    a0 = g.K_phi * H
    ev["v3_K_Omega_h2_max_at_default_K_phi_h"] = {
        "K_phi_h": a0, "certified": sampled.certified_b_max(6, a0),
        "closed_form": sampled.b_range_closed_form(6, a0)}
    ev["v3_lower_bound_check"] = {"K_Omega_h2_equal_K_phi_h_plus": sampled.spectral_radius(
        3, 7, 0.01, 0.0101), "below": sampled.spectral_radius(3, 7, 0.01, 0.0099)}
    return ev, bool(ok)


def _sampled_check(a: Mapping[str, Any]) -> Result:
    from proofs.lyapunov import ring, sampled

    ev, ok = _sampled_data()
    ev = dict(ev)
    g = _gains()
    asserted = {n: _v1_threshold(a["a_max_v1"], n) for n in (5, 6)}
    cert = {n: ev[f"v1_n{n}"]["K_phi_h_certified"] for n in (5, 6)}
    ev["asserted_v1_threshold"] = asserted
    cond = ("explicit Euler at period h: Version 1 K_phi h < 2/m_max (m_max = 2 for even n, "
            "1 + cos(pi/n) for odd n); Version 2 (1 - K_phi h m_k)^2 + (h sin_k / s)^2 < 1 "
            "for every mode; Version 3 K_Omega h < K_phi and K_phi h < 2/m_max + "
            "K_Omega h^2 / 2")
    if not ok:
        return Result("open", ("sdp", "jury", "simulation"), ev)
    wrong = [n for n in (5, 6) if not 0.999 * asserted[n] <= cert[n] <= 1.001 * asserted[n]]
    if wrong:  # a gain between the asserted and the certified threshold
        n = wrong[0]
        kh = 0.5 * (asserted[n] + cert[n])
        gg = ring.Gains(K_phi=kh / H, Omega=g.Omega, s=g.s, K_Omega=g.K_Omega)
        with np.errstate(over="ignore", invalid="ignore"):
            e = sampled.simulate_phases(1, n, gg, H, 4000, np.random.default_rng(7))
        cx = {"version": 1, "n": n, "h": H, "K_phi_h": kh, "asserted_threshold": asserted[n],
              "certified_threshold": cert[n], "growth": float(e[-1] / e[0]),
              "phi0": "splay + 1e-6 N(0,1), seed 7", "steps": 4000}
        return Result("refuted", ("sdp", "jury", "simulation"), ev, counterexample=cx)
    kh = 1.01 * cert[6]
    gg = ring.Gains(K_phi=kh / H, Omega=g.Omega, s=g.s, K_Omega=g.K_Omega)
    with np.errstate(over="ignore", invalid="ignore"):
        e = sampled.simulate_phases(1, 6, gg, H, 4000, np.random.default_rng(7))
    cex = {"version": 1, "n": 6, "h": H, "gains": {**GAINS, "K_phi": kh / H},
           "phi0": "splay + 1e-6 N(0,1), seed 7", "steps": 4000, "growth": float(e[-1] / e[0])}
    return Result("conditional", ("sdp", "jury", "simulation"), ev, condition=cond,
                  counterexample=cex)


@lru_cache(maxsize=1)
def _l2_data() -> dict[str, Any]:
    from proofs.lyapunov import l2gain

    g = _gains()
    ev: dict[str, Any] = {}
    for version in (1, 2, 3):
        A, B, C = l2gain.restricted(version, 6, g)
        gamma, _ = l2gain.brl_gain(A, B, C)
        sweep, w = l2gain.hinf_sweep(A, B, C)
        mc = l2gain.monte_carlo_gain(version, 6, g, np.random.default_rng(5), samples=16,
                                     horizon=100.0, dt=0.05)
        ev[f"v{version}_n6"] = {"gamma_brl": gamma, "gamma_sweep": sweep, "peak_w": w,
                                "monte_carlo": mc, "mc_over_gamma": max(mc.values()) / gamma}
    ev["v1_closed_form_n6"] = l2gain.v1_gain_closed_form(6)
    return ev


def _l2_check(a: Mapping[str, Any]) -> Result:
    ev = dict(_l2_data())
    fac = float(a["bound_factor"])
    ok = True
    for version in (1, 2, 3):
        r = ev[f"v{version}_n6"]
        ok &= abs(r["gamma_brl"] - r["gamma_sweep"]) <= 1e-5 * r["gamma_sweep"]
        ok &= r["mc_over_gamma"] <= fac * (1 + 1e-3)
    v1 = float(sp.sympify(a["v1_gain_n6"]))
    ok &= abs(ev["v1_n6"]["gamma_brl"] - v1) <= 1e-6 * max(v1, 1.0)
    ev["asserted"] = dict(a)
    return Result("confirmed" if ok else "open", ("sdp", "brl", "sweep", "monte-carlo"), ev)


def _tracker_check(a: Mapping[str, Any]) -> Result:
    from proofs.lyapunov import sdp, tracker

    g = _gains()
    Kp, Kd, R = 4.0, 3.0, 0.5
    at, Pt1 = tracker.tracker_certificate(Kp, Kd)
    ex = tracker.dfl_exact_rate(Kp, Kd)
    claimed = float(sp.sympify(a["rate"], locals={"K_p": sp.Float(Kp), "K_d": sp.Float(Kd)}))
    ev: dict[str, object] = {"Kp": Kp, "Kd": Kd, "alpha": at, "exact_rate": ex,
                             "asserted_rate": claimed}
    ok = abs(claimed - ex) <= 1e-9 * ex and (1 - float(a["within"])) * ex <= at <= ex
    for ff in (True, False):
        Ap, At, G, A = tracker.cascade_v1(6, g, Kp, Kd, R, ff)
        ap, Pp, _ = sdp.max_decay_certificate(Ap)
        al = 0.99 * min(ap, at)
        P = tracker.compose(Ap, Pp, At, np.kron(np.eye(6), Pt1), G, al)
        pmin, lmax = sdp.lmi_margins(A, P, al)
        rate = -float(np.max(np.linalg.eigvals(A).real))
        ok &= pmin > 0 and lmax < 0
        ev[f"cascade_feedforward_{ff}"] = {"alpha": al, "exact_rate": rate,
                                           "p_min": pmin, "lmi_max": lmax}
    return Result("confirmed" if ok else "open", ("sdp", "composition", "numpy"), ev)


def _planner_error_step(version: int, n: int, h: float, rng: np.random.Generator
                        ) -> tuple[np.ndarray, np.ndarray]:
    """One explicit-Euler step of the planner as robots run it (neighbours from the sorted
    phases, Eqs. (3)-(6)), near the splay state; returns the error before and after, in the
    Appendix's order ((e_Omega, e_phi) for Version 3)."""
    g = _gains()
    phi = 2 * np.pi * np.arange(n) / n + 0.05 * rng.standard_normal(n)
    Om = 0.05 * rng.standard_normal(n)
    Om -= Om.mean()
    xi = 0.1 * rng.standard_normal(n)

    def err(phi: np.ndarray, Om: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        d = np.concatenate([np.diff(phi), [phi[0] + 2 * np.pi - phi[-1]]])  # ahead gaps
        ahead, behind = d, np.roll(d, 1)
        e_phi = 0.5 * (ahead - behind)
        if version == 3:
            return np.concatenate([Om + xi - xi.mean(), e_phi]), e_phi, 0.5 * (ahead + behind)
        return e_phi, e_phi, 0.5 * (ahead + behind)

    e0, e_phi, delta = err(phi, Om)
    if version == 1:
        rate, dOm = g.Omega + g.K_phi * e_phi, 0 * Om
    elif version == 2:
        rate, dOm = delta / g.s + g.K_phi * e_phi, 0 * Om
    else:
        rate, dOm = Om + g.K_phi * e_phi + xi, g.K_Omega * e_phi
    e1, _, _ = err(phi + h * rate, Om + h * dOm)
    return e0, e1


def _control_check(a: Mapping[str, Any]) -> Result:
    from proofs.lyapunov import pyctrl, sampled

    g = _gains()
    ev: dict[str, object] = {"asserted": dict(a)}
    ok = True
    rng = np.random.default_rng(11)
    for version in (1, 2, 3):
        c = _full5(version, g)
        As = c.basis.T @ c.A @ c.basis
        at_cert = pyctrl.lyap_pd(As, c.alpha)
        above = pyctrl.lyap_pd(As, float(a["above_exact"]) * c.exact)
        Ad = pyctrl.c2d(c.A, H, a["c2d"])
        e0, e1 = _planner_error_step(version, 5, H, rng)
        c2d_err = float(np.abs(Ad @ e0 - e1).max())
        dl = pyctrl.dlyap_pd(c.basis.T @ Ad @ c.basis)
        # python-control's Euler step is the matrix lyapunov-sampled-data certifies
        euler_err = float(np.abs(pyctrl.euler_c2d(c.A, H)
                                 - sampled.euler_matrix(version, 5, g, H)).max())
        ok &= at_cert[0] and not above[0] and c2d_err < 1e-12 and dl[0] and euler_err < 1e-14
        ev[f"v{version}_n5"] = {"lyap_at_alpha": at_cert[1], "lyap_at_asserted": above[1],
                                "c2d_vs_planner_step": c2d_err, "dlyap_min_eig": dl[1],
                                "euler_c2d_vs_sampled_euler_matrix": euler_err}
    return Result("confirmed" if ok else "open", ("python-control", "planner-step"), ev)


@lru_cache(maxsize=3)
def _full5(version: int, g):
    from proofs.lyapunov import sdp

    return sdp.full_certificate(version, 5, g)


_SRC = "Appendix, proofs of Propositions %s"
_CERT_MUTANTS = (mutant("within 1e-6 of the spectral rate", within=1e-6),
                 mutant("certified rate 1% above the spectral rate", within=-0.01),
                 mutant("all-n family within 1e-6", within_alln=1e-6))
_WITHIN = {"within": 0.01, "within_alln": 0.05}
_CERT_SCOPE = {"n": "n = 5 (full), 300 (reduced), 3, 7, 1000, 1e5 (all-n family)",
               "gains": "K_phi = 1, Omega = 0.06, s = 10, K_Omega = 0.25"}
_V3_RATE = "(1 - 1/100)*Min(K_phi*m/2, K_Omega/K_phi)"
CLAIMS = (
    Claim("lyapunov-v1", _SRC % "1", "Version 1 error dynamics e' = K_phi (C-I) e admit "
          "Lyapunov certificates with decay rate within 1% of the spectral rate (full and "
          "symmetry-reduced) and within 5% (all-n family)", lambda a: _version_check(1, a), _WITHIN,
          _CERT_MUTANTS, _CERT_SCOPE, ("dft-block-reduction",), cost=0.3),
    Claim("lyapunov-v2", _SRC % "2", "Version 2 error dynamics e' = (K_phi (C-I) + f D) e "
          "admit Lyapunov certificates within 1% of the spectral rate (full, reduced) and 5% "
          "(all-n family)", lambda a: _version_check(2, a), _WITHIN, _CERT_MUTANTS, _CERT_SCOPE,
          ("dft-block-reduction",), cost=0.3),
    Claim("lyapunov-v3", _SRC % "3", "Version 3 error dynamics on (e_Omega, e_phi) admit "
          "Lyapunov certificates within 1% of the spectral rate (full, reduced) and 5% (all-n "
          "family; 3.8% below at n = 3)", lambda a: _version_check(3, a), _WITHIN,
          _CERT_MUTANTS, _CERT_SCOPE, ("dft-block-reduction",), cost=1.2),
    Claim("lyapunov-all-n-proof", "Appendix, proofs of Propositions 1-3 (every n)",
          "For every n >= 2 and all gains K_phi, K_Omega, s > 0 the error decays at least at "
          "alpha(m_1), m_1 = 1 - cos(2 pi/n), with the explicit per-mode certificates of "
          "proofs.lyapunov.symbolic: alpha = 0.99 K_phi m (Versions 1-2) and "
          "0.99 min(K_phi m/2, K_Omega/K_phi) (Version 3)", _alln_proof,
          {"rate_v12": "(1 - 1/100)*K_phi*m", "rate_v3": _V3_RATE, "K_phi": "positive",
           "K_Omega": "positive"},
          (mutant("Version 1-2 rate doubled", rate_v12="2*K_phi*m"),
           mutant("Version 3 slow rate K_phi m (no 1/2)",
                  rate_v3="(1 - 1/100)*Min(K_phi*m, K_Omega/K_phi)"),
           mutant("Version 3 fast rate 2 K_Omega/K_phi",
                  rate_v3="(1 - 1/100)*Min(K_phi*m/2, 2*K_Omega/K_phi)"),
           mutant("gain domain K_Omega >= 0", K_Omega="nonnegative")),
          {"n": "all n >= 2 (mode parameter m symbolic)",
           "gains": "K_phi > 0, K_Omega > 0, s > 0 (symbolic)"},
          ("dft-block-reduction", "prop1"), cost=1.0),
    Claim("lyapunov-sampled-data", "Sec. 4, Eqs. (3)-(6) as implemented (Euler at h)",
          "Propositions 1-3 (exponential convergence) hold for the sampled planner",
          _sampled_check, {"a_max_v1": "2/m_max"},
          (mutant("Version 1 threshold 4/m_max", a_max_v1="4/m_max"),
           mutant("Version 1 threshold 1 (m_max = 2 for all n)", a_max_v1="1")),
          {"n": "n = 5, 6", "gains": "h = 0.1 s, s = 10, K_Omega = 0.25, K_phi swept"}, cost=1.0),
    Claim("lyapunov-l2gain", "Sec. 4 (broadcast reference phases)", "The L2 gain from "
          "noise on the broadcast phases to the phase error is bounded (bounded-real "
          "lemma), and simulation never exceeds the bound", _l2_check,
          {"bound_factor": 1.0, "v1_gain_n6": "1"},
          (mutant("bound halved", bound_factor=0.5), mutant("Version 1 gain 1/2",
                                                            v1_gain_n6="1/2")),
          {"n": "n = 6", "gains": "K_phi = 1, Omega = 0.06, s = 10, K_Omega = 0.25"}, cost=0.9),
    Claim("lyapunov-tracker", "Sec. 4 (DFL tracker, Oriolo et al. 2002)", "The DFL "
          "tracking error and the cascade planner -> tracker converge exponentially, with "
          "composed certificates", _tracker_check, {"rate": "K_d/2", "within": 0.01},
          (mutant("rate K_d", rate="K_d"), mutant("certificate above the rate", within=-0.01)),
          {"n": "n = 6 (cascade)", "gains": "K_p = 4, K_d = 3, K_phi = 1"}),
    Claim("lyapunov-control-crosscheck", "Appendix", "python-control (lyap, dlyap, c2d) "
          "agrees with the SDP certificates, and its Euler c2d of A is the planner's step",
          _control_check, {"c2d": "euler", "above_exact": 1.01},
          (mutant("zero-order-hold c2d", c2d="zoh"),
           mutant("lyap indefinite already below the exact rate", above_exact=0.99)),
          {"n": "n = 5", "gains": "K_phi = 1, Omega = 0.06, s = 10, K_Omega = 0.25"}, cost=0.7),
)
