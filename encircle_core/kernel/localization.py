"""Compiled kernels of the mutual localizer: the multi-EKF bank of a whole scan step.

The plain references are :class:`encircle_core.localization.multi_ekf.MultiEKF` (one bank of
hypotheses per robot pair, numpy) and :func:`encircle_core.localization.registration.register`;
tests compare these kernels with them (the operations are the same, in the same order, but
2 x 2 solves use the closed-form inverse instead of LAPACK and sums run sequentially, so
results agree to round-off, not bit for bit: states to 1e-9; covariances and log-weights
to 1e-7 relative, the registration's covariances being central differences).

Storage of a scan step's filters (every (observer, carrier) pair of every robot):
``X (H, 3)``, ``P (H, 3, 3)``, ``LW (H,)`` are all hypotheses of all filters, filter ``f``
owning rows ``fstart[f]:fstart[f + 1]``. Detections of every carrier are stacked the same way
(``DP (K, 2)``, ``DC (K, 2, 2)``, ``dstart (C + 1,)``), and ``obs[f]``, ``car[f]`` are the
carrier rows of filter f's observer i and observed carrier j.

Parameters travel as one float vector, ``params`` (layout: the ``K_*`` indices below, packed
by :func:`encircle_core.localization.bank.pack_params`), and the extra blind sectors of the
perception set as ``blind (nb, 2)``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

(K_OFFSET, K_GATE, K_PD, K_CLUTTER, K_PRUNE, K_MERGE_D, K_MERGE_A, K_OFXY, K_ORXY, K_OFTH,
 K_ORTH, K_OTPM, K_RADIUS, K_HALF, K_MINR, K_COSINC, K_YAW, K_OCC, K_OCC_R, K_OCC_W,
 K_OCC_DEPTH, K_OCC_PAD, K_OTHER_SIGMA) = range(23)
N_PARAMS = 23

TWO_PI = 2.0 * math.pi


@njit(cache=True)
def wrap(a: float) -> float:
    """Angle wrapped to (-pi, pi], as :func:`encircle_core.control.geometry.wrap_angle`."""
    w = (a + math.pi) % TWO_PI - math.pi
    if w == -math.pi:
        return math.pi
    return w


@njit(cache=True)
def _mm(a, b, out):
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]


@njit(cache=True)
def _abat(a, b, out, tmp):
    """out = a b a' (3 x 3)."""
    _mm(a, b, tmp)
    for i in range(3):
        for j in range(3):
            out[i, j] = tmp[i, 0] * a[j, 0] + tmp[i, 1] * a[j, 1] + tmp[i, 2] * a[j, 2]


@njit(cache=True)
def predict_rows(X, P, r0, r1, ui, uj, params):
    """Odometry prediction of rows ``r0:r1`` in place (:meth:`MultiEKF.predict`)."""
    dist_i = math.hypot(ui[0], ui[1])
    sxy = params[K_OFXY] + params[K_ORXY] * dist_i
    sth = params[K_OFTH] + params[K_ORTH] * abs(ui[2]) + params[K_OTPM] * dist_i
    qi = np.zeros((3, 3))
    qi[0, 0], qi[1, 1], qi[2, 2] = sxy * sxy, sxy * sxy, sth * sth
    dist_j = math.hypot(uj[0], uj[1])
    sxy = params[K_OFXY] + params[K_ORXY] * dist_j
    sth = params[K_OFTH] + params[K_ORTH] * abs(uj[2]) + params[K_OTPM] * dist_j
    qj = np.zeros((3, 3))
    qj[0, 0], qj[1, 1], qj[2, 2] = sxy * sxy, sxy * sxy, sth * sth
    # a = (-) u_i and the Jacobian of the inverse
    cu, su = math.cos(ui[2]), math.sin(ui[2])
    ax = -cu * ui[0] - su * ui[1]
    ay = su * ui[0] - cu * ui[1]
    at = wrap(-ui[2])
    jinv = np.zeros((3, 3))
    jinv[0, 0], jinv[0, 1], jinv[0, 2] = -cu, -su, su * ui[0] - cu * ui[1]
    jinv[1, 0], jinv[1, 1], jinv[1, 2] = su, -cu, cu * ui[0] + su * ui[1]
    jinv[2, 2] = -1.0
    ca, sa = math.cos(at), math.sin(at)
    jb = np.eye(3)
    jb[0, 0], jb[0, 1], jb[1, 0], jb[1, 1] = ca, -sa, sa, ca
    jq = np.eye(3)
    juj = np.eye(3)
    ja = np.eye(3)
    f = np.empty((3, 3))
    gi = np.empty((3, 3))
    gj = np.empty((3, 3))
    t1 = np.empty((3, 3))
    t2 = np.empty((3, 3))
    t3 = np.empty((3, 3))
    tmp = np.empty((3, 3))
    for h in range(r0, r1):
        c, s = math.cos(X[h, 2]), math.sin(X[h, 2])
        bx = X[h, 0] + c * uj[0] - s * uj[1]
        by = X[h, 1] + s * uj[0] + c * uj[1]
        bt = wrap(X[h, 2] + uj[2])
        jq[0, 2] = -s * uj[0] - c * uj[1]
        jq[1, 2] = c * uj[0] - s * uj[1]
        juj[0, 0], juj[0, 1], juj[1, 0], juj[1, 1] = c, -s, s, c
        ja[0, 2] = -sa * bx - ca * by
        ja[1, 2] = ca * bx - sa * by
        _mm(jb, jq, f)
        _mm(jb, juj, gj)
        _mm(ja, jinv, gi)
        X[h, 0] = ax + ca * bx - sa * by
        X[h, 1] = ay + sa * bx + ca * by
        X[h, 2] = wrap(at + bt)
        _abat(f, P[h], t1, tmp)
        _abat(gi, qi, t2, tmp)
        _abat(gj, qj, t3, tmp)
        for a in range(3):
            for b in range(3):
                P[h, a, b] = t1[a, b] + t2[a, b] + t3[a, b]


@njit(cache=True)
def occluded(zx, zy, ox, oy, half_width, occ_radius, depth, pad):
    """Whether a disc of ``occ_radius`` at ``o`` hides a marker of ``half_width`` at ``z``.

    Both in the observer's frame (observer at the origin): the disc is hidden-side of the
    marker's line of sight when it is not farther than ``depth`` behind it and their
    angular extents, padded by ``pad`` [rad], overlap.
    """
    rz = math.hypot(zx, zy)
    ro = math.hypot(ox, oy)
    if ro - occ_radius >= rz + depth:
        return False
    if ro <= occ_radius or rz <= half_width:
        return True
    az = math.asin(half_width / rz)
    ao = math.asin(occ_radius / ro)
    d = abs(wrap(math.atan2(oy, ox) - math.atan2(zy, zx)))
    return d <= az + ao + pad


@njit(cache=True)
def visible(zx, zy, normal, params, blind, occ, n_occ):
    """Whether a predicted marker at ``z`` with face normal ``normal`` should be detected.

    In the perception set, seen within ``max_incidence`` of its normal and (when occlusion
    is on) hidden by none of the first ``n_occ`` rows of ``occ (M, 2)``.
    """
    r = math.hypot(zx, zy)
    b = wrap(math.atan2(zy, zx))
    if not (r >= params[K_MINR] and r <= params[K_RADIUS] and abs(b) <= params[K_HALF]):
        return False
    for k in range(blind.shape[0]):
        if blind[k, 0] < b < blind[k, 1]:
            return False
    dist = max(r, 1e-12)
    cos_inc = abs(zx * math.cos(normal) + zy * math.sin(normal)) / dist
    if cos_inc < params[K_COSINC]:
        return False
    if params[K_OCC] != 0.0:
        for k in range(n_occ):
            if occluded(zx, zy, occ[k, 0], occ[k, 1], params[K_OCC_W], params[K_OCC_R],
                        params[K_OCC_DEPTH], params[K_OCC_PAD]):
                return False
    return True


@njit(cache=True)
def update_view(X, P, h, which, pts, covs, k0, k1, params, blind, occ, n_occ):
    """Gated nearest-neighbour update of row ``h`` with one robot's detections ``k0:k1``.

    ``which`` 0: i sees j's marker (``h1``), 1: j sees i's (``h2``); ``occ[:n_occ]`` are the
    occluders in the observer's frame: the ``k1 - k0`` detections, then the other carriers'
    estimated markers. Returns the log-likelihood ratio (:meth:`MultiEKF._update_one`).
    """
    off = params[K_OFFSET]
    x0, x1, th = X[h, 0], X[h, 1], X[h, 2]
    c, s = math.cos(th), math.sin(th)
    hm = np.zeros((2, 3))
    if which == 0:
        zx, zy = x0 + c * off, x1 + s * off
        hm[0, 0], hm[1, 1] = 1.0, 1.0
        hm[0, 2], hm[1, 2] = -s * off, c * off
        normal = th + params[K_YAW]
    else:
        wx, wy = off - x0, -x1
        zx, zy = c * wx + s * wy, -s * wx + c * wy
        hm[0, 0], hm[0, 1], hm[1, 0], hm[1, 1] = -c, -s, s, -c
        hm[0, 2] = -(s * wx - c * wy)
        hm[1, 2] = -(c * wx + s * wy)
        normal = -th + params[K_YAW]
    if visible(zx, zy, normal, params, blind, occ, n_occ):
        ll = math.log1p(-params[K_PD])
    else:
        ll = 0.0
    if k1 <= k0:
        return ll
    # log(lambda_h(d) / clutter) of every detection (MultiEKF module notes)
    alt = np.zeros(k1 - k0)
    if params[K_OTHER_SIGMA] > 0:
        sig2 = params[K_OTHER_SIGMA] ** 2
        for k in range(k0, k1):
            c00, c01 = covs[k, 0, 0] + sig2, covs[k, 0, 1]
            c10, c11 = covs[k, 1, 0], covs[k, 1, 1] + sig2
            cdet = c00 * c11 - c01 * c10
            dens = 0.0
            for m in range(k1 - k0, n_occ):
                ex, ey = pts[k, 0] - occ[m, 0], pts[k, 1] - occ[m, 1]
                q = (ex * (c11 * ex - c01 * ey) + ey * (-c10 * ex + c00 * ey)) / cdet
                dens += math.exp(-0.5 * q) / (TWO_PI * math.sqrt(cdet))
            alt[k - k0] = math.log1p(params[K_PD] * dens / params[K_CLUTTER])
    total_alt = 0.0
    for v in alt:
        total_alt += v
    ll += total_alt
    ph = np.empty((3, 2))  # P H'
    for a in range(3):
        for b in range(2):
            ph[a, b] = P[h, a, 0] * hm[b, 0] + P[h, a, 1] * hm[b, 1] + P[h, a, 2] * hm[b, 2]
    hph = np.empty((2, 2))
    for a in range(2):
        for b in range(2):
            hph[a, b] = hm[a, 0] * ph[0, b] + hm[a, 1] * ph[1, b] + hm[a, 2] * ph[2, b]
    best, kbest = np.inf, -1
    for k in range(k0, k1):
        s00 = hph[0, 0] + covs[k, 0, 0]
        s01 = hph[0, 1] + covs[k, 0, 1]
        s10 = hph[1, 0] + covs[k, 1, 0]
        s11 = hph[1, 1] + covs[k, 1, 1]
        det = s00 * s11 - s01 * s10
        nx, ny = pts[k, 0] - zx, pts[k, 1] - zy
        d2 = (nx * (s11 * nx - s01 * ny) + ny * (-s10 * nx + s00 * ny)) / det
        if d2 < best:
            best, kbest = d2, k
    if not best <= params[K_GATE]:
        return ll
    k = kbest
    s00 = hph[0, 0] + covs[k, 0, 0]
    s01 = hph[0, 1] + covs[k, 0, 1]
    s10 = hph[1, 0] + covs[k, 1, 0]
    s11 = hph[1, 1] + covs[k, 1, 1]
    det = s00 * s11 - s01 * s10
    ll = (math.log(params[K_PD]) - math.log(params[K_CLUTTER]) - math.log(TWO_PI)
          - 0.5 * math.log(det) - 0.5 * best + total_alt - alt[k - k0])
    i00, i01, i10, i11 = s11 / det, -s01 / det, -s10 / det, s00 / det
    gain = np.empty((3, 2))
    for a in range(3):
        gain[a, 0] = ph[a, 0] * i00 + ph[a, 1] * i10
        gain[a, 1] = ph[a, 0] * i01 + ph[a, 1] * i11
    nx, ny = pts[k, 0] - zx, pts[k, 1] - zy
    X[h, 0] += gain[0, 0] * nx + gain[0, 1] * ny
    X[h, 1] += gain[1, 0] * nx + gain[1, 1] * ny
    X[h, 2] = wrap(X[h, 2] + gain[2, 0] * nx + gain[2, 1] * ny)
    ikh = np.eye(3)
    for a in range(3):
        for b in range(3):
            ikh[a, b] -= gain[a, 0] * hm[0, b] + gain[a, 1] * hm[1, b]
    pn = np.empty((3, 3))
    tmp = np.empty((3, 3))
    pold = P[h].copy()
    _abat(ikh, pold, pn, tmp)
    for a in range(3):
        for b in range(3):
            kck = 0.0
            for u in range(2):
                for v in range(2):
                    kck += gain[a, u] * covs[k, u, v] * gain[b, v]
            P[h, a, b] = pn[a, b] + kck
    return ll


@njit(cache=True)
def logsumexp(a):
    """``log(sum(exp(a)))`` of a 1-D array, shifted by its maximum."""
    m = -np.inf
    for v in a:
        if v > m:
            m = v
    if not np.isfinite(m):
        m = 0.0
    s = 0.0
    for v in a:
        s += math.exp(v - m)
    return math.log(s) + m


@njit(cache=True)
def _logaddexp(a, b):
    if a == b:
        return a + math.log(2.0)
    d = a - b
    if d > 0:
        return a + math.log1p(math.exp(-d))
    return b + math.log1p(math.exp(d))


@njit(cache=True)
def prune_merge(X, P, LW, params):
    """Prune and merge one bank (:meth:`MultiEKF._prune_and_merge`).

    Returns the kept rows ``(n,)`` (heaviest first) and their normalized log-weights.
    """
    order = np.argsort(-LW, kind="mergesort")
    n = len(order)
    keep = np.empty(n, dtype=np.int64)
    nk = 0
    if params[K_PRUNE] > 0:
        lp = math.log(params[K_PRUNE])
        for k in order:
            if LW[k] >= lp:
                keep[nk] = k
                nk += 1
    else:
        for k in order:
            keep[nk] = k
            nk += 1
    if nk == 0:
        keep[0] = order[0]
        nk = 1
    reps = np.empty(nk, dtype=np.int64)
    mass = np.empty(nk)
    nr = 0
    for q in range(nk):
        k = keep[q]
        merged = False
        for m in range(nr):
            r = reps[m]
            if (math.hypot(X[k, 0] - X[r, 0], X[k, 1] - X[r, 1]) < params[K_MERGE_D]
                    and abs(wrap(X[k, 2] - X[r, 2])) < params[K_MERGE_A]):
                mass[m] = _logaddexp(mass[m], LW[k])
                merged = True
                break
        if not merged:
            reps[nr] = k
            mass[nr] = LW[k]
            nr += 1
    lw = mass[:nr].copy()
    total = logsumexp(lw)
    for m in range(nr):
        lw[m] -= total
    return reps[:nr].copy(), lw


@njit(cache=True)
def marker_centre(x, off):
    """Marker centre ``t + R(theta) (offset, 0)`` of the pose ``x`` (3,)."""
    return x[0] + math.cos(x[2]) * off, x[1] + math.sin(x[2]) * off


@njit(cache=True)
def bank_step(X, P, LW, fstart, obs, car, U, DP, DC, dstart, params, blind):
    """Predict and update every filter of a scan step, then prune and merge each.

    Parameters
    ----------
    X, P, LW, fstart
        All filters' hypotheses (see the module notes); not modified.
    obs, car
        ``(F,)`` carrier rows of each filter's observer i and observed carrier j.
    U
        ``(C, 3)`` odometry increments of every carrier since the last scan.
    DP, DC, dstart
        Stacked detections of every carrier.
    params, blind
        Packed parameters and extra blind sectors.

    Returns
    -------
    ``(X, P, LW, fstart, LL)``: the new hypotheses of every filter (heaviest first in each)
    and ``LL (H,)``, the log-likelihood ratio of each input row for this update. Occluders
    of filter (i, j) are i's detections (for i's view), j's detections (for j's view) and
    the marker centres of the dominant hypotheses (after prediction) of i's filters on the
    other carriers, mapped into j's frame through each hypothesis for j's view.
    """
    nf = len(fstart) - 1
    H = X.shape[0]
    X = X.copy()
    P = P.copy()
    for f in range(nf):
        predict_rows(X, P, fstart[f], fstart[f + 1], U[obs[f]], U[car[f]], params)
    # the marker centre of every filter's dominant hypothesis, in its observer's frame
    dom = np.empty((nf, 2))
    for f in range(nf):
        kb = fstart[f]
        for k in range(fstart[f], fstart[f + 1]):
            if LW[k] > LW[kb]:
                kb = k
        dom[f, 0], dom[f, 1] = marker_centre(X[kb], params[K_OFFSET])
    LL = np.zeros(H)
    nmax = 0
    for c in range(len(dstart) - 1):
        nmax = max(nmax, dstart[c + 1] - dstart[c])
    occ = np.empty((nmax + nf, 2))
    others = np.empty((nf, 2))
    Xo = np.empty_like(X)
    Po = np.empty_like(P)
    LWo = np.empty(H)
    new_fstart = np.zeros(nf + 1, dtype=np.int64)
    out = 0
    for f in range(nf):
        no = 0
        for g in range(nf):
            if g != f and obs[g] == obs[f]:
                others[no, 0], others[no, 1] = dom[g, 0], dom[g, 1]
                no += 1
        a0, a1 = dstart[obs[f]], dstart[obs[f] + 1]
        b0, b1 = dstart[car[f]], dstart[car[f] + 1]
        r0, r1 = fstart[f], fstart[f + 1]
        for h in range(r0, r1):
            m = 0
            for k in range(a0, a1):
                occ[m, 0], occ[m, 1] = DP[k, 0], DP[k, 1]
                m += 1
            for k in range(no):
                occ[m, 0], occ[m, 1] = others[k, 0], others[k, 1]
                m += 1
            ll = update_view(X, P, h, 0, DP, DC, a0, a1, params, blind, occ, m)
            m = 0
            for k in range(b0, b1):
                occ[m, 0], occ[m, 1] = DP[k, 0], DP[k, 1]
                m += 1
            c, s = math.cos(X[h, 2]), math.sin(X[h, 2])
            for k in range(no):
                dx, dy = others[k, 0] - X[h, 0], others[k, 1] - X[h, 1]
                occ[m, 0], occ[m, 1] = c * dx + s * dy, -s * dx + c * dy
                m += 1
            ll += update_view(X, P, h, 1, DP, DC, b0, b1, params, blind, occ, m)
            LL[h] = ll
        lw = LW[r0:r1] + LL[r0:r1]
        lw -= logsumexp(lw)
        rows, lwn = prune_merge(X[r0:r1], P[r0:r1], lw, params)
        for q in range(len(rows)):
            Xo[out] = X[r0 + rows[q]]
            Po[out] = P[r0 + rows[q]]
            LWo[out] = lwn[q]
            out += 1
        new_fstart[f + 1] = out
    return Xo[:out].copy(), Po[:out].copy(), LWo[:out].copy(), new_fstart, LL


# ------------------------------------------------------------------ registration
@njit(cache=True)
def _two_point(ax, ay, bx, by, off):
    """:func:`~encircle_core.localization.registration.two_point_pose` of one pair."""
    ux, uy = ax - off, ay
    wx, wy = off - bx, -by
    th = wrap(math.atan2(uy, ux) - math.atan2(wy, wx))
    c, s = math.cos(th), math.sin(th)
    rex, rey = c * off, s * off
    rbx, rby = c * bx - s * by, s * bx + c * by
    return 0.5 * ((ax - rex) + (off - rbx)), 0.5 * ((ay - rey) + (0.0 - rby)), th


@njit(cache=True)
def _greedy_matches(d2, gate):
    """Size of the greedy one-to-one matching of ``d2 (m, n)`` under ``gate``."""
    m, n = d2.shape
    vals = np.empty(m * n)
    rr = np.empty(m * n, dtype=np.int64)
    cc = np.empty(m * n, dtype=np.int64)
    q = 0
    for r in range(m):
        for c in range(n):
            if d2[r, c] <= gate:
                vals[q], rr[q], cc[q] = d2[r, c], r, c
                q += 1
    if q == 0:
        return 0
    order = np.argsort(vals[:q], kind="mergesort")
    used_r = np.zeros(m, dtype=np.bool_)
    used_c = np.zeros(n, dtype=np.bool_)
    count = 0
    for k in order:
        if not used_r[rr[k]] and not used_c[cc[k]]:
            used_r[rr[k]] = True
            used_c[cc[k]] = True
            count += 1
    return count


@njit(cache=True)
def register_kernel(pi, ci, pj, cj, off, pair_gate, gate, min_score, score_slack,
                    merge_d, merge_a, floor, step):
    """:func:`~encircle_core.localization.registration.register` on arrays.

    Returns ``(poses (n, 3), covs (n, 3, 3), score (n,), ia (n,), jb (n,), merged (n,))``
    of the surviving hypotheses in the reference's order.
    """
    ki, kj = pi.shape[0], pj.shape[0]
    npair = ki * kj
    ia = np.empty(npair, dtype=np.int64)
    jb = np.empty(npair, dtype=np.int64)
    chi = np.empty(npair)
    nc = 0
    for a in range(ki):
        for b in range(kj):
            ux, uy = pi[a, 0] - off, pi[a, 1]
            wx, wy = off - pj[b, 0], -pj[b, 1]
            nu, nw = math.hypot(ux, uy), math.hypot(wx, wy)
            gux, guy = ux / max(nu, 1e-12), uy / max(nu, 1e-12)
            gwx, gwy = wx / max(nw, 1e-12), wy / max(nw, 1e-12)
            var = (gux * (ci[a, 0, 0] * gux + ci[a, 0, 1] * guy)
                   + guy * (ci[a, 1, 0] * gux + ci[a, 1, 1] * guy)
                   + gwx * (cj[b, 0, 0] * gwx + cj[b, 0, 1] * gwy)
                   + gwy * (cj[b, 1, 0] * gwx + cj[b, 1, 1] * gwy))
            c2 = (nu - nw) ** 2 / var
            if c2 <= pair_gate:
                ia[nc], jb[nc], chi[nc] = a, b, c2
                nc += 1
    q = np.empty((nc, 3))
    p = np.zeros((nc, 3, 3))
    score = np.zeros(nc, dtype=np.int64)
    jac = np.empty((3, 4))
    cbig = np.zeros((4, 4))
    d2 = np.empty((ki, kj))
    for h in range(nc):
        a, b = ia[h], jb[h]
        q[h, 0], q[h, 1], q[h, 2] = _two_point(pi[a, 0], pi[a, 1], pj[b, 0], pj[b, 1], off)
        x = np.array([pi[a, 0], pi[a, 1], pj[b, 0], pj[b, 1]])
        for k in range(4):
            xp = x.copy()
            xm = x.copy()
            xp[k] += step
            xm[k] -= step
            p0, p1, p2 = _two_point(xp[0], xp[1], xp[2], xp[3], off)
            m0, m1, m2 = _two_point(xm[0], xm[1], xm[2], xm[3], off)
            jac[0, k] = (p0 - m0) / (2 * step)
            jac[1, k] = (p1 - m1) / (2 * step)
            jac[2, k] = wrap(p2 - m2) / (2 * step)
        cbig[:2, :2] = ci[a]
        cbig[2:, 2:] = cj[b]
        for r in range(3):
            for c in range(3):
                acc = 0.0
                for u in range(4):
                    for v in range(4):
                        acc += jac[r, u] * cbig[u, v] * jac[c, v]
                p[h, r, c] = acc
        for r in range(3):
            p[h, r, r] += floor[r] * floor[r]
        # score: j's other detections mapped into i's frame against i's other ones
        c, s = math.cos(q[h, 2]), math.sin(q[h, 2])
        for n in range(kj):
            mx = q[h, 0] + c * pj[n, 0] - s * pj[n, 1]
            my = q[h, 1] + s * pj[n, 0] + c * pj[n, 1]
            j0, j1 = -s * pj[n, 0] - c * pj[n, 1], c * pj[n, 0] - s * pj[n, 1]
            # cov of the mapped point: R cj R' + J P J', J = [I, (j0, j1)]
            rc00 = c * cj[n, 0, 0] - s * cj[n, 1, 0]
            rc01 = c * cj[n, 0, 1] - s * cj[n, 1, 1]
            rc10 = s * cj[n, 0, 0] + c * cj[n, 1, 0]
            rc11 = s * cj[n, 0, 1] + c * cj[n, 1, 1]
            m00 = rc00 * c - rc01 * s
            m01 = rc00 * s + rc01 * c
            m10 = rc10 * c - rc11 * s
            m11 = rc10 * s + rc11 * c
            jr0 = (p[h, 0, 0] + j0 * p[h, 2, 0], p[h, 0, 1] + j0 * p[h, 2, 1],
                   p[h, 0, 2] + j0 * p[h, 2, 2])
            jr1 = (p[h, 1, 0] + j1 * p[h, 2, 0], p[h, 1, 1] + j1 * p[h, 2, 1],
                   p[h, 1, 2] + j1 * p[h, 2, 2])
            m00 += jr0[0] + jr0[2] * j0
            m01 += jr0[1] + jr0[2] * j1
            m10 += jr1[0] + jr1[2] * j0
            m11 += jr1[1] + jr1[2] * j1
            for m in range(ki):
                if m == a or n == b:
                    d2[m, n] = np.inf
                    continue
                s00, s01 = ci[m, 0, 0] + m00, ci[m, 0, 1] + m01
                s10, s11 = ci[m, 1, 0] + m10, ci[m, 1, 1] + m11
                det = s00 * s11 - s01 * s10
                dx, dy = pi[m, 0] - mx, pi[m, 1] - my
                d2[m, n] = (dx * (s11 * dx - s01 * dy) + dy * (-s10 * dx + s00 * dy)) / det
        score[h] = _greedy_matches(d2, gate)
    if nc == 0:
        e = np.empty(0, dtype=np.int64)
        return q, p, e, e, e, e
    best = score.max()
    o1 = np.argsort(chi[:nc], kind="mergesort")
    order = o1[np.argsort(-score[o1], kind="mergesort")]
    kept = np.empty(nc, dtype=np.int64)
    merged = np.zeros(nc, dtype=np.int64)
    nk = 0
    for h in order:
        if not (score[h] >= min_score and score[h] >= best - score_slack):
            continue
        dup = False
        for g in range(nk):
            r = kept[g]
            if (math.hypot(q[h, 0] - q[r, 0], q[h, 1] - q[r, 1]) < merge_d
                    and abs(wrap(q[h, 2] - q[r, 2])) < merge_a):
                merged[g] += 1
                dup = True
                break
        if not dup:
            kept[nk] = h
            merged[nk] = 1
            nk += 1
    sel = kept[:nk]
    return q[sel], p[sel], score[sel], ia[sel], jb[sel], merged[:nk].copy()
