"""Live gain tuning (notebook ``05-tune-gains``): a scenario from slider values and one
update (simulate, metrics, figure data) per slider move.

Choices (the paper leaves them open):

* **Team built from sliders** (:func:`scenario_from_sliders` without ``base``): ``n``
  robots, all active from ``t = 0``, no events, a static target at the origin. Start
  poses come from ``numpy.random.default_rng(seed)``: distance to the target uniform in
  ``[1.5 R, 3 R]``, phase and heading uniform, redrawn (at most 200 times) until every
  robot is a body diameter from the target and from the others. The radio reaches
  ``max(3, 8 R)`` m, so everyone hears everyone (the ring of the Appendix).
* **Versions.** Version 1 uses ``Omega``; Version 2 uses ``s``; Version 3 uses ``K_Omega``
  and forcing terms ``xi_i = Omega`` for every robot, so that the agreed angular speed
  (``mean xi``, Prop. 3) is the slider's ``Omega``. A scenario gets only the keys of its
  version.
* **From a scenario** (``base``): its robots, events, target and radio are kept; the
  version, the gains and ``dt`` are replaced (a Version 3 base keeps its own ``xi``).
* **Noise** (the slider "noise level"): the simulation loops have no noise source on the
  ideal-localization path, so the noise level is the standard deviation of Gaussian noise
  on the broadcast reference phases; it drives the planner-level noise study of
  :func:`analysis.studies.validation.noise_amplification` (the implemented planner fed
  noisy broadcasts) and the bound ``gamma * noise`` from the L2 gain, and leaves the
  simulated run untouched.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from analysis.studies.spectra import SpectrumMap, spectrum_map
from analysis.studies.validation import noise_amplification, planner_gains_of
from encircle_core.errors import ConfigError
from encircle_core.sim.metrics import formation_series
from encircle_core.sim.run import Run
from encircle_core.sim.scenario import GAIN_NAMES, Scenario, scenario_from_dict
from encircle_core.sim.simulate import simulate

__all__ = ["DEFAULTS", "VERSION_GAINS", "TuneResult", "gains_file_content", "gains_of",
           "scenario_from_sliders", "slider_values_from_gains", "slider_values_of",
           "steady_state_rows", "summarize_run", "tune_update", "wheel_speeds"]

#: Default slider values: the gains of ``paper-fig4`` (s and K_Omega for Versions 2-3).
DEFAULTS: dict[str, float | int] = {
    "version": 1, "n": 3, "R": 0.5, "K_rho": 0.1, "K_phi": 0.1, "Omega": 0.06, "s": 15.0,
    "K_Omega": 0.002, "Kp": 1.0, "Kd": 2.0, "dt": 0.05, "xi_min": 0.005}

#: The gains a scenario of each planner version takes (what a gains file of it holds).
VERSION_GAINS: dict[int, tuple[str, ...]] = {
    1: ("K_rho", "K_phi", "Omega", "Kp", "Kd", "xi_min"),
    2: ("K_rho", "K_phi", "s", "Kp", "Kd", "xi_min"),
    3: ("K_rho", "K_phi", "K_Omega", "Kp", "Kd", "xi_min")}


def _start_poses(n: int, R: float, body: float, seed: int) -> list[list[float]]:
    rng = np.random.default_rng(seed)
    for _ in range(200):
        rho = rng.uniform(1.5 * R, 3.0 * R, n)
        phi = rng.uniform(-np.pi, np.pi, n)
        th = rng.uniform(-np.pi, np.pi, n)
        xy = np.stack([rho * np.cos(phi), rho * np.sin(phi)], -1)
        d = np.linalg.norm(xy[:, None] - xy[None], axis=-1) + np.eye(n) * 1e9
        if rho.min() >= body and d.min() >= body:
            return [[float(x), float(y), float(t)] for (x, y), t in zip(xy, th, strict=True)]
    raise ConfigError(f"cannot place {n} robots {body} m apart between 1.5 R and 3 R "
                      f"(R = {R} m); use a larger R or fewer robots")


def _planner(version: int, R: float, K_rho: float, K_phi: float, Omega: float, s: float,
             K_Omega: float, ids: list[int], xi: dict[int, float] | None) -> dict[str, Any]:
    p: dict[str, Any] = {"version": int(version), "R": float(R), "K_rho": float(K_rho),
                         "K_phi": float(K_phi)}
    if version == 1:
        p["Omega"] = float(Omega)
    elif version == 2:
        p["s"] = float(s)
    elif version == 3:
        p["K_Omega"] = float(K_Omega)
        p["xi"] = dict(xi) if xi else {i: float(Omega) for i in ids}
    else:
        raise ConfigError(f"planner version must be 1, 2 or 3, not {version!r}")
    return p


def scenario_from_sliders(
    version: int = 1, n: int | None = 3, R: float = 0.5, K_rho: float = 0.1,
    K_phi: float = 0.1, Omega: float = 0.06, s: float = 15.0, K_Omega: float = 0.002,
    Kp: float = 1.0, Kd: float = 2.0, dt: float = 0.05, xi_min: float = 0.005, *,
    duration: float = 200.0,
    seed: int = 0, base: Scenario | None = None,
) -> Scenario:
    """A validated scenario from the slider values (module notes).

    Parameters
    ----------
    version
        Planner version (Eqs. (3), (4), (5)-(6)).
    n
        Number of robots of a team built from sliders; must be ``None`` with ``base``.
    R, K_rho, K_phi, Omega, s, K_Omega
        Planner parameters (Eqs. (2)-(6)); those of other versions are not used.
    Kp, Kd, xi_min
        DFL tracker gains and the floor of its speed state (m/s).
    dt
        Control period, s.
    duration
        Run length, s.
    seed
        Seed of the start poses (and of the run).
    base
        A scenario whose robots, events, target and radio are kept.

    Raises
    ------
    ConfigError
        For a value the scenario does not accept (one line naming it).
    """
    if base is not None:
        if n is not None:
            raise ConfigError("n is set by the base scenario's robots; pass n=None")
        data = base.model_dump(mode="python")
        ids = [r["id"] for r in data["robots"]]
        xi = data["planner"].get("forcing") if data["planner"].get("version") == 3 else None
        data["planner"] = _planner(version, R, K_rho, K_phi, Omega, s, K_Omega, ids, xi)
        data["tracker"].update(Kp=float(Kp), Kd=float(Kd), xi_min=float(xi_min))
        data.update(dt=float(dt), duration=float(duration), seed=int(seed))
        return scenario_from_dict(data, origin=f"{base.name} with sliders")
    if n is None or isinstance(n, bool) or int(n) != n or n < 1:
        raise ConfigError(f"n must be a positive whole number of robots, not {n!r}")
    if not (isinstance(R, int | float) and math.isfinite(R) and R > 0):
        raise ConfigError(f"R must be a positive number of metres, not {R!r}")
    n = int(n)
    body = 0.13
    ids = list(range(1, n + 1))
    poses = _start_poses(n, float(R), body, seed)
    data = {
        "name": f"sliders-v{version}-n{n}", "description": "built by scenario_from_sliders",
        "duration": float(duration), "dt": float(dt), "seed": int(seed), "record_every": 2,
        "planner": _planner(version, R, K_rho, K_phi, Omega, s, K_Omega, ids, None),
        "tracker": {"Kp": float(Kp), "Kd": float(Kd), "xi_min": float(xi_min)},
        "robot": {"body_diameter": body},
        "radio": {"range": max(3.0, 8.0 * float(R)), "multihop": True},
        "robots": [{"id": i, "pose": p, "active": True} for i, p in zip(ids, poses, strict=True)],
    }
    return scenario_from_dict(data, origin="sliders")


def wheel_speeds(run: Run) -> NDArray[np.float64]:
    """``(T, N)`` the larger wheel speed ``|v| + |omega| b / 2`` of the commands (NaN
    where a robot is absent); the commands are already saturated at the limit."""
    cmd = run.arrays["cmd"]
    return np.abs(cmd[..., 0]) + np.abs(cmd[..., 1]) * 0.5 * run.scenario.robot.wheel_base


def steady_state_rows(run: Run) -> list[tuple[str, int, str, float, float, float]]:
    """Per steady-state window and quantity: ``(window, n, quantity, expected, ours (mean),
    ours (max rel. error))`` from the run's metrics (any version: the expected angular
    speed is the metrics' own)."""
    a = run.arrays
    t = a["t"]
    rows = []
    for w in run.metrics["windows"]:
        ks = np.flatnonzero((t >= w["start"] - 1e-9) & (t <= w["end"] + 1e-9))
        on = a["active"][ks[-1]]
        # the window and one sample each side (the central differences of the rates)
        sl = slice(max(ks[0] - 1, 0), ks[-1] + 2)
        inner = slice(ks[0] - sl.start, ks[-1] + 1 - sl.start)
        series = {k: v[inner] for k, v in formation_series(
            t[sl], a["pose"][sl], a["active"][sl], a["target"][sl]).items()}
        span = f"{w['start']:.0f}-{w['end']:.0f} s"
        quantities = [("distance to target [m]", "rho", "target_distance")]
        if w["n"] >= 2:
            quantities.insert(0, ("consecutive distance [m]", "gap_dist",
                                  "consecutive_distance"))
        quantities.append(("angular speed [rad/s]", "phase_rate", "angular_speed"))
        for label, key, metric in quantities:
            mean = float(np.nanmean(series[key][:, on]))
            rows.append((span, int(w["n"]), label, float(w[f"{metric}_expected"]), mean,
                         float(w[f"{metric}_max_rel_err"])))
    return rows


@dataclass
class TuneResult:
    """What one slider update shows.

    Attributes
    ----------
    run
        The simulated run (ideal localization unless asked otherwise).
    rows
        :func:`steady_state_rows` of the run.
    peak_wheel_speed, wheel_limit
        The largest wheel speed commanded (m/s) and the robot's limit.
    saturated_fraction
        Share of the robot-samples commanded at the limit (within 0.1%).
    spectrum
        :func:`analysis.studies.spectra.spectrum_map` at the largest team size of the
        run (``None`` when no more than one robot is ever active).
    noise
        The noise study (:func:`analysis.studies.validation.noise_amplification`) when a
        noise level is given, else ``None``.
    """

    run: Run
    rows: list[tuple[str, int, str, float, float, float]]
    peak_wheel_speed: float
    wheel_limit: float
    saturated_fraction: float
    spectrum: SpectrumMap | None
    noise: dict[str, Any] | None = None
    extra: dict[str, Any] = field(default_factory=dict)


def tune_update(scenario: Scenario, *, duration: float | None = None, seed: int | None = None,
                localization: str = "ideal", noise: float = 0.0,
                backend: str = "compiled") -> TuneResult:
    """One update of the tuning notebook: simulate, then metrics and figure data.

    Parameters
    ----------
    scenario
        Typically :func:`scenario_from_sliders`.
    duration, seed, localization, backend
        As :func:`encircle_core.simulate` (``backend="reference"``: the numpy period, the
        benchmark's baseline).
    noise
        Standard deviation (rad) of the noise on broadcast reference phases for the noise
        study (0: no study).

    Raises
    ------
    ConfigError
        For bad input (from the simulation), or a negative noise level.
    """
    _check_noise(noise)
    run = simulate(scenario, duration=duration, seed=seed, localization=localization,
                   backend=backend)
    return summarize_run(run, noise=noise)


def _check_noise(noise: float) -> None:
    if not (isinstance(noise, int | float) and math.isfinite(noise) and noise >= 0):
        raise ConfigError(f"noise level must be a non-negative number, not {noise!r}")


def summarize_run(run: Run, *, noise: float = 0.0) -> TuneResult:
    """What one update shows of a run already simulated (:func:`tune_update` without the
    simulation; the notebook's laser runs come from a worker process).

    Raises
    ------
    ConfigError
        For a negative noise level.
    """
    _check_noise(noise)
    wheels = wheel_speeds(run)
    finite = wheels[np.isfinite(wheels)]
    limit = run.scenario.robot.max_wheel_speed
    peak = float(finite.max()) if finite.size else 0.0
    sat = float(np.mean(finite >= limit * (1 - 1e-3))) if finite.size else 0.0
    n_max = int(run.arrays["active"].sum(axis=1).max())
    gains = planner_gains_of(run.scenario)
    version = run.scenario.planner.version
    spec = spectrum_map(version, n_max, gains, run.scenario.dt) if n_max >= 2 else None
    result = TuneResult(run, steady_state_rows(run), peak, limit, sat, spec)
    if noise > 0 and n_max >= 2:
        result.noise = noise_amplification(run.scenario, n_max, noise,
                                           np.random.default_rng(run.seed))
    return result


def gains_of(scenario: Scenario) -> dict[str, float]:
    """The team's gains of ``scenario``'s planner version (:data:`VERSION_GAINS`), by their
    scenario names: what a gains file of the tuned scenario holds (``simulate --gains``
    applies it to a scenario of the same version)."""
    sections = {"planner": scenario.planner, "tracker": scenario.tracker}
    return {name: float(getattr(sections[GAIN_NAMES[name]], name))
            for name in VERSION_GAINS[scenario.planner.version]}


def gains_file_content(scenario: Scenario) -> dict[str, Any]:
    """What "Export gains" writes: ``{"gains": gains_of(scenario), "tuned": {...}}``, the
    second entry recording the scenario, version, ``R``, ``dt`` and duration tuned (only
    ``gains`` is applied by ``simulate --gains``; docs/architecture.md)."""
    return {"gains": gains_of(scenario),
            "tuned": {"scenario": scenario.name, "version": scenario.planner.version,
                      "R": float(scenario.planner.R), "dt": float(scenario.dt),
                      "duration": float(scenario.duration)}}


def slider_values_of(scenario: Scenario) -> dict[str, float | int]:
    """Slider values that rebuild ``scenario``'s version, radius, gains, ``dt`` and
    duration (a Version 3 scenario keeps its own forcing terms, so ``Omega`` is left out)."""
    values: dict[str, float | int] = {"version": scenario.planner.version,
                                      "R": float(scenario.planner.R),
                                      "dt": float(scenario.dt),
                                      "duration": float(scenario.duration)}
    values.update(gains_of(scenario))
    return values


def slider_values_from_gains(gains: dict[str, float], version: int) -> dict[str, float | int]:
    """Slider values for a gains file's ``gains`` (as
    :func:`analysis.design.gainsfile.load_gains` returns them), the sliders being at
    Planner ``version``: a version's own gain selects it (``Omega`` Version 1, ``s``
    Version 2, ``K_Omega`` Version 3); a file of common gains only keeps ``version``.

    Raises
    ------
    ConfigError
        When the gains belong to two versions at once (one line naming them).
    """
    own = {"Omega": 1, "s": 2, "K_Omega": 3}
    found = sorted(name for name in gains if name in own)
    if len({own[name] for name in found}) > 1:
        raise ConfigError(f"the gains {', '.join(found)} belong to different planner "
                          "versions; keep those of one")
    return {"version": own[found[0]] if found else int(version), **gains}
