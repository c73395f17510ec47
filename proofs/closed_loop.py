"""The robots' full loop certified: the DFL tracker under wheel saturation, sampled at h.

The tracker (Oriolo, De Luca, Vendittelli 2002; docs/architecture.md, "The simulation
loop") drives the wheel-centre position ``y`` to the planner's reference ``y_d = rho^r
(cos phi^r, sin phi^r)`` (Eqs. (2)-(3), Version 1). With ``w = xi (cos theta, sin theta)``
(the compensator speed ``xi`` along the heading) and ``z = (e, e') = (y - y_d, w - y_d')``,
as long as no wheel saturates and ``xi > xi_min`` the continuous loop obeys exactly
``e'' = -K_p e - K_d e'`` on each axis: ``z' = (A (x) I_2) z``, ``A = [[0, 1], [-K_p, -K_d]]``.

Certificate. ``V(z) = z'(P (x) I_2)z`` with a 2 x 2 ``P > 0``; the set ``S_c = {V <= c}``.
Over ``S_c`` (per-axis Cauchy-Schwarz, ``Q = P^-1``): ``|e'| <= sigma_d = sqrt(c Q_22)``,
``|K_p e + K_d e'| <= sigma_u = sqrt(c k'Qk)``, ``k = (K_p, K_d)``. For every reference of
the class ``rho^r in [R - eps_rho, R + eps_rho]``, ``|e_phi,i| <= eps_phi`` (the planner
keeps it: Eq. (2) is monotone and, for ``K_phi h <= 1``, each sampled Eq. (3) step makes
``e_phi,i`` a convex combination of its neighbours', so ``max |e_phi|`` does not grow) the
reference speed is in ``[v_lo, v_hi]`` and ``|y_d''| <= a_hi`` (:func:`reference_bounds`).
Then in ``S_c``: the speed ``xi = |w| >= v_lo - sigma_d``, ``|u| <= u_max = a_hi + sigma_u``,
``|omega| <= u_max / (v_lo - sigma_d)``, and the level is admissible when

* (speed) ``v_lo - sigma_d - h u_max >= xi_min`` (xi stays above its floor after a step),
* (wheels) ``v_hi + sigma_d + (b/2) u_max / (v_lo - sigma_d) <= v_max``.

Sampling (the loop holds ``(v, omega)`` over ``h``, integrates the unicycle exactly, steps
``xi`` by ``h a``; the planner steps its phases by Euler, its radius exactly). One step maps
``z_{k+1} = (F (x) I_2) z_k + d_k`` with ``F = I + h A`` and a mismatch bounded by
``|d_pos| <= D_p = h^2 (u_max + g2)/2``, ``|d_vel| <= D_v = (sqrt(5)/2) h^2 u_max omega_max
+ h^2 G2/2``
(``g2``, ``G2``: second derivatives of the sampled reference's position and velocity
along the step; ``g2 <= a_hi`` as ``phi''`` is 0 along an Euler step, ``G2`` by interval
arithmetic on :func:`g2_components` over the class). With ``F'PF <= lam P``
the P-norm triangle inequality gives ``sqrt V_{k+1} <= sqrt(lam) sqrt V_k + D``,
``D^2 = P_11 D_p^2 + 2|P_12| D_p D_v + P_22 D_v^2``, so ``S_c`` is invariant for the
sampled loop when ``sqrt(lam c) + D <= sqrt(c)``; the condition asked (sampled) keeps half
of the nominal decay at the boundary, ``D <= (1 - SHARE)(1 - sqrt(lam)) sqrt(c)``. Since
``D`` grows with the level, ``s_{k+1} = sqrt(lam) s_k + D(s_k^2)`` bounds ``sqrt V_k``
from ``s_0 = sqrt(c)`` (the analysis' envelope).

Choices (the paper states none of this): the decay ``alpha`` = 0.6 times the tracker rate
for both ``A'P + PA <= -2 alpha P`` and ``lam = exp(-2 alpha h)`` (closer to the rate the
ellipse turns thin and the sampling mismatch, measured in P, dominates: 0.3 admits no
level, 0.9 a thinner set); the SDP maximizes ``log det Q`` at ``trace Q = 1`` (the
roundest invariant shape), the level is then the largest admissible one for that shape
(closed form for speed and wheels, bisection for sampling); ``P`` is rounded to
rationals, the Lyapunov inequalities are checked in exact arithmetic and the level
conditions with mpmath interval arithmetic, for the gains the check is given (not the
SDP's model).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import cvxpy as cp
import mpmath
import numpy as np

from proofs.lyapunov.sdp import solve

iv = mpmath.iv
ALPHA_SHARE = 0.6  # the certified decay rate alpha as a share of the tracker rate
SHARE = 0.5  # the share of the nominal per-step decay of sqrt V kept at the level's
# boundary: the sampled condition asks D <= (1 - SHARE)(1 - sqrt(lam)) sqrt(c)
MARGIN = 1e-3  # the SDP's Lyapunov inequalities are asked with this relative margin, so
# that rounding P to rationals keeps them (the exact check uses no margin)


@dataclass(frozen=True)
class LoopParams:
    """What the certificate is about: tracker, robot, planner reference class, period."""

    Kp: float
    Kd: float
    xi_min: float
    wheel_base: float
    v_max: float
    R: float
    K_rho: float
    K_phi: float
    Omega: float
    eps_rho: float
    eps_phi: float
    h: float

    @property
    def alpha(self) -> float:
        """The certified decay: :data:`ALPHA_SHARE` times the tracker rate ``-max Re`` of
        ``s^2 + K_d s + K_p``."""
        disc = self.Kd ** 2 - 4.0 * self.Kp
        rate = 0.5 * (self.Kd - np.sqrt(disc)) if disc >= 0 else 0.5 * self.Kd
        return ALPHA_SHARE * rate

    @property
    def lam(self) -> float:
        return float(np.exp(-2.0 * self.alpha * self.h))


@dataclass(frozen=True)
class RefBounds:
    """Bounds on the planner's reference over the class (m/s, m/s^2, m/s^3)."""

    v_lo: float
    v_hi: float
    a_hi: float
    g2: float
    G2: float


def _I(x: float) -> Any:
    return iv.mpf(x)


def _abs_hi(x: Any) -> Any:
    return iv.mpf(max(abs(x.a), abs(x.b)))


def g2_components(rho: Any, p1: Any, p2: Any, s: Any, K_rho: Any, R: Any
                  ) -> tuple[Any, Any]:
    """Components on ``U = (cos phi, sin phi)``, ``W = (-sin phi, cos phi)`` of the second
    s-derivative of the sampled reference velocity ``G(s) = rho'(s) U + rho(s) Phi(s) W``
    along one step: ``phi(s) = phi_k + s p1``, ``Phi(s) = p1 + s p2``, ``rho`` the exact
    flow of Eq. (2) (``r1 = rho' = K_rho (R - rho)``, ``r2 = -K_rho r1``,
    ``r3 = K_rho^2 r1``). With ``a = r2 - p1 rho Phi`` and ``b = p1 r1 + r1 Phi + rho p2``
    (``G' = a U + b W``): ``G'' = (a' - p1 b) U + (b' + p1 a) W``. Works on floats, arrays
    and mpmath intervals (the tests compare it with sympy's derivative)."""
    r1 = K_rho * (R - rho)
    r2 = -K_rho * r1
    r3 = K_rho * K_rho * r1
    Phi = p1 + s * p2
    a = r2 - p1 * rho * Phi
    b = p1 * r1 + r1 * Phi + rho * p2
    da = r3 - p1 * (r1 * Phi + rho * p2)
    db = p1 * r2 + r2 * Phi + 2 * r1 * p2
    return da - p1 * b, db + p1 * a


def reference_bounds(p: LoopParams) -> RefBounds:
    """Interval bounds on the reference speed, acceleration and the sampling remainders
    over the reference class (module notes); Version 1, ``Omega > K_phi eps_phi``."""
    rho = iv.mpf([p.R - p.eps_rho, p.R + p.eps_rho])
    drho = _I(p.K_rho) * (_I(p.R) - rho)
    ddrho = -_I(p.K_rho) * drho
    dphi = _I(p.Omega) + _I(p.K_phi) * iv.mpf([-p.eps_phi, p.eps_phi])
    ddphi = _I(p.K_phi) ** 2 * iv.mpf([-2 * p.eps_phi, 2 * p.eps_phi])
    if dphi.a <= 0:
        raise ValueError("the reference class lets the reference phase rate reach zero: "
                         "Omega must exceed K_phi eps_phi")
    v_lo = (rho * dphi).a
    v_hi = iv.sqrt(_abs_hi(drho) ** 2 + _abs_hi(rho * dphi) ** 2).b
    acc_u = _abs_hi(ddrho) + _abs_hi(rho * dphi ** 2)
    acc_w = 2 * _abs_hi(drho * dphi) + _abs_hi(rho * ddphi)
    a_hi = iv.sqrt(acc_u ** 2 + acc_w ** 2).b
    cu, cw = g2_components(rho, dphi, ddphi, iv.mpf([0, p.h]), _I(p.K_rho), _I(p.R))
    vals = [_abs_hi(cu), _abs_hi(cw)]
    G2 = iv.sqrt(vals[0] ** 2 + vals[1] ** 2).b
    return RefBounds(float(v_lo), float(v_hi), float(a_hi), float(a_hi), float(G2))


def class_invariant(p: LoopParams) -> bool:
    """Whether the sampled planner keeps the reference class, exactly: ``e_phi`` steps by
    ``M = (1 - h K_phi) I + (h K_phi / 2)(S + S^-1)``, a convex combination (``max |e_phi|``
    cannot grow) iff ``0 <= h K_phi <= 1``; Eq. (2)'s exact flow never leaves the radius
    band; and the reference phase rate stays positive (``Omega > K_phi eps_phi``)."""
    hk = Fraction(p.h) * Fraction(p.K_phi)
    return bool(0 <= hk <= 1 and Fraction(p.Omega) > Fraction(p.K_phi) * Fraction(p.eps_phi))


def tracker_matrices(Kp: float, Kd: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """``A`` (continuous error dynamics, one axis) and its Euler map ``F = I + h A``."""
    A = np.array([[0.0, 1.0], [-Kp, -Kd]])
    return A, np.eye(2) + h * A


def sdp_shape(p: LoopParams, Kd_model: float) -> dict[str, Any] | None:
    """The shape ``Q = P^-1`` (``trace Q = 1``) of largest volume (``log det Q``) under the
    continuous and the Euler Lyapunov inequalities of the model ``(K_p, Kd_model)``, asked
    with :data:`MARGIN`; ``None`` when the solver finds none that passes a numpy check.
    The level is chosen afterwards (:func:`largest_level`)."""
    A, F = tracker_matrices(p.Kp, Kd_model, p.h)
    Q = cp.Variable((2, 2), symmetric=True)
    cons = [Q >> 1e-9 * np.eye(2), cp.trace(Q) <= 1,
            A @ Q + Q @ A.T + 2 * (1 + MARGIN) * p.alpha * Q << 0,
            cp.bmat([[(1 - MARGIN) * p.lam * Q, F @ Q], [Q @ F.T, Q]]) >> 0]
    prob = cp.Problem(cp.Maximize(cp.log_det(Q)), cons)
    if solve(prob) is None or Q.value is None or not _lmis_hold(Q.value, A, F, p):
        return None
    return {"Q": np.asarray(Q.value), "logdet": float(np.linalg.slogdet(Q.value)[1])}


def _lmis_hold(Q: np.ndarray, A: np.ndarray, F: np.ndarray, p: LoopParams) -> bool:
    """The solver's ``Q`` checked in numpy (a failed solve can report optimal_inaccurate
    with a useless ``Q``): ``Q > 0`` and both Lyapunov inequalities, relative to ``|Q|``."""
    Q = 0.5 * (Q + Q.T)
    sc = np.linalg.norm(Q, 2)
    ev = np.linalg.eigvalsh
    return bool(ev(Q)[0] > 1e-6 * sc
                and ev(A @ Q + Q @ A.T + 2 * p.alpha * Q)[-1] <= 1e-9 * sc
                and ev(p.lam * Q - F @ Q @ F.T)[0] >= -1e-9 * sc)


def rational_P(Q: np.ndarray, digits: int = 8) -> tuple[tuple[Fraction, ...], np.ndarray]:
    """``P = Q^-1`` scaled so that ``P11 = 1``, its entries rounded to ``digits`` decimal
    digits' worth of rationals and then to floats: returned as the exact rationals of those
    floats ``(P11, P12, P22)`` and as the float matrix, so that the exact checks and the
    interval checks are about the same matrix."""
    P = np.linalg.inv(0.5 * (Q + Q.T))
    P = P / P[0, 0]
    lim = 10 ** digits
    p12 = float(Fraction(P[0, 1]).limit_denominator(lim))
    p22 = float(Fraction(P[1, 1]).limit_denominator(lim))
    return (Fraction(1), Fraction(p12), Fraction(p22)), np.array([[1.0, p12], [p12, p22]])


def _psd2(a: Fraction, b: Fraction, c: Fraction) -> bool:
    """``[[a, b], [b, c]] >= 0`` exactly."""
    return a >= 0 and c >= 0 and a * c - b * b >= 0


def lyapunov_exact(Pf: tuple[Fraction, ...], Kp: float, Kd: float, h: float, alpha: float,
                   lam: float) -> dict[str, Any]:
    """Exact rational checks of ``P > 0``, ``-(A'P + PA + 2 alpha P) >= 0`` and
    ``lam P - F'PF >= 0`` for the given gains (floats converted exactly)."""
    p11, p12, p22 = Pf
    kp, kd, hh = Fraction(Kp), Fraction(Kd), Fraction(h)
    al, la = Fraction(alpha), Fraction(lam)
    pos = p11 > 0 and p11 * p22 - p12 * p12 > 0
    # A = [[0, 1], [-kp, -kd]]; M = A'P + PA
    m11 = -2 * kp * p12
    m12 = p11 - kd * p12 - kp * p22
    m22 = 2 * (p12 - kd * p22)
    cont = _psd2(-(m11 + 2 * al * p11), -(m12 + 2 * al * p12), -(m22 + 2 * al * p22))
    f = [[1, hh], [-hh * kp, 1 - hh * kd]]
    FP = [[sum(f[r][i] * [[p11, p12], [p12, p22]][r][j] for r in range(2)) for j in range(2)]
          for i in range(2)]  # F'P
    FPF = [[sum(FP[i][r] * f[r][j] for r in range(2)) for j in range(2)] for i in range(2)]
    disc = _psd2(la * p11 - FPF[0][0], la * p12 - FPF[0][1], la * p22 - FPF[1][1])
    return {"P_positive": bool(pos), "continuous_lyapunov": bool(cont),
            "sampled_lyapunov": bool(disc)}


def level_conditions(P: np.ndarray, c: float, p: LoopParams, rb: RefBounds, *,
                     speed_floor: bool = True) -> dict[str, Any]:
    """The admissibility conditions of level ``c`` (module notes) in interval arithmetic:
    each entry ``(ok, margin)`` with the margin's certified lower end. ``speed_floor=False``
    (a wrong recipe, never a certificate) takes the DFL speed as ``v_lo`` whatever the
    velocity error."""
    Pi = [[_I(P[0, 0]), _I(P[0, 1])], [_I(P[1, 0]), _I(P[1, 1])]]
    det = Pi[0][0] * Pi[1][1] - Pi[0][1] ** 2
    Q22, Q11, Q12 = Pi[0][0] / det, Pi[1][1] / det, -Pi[0][1] / det
    cI = _I(c)
    kp, kd = _I(p.Kp), _I(p.Kd)
    sd = iv.sqrt(cI * Q22)
    su = iv.sqrt(cI * (kp ** 2 * Q11 + 2 * kp * kd * Q12 + kd ** 2 * Q22))
    u_max = _I(rb.a_hi) + su
    xi_lo = _I(rb.v_lo) - sd if speed_floor else _I(rb.v_lo)
    h = _I(p.h)
    speed = xi_lo - h * u_max - _I(p.xi_min)
    wheel = _I(p.v_max) - (_I(rb.v_hi) + sd + _I(p.wheel_base) / 2 * u_max / xi_lo)
    om = u_max / xi_lo
    Dp = h ** 2 * (u_max + _I(rb.g2)) / 2
    Dv = iv.sqrt(5) / 2 * h ** 2 * u_max * om + h ** 2 * _I(rb.G2) / 2
    D = iv.sqrt(Pi[0][0] * Dp ** 2 + 2 * _abs_hi(Pi[0][1]) * Dp * Dv + Pi[1][1] * Dv ** 2)
    sl = iv.sqrt(_I(p.lam))
    sampled = (1 - _I(SHARE)) * (1 - sl) * iv.sqrt(cI) - D
    return {"speed": (bool(speed.a > 0), float(speed.a)),
            "wheels": (bool(wheel.a > 0), float(wheel.a)),
            "sampled": (bool(sampled.a > 0), float(sampled.a)),
            "sigma_d": float(sd.b), "sigma_u": float(su.b), "u_max": float(u_max.b),
            "omega_max": float(om.b), "D": float(D.b), "D_p": float(Dp.b), "D_v": float(Dv.b),
            "ultimate_sqrtV": float((D / (1 - sl)).b)}


def max_level(P: np.ndarray, p: LoopParams, rb: RefBounds, *, wheels: bool = True,
              speed_floor: bool = True) -> float:
    """Largest level ``c`` meeting the wheel and speed conditions, in closed form (the
    smallest positive root of each condition, a quadratic in ``sqrt(c)``).

    ``wheels=False`` drops the wheel condition; ``speed_floor=False`` treats the speed as
    ``v_lo`` whatever the velocity error (drops its positivity). Used to build the level a
    statement asserts; :func:`level_conditions` is what certifies it.
    """
    Q = np.linalg.inv(P)
    k = np.array([p.Kp, p.Kd])
    a_ = np.sqrt(Q[1, 1])  # sigma_d = a_ s
    b_ = np.sqrt(k @ Q @ k)  # sigma_u = b_ s
    half = 0.5 * p.wheel_base
    roots = []
    if speed_floor:
        # v_lo - a_ s - h (a_hi + b_ s) - xi_min = 0
        roots.append((rb.v_lo - p.h * rb.a_hi - p.xi_min) / (a_ + p.h * b_))
    if wheels:
        W = p.v_max - rb.v_hi
        if speed_floor:
            # (W - a_ s)(v_lo - a_ s) - half (a_hi + b_ s) = 0
            qa, qb = a_ * a_, -(a_ * (W + rb.v_lo) + half * b_)
            qc = W * rb.v_lo - half * rb.a_hi
            roots.append((-qb - np.sqrt(qb * qb - 4 * qa * qc)) / (2 * qa))
        else:
            # W - a_ s - half (a_hi + b_ s) / v_lo = 0
            roots.append((W - half * rb.a_hi / rb.v_lo) / (a_ + half * b_ / rb.v_lo))
    if not roots:
        return float("inf")
    s = min(roots) * (1.0 - 1e-9)  # just inside the closed-form root
    return float(s * s) if s > 0 else 0.0


def largest_level(P: np.ndarray, p: LoopParams, rb: RefBounds, *, wheels: bool = True,
                  speed_floor: bool = True, sampled: bool = True) -> float:
    """The largest level of the recipe: :func:`max_level`, then (``sampled``) lowered
    until the sampled invariance condition holds too (a geometric scan, then bisection, in
    floats; :func:`level_conditions` certifies the result). 0 when no level qualifies."""
    top = max_level(P, p, rb, wheels=wheels, speed_floor=speed_floor)
    if not sampled:
        return top

    def ok(c: float) -> bool:
        return level_conditions(P, c, p, rb, speed_floor=speed_floor)["sampled"][0]

    if ok(top):
        return top
    hi, c = top, top
    for _ in range(80):
        c *= 0.85
        if ok(c):
            break
        hi = c
    else:
        return 0.0
    lo = c
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo
