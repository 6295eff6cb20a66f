"""Adaptive bubble sizes (``NavigationSettings(bubble_size="adaptive")``): a passage narrower
than the fixed bubble is passed with every bound held, each bubble obstacle-free at its own
radius, and the certificate measured with each segment's own radius; random rooms reach their
goal or stop safely; the sweep passes the option through with its own resume fingerprints."""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from switchpot.errors import InvalidParameterError, NoPathError
from switchpot.geometry import Scene
from switchpot.summary import key_for
from switchpot.vehicles.unicycle import (
    UNICYCLE_CONTROL_TABLE_3_1,
    NavigationResult,
    NavigationSettings,
    UnicycleNavigator,
)
from tests.conftest import compiled_model

P = UNICYCLE_CONTROL_TABLE_3_1
ADAPTIVE = NavigationSettings(bubble_size="adaptive")

#: A 4 m x 3 m room split by a wall at x = 2 with a 0.7 m gap: wider than the robot's disc
#: (0.406 m) and the smallest adaptive bubble (2 (Ri + R/4) = 0.51 m), narrower than the
#: fixed bubble (2 Ro = 0.812 m).
GAP = 0.7
NARROW = Scene(
    2,
    segments=np.array(
        [[[2.0, 0.0], [2.0, 1.5 - GAP / 2]], [[2.0, 1.5 + GAP / 2], [2.0, 3.0]]], dtype=float
    ),
    bounds=([0.0, 0.0], [4.0, 3.0]),
)
START, GOAL = np.array([0.8, 0.7, 0.5]), np.array([3.2, 2.3, -1.0])


def navigator(scene: Scene, nav_settings: NavigationSettings = ADAPTIVE) -> UnicycleNavigator:
    return UnicycleNavigator(compiled_model("unicycle"), scene, settings=nav_settings)


@functools.cache
def narrow_run() -> tuple[UnicycleNavigator, NavigationResult]:
    nav = navigator(NARROW)
    return nav, nav.run(START, GOAL)


def assert_safe(nav: UnicycleNavigator, result: NavigationResult, scene: Scene) -> None:
    """Every bound recomputed from the trajectory alone, each bubble at its own radius."""
    torque = np.linalg.norm(result.tau, axis=1)
    assert torque.max() <= P.tau_max
    m, Iz = 18.2, 0.39375
    kinetic = 0.5 * m * result.x[:, 3] ** 2 + 0.5 * Iz * result.x[:, 4] ** 2
    assert kinetic.max() <= P.U_KE_max
    # the robot's disc never touches an obstacle
    assert (scene.clearance(result.x[:, :2]) > P.Ri).all()
    # every bubble is obstacle-free at its own radius, and one of the sizes on offer (or the
    # last bubble's)
    allowed = {*nav.bubble_radii, P.R_last}
    for s in result.segments:
        assert s.bubble.R in allowed
        if s.mode != "final":  # the last bubble sits at the goal, whose clearance is checked
            assert scene.clearance(np.array([[s.bubble.x, s.bubble.y]]))[0] >= P.Ri + s.bubble.R
    # inside the active bubble, measured with that bubble's radius
    seg = [result.segments[i] for i in result.segment_index]
    centres = np.array([[s.bubble.x, s.bubble.y] for s in seg])
    radii = np.array([s.bubble.R for s in seg])
    rho = np.linalg.norm(result.x[:, :2] - centres, axis=1)
    assert (rho < radii).all()
    np.testing.assert_allclose(result.rho_ratio, rho / radii, rtol=1e-12)
    # V never rises inside one bubble
    bubble_id = np.cumsum([s.switched for s in result.segments])[result.segment_index]
    same = bubble_id[1:] == bubble_id[:-1]
    dV = np.diff(result.lyapunov)[same]
    assert (dV <= 1e-9 * np.abs(result.lyapunov[:-1][same])).all()
    # each gain is certified by the chi_m of its own bubble's radius
    for s in result.segments:
        chi = nav.controllers[s.kind].chi_m(s.bubble.R)
        assert 0 < s.Kp <= P.tau_max / (nav._B_norm * chi)
    c = result.certificate
    assert c.max_torque_ratio <= 1 and c.max_kinetic_ratio <= 1 and c.min_clearance > 0
    assert not c.left_bubble and c.lyapunov_monotone


# -- a narrow passage ----------------------------------------------------------------------------
def test_fixed_bubbles_have_no_path_through_the_narrow_passage():
    with pytest.raises(NoPathError, match="no path"):
        navigator(NARROW, NavigationSettings(bubble_size="fixed")).run(START, GOAL)


def test_adaptive_bubbles_pass_the_narrow_passage_with_every_bound():
    nav, result = narrow_run()
    c = result.certificate
    assert c.holds, c.as_dict()
    assert c.final_position_error <= P.delta * P.Ri
    assert [s.mode for s in result.segments][-1] == "final"
    assert_safe(nav, result, NARROW)
    # it really crossed the wall through the gap, in bubbles smaller than the fixed one
    crossing = np.flatnonzero(np.diff(np.sign(result.x[:, 0] - 2.0)))
    assert len(crossing) >= 1
    assert (np.abs(result.x[crossing, 1] - 1.5) < GAP / 2 - P.Ri).all()
    inside = {result.segments[result.segment_index[i]].bubble.R for i in crossing}
    assert max(inside) < P.R
    # and it used the full bubble where the room is open
    assert any(s.bubble.R == P.R for s in result.segments if s.switched)


def test_every_new_bubble_is_within_its_own_step_limit():
    """A switch to a bubble of free radius R moved the centre at most sigma_s R from the
    robot, so the robot started at eps <= sigma_s in every bubble, whatever its size."""
    nav, result = narrow_run()
    index = np.searchsorted(result.t, [s.t0 for s in result.segments])
    for s, i in zip(result.segments[1:], index[1:], strict=True):
        if not s.switched or s.mode == "final":
            continue
        step = math.hypot(s.bubble.x - result.x[i, 0], s.bubble.y - result.x[i, 1])
        assert step <= P.sigma_s * s.bubble.R * (1 + 1e-9), (s, step)
        assert nav.step_limit(s.bubble.R) == pytest.approx(P.sigma_s * s.bubble.R, rel=1e-12)


def test_the_certificate_measures_containment_with_each_segments_radius():
    """Move one sample of a small bubble outside that bubble but inside the full radius: the
    certificate must see it (a certificate using the global R would not)."""
    nav, result = narrow_run()
    k = next(i for i, j in enumerate(result.segment_index) if result.segments[j].bubble.R < P.R)
    bubble = result.segments[result.segment_index[k]].bubble
    X = result.x.copy()
    X[k, :2] = [bubble.x + 1.01 * bubble.R, bubble.y]
    assert 1.01 * bubble.R < P.R  # inside a full-size bubble with the same centre
    MON = np.column_stack(
        [np.linalg.norm(result.tau, axis=1), result.kinetic_energy, result.lyapunov]
    )
    args = (result.t, X, result.tau, MON, result.segment_index, result.segments, result.plan)
    moved = nav._result(*args, GOAL, 0.0)
    assert moved.certificate.left_bubble
    assert moved.rho_ratio[k] == pytest.approx(1.01)
    assert not nav._result(result.t, result.x, *args[2:], GOAL, 0.0).certificate.left_bubble


# -- FindFreeBubble with sizes -------------------------------------------------------------------
def test_find_sized_bubble_takes_the_largest_free_size():
    open_room = Scene(2, bounds=([0.0, 0.0], [6.0, 6.0]))
    nav = navigator(open_room)
    assert nav.bubble_radii[0] == P.R and len(nav.bubble_radii) == ADAPTIVE.bubble_levels
    assert nav.bubble_radii[-1] == pytest.approx(ADAPTIVE.bubble_min_fraction * P.R)
    assert list(nav.bubble_radii) == sorted(nav.bubble_radii, reverse=True)
    # open space: the full bubble, straight at the target, as the fixed navigator
    robot, target = np.array([3.0, 3.0]), np.array([5.0, 3.0])
    centre, R = nav.find_sized_bubble(robot, target)
    assert R == P.R
    fixed = navigator(open_room, NavigationSettings())
    np.testing.assert_array_equal(centre, fixed.find_free_bubble(robot, target))
    # the target itself when within reach of a free size
    near = np.array([5.0 - 0.5 * nav.xi_m, 3.0])
    centre, R = nav.find_sized_bubble(near, target)
    np.testing.assert_array_equal(centre, target)
    # in the gap only a small bubble fits: the largest one that does, within its step limit
    robot, target = np.array([1.97, 1.5]), np.array([3.0, 1.5])
    centre, R = navigator(NARROW).find_sized_bubble(robot, target)
    assert R < P.R
    assert NARROW.bubble_is_free(centre, P.Ri + R)
    assert np.linalg.norm(centre - robot) <= nav.step_limit(R) * (1 + 1e-9)
    larger = [r for r in nav.bubble_radii if r > R]
    assert not NARROW.bubbles_are_free(
        np.tile(centre, (len(larger), 1)), P.Ri + np.array(larger)
    ).any()
    # boxed in below the smallest size: nothing
    side = 2 * nav.min_bubble_radius - 0.01
    boxed = Scene(2, bounds=([0.0, 0.0], [side, side]))
    centre = np.array([side / 2, side / 2])
    assert navigator(boxed).find_sized_bubble(centre, np.array([3.0, 3.0])) is None


@settings(max_examples=60, derandomize=True, database=None, deadline=None)
@given(
    x=st.floats(0.3, 3.7),
    y=st.floats(0.3, 2.7),
    tx=st.floats(0.0, 4.0),
    ty=st.floats(0.0, 3.0),
)
def test_one_adaptive_level_proposes_what_the_fixed_navigator_does(x, y, tx, ty):
    """With a single size the adaptive search is the fixed one (same grid, same choice) up to
    rounding: a check of the sized search's bookkeeping."""
    one = navigator(NARROW, NavigationSettings(bubble_size="adaptive", bubble_levels=1))
    fixed = navigator(NARROW, NavigationSettings())
    assert one.bubble_radii == (P.R,) and one.min_bubble_radius == P.Ro
    robot, target = np.array([x, y]), np.array([tx, ty])
    expected = fixed.find_free_bubble(robot, target)
    found = one.find_sized_bubble(robot, target)
    if expected is None:
        assert found is None
        return
    centre, R = found
    assert R == P.R
    d_expected = np.linalg.norm(expected - target)
    assert np.linalg.norm(centre - target) == pytest.approx(d_expected, abs=1e-9)


def test_adaptive_settings_are_validated():
    for bad in (
        {"bubble_size": "shrinking"},
        {"bubble_levels": 0},
        {"bubble_levels": 2.5},
        {"bubble_levels": 17},
        {"bubble_min_fraction": 0.0},
        {"bubble_min_fraction": 1.5},
        {"bubble_min_fraction": math.nan},
        {"bubble_preference": -0.1},
        {"bubble_preference": 1.1},
    ):
        with pytest.raises(InvalidParameterError, match=next(iter(bad))):
            NavigationSettings(**bad)
    assert NavigationSettings().bubble_size == "adaptive"
    assert navigator(NARROW, NavigationSettings(bubble_size="fixed")).bubble_radii == (P.R,)
    assert len(navigator(NARROW, NavigationSettings()).bubble_radii) == 6


def test_start_too_close_for_the_smallest_bubble_is_refused():
    from switchpot.vehicles.unicycle import NavigationError

    # 0.21 m from the wall: more than Ri (0.203 m), less than the smallest bubble (0.223 m)
    with pytest.raises(NavigationError, match="smallest adaptive bubble.*bubble_min_fraction"):
        navigator(NARROW).run([2.0 - 0.21, 0.5, 0.0], GOAL)
    # 0.2 m: the robot itself would overlap the wall, which no bubble setting can change
    with pytest.raises(NavigationError, match="less than the robot's radius") as error:
        navigator(NARROW).run([2.0 - 0.2, 0.5, 0.0], GOAL)
    assert "bubble_min_fraction" not in str(error.value)


def test_goal_too_close_for_the_final_bubble_is_refused():
    """The final bubble (free radius delta Ri = 2.5 cm) is larger than the smallest adaptive
    one (2.0 cm) and is not searched for: a goal between the two clearances is refused."""
    from switchpot.vehicles.unicycle import NavigationError

    nav = navigator(NARROW)
    clearance = 0.5 * (nav.min_bubble_radius + P.Ri + P.R_last)
    assert nav.min_bubble_radius < clearance < P.Ri + P.R_last
    with pytest.raises(NavigationError, match="final bubble"):
        nav.run(START, [2.0 + clearance, 0.5, 0.0])


# -- random rooms --------------------------------------------------------------------------------
@settings(
    max_examples=12,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(index=st.integers(0, 10**6))
def test_adaptive_random_rooms_reach_the_goal_or_stop_safely(index):
    """The sweep's own rooms: a run reaches its goal, or ends stalled / at t_max inside its
    bubble, never with a bound violated; or the room has no path even for the smallest
    bubble."""
    from switchpot.sweep import random_scenario, scene_seed

    scenario = random_scenario(scene_seed(2005, index))
    nav_settings = dataclasses.replace(ADAPTIVE, t_max=300.0)
    nav = navigator(scenario.scene, nav_settings)
    try:
        result = nav.run(scenario.start, scenario.goal)
    except NoPathError:
        return
    assert_safe(nav, result, scenario.scene)
    c = result.certificate
    if not c.holds:
        assert c.stalled or c.time >= nav_settings.t_max - nav_settings.decision_period


# -- the goal bubble shrinks (NavigationSettings.goal_bubble) -----------------------------------
def test_a_shrinking_goal_bubble_lets_room_343_settle_with_every_bound():
    """Room 00343 of ``switchpot sweep random:1000 --seed 2005``: in the full goal bubble
    (``goal_bubble="fixed"``) controller A creeps into the final bubble, enters it near its edge
    and the heading is still 2.4 deg off at t_max = 600 s; with "shrink" it settles
    at 189 s (opt-in: it makes runs about 5 % longer on average)."""
    from switchpot.sweep import random_scenario, scene_seed

    scenario = random_scenario(scene_seed(2005, 343))
    assert NavigationSettings().goal_bubble == "fixed"
    full = navigator(scenario.scene).run(scenario.start, scenario.goal).certificate
    assert not full.goal_reached and full.final_heading_error > math.radians(1.0)
    nav = navigator(scenario.scene, dataclasses.replace(ADAPTIVE, goal_bubble="shrink"))
    result = nav.run(scenario.start, scenario.goal)
    c = result.certificate
    assert c.holds, c.as_dict()
    assert c.time < 250.0
    assert_safe(nav, result, scenario.scene)
    goal = [s for s in result.segments if s.mode == "goal"]
    final = next(s for s in result.segments if s.mode == "final")
    # A moved to smaller bubbles concentric with the goal bubble (each holding the robot at the
    # start margin eps < sigma_s), so the final bubble was entered well inside, not at its edge
    assert len({s.bubble.R for s in goal}) > 1
    assert all((s.bubble.x, s.bubble.y) == (goal[0].bubble.x, goal[0].bubble.y) for s in goal)
    i = int(np.searchsorted(result.t, final.t0))
    g = np.array([final.bubble.x, final.bubble.y])
    assert np.hypot(*(result.x[i, :2] - g)) < 0.75 * P.R_last


def test_the_full_goal_bubble_keeps_the_dissertations_rule():
    """With ``goal_bubble="fixed"`` (the default) A keeps the goal bubble until the final one
    (Sec. 3.5.1)."""
    nav = navigator(NARROW, ADAPTIVE)
    result = nav.run(START, GOAL)
    goal = [s for s in result.segments if s.mode == "goal"]
    assert len({s.bubble.R for s in goal}) == 1
    with pytest.raises(InvalidParameterError, match="goal_bubble"):
        NavigationSettings(goal_bubble="smaller")  # type: ignore[arg-type]


# -- the sweep option ----------------------------------------------------------------------------
def test_sweep_passes_bubble_size_through_with_its_own_fingerprints():
    from switchpot.sweep import SweepError, add_sweep_subcommand, parse_spec

    plain = parse_spec(["random:2", "maze"], seed=3)
    fixed = parse_spec(["random:2", "maze"], seed=3, bubble_size="fixed")
    adaptive = parse_spec(["random:2", "maze"], seed=3, bubble_size="adaptive")
    # same ids; the default ("adaptive") resumes logs written without the option, "fixed"
    # never takes them
    assert [j.job_id for j in plain] == [j.job_id for j in fixed] == [j.job_id for j in adaptive]
    assert [j.fingerprint for j in plain] == [j.fingerprint for j in adaptive]
    assert not {j.fingerprint for j in plain} & {j.fingerprint for j in fixed}
    assert all(j.build().settings.bubble_size == "adaptive" for j in adaptive + plain)
    assert all(j.build().settings.bubble_size == "fixed" for j in fixed)
    # the scene itself is untouched
    np.testing.assert_array_equal(adaptive[0].build().start, plain[0].build().start)
    with pytest.raises(SweepError, match="bubble-size"):
        parse_spec(["maze"], bubble_size="huge")
    import argparse

    parser = argparse.ArgumentParser()
    add_sweep_subcommand(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["sweep", "random:1", "--bubble-size", "adaptive"])
    assert args.bubble_size == "adaptive"
    assert parser.parse_args(["sweep", "random:1"]).bubble_size is None


def test_an_adaptive_sweep_runs_in_the_pool_as_it_runs_here(tmp_path):
    """The option reaches the worker processes (their warm-up prepares the adaptive navigator)
    and the rows hold the certificates of in-process adaptive runs, bit for bit; a rerun with
    the option resumes, one with ``bubble_size="fixed"`` does not take the adaptive rows for
    fixed ones."""
    from switchpot.kinds.navigation import navigate
    from switchpot.sweep import CERTIFICATE_COLUMNS, parse_spec, run_sweep

    jobs = parse_spec(["random:2"], seed=2005, bubble_size="adaptive")
    report = run_sweep(jobs, tmp_path, workers=1, progress=False)
    assert report.ran == 2
    for job, row in zip(jobs, report.rows, strict=True):
        assert row["job_id"] == job.job_id
        try:
            certificate = navigate(job.build()).certificate.as_dict()
        except NoPathError:
            assert row["status"] == "no_path"
            continue
        certificate.pop("checks")  # the named checks: a list, no column of the table
        assert {c: row[c] for c in CERTIFICATE_COLUMNS} == {
            key_for(name): value for name, value in certificate.items()
        }
    assert run_sweep(jobs, tmp_path, workers=1, progress=False).skipped == 2
    fixed = parse_spec(["random:2"], seed=2005, bubble_size="fixed")
    logged = {r["fingerprint"] for r in report.rows}
    assert not logged & {j.fingerprint for j in fixed}


# -- the README's claims about the two settings ----------------------------------------------
def test_adaptive_and_fixed_bubbles_give_the_same_maze_run():
    """README: "maps the fixed bubble passes keep their route and the default maze is the same
    run (237 s, 195 switches)": bit for bit."""
    from switchpot.maps import default_maze
    from switchpot.scenario import default_scenario
    from tests.switchpot.test_switching import maze_run  # the default (adaptive) maze run

    assert NavigationSettings().bubble_size == "adaptive"
    scenario = default_scenario()
    fixed = navigator(default_maze().scene, NavigationSettings(bubble_size="fixed"))
    runs = [maze_run(), fixed.run(scenario.start, scenario.goal)]
    np.testing.assert_array_equal(runs[0].x, runs[1].x)
    np.testing.assert_array_equal(runs[0].tau, runs[1].tau)
    assert (round(float(runs[0].t[-1]), 2), runs[0].certificate.switches) == (237.0, 195)


def test_a_shrinking_goal_bubble_on_the_maze_gives_the_readme_numbers():
    """README: with ``goal_bubble="shrink"`` the maze takes 251 s and 199 switches and ends
    0.7 cm from the goal (instead of 237 s, 195, 1.8 cm)."""
    from switchpot.maps import default_maze
    from switchpot.scenario import default_scenario

    scenario = default_scenario()
    settings = dataclasses.replace(ADAPTIVE, goal_bubble="shrink")
    result = navigator(default_maze().scene, settings).run(scenario.start, scenario.goal)
    c = result.certificate
    assert c.holds, c.violations
    assert (round(float(result.t[-1])), c.switches) == (251, 199)
    assert round(100 * c.final_position_error, 1) == 0.7


#: The 5 rooms of ``switchpot sweep random:1000 --seed 2005`` whose heading had not settled
#: at 600 s with the full goal bubble, and whether "shrink" reaches their goals (README: 4 of 5,
#: at 467, 189, 181 and 280 s; room 00053 circles the goal in small bubbles near a wall).
SHRINK_ROOMS = {85: 467.0, 343: 189.0, 346: 181.0, 917: 280.0, 53: None}


@pytest.mark.parametrize("room", list(SHRINK_ROOMS))
def test_a_shrinking_goal_bubble_reaches_4_of_the_5_unsettled_rooms(room):
    from switchpot.sweep import random_scenario, scene_seed

    scenario = random_scenario(scene_seed(2005, room))
    nav = navigator(scenario.scene, dataclasses.replace(ADAPTIVE, goal_bubble="shrink"))
    result = nav.run(scenario.start, scenario.goal)
    c = result.certificate
    expected = SHRINK_ROOMS[room]
    assert c.goal_reached == (expected is not None), c.violations
    if expected is not None:
        assert c.holds and round(c.time) == pytest.approx(expected, abs=1.0)
    assert_safe(nav, result, scenario.scene)


def _find_sized_bubble_one_query_per_size(scene, position, target, *, Ri, radii, steps,
                                          directions, radial_steps, preference):
    """find_sized_bubble as it was written first: one clearance query per size (the
    reference the batched search must equal to the bit)."""
    from switchpot.navigation.bubbles import _preferred

    r, g = np.asarray(position, dtype=float), np.asarray(target, dtype=float)
    gap = g - r
    distance = float(np.hypot(*gap))

    def straight(xi):
        return g.copy() if distance <= xi else r + gap * (xi / distance)

    first = straight(steps[0])
    if scene.bubble_is_free(first, Ri + radii[0]):
        return first, radii[0]
    if distance <= steps[0]:
        room = float(scene.clearance(g[None, :])[0])
        for R, xi in zip(radii, steps, strict=True):
            if distance <= xi and room >= Ri + R:
                return g.copy(), R
    fractions = np.linspace(0.0, 1.0, radial_steps + 1)
    beta = np.linspace(-np.pi, np.pi, directions, endpoint=False) + math.atan2(gap[1], gap[0])
    unit = np.stack(
        [np.outer(fractions, np.cos(beta)).ravel(), np.outer(fractions, np.sin(beta)).ravel()],
        axis=1,
    )
    best = []
    for k, (R, xi) in enumerate(zip(radii, steps, strict=True)):
        centres = np.vstack([straight(xi)[None, :], r + xi * unit])
        room = scene.clearance(centres)
        free = room >= Ri + R
        if free.any():
            d = np.linalg.norm(centres[free] - g, axis=1)
            i = int(np.argmin(d))
            best.append((distance - float(d[i]), centres[free][i], float(room[free][i])))
        else:
            best.append((-np.inf, None, 0.0))
        rest = min(steps[k + 1], distance) if k + 1 < len(radii) else -np.inf
        chosen = _preferred([b[0] for b in best], rest, preference)
        if chosen is not None:
            break
    _, centre, room = best[chosen]
    if centre is None:
        return None
    return centre.copy(), next(R for R in radii[: chosen + 1] if room >= Ri + R)


def test_the_batched_size_search_finds_the_bubbles_of_one_query_per_size_to_the_bit():
    from switchpot.navigation.bubbles import find_sized_bubble
    from switchpot.sweep import random_scenario, scene_seed

    rng = np.random.default_rng(5)
    Ri, radii = 0.203, (0.203, 0.16646, 0.12992, 0.09338, 0.05684, 0.0203)
    steps = tuple(0.7 * R for R in radii)
    deep = 0
    for k in range(12):
        scene = random_scenario(scene_seed(2005, k)).scene
        lo, hi = scene.extent()
        for _ in range(150):
            position = rng.uniform(lo, hi)
            target = position + rng.normal(size=2) * 0.5
            for preference in (0.5, 0.9):
                kw = dict(Ri=Ri, radii=radii, steps=steps, directions=48, radial_steps=6,
                          preference=preference)  # fmt: skip
                got = find_sized_bubble(scene, position, target, **kw)
                want = _find_sized_bubble_one_query_per_size(scene, position, target, **kw)
                if want is None:
                    assert got is None
                    continue
                assert got[0].tobytes() == want[0].tobytes() and got[1] == want[1]
                deep += want[1] < radii[1]
    assert deep > 50  # the sizes after the first were searched often
