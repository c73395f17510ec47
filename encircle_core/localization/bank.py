"""Every robot's mutual localizer in one object, one multi-EKF per (observer, carrier) pair.

What one scan step does (:meth:`LocalizerBank.step`), the same for both backends:

1. Filters whose carrier the observer no longer hears are dropped.
2. Every remaining filter is predicted with the observer's and the carrier's odometry
   accumulated since the last scan (:meth:`MultiEKF.predict`).
3. The marker centres of the dominant hypotheses of each observer's filters, after the
   prediction, are the "other carriers" of its other filters: occluders
   (:mod:`.visibility`) and the alternative explanation of a detection in the likelihood
   (:mod:`.multi_ekf`, Weights).
4. Every filter is updated with both robots' detections (:meth:`MultiEKF.update`).
5. Pairs without a filter run the multiple registration; their hypotheses start one.
   When ``respawn``, the pairs with a filter run it as well and spawn the hypotheses into
   the bank with ``spawn_weight``.

Backends: ``"compiled"`` runs steps 2-4 (and the prune and merge of 4 and 5) for all
filters of the step in one call of :func:`encircle_core.kernel.localization.bank_step`;
``"reference"`` calls the plain :class:`MultiEKF` methods filter by filter. Filters are
independent, so the two differ only by round-off (tested).
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping, Sequence
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.errors import ConfigError
from encircle_core.kernel import localization as kernel
from encircle_core.localization.multi_ekf import MultiEKF, MultiEKFParams
from encircle_core.localization.registration import (
    Hypothesis,
    RegistrationParams,
    marker_predictions,
    register,
    register_compiled,
)
from encircle_core.sensing.detector import Detections

__all__ = ["LocalizerBank", "Advance", "advance_filters", "register_pair", "spawn_into",
           "pack_params", "BACKENDS"]

BACKENDS = ("compiled", "reference")
Pair = tuple[int, int]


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
    """The kernel's parameter vector and blind sectors ``(nb, 2)`` of ``p``."""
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


def advance_filters(jobs: Sequence[Advance], ekf: MultiEKFParams,
                    backend: Literal["compiled", "reference"] = "compiled") -> None:
    """Steps 2-4 of the module notes for every job, in place: one compiled call for all
    of them (``"compiled"``) or the plain :class:`MultiEKF` methods job by job."""
    if not jobs:
        return
    if backend == "reference":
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
    u_rows: list[NDArray[np.float64]] = []
    dets: list[Detections] = []
    obs, car = [], []
    for job in jobs:
        if job.group not in group_row:
            group_row[job.group] = len(u_rows)
            u_rows.append(np.asarray(job.u_i, dtype=float))
            dets.append(job.det_i)
        obs.append(group_row[job.group])
    for job in jobs:
        car.append(len(u_rows))
        u_rows.append(np.asarray(job.u_j, dtype=float))
        dets.append(job.det_j)
    prm, blind = pack_params(ekf)
    _bank_step_compiled([j.filt for j in jobs], np.array(obs, dtype=np.int64),
                        np.array(car, dtype=np.int64), np.stack(u_rows), dets, prm, blind)


def _bank_step_compiled(fs: Sequence[MultiEKF], obs: NDArray[np.int64],
                        car: NDArray[np.int64], u: NDArray[np.float64],
                        detections: Sequence[Detections], prm: NDArray[np.float64],
                        blind: NDArray[np.float64]) -> None:
    """Predict and update the filters ``fs`` in one call of the compiled bank step
    (``obs``, ``car``: each filter's rows of ``u`` and ``detections``)."""
    sizes = np.array([len(f) for f in fs])
    fstart = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    x = np.concatenate([f.x for f in fs])
    p = np.concatenate([f.P for f in fs])
    lw = np.concatenate([f.logw for f in fs])
    counts = np.array([len(d.points) for d in detections])
    dstart = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    dp = np.concatenate([d.points.reshape(-1, 2) for d in detections]).astype(float)
    dc = np.concatenate([d.covs.reshape(-1, 2, 2) for d in detections]).astype(float)
    xo, po, lwo, fo, _ = kernel.bank_step(x, p, lw, fstart, obs, car, u, dp, dc, dstart,
                                          prm, blind)
    for n, f in enumerate(fs):
        a, b = fo[n], fo[n + 1]
        f.x, f.P, f.logw = xo[a:b], po[a:b], lwo[a:b]


def register_pair(det_i: Detections, det_j: Detections, registration: RegistrationParams,
                  backend: Literal["compiled", "reference"] = "compiled"
                  ) -> list[Hypothesis]:
    """The multiple registration of j's detections against i's (compiled or plain)."""
    reg = register_compiled if backend == "compiled" else register
    return reg(det_i.points, det_i.covs, det_j.points, det_j.covs, registration)


def spawn_into(f: MultiEKF, hyps: Sequence[Hypothesis], weight: float, ekf: MultiEKFParams,
               backend: Literal["compiled", "reference"] = "compiled") -> None:
    """:meth:`MultiEKF.spawn`, with the compiled prune and merge for ``"compiled"``."""
    if backend == "reference":
        f.spawn(hyps, weight)
        return
    n = len(hyps)
    prm, _ = pack_params(ekf)
    x = np.concatenate([f.x, np.stack([h.pose for h in hyps])])
    p = np.concatenate([f.P, np.stack([h.cov for h in hyps])])
    lw = np.concatenate([f.logw + np.log1p(-min(n * weight, 0.5)), np.full(n, np.log(weight))])
    lw = lw - kernel.logsumexp(lw)
    rows, lwn = kernel.prune_merge(x, p, lw, prm)
    f.x, f.P, f.logw = x[rows], p[rows], lwn


class LocalizerBank:
    """The mutual localizers of all robots: a :class:`MultiEKF` per (observer, carrier).

    Parameters
    ----------
    registration, ekf
        Registration and filter parameters (same ``offset``).
    spawn_weight
        Weight of respawned registrations (0: register only once per pair).
    backend
        ``"compiled"`` (numba, batched over all pairs) or ``"reference"`` (numpy, pair by
        pair).
    """

    def __init__(self, registration: RegistrationParams, ekf: MultiEKFParams,
                 spawn_weight: float = 0.01,
                 backend: Literal["compiled", "reference"] = "compiled") -> None:
        if backend not in BACKENDS:
            raise ConfigError(f"unknown localizer backend {backend!r} "
                              f"(choose from {', '.join(BACKENDS)})")
        if not 0 <= spawn_weight < 1:
            raise ConfigError(f"spawn weight must be in [0, 1), got {spawn_weight}")
        self.registration = registration
        self.ekf = ekf
        self.spawn_weight = float(spawn_weight)
        self.backend = backend
        self.filters: dict[Pair, MultiEKF] = {}
        self._prm, self._blind = pack_params(ekf)

    # ------------------------------------------------------------------ membership
    def drop_observer(self, i: int) -> None:
        """Forget every filter robot ``i`` holds (it joins anew or leaves)."""
        for key in [k for k in self.filters if k[0] == i]:
            del self.filters[key]

    def estimate(self, i: int, j: int) -> NDArray[np.float64] | None:
        """Dominant pose of carrier j in robot i's frame, or None without a filter."""
        f = self.filters.get((i, j))
        return None if f is None else f.x[int(np.argmax(f.logw))].copy()

    def dominants(self) -> dict[Pair, NDArray[np.float64]]:
        """Dominant pose of every filter, by (observer, carrier)."""
        return {k: f.x[int(np.argmax(f.logw))].copy() for k, f in self.filters.items()}

    # ----------------------------------------------------------------------- step
    def step(self, carriers: Sequence[int], odometry: ArrayLike,
             detections: Sequence[Detections], heard: Mapping[int, Sequence[int]],
             respawn: bool = True) -> None:
        """One scan step for every observer (module notes, steps 1-5).

        Parameters
        ----------
        carriers
            Carrier ids (robots and the target), the rows of ``odometry`` and
            ``detections``.
        odometry
            ``(C, 3)`` each carrier's odometry increment since the last scan, own frame.
        detections
            Each carrier's detections of this scan, own frame.
        heard
            For each observer (a robot with a localizer) the carriers whose odometry and
            detections it holds.
        respawn
            Also register the pairs that have a filter, and spawn into it.
        """
        row = {c: k for k, c in enumerate(carriers)}
        u = np.asarray(odometry, dtype=float).reshape(-1, 3)
        if len(u) != len(row) or len(detections) != len(row):
            raise ConfigError("localizer step: one odometry row and one detection set per "
                              "carrier are required")
        for key in list(self.filters):
            i, j = key
            if i not in heard or j not in heard[i] or i not in row or j not in row:
                del self.filters[key]
        keys = list(self.filters)
        if keys:
            if self.backend == "compiled":
                self._update_compiled(keys, row, u, detections)
            else:
                self._update_reference(keys, row, u, detections)
        for i, js in heard.items():
            for j in js:
                f = self.filters.get((i, j))
                if f is not None and not (respawn and self.spawn_weight > 0):
                    continue
                di, dj = detections[row[i]], detections[row[j]]
                reg = register_compiled if self.backend == "compiled" else register
                hyps = reg(di.points, di.covs, dj.points, dj.covs, self.registration)
                if not hyps:
                    continue
                if f is None:
                    self.filters[(i, j)] = MultiEKF.from_hypotheses(hyps, self.ekf)
                elif self.backend == "compiled":
                    self._spawn_compiled(f, hyps)
                else:
                    f.spawn(hyps, self.spawn_weight)

    def _others(self, keys: list[Pair]) -> dict[Pair, NDArray[np.float64]]:
        """Occluders of each filter: the observer's dominant estimates of the others."""
        centre = {k: marker_predictions(self.filters[k].x[int(np.argmax(self.filters[k].logw))],
                                        self.ekf.offset)[0] for k in keys}
        return {k: np.array([centre[g] for g in keys if g[0] == k[0] and g != k]
                            ).reshape(-1, 2) for k in keys}

    def _update_reference(self, keys: list[Pair], row: dict[int, int], u: NDArray[np.float64],
                          detections: Sequence[Detections]) -> None:
        for i, j in keys:
            self.filters[(i, j)].predict(u[row[i]], u[row[j]])
        others = self._others(keys)
        for i, j in keys:
            self.filters[(i, j)].update_detections(detections[row[i]], detections[row[j]],
                                                   others[(i, j)])

    def _update_compiled(self, keys: list[Pair], row: dict[int, int], u: NDArray[np.float64],
                         detections: Sequence[Detections]) -> None:
        obs = np.array([row[k[0]] for k in keys], dtype=np.int64)
        car = np.array([row[k[1]] for k in keys], dtype=np.int64)
        _bank_step_compiled([self.filters[k] for k in keys], obs, car, u, detections,
                            self._prm, self._blind)

    def _spawn_compiled(self, f: MultiEKF, hyps: Sequence[Hypothesis]) -> None:
        """:meth:`MultiEKF.spawn` with the compiled prune and merge."""
        spawn_into(f, hyps, self.spawn_weight, self.ekf, "compiled")
