"""A robot's SIL process starved of CPU: it sleeps ``SECONDS`` before planning each step,
so it falls ever further behind the world: ``python sil_slow_robot.py SECONDS
<agent_process arguments>`` (a test's fault)."""

from __future__ import annotations

import sys
import time

from analysis.sil import agent_process, nodes

SECONDS = float(sys.argv.pop(1))
_plan = nodes.CarrierNode.plan


def _slow_plan(self, k, inbox):
    time.sleep(SECONDS)
    return _plan(self, k, inbox)


nodes.CarrierNode.plan = _slow_plan
sys.exit(agent_process.main())
