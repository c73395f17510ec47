"""The localizer's scan step as the laser loop runs it (``Agents.localize`` over
``localization/bank.py``): the compiled backend against the plain numpy reference over a
multi-step scenario, the groups that decide each filter's occluders, the errors, and the
occlusion model of the visibility prediction."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from encircle_core.errors import ConfigError
from encircle_core.kernel import localization as kernel
from encircle_core.localization import (
    Hypothesis,
    MultiEKF,
    MultiEKFParams,
    RegistrationParams,
)
from encircle_core.localization.bank import (
    Advance,
    advance_filters,
    pack_params,
    register_pair,
    spawn_into,
)
from encircle_core.localization.se2 import relative_pose
from encircle_core.localization.visibility import occluded
from encircle_core.sensing import Detections, MarkerParams, detect, scan
from encircle_core.sim import onboard
from encircle_core.sim.agent import TARGET, AgentParams
from encircle_core.sim.phase_radio import radio_channel
from encircle_core.sim.scenario import RadioConfig

OFFSET = MarkerParams().offset
REG = RegistrationParams(offset=OFFSET)
EKF = MultiEKFParams(offset=OFFSET, p_detect=0.5)
CARRIERS = [0, 1, 2, TARGET]
DT = 0.1  # one scan per step (10 Hz)
STEPS = 150
KIDNAP = 100  # robot 2 is removed and joins again with no filters at this step
DEAF = range(60, 80)  # robot 0 does not hear the target during these steps (2 s: the
# lossy radio's timeout is 1 s)


def _world_steps(steps):
    """Three robots turning about a target: per step the true poses, who hears whom, and
    the true increments to the next step (the agents add their odometry noise). Robots 0
    and 2 start on opposite sides of the target, which hides each from the other, and
    robot 1 close to robot 0: with robots 120 deg apart nothing is ever occluded and the
    occlusion model changes nothing (measured: bit-identical filters with and without
    it), and with robot 1 at 130 deg the occluders of step 3 (the dominant estimates of
    the observer's other filters) change nothing with the ideal radio."""
    ang = np.deg2rad([10.0, 40.0, 190.0])
    world = np.vstack([np.stack([0.6 * np.cos(ang), 0.6 * np.sin(ang), ang + np.pi / 2], -1),
                       [0.0, 0.0, 0.0]])
    v, w = np.array([0.05, 0.04, 0.06, 0.0]), np.array([0.1, 0.08, 0.12, 0.0])
    for k in range(steps):
        new = world.copy()
        new[:, 0] += v * DT * np.cos(world[:, 2])
        new[:, 1] += v * DT * np.sin(world[:, 2])
        new[:, 2] += w * DT
        hears = np.ones((4, 4), dtype=bool)
        if k in DEAF:
            hears[0, 3] = hears[3, 0] = False
        yield world, hears, relative_pose(world, new)
        world = new


def _loop(backend, steps, occlusion, loss, calls):
    """``Agents`` (the laser loop's on-board stacks) with this localizer backend, yielded
    after each step's ``localize``. Both backends scan with the numpy laser and detector,
    so that the two runs see the same detections and differ only in the localizer (the
    compiled sensing is tested against the same references in test_detector.py)."""
    base = AgentParams()
    prm = replace(base, ekf=replace(base.ekf, occlusion=occlusion), backend=backend)
    channel = None if loss == 0 else radio_channel(RadioConfig(loss=loss), len(CARRIERS), DT)
    agents = onboard.Agents(prm, np.random.default_rng(3), channel=channel,
                            stations={c: s for s, c in enumerate(CARRIERS)})
    for rid in CARRIERS[:3]:
        agents.join(rid)
    for k, (poses, hears, u) in enumerate(_world_steps(steps)):
        if k == KIDNAP:
            agents.join(2)  # forgets everything robot 2 held, as a kidnap and a join do
        agents.scan_all(CARRIERS, poses)
        agents.exchange(k, CARRIERS, CARRIERS, hears)
        n = len(calls)
        agents.localize()
        assert len(calls) == n + 1  # one batch per localize, as the loop runs it
        yield agents
        agents.odometry(CARRIERS, u, DT)


def _filters(agents):
    return {(i, j): (f, loc.at[j]) for i, loc in agents.localizers.items()
            for j, f in loc.filters.items()}


@pytest.mark.slow
@pytest.mark.parametrize(("occlusion", "loss"), [(True, 0.0), (False, 0.0), (True, 0.3)])
def test_compiled_step_equals_the_reference_to_round_off(monkeypatch, occlusion, loss):
    """The on-board loop with ``backend="compiled"`` and ``"reference"`` (the plain
    :class:`MultiEKF` methods filter by filter) from the same inputs: at every step the
    same filters at the same scans, with the same number of hypotheses, every state,
    covariance and weight equal to round-off. Over 150 scans: registrations, respawns
    every 10 scans, a filter dropped while its carrier is not heard and registered again,
    a kidnapped robot rejoining with no filters; with radio loss (0.3 per message) the
    filters of one observer stand at different scans and form several groups."""
    monkeypatch.setattr(onboard, "scan_compiled", scan)
    monkeypatch.setattr(onboard, "detect_compiled", detect)
    calls = {b: [] for b in ("compiled", "reference")}
    spawns = dict.fromkeys(calls, 0)

    def spy(jobs, ekf, backend):
        calls[backend].append([j.group for j in jobs])
        advance_filters(jobs, ekf, backend)

    def spawn_spy(f, hyps, weight, ekf, backend):
        spawns[backend] += 1
        spawn_into(f, hyps, weight, ekf, backend)

    monkeypatch.setattr(onboard, "advance_filters", spy)
    monkeypatch.setattr(onboard, "spawn_into", spawn_spy)
    fast, ref = (_loop(b, STEPS, occlusion, loss, calls[b]) for b in ("compiled", "reference"))
    worst, n_multi, seen, before, rejoined = np.zeros(3), 0, set(), {}, set()
    for k, (a_agents, b_agents) in enumerate(zip(fast, ref, strict=True)):
        a, b = _filters(a_agents), _filters(b_agents)
        assert a.keys() == b.keys(), k
        seen |= set(a)
        if k == DEAF[-1]:
            assert (0, TARGET) not in a
        if k == STEPS - 1:  # registered again once heard again
            assert (0, TARGET) in a
        if k == KIDNAP:  # robot 2 kept none of its filters
            assert all(a[key][1] == k and a[key][0] is not before.get(key)
                       for key in a if key[0] == 2)
        if k >= KIDNAP:  # and registers anew
            rejoined |= {key for key in a if key[0] == 2}
        before = {key: f for key, (f, _) in a.items()}
        for key, (fa, at) in a.items():
            fb, at_b = b[key]
            assert at == at_b and len(fa) == len(fb), (k, key)
            n_multi += len(fa) > 1
            worst = np.maximum(worst, [np.abs(fa.x - fb.x).max(),
                                       (np.abs(fa.P - fb.P) / np.abs(fb.P).max()).max(),
                                       np.abs(fa.logw - fb.logw).max()])
    # the scenario is what it claims: every pair tracked, hundreds of updates, and the
    # weights compared where they mean something: on filters holding several hypotheses
    # (after registrations and respawns; measured 137, 99 and 109 filter-steps in the
    # three cases); respawns in both runs alike (measured 41, 41, 31)
    assert len(seen) == 9 and n_multi >= 50 and rejoined
    assert spawns["compiled"] == spawns["reference"] > 20
    groups = [g for step in calls["compiled"] for g in step]
    assert len(groups) > 500 and calls["reference"] == calls["compiled"]
    per_observer_scan = {}
    for g in set(groups):
        per_observer_scan.setdefault(g[:2], set()).add(g[2])
    several = sum(len(fs) > 1 for fs in per_observer_scan.values())
    assert several > 0 if loss > 0 else several == 0
    assert max(groups.count(g) for g in set(groups)) == 3  # occluders from 2 other filters
    # states to 1e-9 m / rad, covariances to 1e-7 of their largest entry, log-weights to
    # 1e-7: the registration's covariances are central differences (step 1e-6), so their
    # round-off is about 1e-10 relative, and log-weights add up hundreds of log-likelihoods
    assert worst[0] < 1e-9 and worst[1] < 1e-7 and worst[2] < 1e-7, worst


@pytest.mark.slow
def test_the_scenario_exercises_the_occlusion_model(monkeypatch):
    """Without this the comparison above could pass with the occlusion model switched off
    in both backends: in this scenario the filters with and without it part (measured:
    from scan 103 on, at 47 of the 150 scans, ideal radio)."""
    monkeypatch.setattr(onboard, "scan_compiled", scan)
    monkeypatch.setattr(onboard, "detect_compiled", detect)
    calls = []
    monkeypatch.setattr(onboard, "advance_filters",
                        lambda *a: calls.append(1) or advance_filters(*a))
    runs = [list(map(_states, _loop("compiled", STEPS, occ, 0.0, calls)))
            for occ in (True, False)]
    parted = [k for k, (a, b) in enumerate(zip(*runs, strict=True)) if a != b]
    assert parted


def _states(agents):
    return {key: (len(f), np.round(f.x, 6).tobytes()) for key, (f, _) in _filters(agents).items()}


def _job_pair(group_j, group_k, backend):
    """Robot i's filters on j (two hypotheses: straight behind k, and beside it) and on k
    (its marker 0.8 m ahead of i); no detections (so none occludes), and j's view of i is
    behind it. One step with zero increments; returns ``logw(behind) - logw(beside)``."""
    prm = replace(EKF, prune_weight=0.0)
    cov = np.tile(1e-4 * np.eye(3), (2, 1, 1))
    f_j = MultiEKF(np.array([[1.5, 0.0, 0.0], [1.5, 0.6, 0.0]]), cov, params=prm)
    f_k = MultiEKF(np.array([[0.8 - OFFSET, 0.0, 0.0]]), cov[:1], params=prm)
    none = Detections(np.zeros((0, 2)), np.zeros((0, 2, 2)))
    z = np.zeros(3)
    advance_filters([Advance(f_j, z, z, none, none, group_j),
                     Advance(f_k, z, z, none, none, group_k)], prm, backend)
    return f_j.logw[0] - f_j.logw[1]


@pytest.mark.parametrize("backend", ["compiled", "reference"])
def test_the_group_decides_the_occluders(backend):
    """In one group, k's dominant estimate hides j's marker behind it (no missed-detection
    penalty, ``log(1 - p_d)`` on the hypothesis beside); in separate groups (another scan
    or another observer) it does not, and both hypotheses pay the same."""
    assert _job_pair((0, 5, 4), (0, 5, 4), backend) == pytest.approx(-np.log1p(-0.5), abs=1e-9)
    assert _job_pair((0, 5, 4), (0, 5, 3), backend) == pytest.approx(0.0, abs=1e-9)


def test_bad_backend_spawn_weight_and_increments_raise_config_error():
    """The same refusals from both backends (an unknown backend would otherwise run the
    compiled filters and the plain registration), before any filter changes."""
    u, none = np.zeros(3), Detections(np.zeros((0, 2)), np.zeros((0, 2, 2)))
    f = MultiEKF(np.array([[1.0, 0.0, 0.0]]), 1e-4 * np.eye(3)[None], params=EKF)
    hyp = [Hypothesis(np.array([1.2, 0.1, 0.0]), 1e-4 * np.eye(3), 3, (0, 0))]
    with pytest.raises(ConfigError, match="backend 'fast'"):
        advance_filters([Advance(f, u, u, none, none, 0)], EKF, "fast")
    with pytest.raises(ConfigError, match="backend 'fast'"):
        register_pair(none, none, REG, "fast")
    for backend in ("compiled", "reference"):
        with pytest.raises(ConfigError, match="backend 'fast'"):
            spawn_into(f, hyp, 0.01, EKF, "fast")
        for weight in (0.0, 1.0):
            with pytest.raises(ConfigError, match="spawn weight"):
                spawn_into(f, hyp, weight, EKF, backend)
        for bad in (np.zeros(2), np.array([0.0, np.nan, 0.0])):
            ok = Advance(MultiEKF(f.x, f.P, params=EKF), u, u, none, none, 0)
            with pytest.raises(ConfigError, match="3 finite numbers"):
                advance_filters([ok, Advance(f, u, bad, none, none, 0)], EKF, backend)
            assert np.array_equal(ok.filt.x, f.x) and np.array_equal(ok.filt.P, f.P)
    assert f.x.tolist() == [[1.0, 0.0, 0.0]]


def test_a_bad_increment_of_a_group_s_second_observer_view_is_refused():
    """The compiled backend checks the kernel's odometry rows, one per group: a job whose
    observer increment is not its group's first (a caller's inconsistent group) is still
    checked, job by job, before any filter changes."""
    u, none = np.zeros(3), Detections(np.zeros((0, 2)), np.zeros((0, 2, 2)))
    f = MultiEKF(np.array([[1.0, 0.0, 0.0]]), 1e-4 * np.eye(3)[None], params=EKF)
    ok = Advance(MultiEKF(f.x, f.P, params=EKF), u, u, none, none, 0)
    with pytest.raises(ConfigError, match="odometry of i must be 3 finite numbers"):
        advance_filters([ok, Advance(f, np.array([np.nan, 0.0, 0.0]), u, none, none, 0)], EKF,
                        "compiled")
    assert np.array_equal(ok.filt.x, f.x) and f.x.tolist() == [[1.0, 0.0, 0.0]]


@pytest.mark.parametrize(("key", "value"), [("backend", "fast"), ("spawn_weight", 1.0)])
def test_the_scenario_refuses_a_bad_backend_or_spawn_weight(key, value):
    from encircle_core.sim.scenario import builtin_text, parse_scenario

    with pytest.raises(ConfigError, match=key):
        parse_scenario(builtin_text("paper-fig4")
                       + f"\nlocalization:\n  filter: {{{key}: {value}}}\n")


def test_occlusion_kernel_matches_the_reference(rng):
    prm = EKF
    z = rng.uniform(-2, 2, (400, 2))
    o = z + rng.normal(0, 0.3, (400, 2)) * rng.uniform(0.1, 2, (400, 1))
    want = occluded(z, o[:, None], prm.marker_half_width, prm.occluder_radius,
                    prm.occlusion_depth, prm.occlusion_pad)
    got = [kernel.occluded(*z[k], *o[k], prm.marker_half_width, prm.occluder_radius,
                           prm.occlusion_depth, prm.occlusion_pad) for k in range(len(z))]
    assert np.array_equal(want, got) and 50 < want.sum() < 350


def test_a_marker_hidden_behind_another_costs_no_missed_detection():
    """j's marker straight behind a detected third carrier: no penalty with occlusion, the
    usual log(1 - p_d) without; one beside the occluder is penalized either way."""
    behind = np.array([1.5, 0.0, 0.0])  # j 1.5 m ahead, its marker facing i
    beside = np.array([1.5, 0.6, 0.0])
    occluder = np.array([[0.8, 0.0]])  # a detection of a third carrier's marker
    cov = 1e-4 * np.eye(2)[None]
    miss = np.log1p(-0.5)
    for occlusion, expect in ((True, [0.0, miss]), (False, [miss, miss])):
        prm = MultiEKFParams(offset=OFFSET, p_detect=0.5, occlusion=occlusion,
                             prune_weight=0.0)
        ekf = MultiEKF(np.stack([behind, beside]), np.tile(1e-4 * np.eye(3), (2, 1, 1)),
                       params=prm)
        # j's view of i is out of its field (i behind j): only i's view counts
        ll = ekf.update(occluder, cov, np.zeros((0, 2)), np.zeros((0, 2, 2)))
        assert np.allclose(ll, expect)


def test_an_estimated_third_carrier_occludes_the_view_from_j():
    """``others`` (i's estimate of a third carrier, in i's frame) is mapped into j's frame by
    the hypothesis: between i and j it hides i's marker from j, beside them it does not."""
    x = np.array([[1.5, 0.0, np.pi]])  # j 1.5 m ahead of i, facing i
    z = np.array([[1.55, 0.0]])  # i detects j's marker where it should be
    empty = (np.zeros((0, 2)), np.zeros((0, 2, 2)))
    ll = {}
    for name, others in (("between", [[0.75, 0.0]]), ("beside", [[0.75, 0.8]])):
        ekf = MultiEKF(x, 1e-4 * np.eye(3)[None], params=EKF)
        ll[name] = ekf.update(z, 1e-4 * np.eye(2)[None], *empty, others=np.array(others))[0]
    assert np.isclose(ll["beside"] - ll["between"], np.log1p(-0.5))


def test_pack_params_orders_the_kernel_vector():
    v, blind = pack_params(EKF)
    assert v.shape == (kernel.N_PARAMS,) and blind.shape == (0, 2)
    assert v[kernel.K_PD] == 0.5 and v[kernel.K_OFFSET] == OFFSET
    assert v[kernel.K_OCC] == 1.0 and v[kernel.K_COSINC] == pytest.approx(np.cos(EKF.max_incidence))


def test_the_bank_step_stacks_detections_of_any_empty_shape_as_rows():
    # the detectors' (k, 2) rows pass as they are; an empty block of another rank, or
    # integer points, are reshaped and cast as before
    from encircle_core.localization.bank import _stacked, _starts

    rows = [np.arange(6.0).reshape(3, 2), np.zeros((0, 2)), np.ones((1, 2))]
    for blocks in (rows, rows + [np.zeros(0)], [np.zeros(0), np.zeros(0)],
                   [np.arange(4).reshape(2, 2)]):
        want = np.concatenate([b.reshape(-1, 2) for b in blocks], dtype=float)
        got = _stacked(blocks, (2,))
        assert got.dtype == np.float64 and np.array_equal(got, want)
    assert _starts([3, 0, 2]).tolist() == [0, 3, 3, 5] and _starts([]).tolist() == [0]
