"""What one SIL process runs between the wire and the on-board software: a robot's
``ec.Agent`` or the cooperating target's ``ec.Carrier``, given decoded messages, returning
encoded ones (docs/architecture.md, "Software in the loop").

The node keeps no clock of its own: the world's step says who takes part. A robot that is
not taking part has no software; when it takes part again (a join, a rejoin after a
kidnap) it starts a fresh agent, as the simulation loop does, and reads no odometry at its
first step.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

import encircle_core as ec
from analysis.sil import codec
from encircle_core.control.geometry import polar_of_pose

__all__ = ["CarrierNode"]


class CarrierNode:
    """Carrier ``cid``'s software in ``scenario`` (a robot's agent, or the target's
    carrier for :data:`ec.TARGET`)."""

    def __init__(self, scenario: ec.Scenario, cid: int) -> None:
        self.scenario = scenario
        self.cid = cid
        self.dt_ns = int(round(scenario.dt * 1e9))
        self.software: ec.Agent | ec.Carrier | None = None
        self.fresh = False

    def tick(self, clock: codec.StepClock) -> bool:
        """Take the world's step: whether this carrier takes part (the target always)."""
        on = self.cid == ec.TARGET or self.cid in clock.active
        if not on:
            self.software = None
        elif self.software is None:
            make = ec.Carrier if self.cid == ec.TARGET else ec.Agent
            self.software = make.from_scenario(self.scenario, self.cid)
            self.fresh = True
        else:
            self.fresh = False
        return on

    def expects_odometry(self, k: int) -> bool:
        """Whether the world sends odometry at step ``k`` (it took part in step k-1)."""
        return k > 0 and not self.fresh

    def sense(self, k: int, scan: NDArray[np.float64] | None,
              odometry: tuple[float, ...] | None) -> bytes:
        """Round 1: read the scan and odometry of step ``k``; the broadcast's payload."""
        if self.software is None:
            raise RuntimeError(f"{codec.carrier_name(self.cid)} takes no part this step")
        sent = self.software.sense(k * self.scenario.dt, scan, odometry)
        return codec.encode_broadcast(k, self.dt_ns, sent)

    def plan(self, k: int, inbox: Sequence[ec.Broadcast]) -> bytes:
        """Round 2 (robots): localize with the broadcasts heard; the phase's payload."""
        agent = self._agent()
        return codec.encode_phase(k, self.dt_ns, self.cid, agent.plan(inbox))

    def act(self, k: int, phases: Mapping[int, ec.PhaseMessage | None]
            ) -> tuple[bytes, bytes]:
        """Round 3 (robots): the wheel command from the phases heard; the ``Twist`` and
        the telemetry payloads."""
        agent = self._agent()
        st = agent.controller.state if agent.controller is not None else None
        reference = (float("nan"),) * 3 if st is None or agent.belief is None else (
            float(st.rho_r[0]), float(st.phi_r[0]), float(st.Omega_r[0]))
        polar = None if agent.belief is None else polar_of_pose(agent.belief[None, :])[0]
        command = agent.act(list(phases.values()))
        report = codec.AgentReport(k, self.cid, polar, reference, (command.v, command.omega),
                                   agent.hypotheses())
        return (codec.encode_twist(command.v, command.omega),
                codec.encode_report(report, self.dt_ns))

    def _agent(self) -> ec.Agent:
        if not isinstance(self.software, ec.Agent):
            raise RuntimeError(f"{codec.carrier_name(self.cid)} has no agent this step")
        return self.software

