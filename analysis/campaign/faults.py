"""The fault registry: what each campaign fault does to a scenario, its magnitude (meaning,
unit, default), and the scenario keys it needs.

Every fault is applied to the campaign's base scenario (start poses jittered per seed by
:func:`jitter_start`; the built-in default is stripped of its events, a scenario the user
names keeps them) by ``apply(data, rng, level) -> Injection``,
drawing what it randomizes from the run's generator. Faults with a time strike early
(``EARLY`` = 30-45% of the run, so 60-90 s into the default 200 s campaign run) to leave
the formation time to recover. Faults that change the world or the sensors act from the
start (fault time 0; the recovery time is then the settling time).

A fault's events are added to the scenario's own (:func:`add_events`); the robots it
kidnaps are drawn from those active at the start that no scenario event moves, so the two
never conflict.

Faults that set a scenario key the installed simulator does not know (``needs``) are
refused in one line by :func:`check_supported`, which asks the scenario validator itself,
so they work as soon as the key exists.
"""

from __future__ import annotations

import copy
import difflib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from encircle_core.errors import ConfigError
from encircle_core.sim.scenario import scenario_from_dict

EARLY = (0.30, 0.45)
"""Fault times, as fractions of the run's duration."""
JITTER_XY, JITTER_THETA = 0.05, 0.3
"""Per-seed start-pose jitter: uniform in a disc of this radius (m), heading +- (rad)."""


@dataclass(frozen=True)
class Injection:
    """A fault applied: the scenario mapping, the fault's time (s) and the robot it hit."""

    data: dict[str, Any]
    time: float
    robot: int | None = None


@dataclass(frozen=True)
class Fault:
    """One fault of the registry.

    Parameters
    ----------
    name
        ``--fault`` name.
    description
        What happens, in one sentence.
    magnitude, unit, default
        What ``--levels`` sweeps, its unit, and the level used without ``--levels``.
    apply
        ``apply(data, rng, level) -> Injection``.
    needs
        Dotted scenario keys the fault sets in each run (checked by
        :func:`check_supported`).
    laser_only
        It acts on the on-board sensing, so ``--localization ideal`` is refused.
    tol
        Default tolerance band of the success criterion (relative).
    """

    name: str
    description: str
    magnitude: str
    unit: str
    default: float
    apply: Callable[[dict[str, Any], np.random.Generator, float], Injection]
    needs: tuple[str, ...] = ()
    laser_only: bool = False
    tol: float = 0.02


def active_at_start(data: dict[str, Any]) -> list[dict[str, Any]]:
    """The robot entries active at t = 0."""
    return [r for r in data["robots"] if r.get("active", True)]


def untouched(data: dict[str, Any]) -> list[dict[str, Any]]:
    """The robots active at t = 0 that no event of the scenario names (the ones a fault
    may remove without conflicting with the scenario's own events)."""
    named = {int(e["robot"]) for e in data.get("events", [])}
    return [r for r in active_at_start(data) if int(r["id"]) not in named]


def add_events(data: dict[str, Any], events: list[dict[str, Any]]) -> dict[str, Any]:
    """``data`` with ``events`` added to its own, all in time order (stable)."""
    data["events"] = sorted([*data.get("events", []), *events], key=lambda e: e["time"])
    return data


def strip_events(data: dict[str, Any]) -> dict[str, Any]:
    """The scenario without its own events (and the robots that only joined by them), so
    that the campaign's fault is the only perturbation."""
    data["robots"] = active_at_start(data)
    data["events"] = []
    return data


def jitter_start(data: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
    """Move every start pose by up to :data:`JITTER_XY` m and :data:`JITTER_THETA` rad
    (uniform), so that seeds differ in the ideal loop too."""
    for r in data["robots"]:
        rad, ang = JITTER_XY * np.sqrt(rng.uniform()), rng.uniform(-np.pi, np.pi)
        x, y, th = r["pose"]
        r["pose"] = [float(x + rad * np.cos(ang)), float(y + rad * np.sin(ang)),
                     float(th + rng.uniform(-JITTER_THETA, JITTER_THETA))]
    return data


def _early(data: dict[str, Any], rng: np.random.Generator) -> float:
    return round(float(rng.uniform(*EARLY) * data["duration"]), 2)


def _free_spot(data: dict[str, Any], rng: np.random.Generator, r_lo: float, r_hi: float,
               target: tuple[float, float] = (0.0, 0.0),
               avoid: tuple[list[float], ...] = ()) -> list[float]:
    """A pose between ``r_lo`` and ``r_hi`` from ``target``, 3 body diameters from every
    robot's start pose and from the points ``avoid``."""
    body = data.get("robot", {}).get("body_diameter", 0.13)
    taken = [q["pose"][:2] for q in data["robots"]] + [list(q[:2]) for q in avoid]
    for _ in range(200):
        r, a = rng.uniform(r_lo, r_hi), rng.uniform(-np.pi, np.pi)
        p = [target[0] + r * np.cos(a), target[1] + r * np.sin(a)]
        if all(np.hypot(p[0] - q[0], p[1] - q[1]) > 3 * body for q in taken):
            return [float(p[0]), float(p[1]), float(rng.uniform(-np.pi, np.pi))]
    raise ConfigError(f"no free spot {r_lo:.3g}-{r_hi:.3g} m from the target")


def _target_xy(data: dict[str, Any]) -> tuple[float, float]:
    x, y = data.get("target", {}).get("position", [0.0, 0.0])
    return float(x), float(y)


def _kidnap(data: dict[str, Any], rng: np.random.Generator, level: float) -> Injection:
    robots, left = untouched(data), len(active_at_start(data)) - 1
    k = int(round(level))
    if k != level or not 1 <= k <= min(len(robots), left):
        raise ConfigError(f"fault 'kidnap' removes 1 to {min(len(robots), left)} robots "
                          f"(active from the start, named by no scenario event), not {level}")
    victims = sorted(int(robots[i]["id"]) for i in rng.choice(len(robots), k, replace=False))
    t = _early(data, rng)
    add_events(data, [{"time": t, "kind": "kidnap", "robot": v} for v in victims])
    return Injection(data, t, victims[0])


def _join(data: dict[str, Any], rng: np.random.Generator, level: float) -> Injection:
    R = data["planner"]["R"]
    if not level > R:
        raise ConfigError(f"fault 'join' needs a start distance beyond R = {R} m, not {level}")
    new_id = max(r["id"] for r in data["robots"]) + 1
    pose = _free_spot(data, rng, 0.9 * level, 1.1 * level, _target_xy(data))
    t = _early(data, rng)
    data["robots"].append({"id": new_id, "pose": pose, "active": False})
    add_events(data, [{"time": t, "kind": "join", "robot": new_id}])
    return Injection(data, t, new_id)


def _kidnap_relocate(data: dict[str, Any], rng: np.random.Generator,
                     level: float) -> Injection:
    """Removed, then put back ``level`` s later elsewhere: at a free spot 1.35-1.65 m from
    the target with a random heading (as a joining robot starts), so the teammates'
    filters on it are stale and must be dropped.

    Putting it back at its own start pose was tried first: in the laser loop (paper-fig4,
    200 s) seed 0 put robot 2 back at bearing 118.6 deg of the target's heading, where
    neither it nor its circling teammates could register (alone with the target it never
    localized; with teammates at their starts it did at 0.4 s), 3 of 4 seeds recovered.
    """
    if not level > 0:
        raise ConfigError(f"fault 'kidnap-relocate' needs a positive time away, not {level}")
    robots = untouched(data)
    if len(active_at_start(data)) < 2 or not robots:
        raise ConfigError("fault 'kidnap-relocate' takes a robot away from a team of at least "
                          "2, one active from the start that no scenario event names")
    victim = int(robots[int(rng.integers(len(robots)))]["id"])
    t = _early(data, rng)
    pose = _free_spot(data, rng, 1.35, 1.65, _target_xy(data))
    add_events(data, [{"time": t, "kind": "kidnap", "robot": victim},
                      {"time": round(t + level, 2), "kind": "join", "robot": victim,
                       "pose": pose}])
    return Injection(data, t, victim)


def _splay_chord(data: dict[str, Any]) -> float:
    return 2 * data["planner"]["R"] * np.sin(np.pi / max(len(active_at_start(data)), 2))


def _short_radio(data: dict[str, Any], rng: np.random.Generator, level: float) -> Injection:
    if not level > 0:
        raise ConfigError(f"fault 'short-radio' needs a positive range ratio, not {level}")
    data["radio"] = {**data.get("radio", {}), "range": float(level * _splay_chord(data))}
    return Injection(data, 0.0)


def robot_speed(data: dict[str, Any]) -> float:
    """The robots' speed on the circle at the splay state (m/s): R times the expected
    angular speed (Omega; 2 pi / (n s); the mean forcing term)."""
    p, n = data["planner"], len(active_at_start(data))
    w = {1: lambda: p["Omega"], 2: lambda: 2 * np.pi / (n * p["s"]),
         3: lambda: np.mean(list((p.get("forcing") or {0: 0.0}).values()))}[p.get("version", 1)]()
    return abs(float(w)) * p["R"]


def _target_speed(data: dict[str, Any], rng: np.random.Generator, level: float) -> Injection:
    """From the fault time on, the target walks a straight line in a random direction at
    ``level`` times the robots' speed on the circle."""
    if not level >= 0:
        raise ConfigError(f"fault 'target-speed' needs a non-negative speed ratio, not {level}")
    x0, y0 = _target_xy(data)
    t, T = _early(data, rng), data["duration"]
    a = rng.uniform(-np.pi, np.pi)
    d = level * robot_speed(data) * (T - t)
    data["target"] = {**{k: v for k, v in data.get("target", {}).items() if k != "position"},
                      "waypoints": [[0.0, x0, y0], [t, x0, y0],
                                    [T, float(x0 + d * np.cos(a)), float(y0 + d * np.sin(a))]]}
    return Injection(data, t)


def _set(data: dict[str, Any], dotted: str, value: Any) -> dict[str, Any]:
    """Set ``data[a][b]... = value`` for ``dotted = "a.b..."``, creating mappings."""
    *head, last = dotted.split(".")
    node = data
    for k in head:
        node = node.setdefault(k, {})
    node[last] = value
    return data


def _probability(name: str, level: float) -> None:
    if not 0 <= level < 1:
        raise ConfigError(f"fault {name!r} needs a probability in [0, 1), not {level}")


def _radio_loss(data: dict[str, Any], rng: np.random.Generator, level: float) -> Injection:
    _probability("radio-loss", level)
    return Injection(_set(data, "radio.loss", float(level)), 0.0)


def _radio_delay(data: dict[str, Any], rng: np.random.Generator, level: float) -> Injection:
    if not level >= 0:
        raise ConfigError(f"fault 'radio-delay' needs a non-negative delay, not {level}")
    return Injection(_set(data, "radio.delay", float(level)), 0.0)


def _dropout(data: dict[str, Any], rng: np.random.Generator, level: float) -> Injection:
    _probability("dropout", level)
    return Injection(_set(data, "localization.laser.dropout_prob", float(level)), 0.0)


def _odometry_bias(data: dict[str, Any], rng: np.random.Generator, level: float) -> Injection:
    if not -1 < level < 1:
        raise ConfigError(f"fault 'odometry-bias' needs a scale error in (-1, 1), not {level}")
    return Injection(_set(data, "localization.odometry.bias", float(level)), 0.0)


def _clutter(data: dict[str, Any], rng: np.random.Generator, level: float) -> Injection:
    """``level`` objects 2-4 R from the target, alternately a robot-sized body without a
    marker (``world.clutter``) and a marker-like false feature (``world.false_features``),
    which the detector cannot tell from a marker."""
    k = int(round(level))
    if k != level or k < 0:
        raise ConfigError(f"fault 'clutter' needs a whole number of objects, not {level}")
    R = data["planner"]["R"]
    bodies: list[dict[str, Any]] = []
    posts: list[dict[str, Any]] = []
    placed: list[list[float]] = []
    for i in range(k):
        pose = _free_spot(data, rng, 2 * R, 4 * R, _target_xy(data), tuple(placed))
        placed.append(pose[:2])
        if i % 2 == 0:
            bodies.append({"position": pose[:2], "heading": pose[2], "marker": False})
        else:
            posts.append({"position": pose[:2], "yaw": pose[2]})
    data = _set(data, "world.clutter", bodies)
    return Injection(_set(data, "world.false_features", posts), 0.0)


def _gain_mismatch(data: dict[str, Any], rng: np.random.Generator, level: float) -> Injection:
    """Each robot's K_rho, K_phi and Omega scaled by its own factor uniform in
    [1 - level, 1 + level] (per-robot planner gains, ``robots[i].planner``)."""
    if not 0 <= level < 1:
        raise ConfigError(f"fault 'gain-mismatch' needs a spread in [0, 1), not {level}")
    p = data["planner"]
    for r in data["robots"]:
        r["planner"] = {k: float(p[k] * rng.uniform(1 - level, 1 + level))
                        for k in ("K_rho", "K_phi", "Omega") if p.get(k) is not None}
    return Injection(data, 0.0)


FAULTS: dict[str, Fault] = {f.name: f for f in (
    Fault("kidnap", "robots are removed at 30-45% of the run", "robots removed", "count",
          1, _kidnap),
    Fault("join", "a new robot joins at 30-45% of the run from a free spot, any heading. "
          "It localizes through its own filter on the target when the two see each other, "
          "else through a teammate when it and that teammate do (localization.chaining); "
          "one that sees neither turns in place after 5 s to look (localization.search). "
          "Measured, laser loop, paper-fig4 200 s, seeds 0-39: 40 recover at the defaults, "
          "32 without the search, 25 without chaining either",
          "its start distance from the target", "m", 1.5, _join),
    Fault("kidnap-relocate", "a robot is removed at 30-45% of the run and put back "
          "elsewhere (1.35-1.65 m from the target, any heading): its teammates' filters on "
          "it are stale. As for join, it localizes again through its own filter on the "
          "target or through a teammate, turning in place to look when it sees neither. "
          "Measured, seeds 0-39: 40 recover at the defaults, 29 without the search, 14 "
          "without chaining either",
          "time away", "s", 1.0, _kidnap_relocate),
    Fault("short-radio", "radio range cut to a multiple of the splay chord 2R sin(pi/n) "
          "from the start (below 1 the ring cannot close; in the laser loop a robot that "
          "starts out of range of the target never localizes: the default 1.6 reaches the "
          "paper-fig4 starts, 1.2 does not)", "range / splay chord", "ratio", 1.6,
          _short_radio),
    Fault("target-speed", "the target walks a straight line from 30-45% of the run on",
          "target speed / the robots' speed on the circle", "ratio", 0.1, _target_speed,
          tol=0.10),
    Fault("radio-loss", "every radio message is lost with a probability, from the start",
          "loss probability", "probability", 0.3, _radio_loss, needs=("radio.loss",)),
    Fault("radio-delay", "every radio message arrives late, from the start", "latency", "s",
          0.2, _radio_delay, needs=("radio.delay",)),
    Fault("dropout", "laser beams drop out, from the start", "probability a beam drops",
          "probability", 0.1, _dropout, needs=("localization.laser.dropout_prob",),
          laser_only=True),
    Fault("odometry-bias", "every odometry is scaled wrongly, from the start (the filters "
          "do not know it). Measured, laser loop, paper-fig4 200 s: 0.0025 recovers in 40 of "
          "40 seeds, 0.005 in 29 of 40, 0.01 in 75 of 100, 0.02 in 1 of 40; the failures "
          "hold an error just above the 2% band (2.4-2.9% at 0.005), not a loss: on the "
          "circle nothing observes the target's heading, so each robot's estimate of it "
          "drifts by the bias times its turn, and the phase gaps are off by up to about 5 "
          "times the bias after 200 s (docs/architecture.md, section 13)",
          "fractional scale error", "fraction", 0.01, _odometry_bias,
          needs=("localization.odometry.bias",), laser_only=True),
    Fault("clutter", "objects stand 2-4 R from the target, alternately a robot-sized body "
          "without a marker and a marker-like false feature. Measured, laser loop, "
          "paper-fig4 200 s: 1, 2 and 4 objects recover in 4 of 4 seeds each (a silent "
          "robot-like marker carrier instead of the false feature: 3 of 4)",
          "objects", "count", 2, _clutter,
          needs=("world.clutter",), laser_only=True),
    Fault("gain-mismatch", "each robot runs its own planner gains (K_rho, K_phi, Omega "
          "scaled by 1 +- level). Version 1 then settles with phase errors e_i that balance "
          "K_phi e_i = mean(Omega) - Omega_i, so the gaps stay irregular by about "
          "level Omega / K_phi: measured on paper-fig4 (K_phi = 0.1, Omega = 0.06, 6 seeds), "
          "0.05 keeps every gap within 2%, 0.1 fails 2 of 6, 0.2 about half",
          "relative gain spread", "fraction", 0.05, _gain_mismatch,
          needs=("robots.0.planner",)),
)}


def get_fault(name: str) -> Fault:
    """The fault ``name`` (ConfigError otherwise: the nearest known name, or all of them)."""
    if name not in FAULTS:
        close = difflib.get_close_matches(name.lower(), FAULTS, n=1, cutoff=0.6)
        hint = f"did you mean {close[0]}?" if close else f"choose from {', '.join(FAULTS)}"
        raise ConfigError(f"unknown fault {name!r} ({hint})")
    return FAULTS[name]


def check_supported(fault: Fault, base: dict[str, Any]) -> None:
    """Raise a one-line ConfigError when the scenario model rejects a key ``fault`` sets.

    The fault is applied at its default level to a copy of ``base`` and validated; an
    "unknown key" problem on one of ``fault.needs`` (or a parent of it) means the
    simulator does not know the key the fault would set in each run.
    """
    if not fault.needs:
        return
    data = fault.apply(copy.deepcopy(base), np.random.default_rng(0), fault.default).data
    try:
        scenario_from_dict(data, origin="probe")
    except ConfigError as exc:
        text = str(exc)
        for key in fault.needs:
            parts = key.split(".")
            if any(f"unknown key '{'.'.join(parts[:i])}'" in text
                   for i in range(1, len(parts) + 1)):
                raise ConfigError(f"fault {fault.name} sets scenario key "
                                  f"{key.replace('.0.', '[].')} in each run, which this "
                                  "simulator does not know") from None
        raise
