"""A robot's SIL process that kills itself with SIGKILL when it is about to act at a given
step: ``python sil_kill_at.py STEP <agent_process arguments>`` (a test's fault)."""

from __future__ import annotations

import os
import signal
import sys

from analysis.sil import agent_process, nodes

STEP = int(sys.argv.pop(1))
_act = nodes.CarrierNode.act


def _act_or_die(self, k, phases):
    if k == STEP:
        os.kill(os.getpid(), signal.SIGKILL)
    return _act(self, k, phases)


nodes.CarrierNode.act = _act_or_die
sys.exit(agent_process.main())
