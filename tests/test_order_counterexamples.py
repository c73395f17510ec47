"""Phase-ordering counterexamples of ``proofs`` re-simulated with encircle_core's planners."""

from __future__ import annotations

import numpy as np
import pytest

from encircle_core.control.exosystems import PlannerGains, phase_rates
from encircle_core.control.ordering import RingNeighbours, ring_neighbours
from proofs import ordering as od
from proofs.claims import ordering as oc

TWO_PI = 2 * np.pi


def _gains(cx: dict) -> PlannerGains:
    g = cx["gains"]
    return PlannerGains(version=cx["version"], R=1.0, K_rho=1.0, K_phi=g["K_phi"],
                        Omega=g["Omega"] or 1.0, s=g["s"], K_Omega=g["K_Omega"] or 1.0)


def _fixed(phi: np.ndarray) -> RingNeighbours:
    n = phi.size
    ahead = np.concatenate([np.diff(phi), [phi[0] + TWO_PI - phi[-1]]])
    idx = np.arange(n)
    return RingNeighbours((idx + 1) % n, (idx - 1) % n, ahead, np.roll(ahead, 1))


def simulate(cx: dict, t_end: float, h: float, fixed: bool) -> tuple[np.ndarray, np.ndarray]:
    """Euler run of encircle_core's planner; returns times and the smallest gap per step.

    ``fixed``: the Appendix's fixed indexing (gaps may turn negative); else the sorted ring.
    """
    gains = _gains(cx)
    phi = np.array(cx["phi0"], float)
    Om = np.array(cx["Omega0"], float)
    xi = np.array(cx["xi"], float)
    steps = int(round(t_end / h))
    mins = np.empty(steps)
    for k in range(steps):
        nb = _fixed(phi) if fixed else ring_neighbours(phi)
        mins[k] = nb.gap_ahead.min()
        dphi, dOm = phase_rates(nb, Om, xi, gains)
        phi, Om = phi + h * dphi, Om + h * dOm
    return h * np.arange(steps), mins


CASES = {
    "order-v2": lambda: od.crossing_record(od.v2_counterexample(n=3, kphi=0.5, s=0.5), 10.0),
    "order-v3": lambda: od.crossing_record(od.v3_counterexample_equal_xi(), 20.0),
    "order-v3-forcing": lambda: od.crossing_record(od.v3_forcing_counterexample(), 20.0),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_counterexample_crosses_in_encircle_core(name: str) -> None:
    cx = CASES[name]()
    phi0 = np.array(cx["phi0"])
    assert np.all(np.diff(phi0) > 0) and phi0[0] >= 0 and phi0[-1] < TWO_PI
    tc = cx["t_cross"]
    assert tc is not None and tc > 0
    h = tc / 2000
    ts, mins = simulate(cx, 1.5 * tc, h, fixed=True)
    k = int(np.argmax(mins <= 0.0))
    assert mins[k] <= 0.0, "encircle_core's fixed-index planner must cross too"
    assert abs(ts[k] - tc) < 0.02 * tc + 2 * h
    # the sorted planner (what robots run): two reference phases meet
    _, smins = simulate(cx, 1.5 * tc, h, fixed=False)
    assert smins[0] > 0.05
    assert smins.min() < 0.02 * smins[0]


def test_v1_min_gap_never_decreases_in_encircle_core(rng: np.random.Generator) -> None:
    for n in (2, 3, 5, 8):
        phi0 = np.sort(rng.uniform(0, TWO_PI, n))
        cx = {"version": 1, "gains": {"K_phi": 1.5, "Omega": 0.3, "s": 1.0, "K_Omega": 0.0},
              "phi0": list(phi0), "Omega0": [0.0] * n, "xi": [0.0] * n}
        _, mins = simulate(cx, 5.0, 0.01, fixed=True)
        assert mins.min() >= mins[0] - 1e-12


def test_v2_no_crossing_when_K_phi_ge_f() -> None:
    cx = od.crossing_record(od.v2_counterexample(n=3, kphi=0.5, s=0.5), 10.0)
    cx["gains"]["K_phi"] = 2.0  # f = 2 = K_phi: Metzler boundary case
    _, mins = simulate(cx, 5.0, 1e-3, fixed=True)
    assert mins.min() >= mins[0] - 1e-9


def test_claim_counterexamples_are_the_resimulated_ones() -> None:
    assert oc._order_v2().counterexample == CASES["order-v2"]()
    assert oc._order_v3().counterexample == CASES["order-v3"]()
