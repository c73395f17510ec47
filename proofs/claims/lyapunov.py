"""Claims ``lyapunov-*``: Lyapunov certificates for Props. 1-3 (Appendix), the sampled-data
planner, the noise gain, the DFL tracker and the python-control cross-checks (issue 4).
Every verdict is computed from the certificates and their independent re-checks."""

from __future__ import annotations

import time

import numpy as np

from proofs.registry import Claim, Result

GAINS = {"K_phi": 1.0, "Omega": 0.06, "s": 10.0, "K_Omega": 0.25}
H = 0.1  # control period: 10 Hz scans


def _gains():
    from proofs.lyapunov.ring import Gains

    return Gains(**GAINS)


def _version_check(version: int) -> Result:
    from proofs.lyapunov import alln, check, sdp

    g = _gains()
    ev: dict[str, object] = {"gains": GAINS}
    ok = True
    t0 = time.perf_counter()
    full = sdp.full_certificate(version, 5, g)
    dense = check.check_dense(full.A, full.P, full.alpha, version, 5)
    exact = check.check_exact(full.A, full.P, full.alpha, version, 5)
    ev["full_n5"] = {"alpha": full.alpha, "exact_rate": full.exact, "ratio": full.ratio,
                     "numpy": dense, "rational": exact,
                     "seconds": round(time.perf_counter() - t0, 3)}
    ok &= bool(dense["ok"] and exact["ok"] and 0.99 <= full.ratio <= 1.0)
    red = sdp.reduced_certificate(version, 300, g)
    rd = check.check_dense(red.A, red.P, red.alpha, version, 300)
    rb = check.check_blocks(red.A_blocks, red.P_blocks, red.alpha, version, 300, g)
    ev["reduced_n300"] = {"alpha": red.alpha, "exact_rate": red.exact, "ratio": red.ratio,
                          "numpy": rd, "blocks": rb, "seconds": round(red.seconds, 3)}
    ok &= bool(rd["ok"] and rb["ok"] and 0.99 <= red.ratio <= 1.0)
    fam = alln.family(version, g)
    inst = {}
    for n in (3, 7, 1000, 10**5):
        c = alln.instantiate(fam, n, dense=False)
        cb = check.check_blocks(c.A_blocks, c.P_blocks, c.alpha, version, n, g)
        inst[str(n)] = {"alpha": c.alpha, "exact_rate": c.exact, "ratio": c.ratio,
                        "lmi_max_rel": cb["lmi_max_rel"], "ok": cb["ok"]}
        ok &= bool(cb["ok"] and c.ratio <= 1.0)
    ev["all_n"] = {"pieces": [{"sigma": [p.lo, p.hi], "rate": "c*sigma^2" if p.quadratic
                               else "c", "c": p.c} for p in fam.pieces],
                   "family_seconds": round(fam.seconds, 3), "instances": inst}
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
    return Result("confirmed" if ok else "open", ("sdp", "clarabel", "sos", "numpy",
                  "fractions", "fft"), ev)


def _alln_proof() -> Result:
    from proofs.lyapunov import alln, exact

    g = _gains()
    ev: dict[str, object] = {"gains": GAINS}
    ok = True
    for version in (1, 2, 3):
        fam = alln.family(version, g)
        proof = exact.prove_family(fam)
        ok &= bool(proof["ok"])
        first = fam.pieces[0]
        ev[f"v{version}"] = {
            "rate": f"alpha_n = min_k alpha(sigma_k); alpha = {first.c:.6g} sigma^2 for "
                    f"sigma <= {first.hi:.4g}, constants "
                    f"{[round(p.c, 6) for p in fam.pieces[1:]]} on the other pieces",
            "pieces": [{"sigma": [p.lo, p.hi], "profile": "c*sigma^2" if p.quadratic else "c",
                        "c": p.c} for p in fam.pieces],
            "proof": proof}
    return Result("proved" if ok else "open", ("sos", "clarabel", "fractions", "bernstein"),
                  ev)


def _sampled_check() -> Result:
    from proofs.lyapunov import ring, sampled

    g = _gains()
    ev: dict[str, object] = {"h": H}
    ok = True
    cex = None
    for version in (1, 2, 3):
        b = {1: 0.0, 2: H / g.s, 3: g.K_Omega * H * H}[version]
        for n in (5, 6):
            a_cert, _ = sampled.certified_a_max(version, n, b)
            a_cf = sampled.a_max_closed_form(version, n, b)
            sims = {}
            for fac in (0.99, 1.01):
                gg = ring.Gains(K_phi=fac * a_cert / H, Omega=g.Omega, s=g.s,
                                K_Omega=g.K_Omega)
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
            if cex is None and version == 1 and n == 6:
                cex = {"version": 1, "n": 6, "h": H,
                       "gains": {**GAINS, "K_phi": 1.01 * a_cert / H},
                       "phi0": "splay + 1e-6 N(0,1), seed 7", "steps": 4000,
                       "growth": sims["1.01"]}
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
    cond = ("explicit Euler at period h: Version 1 K_phi h < 2/m_max (m_max = 2 for even n, "
            "1 + cos(pi/n) for odd n); Version 2 (1 - K_phi h m_k)^2 + (h sin_k / s)^2 < 1 "
            "for every mode; Version 3 K_Omega h < K_phi and K_phi h < 2/m_max + "
            "K_Omega h^2 / 2")
    if not ok:
        return Result("open", ("sdp", "jury", "simulation"), ev)
    return Result("conditional", ("sdp", "jury", "simulation"), ev, condition=cond,
                  counterexample=cex)


def _l2_check() -> Result:
    from proofs.lyapunov import l2gain

    g = _gains()
    ev: dict[str, object] = {}
    ok = True
    for version in (1, 2, 3):
        A, B, C = l2gain.restricted(version, 6, g)
        gamma, _ = l2gain.brl_gain(A, B, C)
        sweep, w = l2gain.hinf_sweep(A, B, C)
        mc = l2gain.monte_carlo_gain(version, 6, g, np.random.default_rng(5), samples=16,
                                     horizon=100.0, dt=0.05)
        best = max(mc.values())
        ok &= abs(gamma - sweep) <= 1e-5 * sweep and best <= gamma * (1 + 1e-3)
        ev[f"v{version}_n6"] = {"gamma_brl": gamma, "gamma_sweep": sweep, "peak_w": w,
                                "monte_carlo": mc, "mc_over_gamma": best / gamma}
    ev["v1_closed_form_n6"] = l2gain.v1_gain_closed_form(6)
    return Result("confirmed" if ok else "open", ("sdp", "brl", "sweep", "monte-carlo"), ev)


def _tracker_check() -> Result:
    from proofs.lyapunov import sdp, tracker

    g = _gains()
    Kp, Kd, R = 4.0, 3.0, 0.5
    at, Pt1 = tracker.tracker_certificate(Kp, Kd)
    ex = tracker.dfl_exact_rate(Kp, Kd)
    ev: dict[str, object] = {"Kp": Kp, "Kd": Kd, "alpha": at, "exact_rate": ex}
    ok = 0.99 * ex <= at <= ex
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


def _control_check() -> Result:
    from proofs.lyapunov import pyctrl, sampled, sdp

    g = _gains()
    ev: dict[str, object] = {}
    ok = True
    for version in (1, 2, 3):
        c = sdp.full_certificate(version, 5, g)
        As = c.basis.T @ c.A @ c.basis
        at_cert = pyctrl.lyap_pd(As, c.alpha)
        above = pyctrl.lyap_pd(As, 1.01 * c.exact)
        Ad = pyctrl.euler_c2d(c.A, H)
        c2d_err = float(np.abs(Ad - sampled.euler_matrix(version, 5, g, H)).max())
        dl = pyctrl.dlyap_pd(c.basis.T @ Ad @ c.basis)
        ok &= at_cert[0] and not above[0] and c2d_err < 1e-12 and dl[0]
        ev[f"v{version}_n5"] = {"lyap_at_alpha": at_cert[1], "lyap_above_exact": above[1],
                                "c2d_euler_vs_planner": c2d_err, "dlyap_min_eig": dl[1]}
    return Result("confirmed" if ok else "open", ("python-control",), ev)


_SRC = "Appendix, proofs of Propositions %s"
CLAIMS = (
    Claim("lyapunov-v1", _SRC % "1", "Version 1 error dynamics e' = K_phi (C-I) e admit "
          "Lyapunov certificates with decay rate within 1% of the spectral rate: full, "
          "symmetry-reduced and all-n", lambda: _version_check(1)),
    Claim("lyapunov-v2", _SRC % "2", "Version 2 error dynamics e' = (K_phi (C-I) + f D) e "
          "admit Lyapunov certificates within 1% of the spectral rate (full, reduced, all-n)",
          lambda: _version_check(2)),
    Claim("lyapunov-v3", _SRC % "3", "Version 3 error dynamics on (e_Omega, e_phi) admit "
          "Lyapunov certificates within 1% of the spectral rate (full, reduced, all-n)",
          lambda: _version_check(3)),
    Claim("lyapunov-all-n-proof", "Appendix, proofs of Propositions 1-3 (every n)",
          "For every n >= 2 the error of each version decays at least at the rate "
          "alpha_n = min_k alpha(sigma_k) of one polynomial Lyapunov family, "
          "sigma_k^2 = 1 - cos(2 pi k/n); alpha(sigma) = c sigma^2 on the slow modes "
          "(c ~ K_phi for Versions 1-2, K_phi/2 for Version 3)", _alln_proof),
    Claim("lyapunov-sampled-data", "Sec. 4, Eqs. (3)-(6) as implemented (Euler at h)",
          "Propositions 1-3 (exponential convergence) hold for the sampled planner",
          _sampled_check),
    Claim("lyapunov-l2gain", "Sec. 4 (broadcast reference phases)", "The L2 gain from "
          "noise on the broadcast phases to the phase error is bounded (bounded-real "
          "lemma), and simulation never exceeds the bound", _l2_check),
    Claim("lyapunov-tracker", "Sec. 4 (DFL tracker, Oriolo et al. 2002)", "The DFL "
          "tracking error and the cascade planner -> tracker converge exponentially, with "
          "composed certificates", _tracker_check),
    Claim("lyapunov-control-crosscheck", "Appendix", "python-control (lyap, dlyap, c2d) "
          "agrees with the SDP certificates", _control_check),
)
