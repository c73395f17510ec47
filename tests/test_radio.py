"""The radio: range, loss, multi-hop relaying, delay queue, D_p inside D_c."""

from __future__ import annotations

import numpy as np
import pytest

from encircle_core.errors import ConfigError
from encircle_core.sensing import (
    PerceptionSet,
    Radio,
    RadioParams,
    check_dp_inside_dc,
    link_graph,
    reachability,
)

CHAIN = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [10.0, 0.0]])


def test_links_and_components_of_a_chain():
    adj = link_graph(CHAIN, 1.5)
    assert adj.sum() == 6 and np.array_equal(adj, adj.T) and not adj.diagonal().any()
    reach, hops = reachability(adj)
    assert reach[0, 3] and not reach[0, 4] and reach[4, 4]
    assert hops[0, 3] == 3 and np.isinf(hops[0, 4])
    reach1, _ = reachability(adj, multihop=False)
    assert reach1[0, 1] and not reach1[0, 2]


def test_multihop_delivery_and_isolated_robot(rng):
    radio = Radio(RadioParams(comm_range=1.5))
    held = radio.deliver(CHAIN, [f"m{j}" for j in range(5)], rng)
    assert set(held[0]) == {0, 1, 2, 3} and set(held[4]) == {4}
    assert held[3][0].payload == "m0" and held[3][0].sent_step == 0


def test_inactive_robots_neither_send_nor_relay(rng):
    radio = Radio(RadioParams(comm_range=1.5))
    held = radio.deliver(CHAIN, list("abcde"), rng, active=[True, True, False, True, True])
    assert set(held[0]) == {0, 1} and held[2] == {} and set(held[3]) == {3}


def test_hop_delay_and_queue():
    radio = Radio(RadioParams(comm_range=1.5, delay_steps=1, hop_delay_steps=1,
                              hold_steps=10))
    rng = np.random.default_rng(0)
    seen = []
    for step in range(5):
        held = radio.deliver(CHAIN, [(step, j) for j in range(5)], rng)
        seen.append({j: m.sent_step for j, m in held[0].items()})
    # robot 0 hears j (j hops away) 1 + j steps after sending; its own message at once
    assert seen[0] == {0: 0}
    assert seen[2] == {0: 2, 1: 0}
    assert seen[4] == {0: 4, 1: 2, 2: 1, 3: 0}


def test_loss_is_random_only_through_the_generator():
    p = RadioParams(comm_range=1.5, loss_prob=0.3)

    def run(seed):
        radio, rng = Radio(p), np.random.default_rng(seed)
        return [sorted(radio.deliver(CHAIN, list(range(5)), rng)[0]) for _ in range(200)]

    a, b = run(1), run(1)
    assert a == b
    got1 = np.mean([1 in h for h in a])
    assert abs(got1 - 0.7) < 0.08  # one link of probability 0.7
    assert run(2) != a


def test_late_old_messages_do_not_replace_newer_ones():
    radio = Radio(RadioParams(comm_range=5.0, jitter_steps=3, hold_steps=100))
    rng = np.random.default_rng(3)
    pos = np.array([[0.0, 0.0], [1.0, 0.0]])
    last = -1
    for step in range(40):
        held = radio.deliver(pos, [step, step], rng)
        if 1 in held[0]:
            assert held[0][1].sent_step >= last
            last = held[0][1].sent_step
            assert held[0][1].arrival_step - held[0][1].sent_step <= 3
    assert last > 30


def test_dp_inside_dc_check():
    dp = PerceptionSet(radius=2.0)
    check_dp_inside_dc(dp, RadioParams(comm_range=3.0), marker_offset=0.05)
    with pytest.raises(ConfigError, match="D_p must be inside D_c"):
        check_dp_inside_dc(dp, RadioParams(comm_range=2.02), marker_offset=0.05)


@pytest.mark.parametrize("kw", [{"comm_range": 0.0}, {"loss_prob": 1.0},
                                {"delay_steps": -1}, {"hold_steps": 0}])
def test_bad_parameters(kw):
    with pytest.raises(ConfigError, match=f"RadioParams.{next(iter(kw))}: "):
        RadioParams(**kw)
