"""Robust gain design (analysis.design.robust, noise, paired, laser_validation; `encircle
design --pareto/--validate`): bad input is one line per problem with nothing written, the
noise gains agree with matrix powers, the Pareto front is monotone, the paired statistics
match a hand computation, and the no-worse check flips when the objective is broken."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import encircle_core as ec
from analysis.campaign.faults import strip_events
from analysis.cli import main
from analysis.design.laser_validation import summarize, window_settle_times
from analysis.design.noise import (
    delay_slowdown,
    delayed_ring_rate,
    effective_delay,
    localization_errors,
    stated_noise,
)
from analysis.design.optimize import DesignOptions
from analysis.design.paired import paired_interval
from analysis.design.robust import (
    NO_WORSE_SLACK,
    STEADY_QUANTITIES,
    robust_design,
    tracker_noise_gains,
)

#: t_{0.975, 3}, from a printed table of Student's t (not from scipy).
T_975_3 = 3.182446305


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    """paper-fig4's three robots without events, 40 s, as a scenario file."""
    import yaml

    data = strip_events(ec.load_scenario("paper-fig4").model_dump(mode="json",
                                                                  exclude_none=True))
    data.update(duration=40.0, name="short")
    path = tmp_path_factory.mktemp("robust") / "short.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _quick(sc):
    return DesignOptions(h=4 * sc.dt, interval=2.0, horizon=20.0)


def test_bad_design_input_is_one_line_per_problem_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "gains.json"
    argv = ["design", "paper-fig4", "--pareto", "1", "--validate", "0", "--noise", "x",
            "--workers", "0", "--validate-duration", "10", "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 5 and all(line.startswith("encircle design: error: ") for line in err)
    assert any("--pareto" in e for e in err) and any("--validate" in e for e in err)
    assert not any("Traceback" in e for e in err)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_noise_gains_match_matrix_powers_and_the_casadi_expression():
    import casadi as ca

    h, Kp, Kd, steps = 0.05, 0.7, 1.3, 4000
    got = tracker_noise_gains(Kp, Kd, h, steps)
    F = np.array([[1.0, h], [-h * Kp, 1.0 - h * Kd]])
    want = {k: 0.0 for k in ("ep", "vp", "ev", "vv")}
    Fk = np.eye(2)
    for _ in range(steps):
        want["ep"] += abs(Fk[0, 1] * h * Kp)
        want["vp"] += abs(Fk[1, 1] * h * Kp)
        want["ev"] += abs(Fk[0, 1] * h * Kd)
        want["vv"] += abs(Fk[1, 1] * h * Kd)
        Fk = F @ Fk
    kp, kd = ca.MX.sym("kp"), ca.MX.sym("kd")
    sym = tracker_noise_gains(kp, kd, h, steps)
    f = ca.Function("g", [kp, kd], [sym[k] for k in want])
    for k, v in zip(want, f(Kp, Kd), strict=True):
        assert got[k] == pytest.approx(want[k], rel=1e-12)
        assert float(v) == pytest.approx(want[k], rel=1e-6)
    assert got["tail"] < 1e-12
    # a critically damped tracker follows a position step without overshoot: gain 1
    assert tracker_noise_gains(1.0, 2.0, 0.01)["ep"] == pytest.approx(1.0, abs=1e-6)


def test_effective_delay_adds_the_mean_wait_for_a_lost_message():
    sc = ec.load_scenario("paper-fig4").replace(radio={"loss": 0.3, "delay": 0.2})
    assert effective_delay(sc) == pytest.approx(0.2 + 0.05 * 0.3 / 0.7)
    assert effective_delay(ec.load_scenario("paper-fig4")) == 0.0


def _splay(K_phi, duration, **radio):
    """paper-fig4's three robots started on the circle at the splay state, heading along
    it, with ``radio`` and ``K_phi``."""
    sc = ec.load_scenario("paper-fig4")
    R = sc.planner.R
    robots = [{"id": i + 1, "pose": [R * math.cos(a), R * math.sin(a), a + math.pi / 2],
               "active": True} for i, a in enumerate((0.0, 2 * math.pi / 3, 4 * math.pi / 3))]
    return sc.replace(radio={**sc.radio.model_dump(), **radio}, duration=duration,
                      events=[], robots=robots).with_gains(K_phi=K_phi)


@pytest.mark.parametrize("loss, rel", [(0.0, 1e-5), (0.3, 2e-3)])
def test_delayed_ring_turns_at_the_exact_slowdown(loss, rel):
    """The ideal loop's ring, phases 0.2 s old (and a lossy channel's mean extra wait),
    turns at Omega / (1 + K_phi d): at K_phi = 0.5 the first-order Omega (1 - K_phi d)
    is 1.1% off, far outside the tolerance."""
    sc = _splay(0.5, 60.0, loss=loss, delay=0.2)
    run = ec.simulate(sc, localization="ideal", seed=3)
    a = run.arrays
    phase = np.unwrap(np.arctan2(a["pose"][..., 1], a["pose"][..., 0]), axis=0)
    late = a["t"] >= 20.0
    rate = np.polyfit(a["t"][late], phase[late].mean(axis=1), 1)[0]
    d = effective_delay(sc)
    assert rate == pytest.approx(delayed_ring_rate(sc), rel=rel)
    assert rate != pytest.approx(sc.planner.Omega * (1 - 0.5 * d), rel=5e-3)
    assert delay_slowdown(0.5, d) == pytest.approx(1 - delayed_ring_rate(sc) / 0.06)
    assert delayed_ring_rate(_splay(0.5, 60.0)) == sc.planner.Omega  # ideal radio


def test_settle_time_is_against_the_delayed_loops_steady_state():
    """With phases 0.2 s old the ring turns 2.2% slow, beyond the 2% band, so against
    Omega the angular speed never settles; against the delayed steady state it does,
    and the window's steady-state error still counts the bias against Omega."""
    sc = _splay(0.1, 60.0, delay=0.2)
    run = ec.simulate(sc, localization="ideal")
    (win,) = window_settle_times(run)
    assert win["settle_angular_speed"] == pytest.approx(0.06 / (1 + 0.1 * 0.2))
    assert win["settled"] and win["settle_time"] < 30.0
    assert win["angular_speed"] == pytest.approx(0.02 / 1.02, rel=1e-2)


def test_delay_bias_is_the_exact_slowdown_apart():
    """The design's angular-speed model adds the exact slowdown, and returns it apart."""
    from analysis.design.robust import steady_errors

    sc = strip_events_scenario(radio={"loss": 0.3, "delay": 0.2})
    noise = stated_noise(sc, 0.00188, 0.0032)
    d = effective_delay(sc)
    for K_phi in (0.1, 0.148):
        gains = {"K_rho": 0.1, "K_phi": K_phi, "Kp": 1.0, "Kd": 2.0}
        ss = steady_errors(sc, noise, gains)
        assert ss["delay_bias"] == pytest.approx(K_phi * d / (1 + K_phi * d), rel=1e-12)
        without = steady_errors(sc, stated_noise(sc, 0.0, 0.0), gains)
        assert without["angular_speed"] == pytest.approx(ss["delay_bias"], rel=1e-12)


@pytest.mark.slow
def test_delay_bias_is_capped_at_the_hand_picked_one():
    """Under a delay the design may not raise the exact bias (K_phi at most the
    hand-picked 0.1; without the cap it chose 0.148 on the lossy paper-fig4), while the
    noise part is still traded (here lowered)."""
    sc = strip_events_scenario(radio={"loss": 0.3, "delay": 0.2})
    noise = stated_noise(sc, 0.00188, 0.0032)
    got = robust_design(sc, noise, _quick(sc), weight=1.0)
    assert got.result.gains["K_phi"] <= 0.1 * (1 + 1e-6)
    assert got.steady["delay_bias"] <= got.steady_hand_picked["delay_bias"] * (1 + 1e-6)
    noise_part = {k: v["angular_speed"] - v["delay_bias"]
                  for k, v in (("designed", got.steady), ("hand", got.steady_hand_picked))}
    assert noise_part["designed"] < noise_part["hand"]


def test_an_optimum_above_the_hand_picked_gains_is_refused(monkeypatch):
    """The hand-picked gains are feasible with steady-state index 1: IPOPT ending above
    their objective (band term + weight) left their basin, and the design says so."""
    import analysis.design.robust as robust
    from analysis.design.optimize import DesignError, DesignResult

    sc = ec.load_scenario("paper-fig4")
    hand = {"K_rho": 0.1, "K_phi": 0.1, "Kp": 1.0, "Kd": 2.0}

    def solved(objective):
        def fake(scenario, options, **kwargs):
            return DesignResult(dict(hand), objective, 1.5, {}, {}, options)
        return fake

    noise = stated_noise(sc, 0.001, 0.015)
    monkeypatch.setattr(robust, "design_gains", solved(1.5 + 2.0 + 1e-3))
    with pytest.raises(DesignError, match="above the hand-picked"):
        robust_design(sc, noise, _quick(sc), weight=2.0)
    monkeypatch.setattr(robust, "design_gains", solved(1.5 + 2.0))
    assert robust_design(sc, noise, _quick(sc), weight=2.0).steady_index == pytest.approx(1)


@pytest.mark.slow
def test_design_does_not_depend_on_the_noises_fourth_digit():
    """noncooperating against 2.104 mm, 3.531 mrad and against 2.10 mm, 3.50 mrad: from
    the hand-picked gains alone IPOPT ends in a worse basin at the first (K_rho at its
    bound, above the hand-picked objective); the best of the starts gives the same design
    for both, below it."""
    sc = ec.load_scenario("noncooperating")
    opts = DesignOptions.quick(sc)
    hand = {"K_rho": 0.1, "K_phi": 0.1, "Kp": 1.0, "Kd": 2.0}
    lone = robust_design(sc, stated_noise(sc, 0.002104, 0.003531), opts, start=hand,
                         refuse_worse=False)
    at_hand = lone.result.objective_start + 1.0
    assert lone.result.objective > at_hand
    designs = [robust_design(sc, stated_noise(sc, p, h), opts)
               for p, h in ((0.002104, 0.003531), (0.0021, 0.0035))]
    for d in designs:
        assert d.result.objective < at_hand - 0.5
        assert len(d.result.solver["starts"]) == 3
    a, b = (d.result.gains for d in designs)
    assert a == pytest.approx(b, rel=0.02)


def strip_events_scenario(**changes):
    """paper-fig4's three robots without events, 40 s, with ``changes``."""
    data = strip_events(ec.load_scenario("paper-fig4").model_dump(mode="json",
                                                                  exclude_none=True))
    radio = {**data["radio"], **changes.pop("radio", {})}
    data.update(duration=40.0, name="short", radio=radio, **changes)
    return ec.scenario_from_dict(data, origin="the test's scenario")


def test_localization_errors_of_an_ideal_run_are_zero():
    run = ec.simulate(ec.load_scenario("paper-fig4"), duration=20.0, localization="ideal")
    pos, head = localization_errors(run, 10.0)
    assert len(pos) > 100 and np.max(pos) < 1e-9 and np.max(head) < 1e-9


@pytest.mark.slow
def test_pareto_front_is_monotone(short, tmp_path, capsys):
    out = tmp_path / "gains.json"
    assert main(["design", str(short), "--quick", "--horizon", "20", "--pareto", "3",
                 "--noise", "0.001,0.015", "--quiet", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "design" not in captured.err  # --quiet: no progress lines
    front = json.loads((tmp_path / "gains-pareto.json").read_text())["front"]
    assert len(front) == 3 and (tmp_path / "gains-pareto.png").stat().st_size > 0
    band = [d["band_objective"] for d in front]
    index = [d["steady_index"] for d in front]
    assert all(b1 >= b0 - 1e-6 for b0, b1 in zip(band, band[1:], strict=False)), band
    assert all(i1 <= i0 + 1e-6 for i0, i1 in zip(index, index[1:], strict=False)), index
    assert index[-1] < index[0]  # the weight buys a lower steady-state error


def test_paired_interval_is_the_hand_computed_paired_t():
    designed, hand = [3.0, 5.0, 4.0, 9.0], [2.0, 3.0, 1.0, 5.0]  # differences 1, 2, 3, 4
    c = paired_interval(designed, hand)
    sd = math.sqrt(((1 - 2.5) ** 2 + (2 - 2.5) ** 2 + (3 - 2.5) ** 2 + (4 - 2.5) ** 2) / 3)
    half = T_975_3 * sd / 2.0
    assert c["mean"] == pytest.approx(2.5) and c["sd"] == pytest.approx(sd)
    assert c["low"] == pytest.approx(2.5 - half, rel=1e-8)
    assert c["high"] == pytest.approx(2.5 + half, rel=1e-8)


def _rows(settle_delta, radius_delta):
    rows = []
    for seed, base in enumerate([40.0, 50.0, 45.0, 55.0]):
        for label, sign in (("hand-picked", 0.0), ("designed", 1.0)):
            w = {"start": 170.0, "end": 200.0, "n": 3, "settled": True,
                 "settled_by": "angular_speed",
                 "settle_time": base + sign * settle_delta[seed],
                 "radius": 0.004 + sign * radius_delta[seed], "spacing": 0.004,
                 "angular_speed": 0.01}
            rows.append({"label": label, "seed": seed, "windows": [w]})
    return rows[::-1]  # pairing is by seed, not by order


def test_verdict_is_computed_from_the_intervals():
    ok = summarize(_rows([-20, -25, -18, -30], [0.0, 0.001, -0.001, 0.0]))
    assert ok["verdict"]["pass"], ok["verdict"]
    assert ok["windows"][0]["settled_by"]["designed"] == {
        "radius": 0, "spacing": 0, "phase": 0, "angular_speed": 4}
    assert ok["windows"][0]["settle_time"]["mean"] == pytest.approx(-23.25)
    late = summarize(_rows([-20, 5, -18, 10], [0.0, 0.0, 0.0, 0.0]))
    assert not late["verdict"]["pass"] and "settle time" in late["verdict"]["reasons"][0]
    worse = summarize(_rows([-20, -25, -18, -30], [0.002, 0.003, 0.002, 0.0025]))
    assert not worse["verdict"]["pass"] and "radius" in worse["verdict"]["reasons"][0]


def test_printed_validation_names_the_quantity_that_set_the_settle_time():
    from analysis.commands.design import validation_lines

    summary = summarize(_rows([-20, -25, -18, -30], [0.0, 0.0, 0.0, 0.0]))
    summary.update(scenario="short", duration=200.0, wall_s=1.0, cpu_s=1.0)
    line = validation_lines(summary)[1]
    assert "settled 4/4, settle time set by angular_speed 4/4)" in line, line


def test_window_settle_time_counts_from_the_stretch_start():
    sc = ec.load_scenario("paper-fig4").replace(duration=260.0)
    run = ec.simulate(sc, localization="ideal")
    wins = window_settle_times(run)
    assert [w["stretch_start"] for w in wins] == [0.0, 200.0]
    assert all(w["settled"] and 0 < w["settle_time"] < w["end"] - w["stretch_start"]
               for w in wins)
    first = wins[0]
    from analysis.design.settle import settle_times

    assert first["settle_time"] == pytest.approx(settle_times(run)["settle_time"])
    ref = settle_times(run)["per_quantity"]
    assert first["settle_per_quantity"] == pytest.approx(ref)
    for w in wins:  # the quantity named set the formation's settle time
        per = w["settle_per_quantity"]
        assert w["settle_time"] == pytest.approx(per[w["settled_by"]])
        assert per[w["settled_by"]] == max(per.values())


@pytest.mark.slow
def test_no_worse_check_flips_when_the_objective_is_broken(monkeypatch):
    """The design keeps every predicted steady-state error within its allowance of the
    hand-picked one and lowers the angular-speed error below it; a model that hands the
    optimizer the negated angular-speed error (so it maximizes it) makes the independent
    numpy check fail."""
    sc = ec.load_scenario("paper-fig4")
    noise = stated_noise(sc, 0.001, 0.015)
    good = robust_design(sc, noise, _quick(sc), weight=1.0)
    # IPOPT holds the row to its tolerance (1e-8) in absolute terms; the radius bound is
    # 4.0e-3, so 1e-5 relative is 4e-8 (the best of the starts ends 3e-6 relative over,
    # 1.2e-8 absolute)
    allowed = 1 + NO_WORSE_SLACK + 1e-5
    assert all(good.steady[q] <= good.steady_hand_picked[q] * allowed
               for q in STEADY_QUANTITIES)
    assert good.steady["angular_speed"] < good.steady_hand_picked["angular_speed"]
    import analysis.design.robust as robust

    honest = robust.steady_errors

    def broken(scenario, noise_, gains, steps=None):
        out = honest(scenario, noise_, gains, steps)
        if not isinstance(gains["Kp"], float):  # the optimizer's symbols only
            out["angular_speed"] = -out["angular_speed"]
        return out

    monkeypatch.setattr(robust, "steady_errors", broken)
    bad = robust_design(sc, noise, _quick(sc), weight=1.0)
    assert bad.steady["angular_speed"] > bad.steady_hand_picked["angular_speed"]


@pytest.mark.slow
def test_report_shows_stored_validations_with_their_verdicts(tmp_path, monkeypatch):
    """The report's design section reads the stored validations (none run in the build)
    and states each verdict as its intervals give it."""
    import analysis.report.design as section
    from analysis.report.base import Context

    stored = tmp_path / "stored"
    stored.mkdir()
    for name, rows in (("good", _rows([-20, -25, -18, -30], [0.0, 0.001, -0.001, 0.0])),
                       ("worse", _rows([-20, -25, -18, -30], [0.002, 0.003, 0.002, 0.0025]))):
        summary = summarize(rows)
        summary.update(scenario=name, wall_s=1.0, cpu_s=1.0,
                       gains={"designed": {"K_rho": 0.3}, "hand-picked": {"K_rho": 0.1}})
        (stored / f"{name}.json").write_text(json.dumps(summary))
    monkeypatch.setattr(section, "VALIDATIONS", stored)
    md, figs, errors = section.laser_validations(Context(tmp_path / "report", quick=True))
    text = "\n".join(md)
    assert "**good**" in text and "**worse**" in text and len(figs) == 2 and not errors
    good, worse = text.split("**worse**")
    assert "**PASS**" in good and "**FAIL**" in worse and "radius error worse" in worse
    assert "| angular_speed 4/4 |" in good  # the quantity that set the settle times
