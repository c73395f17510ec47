"""The disturbances a robust design is made against: the size of the localization error
(measured from a short laser run of the scenario, or stated by the user) and the radio's
effective delay (docs/architecture.md, "Robust gain design").

The localization error of robot i at a sample is its on-board estimate of its pose in the
target's frame (``run.arrays["est_polar"]``: ``rho, gamma, phi`` with ``gamma = phi + pi -
theta``, Fig. 2) against the truth. Its size is a high quantile of the position error norm [m] and
of the heading error [rad] over the last ``window`` seconds of the run (the steady-state
window of the run's metrics; the filters take about 40 s to converge on paper-fig4, with
heading errors up to 1 rad before). The size is the root mean square: the 99% quantile
made the steady-state bound of :mod:`analysis.design.robust` about 7 times the measured
errors and ranked the tracker gains against the laser runs (docs/architecture.md).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from encircle_core.errors import ConfigError
from encircle_core.sim.scenario import Scenario

__all__ = ["NoiseModel", "delay_slowdown", "delayed_ring_rate", "effective_delay",
           "measured_noise", "stated_noise", "parse_noise"]

#: Quantile of the measured errors taken as their size.
QUANTILE = 0.99  # reported beside the RMS


@dataclass(frozen=True)
class NoiseModel:
    """Localization error sizes and the radio's effective delay.

    Attributes
    ----------
    position, heading
        Size of the position error [m] and heading error [rad] of a robot's own estimate.
    delay
        Effective age of a neighbour's phase [s] (:func:`effective_delay`).
    source
        ``"measured"`` (a laser run) or ``"stated"`` (given by the user).
    detail
        How it was obtained (run length, seed, samples, standard deviations).
    """

    position: float
    heading: float
    delay: float
    source: str
    detail: dict[str, Any]

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready mapping (the design file's ``noise``)."""
        return asdict(self)

    def describe(self) -> str:
        """One line for the CLI: what the design is made against, and where it came from."""
        how = (f"measured from a {self.detail['seconds']:g} s laser run, seed "
               f"{self.detail['seed']}, RMS over its last {self.detail['window_s']:g} s"
               if self.source == "measured" else "stated by --noise")
        return (f"localization error {1e3 * self.position:.3g} mm, "
                f"{1e3 * self.heading:.3g} mrad ({how}); radio delay {self.delay:.3g} s "
                f"effective")


def effective_delay(scenario: Scenario) -> float:
    """Mean age of a held neighbour phase [s]: the radio's delay plus, with loss ``p`` per
    message sent every control step, the mean extra wait ``dt p / (1 - p)`` for the next
    message that arrives (geometric)."""
    radio = scenario.radio
    loss = float(radio.loss or 0.0)
    return float(radio.delay or 0.0) + scenario.dt * loss / (1.0 - loss)


def delay_slowdown(K_phi: Any, delay: float) -> Any:
    """Relative slowdown ``K_phi d / (1 + K_phi d)`` of Version 1's ring with phases ``d``
    old (floats or casadi symbols): on the splay state every robot holds its neighbours
    ``w d`` behind, so ``phi_bar_i - phi_i = -w d`` and ``w = Omega + K_phi (phi_bar_i -
    phi_i)`` gives ``w = Omega / (1 + K_phi d)``; the explicit Euler step keeps it, the
    consensus term being linear in the held phases (a random age enters by its mean)."""
    return K_phi * delay / (1.0 + K_phi * delay)


def delayed_ring_rate(scenario: Scenario) -> float | None:
    """The angular speed Version 1's ring settles to with the scenario's radio and its
    K_phi, ``Omega (1 - delay_slowdown)`` (:func:`delay_slowdown`); None for Versions 2
    and 3, whose delayed steady state is not derived here."""
    pl = scenario.planner
    if pl.version != 1:
        return None
    return float(pl.Omega) * (1.0 - delay_slowdown(float(pl.K_phi), effective_delay(scenario)))


def stated_noise(scenario: Scenario, position: float, heading: float) -> NoiseModel:
    """A noise model with the user's sizes (m, rad) and the scenario's radio."""
    return NoiseModel(float(position), float(heading), effective_delay(scenario), "stated",
                      {"position_m": float(position), "heading_rad": float(heading)})


def parse_noise(text: str) -> tuple[float, float] | None:
    """``"measured"`` gives None; ``"P,H"`` gives the stated sizes (m, rad).

    Raises
    ------
    ConfigError
        For anything else, or sizes that are not non-negative finite numbers.
    """
    if text == "measured":
        return None
    parts = text.split(",")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        vals = []
    if len(vals) != 2 or not all(np.isfinite(v) and v >= 0 for v in vals):
        raise ConfigError(f"--noise must be 'measured' or POSITION_M,HEADING_RAD (two "
                          f"non-negative numbers), not {text!r}")
    return vals[0], vals[1]


def localization_errors(run: Any, window: float) -> tuple[np.ndarray, np.ndarray]:
    """Position error norms [m] and absolute heading errors [rad] of every robot's own
    estimate over the last ``window`` seconds of ``run`` (flattened over robots)."""
    a = run.arrays
    est, pose, t = a["est_polar"], a["pose"], a["t"]
    rel = pose[..., :2] - a["target"][:, None, :]
    ex = est[..., 0] * np.cos(est[..., 2]) - rel[..., 0]
    ey = est[..., 0] * np.sin(est[..., 2]) - rel[..., 1]
    theta = est[..., 2] + np.pi - est[..., 1]
    eth = np.abs(np.angle(np.exp(1j * (theta - pose[..., 2]))))
    pos, head = [], []
    for j in range(est.shape[1]):
        keep = (t >= t[-1] - window) & np.isfinite(est[:, j, 0])
        pos.append(np.hypot(ex[keep, j], ey[keep, j]))
        head.append(eth[keep, j])
    if not pos or sum(len(p) for p in pos) < 10:
        raise ConfigError("the laser run gave fewer than 10 localized samples to measure the "
                          "localization error from (lengthen --noise-seconds)")
    return np.concatenate(pos), np.concatenate(head)


def measured_noise(scenario: Scenario, seconds: float = 90.0, seed: int = 0,
                   window: float = 30.0) -> NoiseModel:
    """Run ``scenario`` (its own gains) ``seconds`` in the laser loop and measure the size of
    its localization error (module notes)."""
    from encircle_core.sim.simulate import simulate

    run = simulate(scenario, duration=seconds, localization="laser", seed=seed)
    if not 0 < window < seconds:
        raise ConfigError(f"--noise-seconds must exceed the {window:g} s window it is "
                          f"measured over, not {seconds:g}")
    pos, head = localization_errors(run, window)
    detail = {"seconds": float(seconds), "seed": int(seed), "window_s": window,
              "samples": int(len(pos)), "quantile": QUANTILE,
              "position_q99_m": float(np.quantile(pos, QUANTILE)),
              "heading_q99_rad": float(np.quantile(head, QUANTILE)),
              "position_max_m": float(np.max(pos)), "heading_max_rad": float(np.max(head))}
    return NoiseModel(float(np.sqrt(np.mean(pos**2))), float(np.sqrt(np.mean(head**2))),
                      effective_delay(scenario), "measured", detail)
