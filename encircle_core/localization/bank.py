"""One scan step of the mutual localizers of all robots: every (observer, carrier) filter
advanced in one batch.

The loop that uses these functions is :meth:`encircle_core.sim.onboard.Agents.localize`;
what one scan step does there, the same for both backends:

1. Robot i drops its filters on the carriers it no longer holds news of (kidnapped, out
   of radio range; :meth:`~encircle_core.sim.onboard.Localizer.drop`), and the filters
   whose increments are no longer in the history (a gap: they are registered afresh).
2. Every remaining filter that has news (a scan m newer than the scan f it stands at)
   becomes an :class:`Advance` job: predicted with the observer's and the carrier's
   odometry composed over scans f+1..m (:meth:`MultiEKF.predict`), then updated with both
   robots' detections of scan m (:meth:`MultiEKF.update`). :func:`advance_filters` runs
   all jobs of the step.
3. Within :func:`advance_filters`, the marker centres of the dominant hypotheses of the
   filters of a job's ``group`` (same observer, same scan m, same scan f), after the
   prediction, are the "other carriers" of the job's update: occluders
   (:mod:`.visibility`) and the alternative explanation of a detection in the likelihood
   (:mod:`.multi_ekf`, Weights).
4. Then the pairs with news but without a filter run the multiple registration
   (:func:`register_pair`) and their hypotheses start one; every ``respawn_every``
   scans the pairs with a filter run it as well and :func:`spawn_into` adds the
   hypotheses to the filter with ``spawn_weight``
   (:meth:`~encircle_core.sim.onboard.Localizer.register`).

Backends: ``"compiled"`` runs steps 2-3 (with the prune and merge of each update) for all
jobs in one call of :func:`encircle_core.kernel.localization.bank_step`, the registration
with :func:`~.registration.register_compiled` and the prune and merge of a spawn with
:func:`encircle_core.kernel.localization.prune_merge`; ``"reference"`` calls the plain
:class:`MultiEKF` methods and :func:`~.registration.register`, filter by filter. Filters
are independent given their group's occluders, so the two differ only by round-off
(tested over a multi-step scenario of the on-board loop). Both refuse an unknown backend,
a spawn weight outside (0, 1) and an odometry increment that is not 3 finite numbers.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from functools import lru_cache
from itertools import accumulate
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.errors import ConfigError
from encircle_core.kernel import localization as kernel
from encircle_core.localization.multi_ekf import MultiEKF, MultiEKFParams, _increment
from encircle_core.localization.registration import (
    Hypothesis,
    RegistrationParams,
    marker_predictions,
    register,
    register_compiled,
)
from encircle_core.sensing.detector import Detections

__all__ = ["Advance", "advance_filters", "register_pair", "spawn_into", "pack_params",
           "BACKENDS"]

BACKENDS = ("compiled", "reference")


def _check_backend(backend: str) -> None:
    if backend not in BACKENDS:
        raise ConfigError(f"unknown localizer backend {backend!r} "
                          f"(choose from {', '.join(BACKENDS)})")


_SCALARS = (
    (kernel.K_OFFSET, "offset"), (kernel.K_GATE, "gate"), (kernel.K_PD, "p_detect"),
    (kernel.K_CLUTTER, "clutter_density"), (kernel.K_PRUNE, "prune_weight"),
    (kernel.K_MERGE_D, "merge_distance"), (kernel.K_MERGE_A, "merge_angle"),
    (kernel.K_OFXY, "odo_floor_xy"), (kernel.K_ORXY, "odo_rel_xy"),
    (kernel.K_OFTH, "odo_floor_theta"), (kernel.K_ORTH, "odo_rel_theta"),
    (kernel.K_OTPM, "odo_theta_per_m"), (kernel.K_YAW, "marker_yaw"),
    (kernel.K_OCC_R, "occluder_radius"), (kernel.K_OCC_W, "marker_half_width"),
    (kernel.K_OCC_DEPTH, "occlusion_depth"), (kernel.K_OCC_PAD, "occlusion_pad"),
    (kernel.K_OTHER_SIGMA, "other_sigma"),
)


def pack_params(p: MultiEKFParams) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The kernel's parameter vector and blind sectors ``(nb, 2)`` of ``p`` (fresh arrays)."""
    v = np.zeros(kernel.N_PARAMS)
    for k, name in _SCALARS:
        v[k] = getattr(p, name)
    v[kernel.K_RADIUS] = p.perception.radius
    v[kernel.K_HALF] = p.perception.half_angle
    v[kernel.K_MINR] = p.perception.min_range
    v[kernel.K_COSINC] = np.cos(p.max_incidence)
    v[kernel.K_OCC] = 1.0 if p.occlusion else 0.0
    blind = np.array(p.perception.blind_sectors, dtype=float).reshape(-1, 2)
    return v, blind


@lru_cache(maxsize=16)
def _packed(p: MultiEKFParams) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`pack_params` once per parameter set (every scan step of the laser loop asks
    for the same one); the kernels only read these arrays."""
    return pack_params(p)


class Advance(NamedTuple):
    """One filter's step: predict with the observer's increment ``u_i`` and the carrier's
    ``u_j``, then update with the detections ``det_i`` (observer) and ``det_j`` (carrier).

    ``group``: the filters whose observer view is the same (the same observer at the same
    scan, predicted from the same scan, so with the same ``u_i`` and ``det_i``); each
    filter's occluders and alternative explanations are the dominant estimates of the
    other filters of its group (module notes, step 3).
    """

    filt: MultiEKF
    u_i: NDArray[np.float64]
    u_j: NDArray[np.float64]
    det_i: Detections
    det_j: Detections
    group: Hashable


def _check_increments(jobs: Sequence[Advance]) -> None:
    """The check of :meth:`MultiEKF.predict` on every job's increments, before any filter
    is touched: all at once when they are well formed, job by job (the first bad one
    named) when not."""
    try:
        u = np.array([(job.u_i, job.u_j) for job in jobs], dtype=float)
        fine = u.shape == (len(jobs), 2, 3) and bool(np.isfinite(u).all())
    except (TypeError, ValueError):
        fine = False
    if fine:
        return
    for job in jobs:
        _increment(job.u_i, "odometry of i")
        _increment(job.u_j, "odometry of j")


def advance_filters(jobs: Sequence[Advance], ekf: MultiEKFParams,
                    backend: Literal["compiled", "reference"] = "compiled") -> None:
    """Steps 2-3 of the module notes for every job, in place: one compiled call for all
    of them (``"compiled"``) or the plain :class:`MultiEKF` methods job by job.

    Raises
    ------
    ConfigError
        An unknown ``backend``, or an increment that is not 3 finite numbers (checked for
        every job before any filter changes).
    """
    _check_backend(backend)
    if not jobs:
        return
    if backend == "reference":
        _check_increments(jobs)
        for job in jobs:
            job.filt.predict(job.u_i, job.u_j)
        centre = [marker_predictions(j.filt.x[int(np.argmax(j.filt.logw))], ekf.offset)[0]
                  for j in jobs]
        for n, job in enumerate(jobs):
            others = np.array([centre[m] for m, o in enumerate(jobs)
                               if m != n and o.group == job.group]).reshape(-1, 2)
            job.filt.update_detections(job.det_i, job.det_j, others)
        return
    # rows of the kernel's odometry and detection arrays: one per group (the observer's
    # view) and one per job (the carrier's)
    group_row: dict[Hashable, int] = {}
    u_rows: list[ArrayLike] = []
    dets: list[Detections] = []
    obs = []
    shared = True  # every job's u_i is its group's first (then the kernel's rows hold all)
    for job in jobs:
        row = group_row.get(job.group)
        if row is None:
            row = group_row[job.group] = len(u_rows)
            u_rows.append(job.u_i)
            dets.append(job.det_i)
        elif job.u_i is not u_rows[row]:
            shared = False
        obs.append(row)
    car = np.arange(len(u_rows), len(u_rows) + len(jobs), dtype=np.int64)
    u_rows += [job.u_j for job in jobs]
    dets += [job.det_j for job in jobs]
    u = _finite_rows(u_rows)
    if u is None or not shared:  # job by job: the first bad increment named
        _check_increments(jobs)
        u = np.array(u_rows, dtype=float)
    prm, blind = _packed(ekf)
    _bank_step_compiled([j.filt for j in jobs], np.array(obs, dtype=np.int64), car,
                        u, dets, prm, blind)


def _finite_rows(rows: Sequence[ArrayLike]) -> NDArray[np.float64] | None:
    """``rows`` as an ``(n, 3)`` float array when every row is 3 finite numbers, else
    None: the check of :func:`_check_increments` on the kernel's odometry rows (when
    every job's increments are among them), without stacking them twice."""
    try:
        u = np.array(rows, dtype=float)
    except (TypeError, ValueError):
        return None
    return u if u.shape == (len(rows), 3) and bool(np.isfinite(u).all()) else None


def _bank_step_compiled(fs: Sequence[MultiEKF], obs: NDArray[np.int64],
                        car: NDArray[np.int64], u: NDArray[np.float64],
                        detections: Sequence[Detections], prm: NDArray[np.float64],
                        blind: NDArray[np.float64]) -> None:
    """Predict and update the filters ``fs`` in one call of the compiled bank step
    (``obs``, ``car``: each filter's rows of ``u`` and ``detections``)."""
    fstart = _starts([len(f.x) for f in fs])
    x = np.concatenate([f.x for f in fs])
    p = np.concatenate([f.P for f in fs])
    lw = np.concatenate([f.logw for f in fs])
    dstart = _starts([len(d.points) for d in detections])
    dp = _stacked([d.points for d in detections], (2,))
    dc = _stacked([d.covs for d in detections], (2, 2))
    xo, po, lwo, fo, _ = kernel.bank_step(x, p, lw, fstart, obs, car, u, dp, dc, dstart,
                                          prm, blind)
    for n, f in enumerate(fs):
        a, b = fo[n], fo[n + 1]
        f.x, f.P, f.logw = xo[a:b], po[a:b], lwo[a:b]


def _starts(sizes: Sequence[int]) -> NDArray[np.int64]:
    """``[0, s0, s0 + s1, ...]``: where each block of ``sizes`` starts, and the end (summed
    on Python ints: cheaper than numpy's for a scan's few dozen blocks)."""
    return np.array([0, *accumulate(sizes)], dtype=np.int64)


def _stacked(blocks: Sequence[NDArray[np.float64]], row: tuple[int, ...]
             ) -> NDArray[np.float64]:
    """The ``blocks`` stacked as float rows of shape ``row``: as given when they are
    (the detectors' output), else each reshaped and cast first."""
    try:
        out = np.concatenate(blocks)
    except ValueError:  # an empty block of another rank among them
        out = None
    if out is None or out.shape[1:] != row or out.dtype != np.float64:
        out = np.concatenate([b.reshape(-1, *row) for b in blocks], dtype=float)
    return out


def register_pair(det_i: Detections, det_j: Detections, registration: RegistrationParams,
                  backend: Literal["compiled", "reference"] = "compiled"
                  ) -> list[Hypothesis]:
    """The multiple registration of j's detections against i's (compiled or plain)."""
    _check_backend(backend)
    reg = register_compiled if backend == "compiled" else register
    return reg(det_i.points, det_i.covs, det_j.points, det_j.covs, registration)


def spawn_into(f: MultiEKF, hyps: Sequence[Hypothesis], weight: float, ekf: MultiEKFParams,
               backend: Literal["compiled", "reference"] = "compiled") -> None:
    """:meth:`MultiEKF.spawn`, with the compiled prune and merge for ``"compiled"``
    (both refuse a ``weight`` outside (0, 1) with a :class:`ConfigError`)."""
    _check_backend(backend)
    if not 0 < weight < 1:
        raise ConfigError(f"spawn weight must be in (0, 1), got {weight}")
    if backend == "reference":
        f.spawn(hyps, weight)
        return
    n = len(hyps)
    prm, _ = _packed(ekf)
    x = np.concatenate([f.x, np.stack([h.pose for h in hyps])])
    p = np.concatenate([f.P, np.stack([h.cov for h in hyps])])
    lw = np.concatenate([f.logw + np.log1p(-min(n * weight, 0.5)), np.full(n, np.log(weight))])
    lw = lw - kernel.logsumexp(lw)
    rows, lwn = kernel.prune_merge(x, p, lw, prm)
    f.x, f.P, f.logw = x[rows], p[rows], lwn
