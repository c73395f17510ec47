"""The radio of the loop: the channel's loss, bursts, delay and timeout, and what they do
to the ring (the phases each robot holds) in the ideal loop."""

from __future__ import annotations

import numpy as np
import pytest

from encircle_core.errors import ConfigError
from encircle_core.sensing.radio import Channel, ChannelParams
from encircle_core.sim.scenario import load_scenario
from encircle_core.sim.simulate import simulate

ALL = ~np.eye(3, dtype=bool)


def _run(params, steps=2000, seed=0, reach=ALL):
    ch, rng = Channel(3, params), np.random.default_rng(seed)
    return [ch.step(k, reach, rng) for k in range(steps)]


def test_delay_and_timeout():
    out = _run(ChannelParams(delay_steps=3, timeout_steps=0), steps=6)
    assert out[2][0][0, 1] == -1 and not out[2][1][0, 1]       # nothing yet
    assert out[3][0][0, 1] == 0 and out[5][0][0, 1] == 2       # 3 steps late, in order
    assert out[5][1].all() and (np.diag(out[5][0]) == 5).all()  # own state: now
    ch, rng = Channel(2, ChannelParams(timeout_steps=2)), np.random.default_rng(0)
    ch.step(0, ~np.eye(2, dtype=bool), rng)
    heard = [ch.step(k, np.zeros((2, 2), bool), rng)[1][0, 1] for k in range(1, 5)]
    assert heard == [True, True, False, False]                 # forgotten after 2 steps


@pytest.mark.slow
def test_loss_rate_and_determinism():
    a = _run(ChannelParams(loss=0.3))
    b = _run(ChannelParams(loss=0.3))
    c = _run(ChannelParams(loss=0.3), seed=1)
    got = np.array([h[0, 1] == k for k, (h, _) in enumerate(a)])
    assert abs(got.mean() - 0.7) < 0.03
    assert all(np.array_equal(x[0], y[0]) for x, y in zip(a, b, strict=True))
    assert not all(np.array_equal(x[0], y[0]) for x, y in zip(a, c, strict=True))
    none = _run(ChannelParams(loss=0.3), reach=np.zeros((3, 3), bool))
    assert (none[-1][0][~np.eye(3, dtype=bool)] == -1).all()   # out of reach: nothing


@pytest.mark.slow
def test_gilbert_elliott_bursts():
    """Same mean loss, longer runs of losses than independent draws."""
    g2b, b2g, bad = 0.02, 0.1, 0.9
    pi_bad = g2b / (g2b + b2g)
    mean = 0.1 * (1 - pi_bad) + bad * pi_bad
    burst = _run(ChannelParams(loss=0.1, burst=(g2b, b2g, bad)), steps=20000)
    indep = _run(ChannelParams(loss=mean), steps=20000)

    def stats(out):
        lost = np.array([h[0, 1] != k for k, (h, _) in enumerate(out)])
        runs = np.diff(np.flatnonzero(np.diff(np.r_[0, lost.astype(int), 0])))[::2]
        return lost.mean(), runs.mean()

    (lb, rb), (li, ri) = stats(burst), stats(indep)
    assert abs(lb - mean) < 0.03 and abs(li - mean) < 0.03
    assert rb > 1.6 * ri  # measured 2.4 against 1.3


@pytest.mark.parametrize("kw", [{"loss": 1.0}, {"loss": -0.1}, {"delay_steps": -1}])
def test_bad_channel_parameters(kw):
    with pytest.raises(ConfigError, match=f"ChannelParams.{next(iter(kw))}: "):
        ChannelParams(**kw)


def _fig4(**radio):
    sc = load_scenario("paper-fig4")
    return sc.replace(radio={**sc.radio.model_dump(), **radio}, duration=160.0, events=[],
                      robots=[r.model_dump() for r in sc.robots if r.active])


def _speed_err(run):
    w = run.metrics["windows"][-1]
    return w["angular_speed_max_rel_err"], w["consecutive_distance_max_rel_err"]


@pytest.mark.slow
def test_delay_slows_the_ring_by_K_phi_d():
    """Delayed phases put every robot Omega d behind its neighbours: Version 1 turns at
    Omega (1 - K_phi d) (module notes of encircle_core.sim.phase_radio)."""
    run = simulate(_fig4(delay=0.2), localization="ideal")
    a = run.arrays
    on = a["active"][-1]
    ph = np.unwrap(np.arctan2(a["pose"][:, on, 1], a["pose"][:, on, 0]), axis=0)
    last = a["t"] >= 130.0
    rate = np.polyfit(a["t"][last], ph[last].mean(axis=1), 1)[0]
    assert rate == pytest.approx(0.06 * (1 - 0.1 * 0.2), rel=2e-3)
    speed, gap = _speed_err(run)
    assert 0.015 < speed < 0.025 and gap < 1e-3
    speed0, _ = _speed_err(simulate(_fig4(), localization="ideal"))
    assert speed0 < 1e-3


@pytest.mark.slow
def test_lossy_radio_still_encircles_and_is_seeded():
    sc = _fig4(loss=0.3, delay=0.2)
    a = simulate(sc, localization="ideal", seed=1)
    b = simulate(sc, localization="ideal", seed=1)
    c = simulate(sc, localization="ideal", seed=2)
    assert np.array_equal(a.arrays["pose"], b.arrays["pose"])
    assert not np.array_equal(a.arrays["pose"], c.arrays["pose"])
    speed, gap = _speed_err(a)
    w = a.metrics["windows"][-1]
    assert speed < 0.10 and gap < 0.05 and w["target_distance_max_rel_err"] < 0.05


def test_bad_radio_values_exit_2_with_one_line(tmp_path, capsys):
    """One line per problem: a burst lacking two keys gives two lines."""
    from analysis.cli import main
    from encircle_core.sim.scenario import builtin_text

    for bad, key, lines in (("{loss: 1.0}", "radio.loss", 1), ("{delay: -0.2}", "radio.delay", 1),
                            ("{loss: 0.1, burst: {p_good_to_bad: 0.1}}", "radio.burst", 2),
                            ("{los: 0.1}", "radio.los", 1)):
        text = builtin_text("paper-fig4").replace("radio:\n  range: 3.0\n  multihop: true",
                                                  f"radio: {bad}")
        assert f"radio: {bad}" in text
        path = tmp_path / "sc.yaml"
        path.write_text(text)
        assert main(["simulate", str(path), "--duration", "1", "--out",
                     str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err
        got = err.strip().splitlines()
        assert len(got) == lines and all(key in line for line in got), err
        assert "Traceback" not in err and not (tmp_path / "o").exists()


def test_ideal_radio_with_phase_frames_carries_the_broadcast_rates():
    """A silent target's robots go through the channel even with the ideal radio (their
    phases are rotated into each other's frames): the neighbours' rates they hear are the
    ones sent with the phases, not 0 (which biased phi^r'' by -K_phi Omega)."""
    from encircle_core.sim.phase_radio import PhaseRadio

    radio = load_scenario("noncooperating").radio
    assert radio.ideal
    pr = PhaseRadio(radio, 3, 0.05, np.random.default_rng(0))
    idx = np.arange(3)
    pose = np.array([[0.5, 0.0, 0.0], [-0.25, 0.43, 0.0], [-0.25, -0.43, 0.0]])
    phases = np.array([0.0, 2.1, 4.2])
    rates = np.array([0.061, 0.059, 0.060])
    rot = np.zeros((3, 3))
    pr.neighbours(0, pose, idx, phases, rot)
    pr.sent_rates(0, idx, rates)
    nb, (succ_rate, pred_rate) = pr.neighbours(1, pose, idx, phases + 0.003, rot)
    np.testing.assert_array_equal(succ_rate, rates[nb.succ])
    np.testing.assert_array_equal(pred_rate, rates[nb.pred])
