"""Compiled (numba) ray casting and marker detection, for the laser loop.

Same functions as :func:`.raycast.cast_rays` and :func:`.detector.detect` (the plain numpy
references, which tests compare these with), written as loops: per (robot, segment) pair
the beams inside the segment's padded angular interval (as :func:`.raycast.cast_rays`
culls them), and per scan segment the detector's steps 1-4 (:mod:`.detector`). The
arithmetic is the references' in the same order; only the elementary functions (cos, sin,
atan2) may differ in the last bit between numpy's and LLVM's implementations, so ranges
agree to round-off and a beam grazing a segment's end may, rarely, hit in one and not in
the other.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from encircle_core.errors import ConfigError
from encircle_core.sensing.detector import Detections, DetectorParams
from encircle_core.sensing.laser import LaserParams, add_noise
from encircle_core.sensing.scene import _FEW, MarkerParams, Scene, scene_segments

__all__ = ["add_noise_compiled", "cast_rays_compiled", "detect_compiled", "marker_scan_compiled",
           "scan_compiled"]

_TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _cast(o, h, a, seg, own, exc, use_owner, max_range, pad):
    n_r, n_b, n_s = o.shape[0], a.shape[0], seg.shape[0]
    ranges = np.full((n_r, n_b), np.inf)
    index = np.full((n_r, n_b), -1, dtype=np.int64)
    dx = np.empty(n_b)
    dy = np.empty(n_b)
    known = np.zeros(n_b, dtype=np.bool_)  # beam directions are computed on first use
    for r in range(n_r):
        known[:] = False
        for k in range(n_s):
            if use_owner and own[k] == exc[r]:
                continue
            px, py = seg[k, 0, 0] - o[r, 0], seg[k, 0, 1] - o[r, 1]
            qx, qy = seg[k, 1, 0] - o[r, 0], seg[k, 1, 1] - o[r, 1]
            ex, ey = qx - px, qy - py
            ee = ex * ex + ey * ey
            lam = -(px * ex + py * ey) / (ee if ee > 0 else 1.0)
            lam = min(max(lam, 0.0), 1.0)
            dist = math.hypot(px + lam * ex, py + lam * ey)
            if dist > max_range:
                continue
            ap = math.atan2(py, px) - h[r]
            aq = math.atan2(qy, qx) - h[r]
            ap = (ap + math.pi) % _TWO_PI - math.pi
            delta = (aq - ap + math.pi) % _TWO_PI - math.pi
            lo = ap if delta >= 0 else ap + delta
            span = abs(delta)
            if dist <= 1e-9 or span > math.pi - 1e-6:
                lo, span = -math.pi, _TWO_PI
            lo = lo - pad
            hi = lo + span + 2 * pad
            for shift in (-_TWO_PI, 0.0, _TWO_PI):
                i0 = np.searchsorted(a, lo + shift, side="left")
                i1 = np.searchsorted(a, hi + shift, side="right")
                for b in range(i0, i1):
                    if not known[b]:
                        ang = h[r] + a[b]
                        dx[b], dy[b] = math.cos(ang), math.sin(ang)
                        known[b] = True
                    den = dx[b] * ey - dy[b] * ex
                    if den == 0.0:
                        continue
                    t = (px * ey - py * ex) / den
                    u = (px * dy[b] - py * dx[b]) / den
                    if t > 0.0 and t <= max_range and u >= 0.0 and u <= 1.0:
                        if t <= ranges[r, b]:
                            ranges[r, b] = t
                            index[r, b] = k
    return ranges, index


def cast_rays_compiled(origins: ArrayLike, headings: ArrayLike, beam_angles: ArrayLike,
                       segments: ArrayLike, max_range: float, *,
                       owner: ArrayLike | None = None, exclude: ArrayLike | None = None,
                       return_index: bool = False
                       ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.int64]]:
    """:func:`.raycast.cast_rays`, compiled; same parameters and returns."""
    from encircle_core.sensing.raycast import _prepare

    o, h, a, s, own, exc = _prepare(origins, headings, beam_angles, segments, owner, exclude)
    use = own is not None
    own_ = own if use else np.zeros(s.shape[0], dtype=np.int64)
    exc_ = exc if use else np.zeros(o.shape[0], dtype=np.int64)
    pad = (float(np.max(np.diff(a))) if a.shape[0] > 1 else 0.0) + 1e-9
    ranges, index = _cast(o, h, a, s, own_, exc_, use, float(max_range), pad)
    return (ranges, index) if return_index else ranges


def scan_compiled(poses: ArrayLike, scene: Scene, params: LaserParams,
                  rng: np.random.Generator, owners: ArrayLike | None = None
                  ) -> NDArray[np.float64]:
    """:func:`.laser.scan` with the compiled ray caster (same draws from ``rng``)."""
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    own = np.arange(p.shape[0]) if owners is None else np.asarray(owners, dtype=np.int64)
    r = cast_rays_compiled(p[:, :2], p[:, 2], params.beam_angles, scene.segments,
                           params.max_range, owner=scene.owner, exclude=own)
    return add_noise(r, params, rng)


@njit(cache=True)
def _sensor_model(r, z, u, sigma, sigma_rel, max_range, min_range, dropout):
    """:func:`.laser.add_noise` on ``r`` given its draws: ``z`` the standard normals,
    ``u`` the uniforms (the same arithmetic, element by element, the reading rounded to
    float32 as there)."""
    out = np.empty_like(r)
    for i in range(r.shape[0]):
        for b in range(r.shape[1]):
            ri = r[i, b]
            s = sigma + sigma_rel * (ri if np.isfinite(ri) else 0.0)
            o = np.float64(np.float32(ri + s * z[i, b]))  # a LaserScan's float32
            if o > max_range:
                o = np.inf
            if o < min_range or u[i, b] < dropout:
                o = np.nan
            out[i, b] = o
    return out


def add_noise_compiled(ranges: ArrayLike, params: LaserParams, rng: np.random.Generator
                       ) -> NDArray[np.float64]:
    """:func:`.laser.add_noise` of ``ranges (R, B)``, compiled: the same two draws from
    ``rng`` in the same order (the normals, then the uniforms), the same numbers."""
    r = np.asarray(ranges, dtype=float)
    z = rng.standard_normal(r.shape)
    u = rng.random(r.shape)
    shape = r.shape
    rows = r.reshape(-1, shape[-1]) if r.ndim else r.reshape(1, 1)
    out = _sensor_model(rows, z.reshape(rows.shape), u.reshape(rows.shape),
                        float(params.range_sigma), float(params.range_sigma_rel),
                        float(params.max_range), float(params.min_range),
                        float(params.dropout_prob))
    return out.reshape(shape)


@njit(cache=True)
def _marker_segments(p, offset, hx, hy, yaw):
    """The markers' four sides ``(4 N, 2, 2)`` of carriers at ``p (N, 3)``, as
    :func:`.scene.scene_segments` builds them for a few carriers."""
    n = p.shape[0]
    segs = np.empty((4 * n, 2, 2))
    cx4, cy4 = np.empty(4), np.empty(4)
    for i in range(n):
        cx = p[i, 0] + offset * math.cos(p[i, 2])
        cy = p[i, 1] + offset * math.sin(p[i, 2])
        w = p[i, 2] + yaw
        cw, sw = math.cos(w), math.sin(w)
        for k in range(4):
            sx = 1.0 if k == 0 or k == 3 else -1.0
            sy = 1.0 if k < 2 else -1.0
            cx4[k] = cx + cw * (sx * hx) - sw * (sy * hy)
            cy4[k] = cy + sw * (sx * hx) + cw * (sy * hy)
        for k in range(4):
            segs[4 * i + k, 0, 0], segs[4 * i + k, 0, 1] = cx4[k], cy4[k]
            segs[4 * i + k, 1, 0], segs[4 * i + k, 1, 1] = cx4[(k + 1) % 4], cy4[(k + 1) % 4]
    return segs


@njit(cache=True)
def _marker_cast(p, markers, offset, hx, hy, yaw, a, max_range):
    """True ranges of the carriers at ``p (C, 3)`` over the markers of ``markers (M, 3)``
    (the scanners first, each skipping its own), as :func:`cast_rays_compiled` casts on
    that scene."""
    segs = _marker_segments(markers, offset, hx, hy, yaw)
    owner = np.empty(segs.shape[0], dtype=np.int64)
    for k in range(segs.shape[0]):
        owner[k] = k // 4
    exclude = np.arange(p.shape[0])
    pad = 0.0
    for b in range(1, a.shape[0]):
        pad = max(pad, a[b] - a[b - 1])
    o = np.empty((p.shape[0], 2))
    h = np.empty(p.shape[0])
    for r in range(p.shape[0]):
        o[r, 0], o[r, 1], h[r] = p[r, 0], p[r, 1], p[r, 2]
    return _cast(o, h, a, segs, owner, exclude, True, max_range, pad + 1e-9)[0]


def marker_scan_compiled(poses: ArrayLike, markers: ArrayLike, marker: MarkerParams,
                         params: LaserParams, rng: np.random.Generator
                         ) -> NDArray[np.float64]:
    """:func:`.laser.scan` of the carriers at ``poses (C, 3)`` over the scene of the
    markers of ``markers (M, 3)`` (``scene_segments(markers, marker)``: no walls or
    posts; the scanners first), the scene, the cast and the sensor model compiled, the
    same draws from ``rng``."""
    p = np.ascontiguousarray(poses, dtype=float).reshape(-1, 3)
    m = np.ascontiguousarray(markers, dtype=float).reshape(-1, 3)
    if m.shape[0] > _FEW:  # scene_segments builds many markers with numpy's cos and sin
        return scan_compiled(p, scene_segments(m, marker), params, rng)
    if not np.isfinite(m).all():
        raise ConfigError("scene poses must be finite")
    a = np.ascontiguousarray(params.beam_angles, dtype=float)
    ranges = _marker_cast(p, m, float(marker.offset), marker.thickness / 2,
                          marker.width / 2, float(marker.yaw), a, float(params.max_range))
    return add_noise_compiled(ranges, params, rng)


@njit(cache=True)
def _end_gap(r, cos_inc, sin_edge, da, thickness):
    w = thickness * sin_edge / r
    a = max(da - w, 0.0)
    scale = r / cos_inc
    mean = a**2 / (2.0 * da) * scale
    second = a**3 / (3.0 * da) * scale**2
    return mean, max(second - mean**2, 0.0)


@njit(cache=True)
def _detect(r2, angles, res, sigma, sigma_rel, max_range, jump, lam, min_width, max_width,
            width_tol, min_points, cos_max_inc, thick, floor):
    n_r, n_b = r2.shape
    out_rob = np.empty(n_r * n_b, dtype=np.int64)
    out_pts = np.empty((n_r * n_b, 2))
    out_cov = np.empty((n_r * n_b, 2, 2))
    n_out = 0
    s_res, s_lam = math.sin(res), math.sin(lam - res)
    rr = np.empty(n_b)
    aa = np.empty(n_b)
    thr = np.empty(n_b)
    for row in range(n_r):
        m = 0
        for b in range(n_b):
            v = r2[row, b]
            if not np.isnan(v):
                rr[m], aa[m] = v, angles[b]
                if np.isfinite(v):
                    d = v * s_res / s_lam + 5.0 * math.sqrt(2.0) * (sigma + sigma_rel * v)
                else:
                    d = 0.0
                thr[m] = max(d, jump)
                m += 1
        start = 0
        while start < m:
            end = start
            while (end + 1 < m and np.isfinite(rr[end]) and np.isfinite(rr[end + 1])
                   and abs(rr[end + 1] - rr[end]) <= min(thr[end + 1], thr[end])):
                end += 1
            s0, s1 = start, end
            start = end + 1
            if not np.isfinite(rr[s0]):
                continue
            left = rr[s0 - 1] if s0 > 0 else -np.inf
            right = rr[s1 + 1] if s1 < m - 1 else -np.inf
            if not (left - rr[s0] > thr[s0] and right - rr[s1] > thr[s1]):
                continue
            open_l, open_r = left == np.inf, right == np.inf
            n = s1 - s0 + 1
            sr = sx = sy = 0.0
            for q in range(s0, s1 + 1):
                sr += rr[q]
                sx += rr[q] * math.cos(aa[q])
                sy += rr[q] * math.sin(aa[q])
            rbar, mx, my = sr / n, sx / n, sy / n
            sxx = syy = sxy = 0.0
            for q in range(s0, s1 + 1):
                ddx = rr[q] * math.cos(aa[q]) - mx
                ddy = rr[q] * math.sin(aa[q]) - my
                sxx += ddx * ddx
                syy += ddy * ddy
                sxy += ddx * ddy
            phi = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
            tx, ty = math.cos(phi), math.sin(phi)
            p0x, p0y = rr[s0] * math.cos(aa[s0]), rr[s0] * math.sin(aa[s0])
            p1x, p1y = rr[s1] * math.cos(aa[s1]), rr[s1] * math.sin(aa[s1])
            if (p1x - p0x) * tx + (p1y - p0y) * ty < 0:
                tx, ty = -tx, -ty
            hm = math.hypot(mx, my)
            ubx, uby = mx / hm, my / hm
            nx, ny = ty, -tx
            if nx * ubx + ny * uby < 0:
                nx, ny = -nx, -ny
            width = math.hypot(p1x - p0x, p1y - p0y) + rbar * res
            cos_m = ubx * nx + uby * ny
            tan_m = math.sqrt(max(1.0 - cos_m**2, 0.0)) / max(cos_m, 0.05)
            near_max = rbar > max_range - 4 * (sigma + sigma_rel * rbar)
            cut_l = max_range - (rr[s0] * res * tan_m
                                 + 4 * math.sqrt(2.0) * (sigma + sigma_rel * rr[s0]))
            cut_r = max_range - (rr[s1] * res * tan_m
                                 + 4 * math.sqrt(2.0) * (sigma + sigma_rel * rr[s1]))
            cut = ((open_l and (rr[s0] > cut_l or near_max))
                   or (open_r and (rr[s1] > cut_r or near_max)))
            if not (n >= min_points and width >= min_width and width <= max_width + width_tol
                    and cos_m >= cos_max_inc and not cut):
                continue
            h0, h1 = math.hypot(p0x, p0y), math.hypot(p1x, p1y)
            u0x, u0y, u1x, u1y = p0x / h0, p0y / h0, p1x / h1, p1y / h1
            cos0 = max(abs(u0x * nx + u0y * ny), 0.05)
            cos1 = max(abs(u1x * nx + u1y * ny), 0.05)
            ut0, ut1 = u0x * tx + u0y * ty, u1x * tx + u1y * ty
            ext0, var0 = _end_gap(rr[s0], cos0, max(ut0, 0.0), res, thick)
            ext1, var1 = _end_gap(rr[s1], cos1, max(-ut1, 0.0), res, thick)
            sa = (p0x - mx) * tx + (p0y - my) * ty - ext0
            sb = (p1x - mx) * tx + (p1y - my) * ty + ext1
            s_mid = 0.5 * (sa + sb)
            sig0 = sigma + sigma_rel * rr[s0]
            sig1 = sigma + sigma_rel * rr[s1]
            sigm = sigma + sigma_rel * rbar
            sss = 0.0
            for q in range(s0, s1 + 1):
                ddx = rr[q] * math.cos(aa[q]) - mx
                ddy = rr[q] * math.sin(aa[q]) - my
                sss += (ddx * tx + ddy * ty) ** 2
            var_t = 0.25 * (var0 + var1 + (sig0 * ut0) ** 2 + (sig1 * ut1) ** 2)
            var_n = (sigm * cos_m) ** 2 / n * (1.0 + n * s_mid**2 / max(sss, 1e-12))
            out_rob[n_out] = row
            out_pts[n_out, 0] = mx + s_mid * tx + 0.5 * thick * nx
            out_pts[n_out, 1] = my + s_mid * ty + 0.5 * thick * ny
            f2 = floor * floor
            out_cov[n_out, 0, 0] = var_t * tx * tx + var_n * nx * nx + f2
            out_cov[n_out, 0, 1] = var_t * tx * ty + var_n * nx * ny
            out_cov[n_out, 1, 0] = var_t * ty * tx + var_n * ny * nx
            out_cov[n_out, 1, 1] = var_t * ty * ty + var_n * ny * ny + f2
            n_out += 1
    return out_rob[:n_out].copy(), out_pts[:n_out].copy(), out_cov[:n_out].copy()


def detect_compiled(ranges: ArrayLike, laser: LaserParams | None = None,
                    params: DetectorParams | None = None) -> list[Detections]:
    """:func:`.detector.detect`, compiled; same parameters and returns."""
    laser = LaserParams() if laser is None else laser
    params = DetectorParams() if params is None else params
    r2 = np.ascontiguousarray(np.atleast_2d(np.asarray(ranges, dtype=float)))
    if r2.shape[1] != laser.n_beams:
        raise ValueError(f"scan has {r2.shape[1]} beams, laser has {laser.n_beams}")
    rob, pts, covs = _detect(
        r2, np.asarray(laser.beam_angles), laser.resolution, laser.range_sigma,
        laser.range_sigma_rel, laser.max_range, params.jump, params.breakpoint_angle,
        params.min_width, params.max_width, params.width_tolerance, int(params.min_points),
        float(np.cos(params.max_incidence)), params.marker_thickness, params.cov_floor)
    bounds = np.searchsorted(rob, np.arange(r2.shape[0] + 1))
    return [Detections(pts[bounds[i]:bounds[i + 1]], covs[bounds[i]:bounds[i + 1]])
            for i in range(r2.shape[0])]
