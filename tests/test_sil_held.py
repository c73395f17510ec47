"""The messages a SIL robot takes from its teammates for a step: that step's in lockstep,
in real time the newest of that step or before (never one of a later step)."""

from __future__ import annotations

from analysis.sil.agent_process import Held


def _held() -> Held:
    held = Held()
    for k in (3, 5, 8):
        held.keep(k, 1, f"robot 1 at {k}")
    held.keep(9, -1, "target at 9")
    return held


def test_lockstep_takes_the_messages_of_the_step_only() -> None:
    held = _held()
    assert held.of_step(5) == {1: "robot 1 at 5"}
    assert held.of_step(6) == {}
    assert held.of_step(9) == {-1: "target at 9"}


def test_real_time_takes_the_newest_of_the_step_or_before_not_a_later_one() -> None:
    held = _held()
    assert held.newest_until(2) == {}
    assert held.newest_until(6) == {1: "robot 1 at 5"}
    assert held.newest_until(8) == {1: "robot 1 at 8"}
    assert held.newest_until(12) == {1: "robot 1 at 8", -1: "target at 9"}


def test_forgetting_keeps_the_newest_older_message_of_each_sender() -> None:
    held = _held()
    held.forget_before(7)
    assert held.by_sender[1] == {5: "robot 1 at 5", 8: "robot 1 at 8"}
    assert held.newest_until(7) == {1: "robot 1 at 5"}
    held.forget_before(10)
    assert held.by_sender == {1: {8: "robot 1 at 8"}, -1: {9: "target at 9"}}


def test_a_later_message_of_the_same_step_replaces_the_first() -> None:
    held = _held()
    held.keep(5, 1, "robot 1 at 5, again")
    assert held.newest_until(6) == {1: "robot 1 at 5, again"}
