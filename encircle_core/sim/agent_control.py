"""One robot's encirclement controller as its own state: the exosystem (rho^r, phi^r,
Omega^r), the DFL's xi, and what it broadcasts of them
(:class:`~encircle_core.sim.messages.PhaseMessage`).

It runs :func:`~encircle_core.control.controller.control_step` for its robot alone
(n = 1), with the ring and the neighbours' phase rates computed from the phases it holds
(its own and the teammates' it hears): with the ideal radio every robot of a connected
component holds the same phases, so each computes the same ring and the same rates as
the loop's batch over all robots (:mod:`encircle_core.sim.simulate`), and the numbers are
the same. Neighbours' rates use the neighbours' phase gains (``K_phi``, ``Omega``), which
their phase messages carry: robots may run their own (``robots[].planner``).
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from encircle_core.control.controller import ControllerState, control_step
from encircle_core.control.dfl import TrackerGains, init_xi
from encircle_core.control.exosystems import PlannerGains, phase_rates, planner_rates
from encircle_core.control.flatness import flat_map
from encircle_core.control.ordering import RingNeighbours, ring_neighbours
from encircle_core.control.unicycle import RobotParams
from encircle_core.sim.messages import STOP, Command, PhaseMessage

__all__ = ["RobotController"]


class RobotController:
    """The exosystem and tracker of robot ``rid`` (see the module notes)."""

    def __init__(self, rid: int, gains: PlannerGains, tracker: TrackerGains,
                 robot: RobotParams, dt: float, forcing: float = 0.0) -> None:
        self.id = rid
        self.gains = gains
        self.tracker = tracker
        self.robot = robot
        self.dt = dt
        self.forcing = float(forcing)
        self.state: ControllerState | None = None
        self._fresh = False
        #: its own phase gains, as its messages carry them
        self._K_phi = _own(gains.K_phi)
        self._Omega = None if gains.Omega is None else _own(gains.Omega)

    def start(self, polar: NDArray[np.float64]) -> None:
        """Start the exosystem at the belief ``polar = (rho, gamma, phi)``: ``rho^r = rho``,
        ``phi^r = phi``, ``Omega^r = 0``; xi follows at the first :meth:`act`, from the
        ring of that step."""
        z = np.zeros(1)
        self.state = ControllerState(polar[None, 0].copy(), polar[None, 2].copy(), z, z.copy())
        self._fresh = True

    def stop(self) -> None:
        """No belief: the exosystem stops (it restarts at the next belief)."""
        self.state = None

    def message(self) -> PhaseMessage | None:
        """What it broadcasts this step (None before its exosystem runs)."""
        if self.state is None:
            return None
        return PhaseMessage(self.id, float(self.state.phi_r[0]), float(self.state.Omega_r[0]),
                            self.forcing, self._K_phi, self._Omega)

    def _ring_gains(self, held: Sequence[PhaseMessage]) -> PlannerGains:
        """Its gains, with the phase gains of ``held`` (in their order) as per-robot
        arrays when some sender's differ from its own (a message without them: its own)."""
        kp = [self._K_phi if m.K_phi is None else m.K_phi for m in held]
        om = [self._Omega if m.Omega is None else m.Omega for m in held]
        if all(k == self._K_phi for k in kp) and all(o == self._Omega for o in om):
            return self.gains
        new = copy.copy(self.gains)
        object.__setattr__(new, "K_phi", np.array(kp, dtype=float))
        if self._Omega is not None:
            object.__setattr__(new, "Omega", np.array(om, dtype=float))
        return new

    def _ring(self, phases: Sequence[PhaseMessage]
              ) -> tuple[RingNeighbours, tuple[NDArray[np.float64], NDArray[np.float64]]]:
        """Its own ring row and its neighbours' phase rates, from the phases it holds."""
        held = sorted([m for m in phases if m.sender != self.id] + [self.message()],
                      key=lambda m: m.sender)
        a = [m.sender for m in held].index(self.id)
        nb = ring_neighbours(np.array([m.phase for m in held]))
        dphi, _ = phase_rates(nb, np.array([m.Omega_r for m in held]),
                              np.array([m.forcing for m in held]), self._ring_gains(held))
        own = RingNeighbours(np.zeros(1, dtype=np.intp), np.zeros(1, dtype=np.intp),
                             nb.gap_ahead[a:a + 1], nb.gap_behind[a:a + 1])
        return own, (dphi[nb.succ[a:a + 1]], dphi[nb.pred[a:a + 1]])

    def act(self, pose: NDArray[np.float64], phases: Sequence[PhaseMessage]) -> Command:
        """One control period from the belief ``pose (3,)`` (own pose in the target
        frame) and the teammates' phases heard; the state advances."""
        if self.state is None:
            return STOP
        nb, dphi = self._ring(phases)
        forcing = np.array([self.forcing])
        st = self.state
        if self._fresh:  # the DFL's xi at the reference speed of this ring
            r = planner_rates(st.rho_r, nb, st.Omega_r, forcing, self.gains, dphi)
            ref = flat_map(st.rho_r, r.drho, r.ddrho, st.phi_r, r.dphi, r.ddphi)
            st = self.state = st._replace(xi=init_xi(ref.v, self.tracker))
            self._fresh = False
        out = control_step(st, pose[None, :], nb, forcing, self.gains, self.tracker,
                           self.robot, self.dt, dphi)
        self.state = out.next_state
        return Command(float(out.v[0]), float(out.omega[0]))


def _own(gain: float | NDArray[np.float64]) -> float:
    """A robot's own gain: the team's scalar, or its entry of a per-robot ``(1,)``."""
    return float(np.asarray(gain, dtype=float).reshape(-1)[0])
