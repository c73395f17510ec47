"""The SIL world: the true poses, the events, every carrier's laser and odometry
(``ec.SensorWorld``, in the simulation loop's order), the unicycles and the recorder of
``run.npz`` (docs/architecture.md, "Software in the loop").

Per lockstep step ``k``: :meth:`WorldModel.begin` applies the events due, draws the scans
and returns the messages to publish (scans, the odometry of the last period, the step);
:meth:`WorldModel.finish` records the robots' reports, moves the robots by their commands
and draws the odometry of the period. A robot whose software is lost is removed at the
next step (:meth:`WorldModel.lose`), a kidnap for everyone else.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

import encircle_core as ec
from analysis.sil import codec
from encircle_core.control.geometry import wrap_angle
from encircle_core.localization.se2 import compose3
from encircle_core.sim.agent import reading_of_twist
from encircle_core.sim.estimation_metrics import localization_metrics
from encircle_core.sim.runfile import empty_arrays
from encircle_core.sim.scenario import event_record, pop_due_events

__all__ = ["WorldModel"]


class WorldModel:
    """The world of ``scenario`` (a cooperating target, the ideal radio)."""

    def __init__(self, scenario: ec.Scenario) -> None:
        self.scenario = sc = scenario
        self.sensors = ec.SensorWorld(sc)
        self.ids = [r.id for r in sc.robots]
        self.dt_ns = int(round(sc.dt * 1e9))
        self.steps = int(round(sc.duration / sc.dt))
        self.pose = np.full((len(self.ids), 3), np.nan)
        self.active = np.zeros(len(self.ids), dtype=bool)
        for c, r in enumerate(sc.robots):
            if r.active:
                self.pose[c], self.active[c] = r.pose, True
        self.pending = sorted(sc.events, key=lambda e: e.time)
        self.lost: list[int] = []
        self.removed: set[int] = set()
        self.back: list[int] = []
        self.happened: list[dict[str, Any]] = []
        self.out = empty_arrays(self.steps, sc.record_every, sc.dt, len(self.ids))
        self.recorded = set(range(0, self.steps + 1, sc.record_every))
        self.odometric: dict[int, tuple[float, float, float]] = {}
        self.twists: dict[int, np.ndarray] = {}
        self.carriers: list[int] = []
        self._was: set[int] = set()
        self._poses = np.zeros((0, 3))
        self._on = np.zeros(0, dtype=np.intp)

    def _target(self, k: int) -> np.ndarray:
        return np.array([*self.scenario.target_position(k * self.scenario.dt), 0.0])

    def lose(self, rid: int) -> None:
        """Robot ``rid``'s software stopped answering: it leaves at the next step."""
        if rid not in self.lost:
            self.lost.append(rid)

    def restarted(self, rid: int) -> None:
        """Robot ``rid``'s software is back after a loss: it rejoins at the next step, at
        its scenario pose (as a join event places a robot)."""
        if rid in self.removed and rid not in self.back:
            self.back.append(rid)

    def _events(self, k: int) -> None:
        t = k * self.scenario.dt
        for ev in pop_due_events(self.pending, t):
            c = self.ids.index(ev.robot)
            if ev.kind == "join":
                self.pose[c] = self.scenario.robots[c].pose if ev.pose is None else ev.pose
                self.active[c] = True
            else:
                self.active[c], self.pose[c] = False, np.nan
            self.happened.append(event_record(ev, t))
        for rid in self.lost:
            c = self.ids.index(rid)
            if self.active[c]:
                self.active[c], self.pose[c] = False, np.nan
                self.removed.add(rid)
                self.happened.append({"time": round(t, 9), "kind": "kidnap", "robot": rid,
                                      "scheduled": None, "cause": "software lost"})
        self.lost.clear()
        for rid in self.back:
            c = self.ids.index(rid)
            self.removed.discard(rid)
            self.pose[c], self.active[c] = self.scenario.robots[c].pose, True
            self.happened.append({"time": round(t, 9), "kind": "join", "robot": rid,
                                  "scheduled": None, "cause": "software restarted"})
        self.back.clear()

    def begin(self, k: int) -> tuple[codec.StepClock, list[tuple[str, bytes]]]:
        """Step ``k`` starts: its clock and the messages to publish before it."""
        self._events(k)
        on = np.flatnonzero(self.active)
        robots = [self.ids[c] for c in on]
        carriers = [*robots, ec.TARGET]
        poses = np.vstack([self.pose[on], self._target(k)])
        scans = self.sensors.scans(k, poses)
        out: list[tuple[str, bytes]] = []
        laser = self.sensors.params.laser
        for n, cid in enumerate(carriers):
            if scans is not None:
                out.append((codec.key(cid, "scan"),
                            codec.encode_scan(k, self.dt_ns, cid, scans[n], laser)))
            if cid in self.twists:
                out.append((codec.key(cid, "odom"), codec.encode_odometry(
                    k, self.dt_ns, cid, np.array(self.odometric[cid]), self.twists[cid])))
        self.carriers, self._poses, self._on = carriers, poses, on
        clock = codec.StepClock(k, tuple(robots), False)
        out.append((codec.STEP_KEY, codec.encode_step(clock, self.dt_ns)))
        return clock, out

    def finish(self, k: int, reports: Mapping[int, codec.AgentReport]) -> None:
        """Record step ``k`` from the robots' ``reports`` (a robot without one stands
        still), move the robots, draw the odometry of the period."""
        on, n = self._on, len(self.ids)
        v, omega = np.zeros(n), np.zeros(n)
        for c in on:
            rep = reports.get(self.ids[c])
            if rep is not None:
                v[c], omega[c] = rep.command
        if k in self.recorded:
            self._record(k, reports, v, omega)
        if k == self.steps:
            return
        self.pose[on] = ec.unicycle_step(self.pose[on], v[on], omega[on], self.scenario.dt)
        after = np.vstack([self.pose[on], self._target(k + 1)])
        twists = self.sensors.twists(self._poses, after)
        self.twists = dict(zip(self.carriers, twists, strict=True))
        readings = reading_of_twist(twists, self.scenario.dt)
        for cid, u in zip(self.carriers, readings.tolist(), strict=True):
            start = self.odometric.get(cid, (0.0, 0.0, 0.0)) if cid in self._was else \
                (0.0, 0.0, 0.0)
            self.odometric[cid] = compose3(start, tuple(u))
        self._was = set(self.carriers)

    def _record(self, k: int, reports: Mapping[int, codec.AgentReport], v: np.ndarray,
                omega: np.ndarray) -> None:
        s, o, on = k // self.scenario.record_every, self.out, self._on
        o["pose"][s], o["active"][s] = self.pose, self.active
        o["target"][s] = self._poses[-1, :2]
        o["cmd"][s, on, 0], o["cmd"][s, on, 1] = v[on], omega[on]
        for c in on:
            rep = reports.get(self.ids[c])
            if rep is None:
                continue
            o["hypotheses"][s, c] = rep.hypotheses
            if rep.polar is not None:
                o["est_polar"][s, c] = rep.polar
                o["ref"][s, c] = rep.reference[0], wrap_angle(rep.reference[1])
                o["Omega_r"][s, c] = rep.reference[2]

    def run(self) -> ec.Run:
        """The recorded run (metrics and verdict as ``ec.simulate`` gives a laser run;
        the localization metrics without the dominance counts, which need the truth of
        every filter)."""
        from encircle_core.sim.metrics import run_metrics

        sc = self.scenario
        forcing = np.array([sc.planner.forcing.get(rid, 0.0) for rid in self.ids])
        run = ec.Run(sc, sc.seed, "laser", self.ids, forcing, self.out, self.happened)
        run.metrics = run_metrics(run)
        run.metrics["localization"] = localization_metrics(run,
                                                           run.metrics["window_seconds"])
        run.judge()
        return run
