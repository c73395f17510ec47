"""Sec. 3's identification of a non-cooperating target, checked on the laser loop.

The paper (Sec. 3): "a non-cooperating target can still be singled out by the mutual
localization module as the only 'robotlike' object that does not communicate its data.
From the mutual localization results, each robot can directly derive an estimate of its
configuration ... with respect to a *common* target-centered frame." Two statements:

1. *identification*: each robot's estimate of where the target is (in its own body frame)
   is the true target's, to ``tol_position`` [m];
2. *common frame*: the target-centred frames agree: for every pair (i, j) of robots, the
   phase of j that i computes in its own frame (j's broadcast phase rotated by i's estimate
   of the orientation of j's frame, the strategy's ``phase_rotations``) differs from i's
   own phase by the true phase difference, to ``tol_phase`` [rad]; a pair without an
   estimate fails.

Choices (the paper leaves them open):
    * Scene: the built-in ``noncooperating`` scenario (three robots about a silent target),
      seed 0, judged at ``T`` = 40 s (after the first fixes, ~2 s, and after the robots
      have moved enough to confirm their mutual registrations; by then they are closing on
      the circle).
    * "Robot-like object that does not communicate": a silent marker carrier
      (``world.clutter`` with ``marker: true``: a robot that fell silent). The asserted
      number of such objects, the target included, is ``silent_candidates``; the second
      candidate is put at :data:`DECOYS` (0.6 m in front of robot 1, nearer to it than the
      target, and seen by robot 2 too).
    * Verdict: the paper's own premise is that the target is the *only* silent object, so
      the claim is ``confirmed`` when the statements hold with the target alone and
      ``refuted`` when they fail; the run with a second silent candidate is evidence of the
      premise's limit (``limit``), not a condition the paper left out.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np

from proofs.registry import Claim, Result, mutant

#: where the extra silent candidates stand (world frame, m)
DECOYS = ((0.72, 0.76), (-1.0, 0.2))
SCENARIO, SEED = "noncooperating", 0


@lru_cache(maxsize=4)
def identification(extra_candidates: int, T: float) -> dict[str, Any]:
    """Run ``noncooperating`` for ``T`` s with ``extra_candidates`` silent marker carriers
    and return, per robot, the error of its target estimate and, per pair, the error of
    the phase difference in its frame (NaN: no estimate)."""
    from encircle_core.control.geometry import wrap_angle
    from encircle_core.localization.se2 import inverse, transform
    from encircle_core.sim.scenario import load_scenario, scenario_from_dict
    from encircle_core.sim.simulate import run_strategy
    from encircle_core.sim.strategies import World, make_localization

    if extra_candidates > len(DECOYS):
        raise ValueError(f"at most {len(DECOYS)} extra candidates are placed")
    data = load_scenario(SCENARIO).model_dump()
    data["duration"] = T
    data["world"]["clutter"] = [{"position": list(p), "heading": 0.0, "marker": True}
                                for p in DECOYS[:extra_candidates]]
    sc = scenario_from_dict(data)
    rng = np.random.default_rng(SEED)
    ids = [r.id for r in sc.robots]
    loc = make_localization("laser", sc, ids, rng)
    run = run_strategy(sc, loc, rng)
    a = run.arrays
    on = np.flatnonzero(a["active"][-1])
    pose, tg = a["pose"][-1], np.r_[a["target"][-1], 0.0]
    belief = loc.believe(World(pose.copy(), a["active"][-1].copy(), tg), on)
    # the target in each robot's body frame: estimated (the target is the origin of the
    # robot's target frame) and true
    est_body = transform(inverse(belief.pose), np.zeros(2))
    true_body = transform(inverse(pose[on]), tg[:2])
    pos_err = np.linalg.norm(est_body - true_body, axis=1)
    rot = loc.phase_rotations(on)
    phi = np.arctan2(pose[on, 1] - tg[1], pose[on, 0] - tg[0])
    phase_err = wrap_angle(belief.polar[None, :, 2] + rot - belief.polar[:, None, 2]
                           - (phi[None, :] - phi[:, None]))
    return {"robots": [ids[k] for k in on], "position_error_m": pos_err.tolist(),
            "phase_difference_error_rad": phase_err.tolist(),
            "candidates": [[0.0, 0.0], *[list(p) for p in DECOYS[:extra_candidates]]]}


def _holds(r: Mapping[str, Any], tol_pos: float, tol_phase: float) -> bool:
    pos = np.asarray(r["position_error_m"], dtype=float)
    ph = np.asarray(r["phase_difference_error_rad"], dtype=float)
    return bool(np.all(np.isfinite(pos)) and np.all(pos <= tol_pos)
                and np.all(np.isfinite(ph)) and np.all(np.abs(ph) <= tol_phase))


def _summary(r: Mapping[str, Any]) -> dict[str, Any]:
    ph = np.abs(np.asarray(r["phase_difference_error_rad"], dtype=float))
    return {**r, "max_position_error_m": float(np.nanmax(r["position_error_m"])),
            "max_phase_difference_error_rad": float(np.nanmax(ph)),
            "pairs_without_estimate": int(np.isnan(ph).sum())}


def _check(a: Mapping[str, Any]) -> Result:
    k, T = int(a["silent_candidates"]), float(a["T"])
    tol_pos, tol_phase = float(a["tol_position"]), float(a["tol_phase"])
    methods = ("simulation", "laser-loop")
    asserted = _summary(identification(k - 1, T))
    ev: dict[str, Any] = {"scenario": f"{SCENARIO}, seed {SEED}, judged at t = {T} s",
                          f"with_{k}_silent_candidates": asserted,
                          "tol_position_m": tol_pos, "tol_phase_rad": tol_phase}
    cx = {"scenario": SCENARIO, "seed": SEED, "duration": T, "localization": "laser"}
    if not _holds(asserted, tol_pos, tol_phase):
        return Result("refuted", methods, ev, counterexample={
            **cx, "silent_candidates": asserted["candidates"],
            "max_position_error_m": asserted["max_position_error_m"],
            "max_phase_difference_error_rad": asserted["max_phase_difference_error_rad"],
            "pairs_without_estimate": asserted["pairs_without_estimate"]})
    if k - 1 < len(DECOYS):
        more = _summary(identification(k, T))
        ev[f"with_{k + 1}_silent_candidates"] = more
        ev["limit"] = (f"with {k + 1} silent robot-like objects the statements "
                       f"{'still hold' if _holds(more, tol_pos, tol_phase) else 'fail'}: "
                       f"max position error {more['max_position_error_m']:.3g} m, "
                       f"{more['pairs_without_estimate']} pair(s) without an estimate")
    return Result("confirmed", methods, ev)


CLAIMS = (
    Claim("sec3-target-identification", "Sec. 3", "a non-cooperating target is singled out "
          "as the only robot-like object that does not communicate, and a common "
          "target-centred frame follows from mutual localization", _check,
          {"silent_candidates": 1, "tol_position": 0.03, "tol_phase": 0.05, "T": 40.0},
          (mutant("two silent robot-like objects (a robot that fell silent) are told apart",
                  silent_candidates=2),
           mutant("identification to 0.1 mm", tol_position=1e-4),
           mutant("phase differences to 1e-4 rad", tol_phase=1e-4)),
          {"n": "n = 3 (noncooperating, the first 40 s)",
           "gains": "paper-fig4 (K_phi = 0.1, Omega = 0.06, K_p = 1, K_d = 2)"},
          cost=4.0),
)
