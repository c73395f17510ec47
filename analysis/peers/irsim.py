"""Our robots' on-board software driven by IR-SIM, a peer simulator: IR-SIM moves the
diff-drive robots and casts its own 2-D lidar; our detector, mutual localizer and
controller (the laser loop of :mod:`encircle_core.sim.simulate`) read its ranges and
command its wheels. Choices and measurements: docs/architecture.md ("Peer simulator
(IR-SIM)").
"""

from __future__ import annotations

import contextlib
import io
import tempfile
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import yaml
from numpy.typing import NDArray

from encircle_core.errors import ConfigError, SimulationError
from encircle_core.sim.agent import TARGET, AgentParams
from encircle_core.sim.run import Run
from encircle_core.sim.scenario import Scenario
from encircle_core.sim.strategies import TeamLocalization

__all__ = ["IrsimWorld", "IrsimLocalization", "PeerRun", "peer_problems", "prepare_irsim",
           "run_irsim", "run_prepared", "without_events", "TOLERANCE"]

#: The relative tolerance of every Fig. 5 quantity the peer run is judged by (the ideal
#: runs' band, :data:`encircle_core.sim.metrics_verdict.TOLERANCES`).
TOLERANCE = {"target_distance": 0.02, "consecutive_distance": 0.02, "angular_speed": 0.02}


def _irsim() -> Any:
    """The ``irsim`` package, imported quietly (at import it tries the GUI backends and
    prints each failure; it settles on Agg without a display)."""
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            import irsim
    except ImportError as exc:
        raise ConfigError("the IR-SIM peer needs the 'peers' extra: "
                          'pip install "encircle[peers]"') from exc
    return irsim


def peer_problems(scenario: Scenario) -> list[str]:
    """What the adapter does not model in ``scenario`` (empty: it runs): events, robots
    inactive at the start, a silent or moving target."""
    out = []
    if scenario.events:
        out.append(f"{len(scenario.events)} events: the IR-SIM peer runs a fixed team "
                   "(drop them, e.g. without_events)")
    if any(not r.active for r in scenario.robots):
        out.append("robots inactive at the start: the IR-SIM peer runs a fixed team")
    if not scenario.target.cooperating:
        out.append("a silent target: the IR-SIM peer runs a cooperating target")
    if scenario.target.waypoints:
        out.append("a moving target: the IR-SIM peer runs a stationary target")
    return out


def without_events(scenario: Scenario) -> Scenario:
    """``scenario`` with no events and only the robots active at its start."""
    robots = [{"id": r.id, "pose": list(r.pose), "active": True}
              for r in scenario.robots if r.active]
    return scenario.replace(events=[], robots=robots)


class IrsimWorld:
    """An IR-SIM world of our robots and target: each a diff-drive carrier whose body is
    its marker (the 2-D section of the cardboard square, mounted in its laser's blind
    rear as in :mod:`encircle_core.sensing.scene`) and which carries IR-SIM's ``lidar2d``
    set up as our laser. Objects 0..N-1 are the robots, N the target.

    Parameters
    ----------
    scenario
        Robots, target, robot and ``dt`` (IR-SIM's step time).
    params
        Laser and marker geometry.
    seed
        IR-SIM's generator (its lidar noise).
    """

    def __init__(self, scenario: Scenario, params: AgentParams, seed: int) -> None:
        irsim = _irsim()
        self.params = params
        self.n = len(scenario.robots)
        world = self._world(scenario, params)
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "world.yaml"
            path.write_text(yaml.safe_dump(world))
            with contextlib.redirect_stdout(io.StringIO()):
                self.env = irsim.make(str(path), display=False, headless=True, seed=seed,
                                      log_level="WARNING")
        self.objects = list(self.env.robot_list)
        if len(self.objects) != self.n + 1 or abs(self.env.step_time - scenario.dt) > 1e-12:
            raise ConfigError(f"IR-SIM built {len(self.objects)} robots at step "
                              f"{self.env.step_time} s, not {self.n + 1} at {scenario.dt} s")
        # IR-SIM ticks an object's sensors at every step (20 Hz here); the lidars are
        # taken off that list and cast at the laser's own rate, by scan()
        self.lidars = [obj.lidar for obj in self.objects]
        for obj in self.objects:
            obj.sensors = [s for s in obj.sensors if s is not obj.lidar]

    @staticmethod
    def _world(scenario: Scenario, params: AgentParams) -> dict[str, Any]:
        """The IR-SIM world file (as a mapping)."""
        las, mk, rob = params.laser, params.marker, scenario.robot.params
        hx, hy = mk.thickness / 2, mk.width / 2
        c, s = np.cos(mk.yaw), np.sin(mk.yaw)
        body = [[float(mk.offset + c * sx * hx - s * sy * hy), float(s * sx * hx + c * sy * hy)]
                for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
        lidar = {"name": "lidar2d", "range_min": float(las.min_range),
                 "range_max": float(las.max_range), "angle_range": float(las.fov),
                 "number": int(las.n_beams), "scan_time": float(las.period),
                 "noise": bool(las.range_sigma > 0), "std": float(las.range_sigma)}
        v_max = float(rob.max_wheel_speed)
        w_max = 2.0 * v_max / float(rob.wheel_base)
        tx, ty = scenario.target_position(0.0)
        poses = [list(map(float, r.pose)) for r in scenario.robots] + [[tx, ty, 0.0]]
        carriers = [{"number": 1, "kinematics": {"name": "diff"},
                     "shape": {"name": "polygon", "vertices": body},
                     "state": pose, "vel_max": [v_max, w_max], "vel_min": [-v_max, -w_max],
                     "acce": [1e9, 1e9], "sensors": [dict(lidar)]} for pose in poses]
        xs = [p[0] for p in poses]
        ys = [p[1] for p in poses]
        margin = 3.0
        return {"world": {"width": max(xs) - min(xs) + 2 * margin,
                          "height": max(ys) - min(ys) + 2 * margin,
                          "offset": [min(xs) - margin, min(ys) - margin],
                          "step_time": float(scenario.dt), "sample_time": float(scenario.dt),
                          "collision_mode": "unobstructed"},
                "robot": carriers}

    def poses(self) -> NDArray[np.float64]:
        """``(N + 1, 3)`` IR-SIM's poses of the robots and the target."""
        return np.array([obj.state[:3, 0] for obj in self.objects], dtype=float)

    def move(self, pose: NDArray[np.float64], v: NDArray[np.float64],
             omega: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
        """One IR-SIM step with the robots' commands (the target stands); the robots' new
        poses. ``pose`` is what the loop holds: IR-SIM's own, checked."""
        held = self.poses()[:self.n]
        if pose.shape != held.shape or not np.allclose(pose, held, rtol=0, atol=1e-12):
            raise SimulationError("the loop's robots are not IR-SIM's (a join or a kidnap?)")
        actions = [np.array([[vi], [wi]]) for vi, wi in zip(v, omega, strict=True)]
        self.env.step(actions + [np.zeros((2, 1))], action_id=list(range(self.n + 1)))
        return self.poses()[:self.n]

    def scan(self) -> NDArray[np.float64]:
        """``(N + 1, B)`` every carrier's lidar cast now (IR-SIM's ``Lidar2D.step`` on its
        geometry tree, as its own sensor step does), in our convention
        (:mod:`encircle_core.sensing.laser`): a valid return as read, ``inf`` for no
        return within range (IR-SIM reads ``range_max``), ``nan`` for a return closer
        than ``range_min`` (IR-SIM reads ``range_min``)."""
        self.env.build_tree()
        out = np.empty((len(self.lidars), self.params.laser.n_beams))
        for row, lidar, obj in zip(out, self.lidars, self.objects, strict=True):
            lidar.step(obj.state[0:3])
            scan = lidar.get_scan()
            r, ok = np.asarray(scan["ranges"], dtype=float), np.asarray(scan["valid"])
            row[:] = np.where(ok, r, np.where(r >= lidar.range_max, np.inf, np.nan))
        return out


class IrsimLocalization(TeamLocalization):
    """Our robots' agents (``ec.Agent``, batched by :class:`~encircle_core.sim.team.Team`)
    with IR-SIM's lidar for their ray caster: at each scan every carrier's IR-SIM ranges
    go to ``Team.read_scans``, which hands each agent its own scan (detector, then its
    mutual localizer); the odometry is IR-SIM's true motion with our noise model."""

    def __init__(self, scenario: Scenario, ids: list[int], params: AgentParams,
                 rng: np.random.Generator, world: IrsimWorld) -> None:
        super().__init__(scenario, ids, params, rng)
        self.world = world

    def scan(self, carriers: list[int], poses: NDArray[np.float64],
             silent: NDArray[np.float64] | None) -> None:
        expected = self.ids + [TARGET]
        if carriers != expected or not np.allclose(poses[:, :2], self.world.poses()[:, :2],
                                                   rtol=0, atol=1e-12):
            raise SimulationError("the scanning carriers are not IR-SIM's robots and target")
        self.agents.read_scans(carriers, self.world.scan())


class PeerRun(NamedTuple):
    """What :func:`run_irsim` runs, kept by a caller that inspects it afterwards."""

    scenario: Scenario
    world: IrsimWorld
    localization: IrsimLocalization
    rng: np.random.Generator


def prepare_irsim(scenario: Scenario | str, *, duration: float | None = None,
                  seed: int | None = None) -> PeerRun:
    """The IR-SIM world and our strategy for ``scenario`` (not run yet).

    Raises
    ------
    ConfigError
        One line per thing the adapter does not model (:func:`peer_problems`), a bad
        duration or seed, or the ``peers`` extra missing.
    """
    from encircle_core.sim.run_arguments import check_run_arguments
    from encircle_core.sim.sensing_config import agent_params
    from encircle_core.sim.simulate import BACKENDS, LOCALIZATION_MODES

    scenario, seed, T = check_run_arguments(scenario, localization="laser", seed=seed,
                                            duration=duration, backend="reference",
                                            modes=LOCALIZATION_MODES, backends=BACKENDS)
    scenario = scenario.replace(duration=T, seed=seed)
    if problems := peer_problems(scenario):
        raise ConfigError("\n".join(problems))
    params = agent_params(scenario.localization)
    rng = np.random.default_rng(seed)
    world = IrsimWorld(scenario, params, seed)
    ids = [r.id for r in scenario.robots]
    return PeerRun(scenario, world, IrsimLocalization(scenario, ids, params, rng, world), rng)


def run_prepared(peer: PeerRun) -> Run:
    """Run ``peer`` through our loop and judge the Fig. 5 windows at :data:`TOLERANCE`."""
    from encircle_core.sim.simulate import run_strategy

    run = run_strategy(peer.scenario, peer.localization, peer.rng, peer.world.move)
    run.judge(TOLERANCE)
    return run


def run_irsim(scenario: Scenario | str, *, duration: float | None = None,
              seed: int | None = None) -> Run:
    """Run ``scenario`` with IR-SIM as the world (module notes) and judge the Fig. 5
    windows at :data:`TOLERANCE` (errors: :func:`prepare_irsim`)."""
    return run_prepared(prepare_irsim(scenario, duration=duration, seed=seed))
