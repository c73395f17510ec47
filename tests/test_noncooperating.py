"""The non-cooperating target: it neither scans nor talks; each robot identifies it as the
persistent robot-like feature no teammate explains (encircle_core/localization/target.py),
including when two candidates compete (a robot that fell silent)."""

from __future__ import annotations

import numpy as np
import pytest

from encircle_core.errors import ConfigError
from encircle_core.localization.target import TargetParams, TargetTracker, unexplained
from encircle_core.sim.scenario import load_scenario
from encircle_core.sim.simulate import _run_loop
from encircle_core.sim.strategies import make_localization

OFF = -0.05
ME = np.zeros(3)  # robot i at the origin of its odometric frame


def _feed(tr, scans, start=0, own=(), teammates=None):
    for s in range(start, start + scans):
        tr.update(s, 1, ME, np.array(own, dtype=float).reshape(-1, 2), teammates or {})


def test_explained_detections_are_teammates():
    teammate = np.array([1.0, 0.5, np.pi])      # j in i's frame, marker at (1.05, 0.5)
    own = [[1.05, 0.5], [0.8, -0.3]]
    assert unexplained(own, [[1.05, 0.5]], 0.08).tolist() == [False, True]
    tr = TargetTracker(TargetParams(), OFF)
    _feed(tr, 25, own=own, teammates={2: (teammate, np.zeros((0, 2)))})
    np.testing.assert_allclose(tr.target(), [0.8, -0.3], atol=1e-9)
    assert len(tr.tracks) == 1


def test_persistence_is_needed_and_the_persistent_candidate_wins():
    tr = TargetTracker(TargetParams(), OFF)
    _feed(tr, 19, own=[[0.9, 0.0]])
    assert tr.target() is None                   # 19 scans: not yet (min_hits 20)
    for s in range(19, 60):                      # an artefact flickers on and off
        pts = [[0.9, 0.0]] + ([[0.5, 0.5]] if s % 3 == 0 else [])
        tr.update(s, 1, ME, np.array(pts), {})
    np.testing.assert_allclose(tr.target(), [0.9, 0.0], atol=1e-9)


def test_a_robot_that_falls_silent_does_not_steal_the_lock():
    """Once locked, a second robot-like object (a kidnapped robot put down with its radio
    off, seen as well and as persistently) does not take over; the lock moves to it only
    when the target is lost (not seen for keep_locked_scans scans)."""
    prm = TargetParams()
    tr = TargetTracker(prm, OFF)
    _feed(tr, 30, own=[[0.9, 0.0]])
    _feed(tr, 200, start=30, own=[[0.9, 0.0], [0.6, 0.6]])
    np.testing.assert_allclose(tr.target(), [0.9, 0.0], atol=1e-9)
    hidden = prm.keep_locked_scans - 1
    _feed(tr, hidden, start=230, own=[[0.6, 0.6]])   # the target hidden ...
    np.testing.assert_allclose(tr.target(), [0.9, 0.0], atol=1e-9)
    _feed(tr, 2, start=230 + hidden, own=[[0.6, 0.6]])  # ... and lost: the silent robot
    np.testing.assert_allclose(tr.target(), [0.6, 0.6], atol=1e-9)


def test_a_teammate_predicted_on_the_locked_target_does_not_explain_it_away():
    tr = TargetTracker(TargetParams(), OFF)
    _feed(tr, 25, own=[[0.9, 0.0]])
    wrong = np.array([0.95, 0.0, 0.0])  # a wrong hypothesis: j's marker on the target
    _feed(tr, 50, start=25, own=[[0.9, 0.0]], teammates={2: (wrong, np.zeros((0, 2)))})
    assert tr.locked.last_seen == 74


def test_before_the_lock_the_better_supported_candidate_wins():
    """Two equally persistent candidates, one of them also seen by a teammate: that one."""
    tr = TargetTracker(TargetParams(), OFF)
    teammate = np.array([2.0, 0.0, np.pi])      # j at (2, 0) facing i
    a, b = np.array([0.6, 0.6]), np.array([0.9, -0.2])
    # j sees candidate b: in j's frame, b = R(pi)^T (b - t)
    b_in_j = -(b - teammate[:2])
    _feed(tr, 25, own=[a, b], teammates={2: (teammate, b_in_j[None, :])})
    np.testing.assert_allclose(tr.target(), b, atol=1e-3)
    assert next(t for t in tr.tracks if t is tr.locked).support(24, 20) == 2


def test_bad_identification_parameters():
    with pytest.raises(ConfigError, match="TargetParams.gate: "):
        TargetParams(gate=0.0)
    with pytest.raises(ConfigError, match="TargetParams.min_hits: "):
        TargetParams(min_hits=0)
    with pytest.raises(ConfigError, match="TargetParams.outlier_views: "):
        TargetParams(outlier_views=0)
    from encircle_core.localization.phase_frames import FrameParams

    with pytest.raises(ConfigError, match="FrameParams.tol: "):
        FrameParams(tol=-1.0)
    with pytest.raises(ConfigError, match="FrameParams.agree: "):
        FrameParams(agree=float("nan"))
    with pytest.raises(ConfigError, match="TargetParams.q: "):
        TargetParams(q=float("inf"))
    with pytest.raises(ConfigError, match="FrameParams.lock_scans: "):
        FrameParams(lock_scans=0)


@pytest.fixture(scope="module")
def silent_run():
    sc = load_scenario("noncooperating").replace(duration=12.0)
    rng = np.random.default_rng(0)
    loc = make_localization("laser", sc, [r.id for r in sc.robots], rng)
    return loc, _run_loop(sc, loc, rng)


@pytest.mark.slow
def test_the_silent_target_neither_scans_nor_talks(silent_run):
    loc, _ = silent_run
    from encircle_core.sim.agent import TARGET

    team = loc.agents
    assert TARGET not in team.carriers and all(TARGET not in a.held
                                               for a in team.agents.values())
    assert all(TARGET not in a.localizer.filters for a in team.agents.values())


def test_robots_lock_on_the_target_and_know_their_distance(silent_run):
    """Seed 0: every robot locks on the target within 3 s (20 of its own scans; the
    filters between robots standing still explain nothing until motion confirms them),
    then knows rho to a few cm and moves."""
    from encircle_core.sim.estimation_metrics import estimation_errors

    _, run = silent_run
    a = run.arrays
    e_rho, _ = estimation_errors(a)
    first = run.metrics["localization"]["first_estimate_time"]
    for rid in (1, 2, 3):
        assert first[str(rid)] is not None and first[str(rid)] < 3.0
    k = a["t"] >= 5.0
    on = a["active"][-1]
    assert np.nanmax(np.abs(e_rho[k][:, on])) < 0.03
    assert np.all(np.ptp(a["pose"][:, on, 0], axis=0) > 0.05)  # they move
    assert np.all(np.isfinite(a["ref"][k][:, on]))


def _silent(localization: dict, duration: float = 12.0):
    """``noncooperating`` (seed 0) with the scenario's ``localization`` section set."""
    from encircle_core.sim.scenario import scenario_from_dict

    data = load_scenario("noncooperating").model_dump(exclude_none=True)
    data["localization"] = localization
    data["duration"] = duration
    sc = scenario_from_dict(data)
    rng = np.random.default_rng(0)
    loc = make_localization("laser", sc, [r.id for r in sc.robots], rng)
    return loc, _run_loop(sc, loc, rng)


def test_without_confirmation_a_wrong_registration_hides_the_target():
    """With confirm_travel = 0 (set in the scenario file), robots 1 and 2 (standing, both
    seeing only the target, which each takes for the other's marker when they register)
    explain their views of the target away and never lock within 12 s; with the default
    they lock within 3 s (test above). They stand because searching is off here: turning
    in place after 5 s without a belief, robot 1 locks at 10.3 s."""
    loc, run = _silent({"identification": {"confirm_travel": 0}, "search": {"turn_rate": 0}})
    assert loc.agents.target_params.confirm_travel == 0.0
    first = run.metrics["localization"]["first_estimate_time"]
    assert first["1"] is None and first["2"] is None and first["3"] is not None


def test_the_scenario_sets_the_phase_frames(silent_run):
    """``localization.frames.lock_scans`` from the scenario file: with the default (20)
    every robot has locked its teammates' frames within 12 s; asking for more agreeing
    scans than 12 s hold (200 at 10 Hz) leaves every frame unlocked."""
    default, _ = silent_run
    assert all(len(a.frames.locked) == 2 for a in default.agents.agents.values())
    loc, _ = _silent({"frames": {"lock_scans": 200}})
    assert loc.agents.params.frames.lock_scans == 200
    frames = [a.frames for a in loc.agents.agents.values()]
    assert frames and not any(f.locked for f in frames)


@pytest.mark.parametrize(("section", "needle"), [
    ({"frames": {"lock_scans": 0}}, "localization.frames.lock_scans"),
    ({"frames": {"dominance": 1.5}}, "localization.frames.dominance"),
    ({"identification": {"views_gain": 0}}, "localization.identification.views_gain"),
    ({"identification": {"gat": 0.1}}, "did you mean gate"),
])
def test_bad_frames_and_identification_keys_are_one_line(section, needle):
    from encircle_core.sim.scenario import scenario_from_dict

    data = load_scenario("noncooperating").model_dump(exclude_none=True)
    data["localization"] = section
    with pytest.raises(ConfigError, match=needle) as info:
        scenario_from_dict(data)
    assert "\n" not in str(info.value)


def test_a_moving_candidate_is_not_the_target():
    """A teammate not yet localized, circling at 3 cm/s (3 mm per scan), is persistent and
    seen well, but it moves: the still feature is chosen; a locked track that starts to
    move is let go."""
    tr = TargetTracker(TargetParams(), OFF)
    for s in range(40):
        mover = [0.5 + 0.003 * s, 0.4]
        tr.update(s, 1, ME, np.array([mover, [0.9, -0.3]]), {})
    np.testing.assert_allclose(tr.target(), [0.9, -0.3], atol=1e-9)
    tr = TargetTracker(TargetParams(), OFF)
    _feed(tr, 25, own=[[0.5, 0.4]])
    assert tr.target() is not None
    for s in range(25, 60):
        tr.update(s, 1, ME, np.array([[0.5 + 0.003 * (s - 24), 0.4]]), {})
    assert tr.target() is None


def test_a_locked_frame_rotation_ignores_symmetric_hypotheses():
    """R_ij locks after lock_scans agreeing estimates, follows drift within agree, and an
    estimate rotated by 2 pi / 3 (a symmetric hypothesis of a regular formation) never
    replaces it, however long it persists."""
    from encircle_core.localization.phase_frames import FrameLocks, FrameParams

    locks = FrameLocks(FrameParams(lock_scans=5))
    for _ in range(4):
        locks.offer(2, 0.5)
    assert 2 not in locks.locked
    locks.offer(2, 0.5)
    assert locks.locked[2] == pytest.approx(0.5)
    for _ in range(5000):
        locks.offer(2, 0.5 + 2 * np.pi / 3)
    assert locks.locked[2] == pytest.approx(0.5)
    locks.offer(2, 0.55)                          # drift is followed
    assert locks.locked[2] == pytest.approx(0.55)
    locks.offer(3, 1.0)
    locks.offer(3, 1.0 + 2 * np.pi / 3)           # a candidate that flips starts again
    assert locks.candidate[3][1] == 1


def test_cycle_consensus_corrects_a_wrong_lock():
    """Robot 3 locked F_4 wrong by -2 pi / 3 (its filter on 4 held only symmetric
    hypotheses); the paths through 1 and 2 agree on the true value and correct it. With
    one path against one (three robots) the own lock stays, unless the reverse lock (j's on
i) sides with the path."""
    from encircle_core.localization.phase_frames import consensus

    true = {1: 0.0, 2: 0.7, 3: -1.2, 4: 2.0}      # orientations of the frames F_k
    rel = {(a, b): true[b] - true[a] for a in true for b in true if a != b}
    locks = {k: {j: rel[(k, j)] for j in true if j != k} for k in true}
    locks[3][4] = rel[(3, 4)] - 2 * np.pi / 3
    locks[4][3] = rel[(4, 3)] + 2 * np.pi / 3
    got = consensus(3, locks, 0.3)
    for j in (1, 2, 4):
        assert abs(np.angle(np.exp(1j * (got[j] - rel[(3, j)])))) < 1e-9
    assert abs(np.angle(np.exp(1j * (locks[3][4] - rel[(3, 4)])))) < 1e-9
    few = {k: {j: rel[(k, j)] for j in (1, 2, 3) if j != k} for k in (1, 2, 3)}
    few[3][1] = rel[(3, 1)] + 2 * np.pi / 3
    few[1][3] = rel[(1, 3)] - 2 * np.pi / 3
    assert consensus(3, few, 0.3)[1] == pytest.approx(rel[(3, 1)] + 2 * np.pi / 3)
    few[1][3] = rel[(1, 3)]                       # the two directions disagree: half a
    assert consensus(3, few, 0.3)[1] == pytest.approx(rel[(3, 1)])  # vote each
    assert few[3][1] == pytest.approx(rel[(3, 1)])


@pytest.mark.slow
def test_noncooperating_encircles_through_the_join():
    """The encirclement checks on the silent target across the join at 200 s (300 s, seed 6):
    over the last 30 s before the join and at the end (n = 4, 70 s after it; the joiner
    starts 1.2 m off the circle and rho converges with K_rho = 0.1 /s), gaps within
    5% of 2R sin(pi/n), radius within 5% of R, angular speed within 10% of Omega, and the
    RMS error of rho below 5 cm; every robot's phase frames agree with the truth (the ring
    of four holds only when the joiner's rotations are right; measured: radius 0.33%,
    gaps 0.53%, speed 2.3% in the last window)."""
    from encircle_core.sim.simulate import simulate

    run = simulate(load_scenario("noncooperating"), seed=6, duration=300.0)
    ws = run.metrics["windows"]
    assert [w["n"] for w in ws] == [3, 4]
    for w in ws:
        assert w["target_distance_max_rel_err"] < 0.05, w
        assert w["consecutive_distance_max_rel_err"] < 0.05, w
        assert w["angular_speed_max_rel_err"] < 0.10, w
    assert run.metrics["localization"]["whole_run"]["rho_rms_err"] < 0.05


def test_a_burst_of_outlying_views_does_not_move_the_target():
    """Views of the target's marker seen almost edge-on come 4-7 cm off (a few scans in a
    row): fewer than outlier_views of them are dropped, even after the target was unseen
    for 50 scans; a persistent offset is taken (the moving-candidate test above)."""
    prm = TargetParams()
    tr = TargetTracker(prm, OFF)
    _feed(tr, 30, own=[[0.9, 0.0]])
    _feed(tr, 50, start=30)                                   # unseen
    _feed(tr, prm.outlier_views - 1, start=80, own=[[0.95, 0.0]])
    np.testing.assert_allclose(tr.target(), [0.9, 0.0], atol=2e-3)
    _feed(tr, 5, start=80 + prm.outlier_views, own=[[0.9, 0.0]])
    np.testing.assert_allclose(tr.target(), [0.9, 0.0], atol=2e-3)
    loose = TargetTracker(TargetParams(q=0.01, chi2_gate=1e6), OFF)   # no gate: it jumps
    _feed(loose, 30, own=[[0.9, 0.0]])
    _feed(loose, 50, start=30)
    _feed(loose, 1, start=80, own=[[0.95, 0.0]])
    assert len(loose.tracks) == 1 and loose.tracks[0].x[0] > 0.94


def test_the_views_tell_a_mover_before_the_lagging_track():
    """The track's filter lags a mover (its drift is only the odometry's), so stillness is
    judged on a running mean of the own views too: a locked candidate moving 3 mm per scan
    is let go after 17 scans, 25 with the filtered track alone (views_gain ~ 0)."""
    def unlocked_after(gain):
        tr = TargetTracker(TargetParams(views_gain=gain), OFF)
        _feed(tr, 25, own=[[0.5, 0.4]])
        for s in range(25, 80):
            tr.update(s, 1, ME, np.array([[0.5 + 0.003 * (s - 24), 0.4]]), {})
            if tr.target() is None:
                return s - 24
        return None

    assert unlocked_after(0.2) <= 18
    assert unlocked_after(1e-9) >= 24


def test_angle_diff_wraps_as_wrap_angle():
    """The scalar wrap of the phase frames agrees with the array one it mirrors."""
    from encircle_core.control.geometry import wrap_angle
    from encircle_core.localization.phase_frames import angle_diff

    rng = np.random.default_rng(0)
    a, b = rng.uniform(-30, 30, (2, 2000))
    edges = [(np.pi, 0.0), (-np.pi, 0.0), (3 * np.pi, 0.0), (0.0, 0.0)]
    got = [angle_diff(x, y) for x, y in [*zip(a, b, strict=True), *edges]]
    want = wrap_angle(np.r_[a - b, [x - y for x, y in edges]])
    np.testing.assert_allclose(got, want, atol=1e-12)
