"""The SIL's lockstep loop in one process, without the middleware: the same world and
nodes exchanging the same encoded payloads by function calls (docs/architecture.md,
"Software in the loop"). The processes over Zenoh must give its numbers exactly, and so
must ``ec.simulate``, whose sensors report what the payloads carry (float32 scan ranges,
the odometry as a twist over ``dt``)."""

from __future__ import annotations

import encircle_core as ec
from analysis.sil import codec
from analysis.sil.nodes import CarrierNode
from analysis.sil.world import WorldModel

__all__ = ["run_in_process"]


def run_in_process(scenario: ec.Scenario) -> ec.Run:
    """The lockstep run of ``scenario`` with every node in this process."""
    world = WorldModel(scenario)
    beams = world.sensors.params.laser.n_beams
    dt, dt_ns = scenario.dt, world.dt_ns
    nodes = {cid: CarrierNode(scenario, cid) for cid in [*world.ids, ec.TARGET]}
    for k in range(world.steps + 1):
        clock, messages = world.begin(k)
        wire = dict(messages)
        sent = {}
        for cid in [*clock.active, ec.TARGET]:
            node = nodes[cid]
            node.tick(clock)
            scan = wire.get(codec.key(cid, "scan"))
            odom = wire.get(codec.key(cid, "odom")) if node.expects_odometry(k) else None
            sent[cid] = node.sense(k, None if scan is None else
                                   codec.decode_scan(scan, dt_ns, beams)[1],
                                   None if odom is None else
                                   codec.decode_odometry(odom, dt_ns, dt)[1])
        for cid in world.ids:
            if cid not in clock.active:
                nodes[cid].tick(clock)
        heard = [codec.decode_broadcast(sent[c], codec.key(c, "radio/broadcast"))[1]
                 for c in [*clock.active, ec.TARGET]]
        phases = {}
        for rid in clock.active:
            inbox = [b for b in heard if b.sender != rid]
            _, _, phases[rid] = codec.decode_phase(nodes[rid].plan(k, inbox),
                                                   codec.key(rid, "radio/phase"))
        reports = {}
        for rid in clock.active:
            _, report = nodes[rid].act(k, {j: p for j, p in phases.items() if j != rid})
            reports[rid] = codec.decode_report(report, codec.key(rid, "agent_state"))
        world.finish(k, reports)
    return world.run()
