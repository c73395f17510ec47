"""The one conversion of the runtime's planner gains to the proofs' :class:`Gains`.

``encircle_core`` never imports ``proofs``, so the adapter lives here, in ``analysis``,
the layer that uses both.
"""

from __future__ import annotations

from encircle_core.control.exosystems import PlannerGains
from proofs.lyapunov import ring

__all__ = ["proof_gains"]


def proof_gains(gains: PlannerGains, *, K_phi: float | None = None) -> ring.Gains:
    """``gains`` as :class:`proofs.lyapunov.ring.Gains`, the matrices' parameters.

    A key the planner's version does not use (``Omega`` outside Version 1, ``s`` outside
    Version 2, ``K_Omega`` outside Version 3; ``None`` in :class:`PlannerGains`) takes
    ``ring.Gains``'s own default: no matrix of that version reads it (a test holds the
    error dynamics unchanged when it varies). ``K_phi`` replaces the team's phase gain
    (a robot running its own).
    """
    default = ring.Gains()
    values = {name: getattr(gains, name) for name in ("Omega", "s", "K_Omega")}
    return ring.Gains(K_phi=float(gains.K_phi if K_phi is None else K_phi),
                      **{name: getattr(default, name) if value is None else float(value)
                         for name, value in values.items()})
