"""Exact 2-D ray casting: beams against segments, vectorized over robots and beams.

Beam b of robot r leaves ``origins[r]`` in the world direction ``headings[r] +
beam_angles[b]``. Its range is the smallest ``t > 0`` with ``o + t d = p + u (q - p)``,
``0 <= u <= 1``, over the segments ``(p, q)`` not owned by the robot itself, or ``inf``
when there is none within ``max_range``. Segments have zero thickness; a beam exactly
parallel to a segment does not hit it (a closed outline is still hit at its corners).

Three implementations compute the same function:

* :func:`cast_rays` — the fast one. Per (robot, segment) pair it computes the angular
  interval the segment spans and intersects only the beams inside it (padded by one beam
  on each side), so the work is about the number of beam/segment crossings rather than
  ``R * B * S``; segments beyond ``max_range`` or owned by the robot are dropped first.
* :func:`cast_rays_bruteforce` — all ``R * B * S`` intersections by broadcasting.
* :func:`cast_rays_reference` — a per-robot, per-beam, per-segment Python loop, the
  obviously-correct specification (optionally in exact rational arithmetic).

All three solve the same 2 x 2 system by Cramer's rule:
``t = cross(p - o, e) / cross(d, e)``, ``u = cross(p - o, d) / cross(d, e)``, ``e = q - p``.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["cast_rays", "cast_rays_bruteforce", "cast_rays_reference"]

_TWO_PI = 2.0 * np.pi


def _prepare(origins: ArrayLike, headings: ArrayLike, beam_angles: ArrayLike,
             segments: ArrayLike, owner: ArrayLike | None, exclude: ArrayLike | None
             ) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray | None, NDArray | None]:
    o = np.asarray(origins, dtype=float).reshape(-1, 2)
    h = np.asarray(headings, dtype=float).reshape(-1)
    a = np.asarray(beam_angles, dtype=float).reshape(-1)
    s = np.asarray(segments, dtype=float).reshape(-1, 2, 2)
    if h.shape[0] != o.shape[0]:
        raise ValueError(f"headings {h.shape} do not match origins {o.shape}")
    own = None if owner is None else np.asarray(owner, dtype=np.int64).reshape(-1)
    exc = None if exclude is None else np.asarray(exclude, dtype=np.int64).reshape(-1)
    if (own is None) != (exc is None):
        raise ValueError("owner and exclude must be given together")
    if own is not None and (own.shape[0] != s.shape[0] or exc.shape[0] != o.shape[0]):
        raise ValueError("owner must be (S,) and exclude (R,)")
    return o, h, a, s, own, exc


def cast_rays(origins: ArrayLike, headings: ArrayLike, beam_angles: ArrayLike,
              segments: ArrayLike, max_range: float, *, owner: ArrayLike | None = None,
              exclude: ArrayLike | None = None, return_index: bool = False
              ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.int64]]:
    """True ranges of all beams of all robots (fast, exact).

    Parameters
    ----------
    origins
        ``(R, 2)`` beam origins [m], world frame.
    headings
        ``(R,)`` robot headings [rad].
    beam_angles
        ``(B,)`` beam angles in the robot frame [rad], strictly increasing, in [-pi, pi].
    segments
        ``(S, 2, 2)`` segment endpoints [m], world frame.
    max_range
        Hits farther than this [m] are not returned.
    owner, exclude
        ``(S,)`` owner labels of the segments and ``(R,)`` the label each robot ignores
        (its own marker); both or neither.
    return_index
        Also return the index of the segment hit (-1 for none).

    Returns
    -------
    ranges
        ``(R, B)`` distances [m] to the first hit, ``inf`` where nothing is hit within
        ``max_range``.
    index
        ``(R, B)`` segment indices, only if ``return_index``.

    Notes
    -----
    Culling is conservative (intervals padded by one beam; segments passing within 1e-9 m
    of an origin or spanning nearly pi take every beam), so the result equals
    :func:`cast_rays_bruteforce` up to floating-point ties; the exact test decides every
    hit.
    """
    o, h, a, s, own, exc = _prepare(origins, headings, beam_angles, segments, owner, exclude)
    n_r, n_b, n_s = o.shape[0], a.shape[0], s.shape[0]
    ranges = np.full(n_r * n_b, np.inf)
    index = np.full(n_r * n_b, -1, dtype=np.int64)
    if n_r == 0 or n_b == 0 or n_s == 0:
        out = ranges.reshape(n_r, n_b)
        return (out, index.reshape(n_r, n_b)) if return_index else out
    p = s[None, :, 0, :] - o[:, None, :]  # (R, S, 2) endpoints relative to the origin
    q = s[None, :, 1, :] - o[:, None, :]
    e = q - p
    # distance from the origin to each segment, to drop far and own segments
    ee = np.einsum("rsk,rsk->rs", e, e)
    lam = np.clip(-np.einsum("rsk,rsk->rs", p, e) / np.where(ee > 0, ee, 1.0), 0.0, 1.0)
    closest = p + lam[..., None] * e
    dist = np.hypot(closest[..., 0], closest[..., 1])
    keep = dist <= max_range
    if own is not None:
        keep &= own[None, :] != exc[:, None]
    ri, si = np.nonzero(keep)
    if ri.size == 0:
        out = ranges.reshape(n_r, n_b)
        return (out, index.reshape(n_r, n_b)) if return_index else out
    pk, qk, ek = p[ri, si], q[ri, si], e[ri, si]
    # angular interval spanned by the segment, in the robot frame
    ap = np.arctan2(pk[:, 1], pk[:, 0]) - h[ri]
    aq = np.arctan2(qk[:, 1], qk[:, 0]) - h[ri]
    ap = np.mod(ap + np.pi, _TWO_PI) - np.pi
    delta = np.mod(aq - ap + np.pi, _TWO_PI) - np.pi
    lo = np.where(delta >= 0, ap, ap + delta)
    span = np.abs(delta)
    # origin (almost) on the segment's line inside it: the short-arc rule is unreliable,
    # test every beam
    near = (dist[ri, si] <= 1e-9) | (span > np.pi - 1e-6)
    lo = np.where(near, -np.pi, lo)
    span = np.where(near, _TWO_PI, span)
    # pad by one beam spacing (beams may be unevenly spaced: use the largest gap)
    pad = (np.max(np.diff(a)) if n_b > 1 else 0.0) + 1e-9
    lo = lo - pad
    hi = lo + span + 2 * pad
    starts, counts, pairs = [], [], []
    for shift in (-_TWO_PI, 0.0, _TWO_PI):
        i0 = np.searchsorted(a, lo + shift, side="left")
        i1 = np.searchsorted(a, hi + shift, side="right")
        c = i1 - i0
        m = c > 0
        starts.append(i0[m])
        counts.append(c[m])
        pairs.append(np.nonzero(m)[0])
    start = np.concatenate(starts)
    count = np.concatenate(counts)
    pair = np.concatenate(pairs)
    total = int(count.sum())
    if total == 0:
        out = ranges.reshape(n_r, n_b)
        return (out, index.reshape(n_r, n_b)) if return_index else out
    pair_rep = np.repeat(pair, count)
    offs = np.arange(total) - np.repeat(np.cumsum(count) - count, count)
    beam = np.repeat(start, count) + offs
    rob = ri[pair_rep]
    ang = h[rob] + a[beam]
    dx, dy = np.cos(ang), np.sin(ang)
    px, py = pk[pair_rep, 0], pk[pair_rep, 1]
    ex, ey = ek[pair_rep, 0], ek[pair_rep, 1]
    den = dx * ey - dy * ex
    ok = den != 0.0
    den = np.where(ok, den, 1.0)
    t = (px * ey - py * ex) / den
    u = (px * dy - py * dx) / den
    hit = ok & (t > 0.0) & (t <= max_range) & (u >= 0.0) & (u <= 1.0)
    flat = rob[hit] * n_b + beam[hit]
    th = t[hit]
    np.minimum.at(ranges, flat, th)
    out = ranges.reshape(n_r, n_b)
    if not return_index:
        return out
    best = th == ranges[flat]
    index[flat[best]] = si[pair_rep[hit][best]]
    return out, index.reshape(n_r, n_b)


def cast_rays_bruteforce(origins: ArrayLike, headings: ArrayLike, beam_angles: ArrayLike,
                         segments: ArrayLike, max_range: float, *,
                         owner: ArrayLike | None = None, exclude: ArrayLike | None = None
                         ) -> NDArray[np.float64]:
    """Same as :func:`cast_rays` by full ``(R, B, S)`` broadcasting (no culling).

    Parameters and Returns as :func:`cast_rays` (without ``return_index``).
    """
    o, h, a, s, own, exc = _prepare(origins, headings, beam_angles, segments, owner, exclude)
    ang = h[:, None] + a[None, :]
    dx, dy = np.cos(ang)[..., None], np.sin(ang)[..., None]  # (R, B, 1)
    px = (s[None, :, 0, 0] - o[:, None, 0])[:, None, :]  # (R, 1, S)
    py = (s[None, :, 0, 1] - o[:, None, 1])[:, None, :]
    ex = (s[:, 1, 0] - s[:, 0, 0])[None, None, :]
    ey = (s[:, 1, 1] - s[:, 0, 1])[None, None, :]
    den = dx * ey - dy * ex
    ok = den != 0.0
    den = np.where(ok, den, 1.0)
    t = (px * ey - py * ex) / den
    u = (px * dy - py * dx) / den
    hit = ok & (t > 0.0) & (t <= max_range) & (u >= 0.0) & (u <= 1.0)
    if own is not None:
        hit &= (own[None, :] != exc[:, None])[:, None, :]
    t = np.where(hit, t, np.inf)
    return t.min(axis=2) if s.shape[0] else np.full(ang.shape, np.inf)


def cast_rays_reference(origins: ArrayLike, headings: ArrayLike, beam_angles: ArrayLike,
                        segments: ArrayLike, max_range: float, *,
                        owner: ArrayLike | None = None, exclude: ArrayLike | None = None,
                        exact: bool = False, tol: float = 0.0
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Slow, obviously-correct reference: a Python loop over robots, beams and segments.

    Parameters
    ----------
    origins, headings, beam_angles, segments, max_range, owner, exclude
        As :func:`cast_rays`.
    exact
        Solve each intersection in exact rational arithmetic (the float inputs and the
        float beam direction taken exactly), rounding only the final range.
    tol
        Decisions within ``tol`` of a boundary (``u`` near 0 or 1, ``t`` near 0 or
        ``max_range``) are *ambiguous*: a grazing beam may legitimately hit or miss.

    Returns
    -------
    strict
        ``(R, B)`` ranges counting only unambiguous hits.
    lenient
        ``(R, B)`` ranges counting ambiguous hits as well. Any correct floating-point
        implementation returns a value in ``[lenient, strict]`` (equal when ``tol = 0``).
    """
    o, h, a, s, own, exc = _prepare(origins, headings, beam_angles, segments, owner, exclude)
    n_r, n_b = o.shape[0], a.shape[0]
    strict = np.full((n_r, n_b), np.inf)
    lenient = np.full((n_r, n_b), np.inf)
    num = Fraction if exact else float
    for r in range(n_r):
        ox, oy = num(float(o[r, 0])), num(float(o[r, 1]))
        for b in range(n_b):
            ang = float(h[r]) + float(a[b])
            dx, dy = num(math.cos(ang)), num(math.sin(ang))
            best_s, best_l = math.inf, math.inf
            for k in range(s.shape[0]):
                if own is not None and own[k] == exc[r]:
                    continue
                px, py = num(float(s[k, 0, 0])) - ox, num(float(s[k, 0, 1])) - oy
                ex = num(float(s[k, 1, 0])) - num(float(s[k, 0, 0]))
                ey = num(float(s[k, 1, 1])) - num(float(s[k, 0, 1]))
                den = dx * ey - dy * ex
                if den == 0:
                    continue  # parallel: no single crossing point
                t = (px * ey - py * ex) / den
                u = (px * dy - py * dx) / den
                tf, uf = float(t), float(u)
                if (0.0 < tf <= max_range) and (0.0 <= u <= 1):
                    if tol <= uf <= 1 - tol and tol < tf <= max_range - tol:
                        best_s = min(best_s, tf)
                    best_l = min(best_l, tf)
                elif -tol <= uf <= 1 + tol and -tol < tf <= max_range + tol:
                    best_l = min(best_l, tf)
            strict[r, b], lenient[r, b] = best_s, best_l
    return strict, lenient
