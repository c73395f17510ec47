"""Theory against simulation (notebook ``04-validation``): decay rates of the phase error
after each event, and the amplification of noise on the broadcast phases against the
L2 gain of :mod:`proofs.lyapunov.l2gain`.

Choices (the paper leaves them open):

* **Phase error.** ``e_i = phi_bar_i - phi_i`` from the phases of the robots active at a
  sample, on the ring of all of them (everyone hears everyone; the radio disc of a scenario
  is not consulted), either of the reference phases ``phi^r`` the planners broadcast
  (``ref``) or of the robots' true phases about the target (``pose``). Its size is the
  Euclidean norm over the robots.
* **Decay fit.** In each stretch between events with ``n >= 2`` robots, a least-squares
  line through ``log |e|`` over the samples where ``|e|`` has fallen below half its largest
  value in the stretch (the faster modes and the tracker transient are gone) until it
  first reaches a floor: ``1e-8`` rad, or, when the stretch's last fifth is flat (its
  first quarter's median under twice its last quarter's), ten times that fifth's median
  (the noise floor of a laser run), whichever is larger. At least 20 samples, else no fit.
* **Prediction.** The slowest mode's rate: ``-max Re lambda`` of the Appendix error
  dynamics (continuous time) and ``-log max |1 + dt lambda| / dt`` (the Euler planner as
  implemented, :mod:`analysis.studies.spectra`).
* **Noise.** Robot i hears robot j's reference phase as ``phi_j + w_j`` (one noise value
  per broadcaster and broadcast, held ``hold`` s: 10 Hz), its own phase exactly: the input
  of the L2 gain. The measurement steps the planner of :mod:`encircle_core.control`
  (``phase_rates`` on the ring of the true phases with the heard gaps) at the scenario's
  ``dt`` from the splay state, and reports ``||e_phi||_2 / ||w||_2`` for white noise and
  for the worst-case sinusoid (the frequency and input direction of the peak of
  ``sigma_max(G(j w))``), the latter approaching the gain from below on a long horizon.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from analysis.proof_gains import proof_gains
from analysis.studies.spectra import spectrum_map
from encircle_core.control.exosystems import phase_rates
from encircle_core.control.ordering import RingNeighbours, ring_neighbours
from encircle_core.sim.run import Run
from encircle_core.sim.scenario import Scenario
from proofs.lyapunov import l2gain, ring

__all__ = ["decay_fits", "fit_decay_rate", "l2_gain", "noise_amplification",
           "phase_error_norm", "planner_gains_of"]

FLOOR = 1e-8


def planner_gains_of(scenario: Scenario) -> ring.Gains:
    """The scenario's planner gains as :class:`proofs.lyapunov.ring.Gains`
    (:func:`analysis.proof_gains.proof_gains`)."""
    return proof_gains(scenario.planner.gains)


def phase_error_norm(run: Run, source: str = "ref") -> NDArray[np.float64]:
    """``(T,)`` the norm of the phase error over the active robots (module notes); NaN at
    samples with fewer than two robots, or, for ``ref``, without every reference phase."""
    a = run.arrays
    if source == "ref":
        phases = a["ref"][..., 1]
    elif source == "pose":
        rel = a["pose"][..., :2] - a["target"][:, None, :]
        phases = np.arctan2(rel[..., 1], rel[..., 0])
    else:
        raise ValueError(f"source must be 'ref' or 'pose', not {source!r}")
    out = np.full(len(a["t"]), np.nan)
    for k in range(len(a["t"])):
        on = a["active"][k] & np.isfinite(phases[k])
        if on.sum() >= 2 and on.sum() == a["active"][k].sum():
            out[k] = float(np.linalg.norm(ring_neighbours(phases[k, on]).phase_error))
    return out


def fit_decay_rate(t: NDArray[np.float64], e: NDArray[np.float64],
                   floor: float = FLOOR, min_samples: int = 20) -> dict[str, Any] | None:
    """Exponential rate of ``e(t)`` by the fit of the module notes; ``None`` without
    enough samples. Returns ``rate`` (1/s), the fit window and the samples used."""
    ok = np.isfinite(e) & (e > 0)
    if ok.sum() < min_samples:
        return None
    tail = e[ok][-max(4, ok.sum() // 5):]
    q = max(1, len(tail) // 4)
    if np.median(tail[:q]) < 2.0 * np.median(tail[-q:]):  # a flat tail: the noise floor
        floor = max(floor, 10.0 * float(np.median(tail)))
    k0 = int(np.argmax(np.where(ok, e, -np.inf)))
    idx = np.arange(len(e))
    half = np.flatnonzero((idx >= k0) & ok & (e <= 0.5 * e[k0]))
    if not half.size:
        return None
    low = np.flatnonzero((idx > half[0]) & ok & (e <= floor))
    stop = low[0] if low.size else len(e)
    sel = ok & (idx >= half[0]) & (idx < stop)
    if sel.sum() < min_samples:
        return None
    slope, _ = np.polyfit(t[sel], np.log(e[sel]), 1)
    return {"rate": float(-slope), "start": float(t[sel][0]), "end": float(t[sel][-1]),
            "samples": int(sel.sum()), "floor": floor}


def decay_fits(run: Run, source: str = "ref") -> list[dict[str, Any]]:
    """Per stretch between events with ``n >= 2``: the predicted slowest-mode rates and
    the measured one (module notes); ``measured`` is ``None`` when nothing can be fitted."""
    a = run.arrays
    t = a["t"]
    e = phase_error_norm(run, source)
    cuts = sorted({float(ev["time"]) for ev in run.events if t[0] < ev["time"] <= t[-1]})
    starts, ends = [float(t[0]), *cuts], [*cuts, float(t[-1])]
    gains = planner_gains_of(run.scenario)
    out = []
    for start, end in zip(starts, ends, strict=True):
        ks = np.flatnonzero((t > start + 1e-9 if start > t[0] else t >= start)
                            & (t < end - 1e-9 if end < t[-1] else t <= end))
        if len(ks) < 3:
            continue
        n = int(a["active"][ks[-1]].sum())
        if n < 2:
            continue
        spec = spectrum_map(run.scenario.planner.version, n, gains, run.scenario.dt)
        fit = fit_decay_rate(t[ks], e[ks])
        out.append({"start": start, "end": end, "n": n, "source": source,
                    "predicted_continuous": spec.exact_rate,
                    "predicted_sampled": spec.sampled_rate,
                    "measured": None if fit is None else fit["rate"], "fit": fit})
    return out


def l2_gain(version: int, n: int, gains: ring.Gains, method: str = "sweep",
            ) -> tuple[float, float]:
    """L2 gain from broadcast-phase noise to the phase error on ``1'e = 0``
    (:mod:`proofs.lyapunov.l2gain`): ``(gain, peak frequency)``. ``method``: ``sweep``
    (frequency grid, a lower bound that the grid makes tight) or ``brl`` (bounded-real
    lemma SDP, an upper bound; the frequency is then that of the sweep)."""
    A, B, C = l2gain.restricted(version, n, gains)
    peak, w = l2gain.hinf_sweep(A, B, C, wmax=10.0 * float(np.max(np.abs(A))) + 1.0,
                                points=400)
    if method == "sweep":
        return peak, w
    if method == "brl":
        return l2gain.brl_gain(A, B, C)[0], w
    raise ValueError(f"method must be 'sweep' or 'brl', not {method!r}")


def _worst_direction(version: int, n: int, gains: ring.Gains, w: float
                     ) -> NDArray[np.complex128]:
    """Unit input direction of the largest singular value of ``G(j w)`` (real at DC)."""
    A, B, C = l2gain.restricted(version, n, gains)
    G = C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B)
    if w == 0.0:
        return np.linalg.svd(G.real)[2][0].astype(complex)
    return np.linalg.svd(G)[2][0].conj()


def _planner_with_noise(scenario: Scenario, n: int, noise: NDArray[np.float64], hold: int,
                        ) -> tuple[float, float]:
    """Step the implemented phase planner from the splay state with the broadcast noise
    ``noise`` ``(blocks, n)`` (each block held ``hold`` steps); ``(||z||^2, ||w||^2)``
    integrated over the run (``z`` the true phase error)."""
    gains = scenario.planner.gains
    dt = scenario.dt
    phi = 2 * np.pi * np.arange(n) / n
    Om = np.zeros(n)
    p = scenario.planner
    forcing = np.full(n, np.mean(list(p.forcing.values())) if p.forcing else 0.0)
    z2 = w2 = 0.0
    for k in range(noise.shape[0] * hold):
        w = noise[k // hold]
        nb = ring_neighbours(phi)
        heard = RingNeighbours(nb.succ, nb.pred, nb.gap_ahead + w[nb.succ],
                               nb.gap_behind - w[nb.pred])
        dphi, dOm = phase_rates(heard, Om, forcing, gains)
        phi, Om = phi + dt * dphi, Om + dt * dOm
        z2 += dt * float(np.sum(ring_neighbours(phi).phase_error ** 2))
        w2 += dt * float(np.sum(w**2))
    return z2, w2


def noise_amplification(scenario: Scenario, n: int, noise: float, rng: np.random.Generator,
                        *, horizon: float = 200.0, hold: float = 0.1,
                        gain_method: str = "sweep") -> dict[str, Any]:
    """Measured amplification of broadcast-phase noise against the L2 gain (module notes).

    Parameters
    ----------
    scenario
        Gives the version, the gains and ``dt``.
    n
        Team size.
    noise
        Standard deviation of the noise (rad).
    rng
        The source of the white noise.
    horizon, hold
        Run length and how long a broadcast is held (s).

    Returns
    -------
    dict
        ``gain`` and ``peak_frequency`` (prediction), ``white`` and ``worst`` (measured
        ratios ``||z|| / ||w||``), ``rms_error_white`` and ``rms_bound_white``
        (``gain * rms(w)``), all in rad or rad/rad.
    """
    version = scenario.planner.version
    gains = planner_gains_of(scenario)
    gain, w_peak = l2_gain(version, n, gains, gain_method)
    per = max(1, int(round(hold / scenario.dt)))
    blocks = int(np.ceil(horizon / (per * scenario.dt)))
    white = noise * rng.standard_normal((blocks, n))
    zw, ww = _planner_with_noise(scenario, n, white, per)
    v = _worst_direction(version, n, gains, w_peak)
    tb = np.arange(blocks) * per * scenario.dt
    # unit direction, scaled so that each broadcaster's RMS is about ``noise``
    worst = noise * np.sqrt(n) * (v[None, :] * np.exp(1j * w_peak * tb)[:, None]).real
    if w_peak > 0.0:
        worst *= np.sqrt(2.0)
    zs, ws = _planner_with_noise(scenario, n, worst, per)
    T = blocks * per * scenario.dt
    return {"n": n, "noise": noise, "gain": gain, "peak_frequency": w_peak,
            "white": float(np.sqrt(zw / ww)), "worst": float(np.sqrt(zs / ws)),
            "rms_error_white": float(np.sqrt(zw / T)),
            "rms_bound_white": gain * float(np.sqrt(ww / T)), "horizon": T}

