"""The compiled bubble search (switchpot.navigation.native, bubbles.c) against its Python
reference: the same centre and radius to the bit on random scenes and points, and the Python
code itself (with one warning when no compiler exists) wherever the C cannot serve."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from switchpot.codegen import native as native_module
from switchpot.errors import CacheWarning, CCompilerError
from switchpot.geometry import Scene
from switchpot.navigation import bubbles, native

RADII = (0.3, 0.25, 0.2, 0.15, 0.1)


def _random_scene(rng) -> Scene:
    nb, ns = int(rng.integers(0, 9)), int(rng.integers(0, 4))
    bounds = ((0.0, 0.0), (5.0, 4.0)) if rng.random() < 0.7 else None
    return Scene(
        2,
        ball_centres=rng.uniform(0.0, 5.0, (nb, 2)),
        ball_radii=rng.uniform(0.1, 0.8, nb),
        segments=rng.uniform(0.0, 5.0, (ns, 2, 2)),
        bounds=bounds,
    )


def _same(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    if isinstance(b, tuple):
        return np.array_equal(a[0], b[0]) and a[1] == b[1] and type(a[1]) is type(b[1])
    return np.array_equal(a, b)


def _compare(scene, rng, cases: int, tally: dict[str, int]) -> None:
    assert native.kernel(scene) is not None
    for _ in range(cases):
        position = rng.uniform(-0.5, 5.5, 2)  # outside the bounds too
        spread = 0.1 if rng.random() < 0.4 else 2.0  # target often within reach
        target = position + rng.normal(0.0, spread, 2)
        directions, radial = int(rng.integers(3, 50)), int(rng.integers(1, 7))
        radii = RADII[: int(rng.integers(1, len(RADII) + 1))]
        sized = dict(
            Ri=0.1,
            radii=radii,
            steps=tuple(0.5 * R for R in radii),
            directions=directions,
            radial_steps=radial,
            preference=float(rng.choice([0.0, 0.5, 0.8, 1.0])),
        )
        got = bubbles.find_sized_bubble(scene, position, target, **sized)
        want = bubbles._find_sized_bubble_python(scene, position, target, **sized)
        assert _same(got, want), (position, target, sized, got, want)
        fixed = dict(radius=0.35, step=0.15, directions=directions, radial_steps=radial)
        got = bubbles.find_free_bubble(scene, position, target, **fixed)
        want = bubbles._find_free_bubble_python(scene, position, target, **fixed)
        assert _same(got, want), (position, target, fixed, got, want)
        tally["none" if want is None else "found"] += 1
        if want is not None and np.array_equal(want, target):
            tally["target"] += 1
        points = rng.uniform(-1.0, 6.0, (int(rng.integers(1, 30)), 2))
        assert np.array_equal(native.kernel(scene).clearance(points), scene.clearance(points))


@pytest.mark.parametrize("seed", range(4))
def test_the_compiled_search_gives_the_python_results_to_the_bit(seed):
    rng = np.random.default_rng(1000 + seed)
    tally = {"none": 0, "found": 0, "target": 0}
    for _ in range(40):
        _compare(_random_scene(rng), rng, 20, tally)
    # the cases that matter were met: no free centre, a free one, the target itself
    assert min(tally.values()) > 10, tally


def test_edge_scenes_give_the_python_results_to_the_bit(rng):
    tally = {"none": 0, "found": 0, "target": 0}
    scenes = [
        Scene(2),  # empty and unbounded: every centre is free
        Scene(2, bounds=((0.0, 0.0), (1.0, 1.0))),  # bounds only (a tight box)
        Scene(2, segments=[[[0.0, 0.0], [0.0, 0.0]], [[1.0, 0.0], [1.0, 3.0]]]),  # a point wall
        Scene(2, ball_centres=[[2.0, 2.0]], ball_radii=[1.9]),  # nearly all blocked
        Scene(2, ball_centres=[[0.5 * i, 2.0] for i in range(10)], ball_radii=[0.2] * 10,
              bounds=((0.0, 0.0), (5.0, 4.0))),
    ]
    for scene in scenes:
        _compare(scene, rng, 150, tally)
    assert tally["none"] and tally["found"] and tally["target"], tally


def test_a_boxed_robot_has_no_bubble_either_way():
    boxed = Scene(2, bounds=((0.0, 0.0), (0.3, 0.3)))
    kw = dict(Ri=0.1, radii=RADII, steps=tuple(0.5 * R for R in RADII), directions=12,
              radial_steps=3, preference=0.8)
    position, target = np.array([0.15, 0.15]), np.array([3.0, 3.0])
    assert native.kernel(boxed) is not None
    assert bubbles.find_sized_bubble(boxed, position, target, **kw) is None
    assert bubbles._find_sized_bubble_python(boxed, position, target, **kw) is None


def test_the_python_code_serves_3d_large_and_non_finite_queries(rng):
    assert native.kernel(Scene(3, ball_centres=[[0.0, 0.0, 0.0]], ball_radii=[1.0])) is None
    many = Scene(2, ball_centres=rng.uniform(0, 20, (80, 2)), ball_radii=np.full(80, 0.1))
    assert native.kernel(many) is None  # its clearance goes through a KD-tree
    small = Scene(2, ball_centres=[[1.0, 1.0]], ball_radii=[0.5])
    kernel = native.kernel(small)
    nan = np.array([np.nan, 0.0])
    assert kernel.find_free(nan, np.zeros(2), 0.3, 0.1, 8, 2) is NotImplemented
    kw = dict(Ri=0.1, radii=RADII, steps=RADII, directions=8, radial_steps=2, preference=0.8)
    assert _same(
        bubbles.find_sized_bubble(small, nan, np.zeros(2), **kw),
        bubbles._find_sized_bubble_python(small, nan, np.zeros(2), **kw),
    )


def test_switchpot_no_native_runs_the_python_search(monkeypatch):
    monkeypatch.setenv("SWITCHPOT_NO_NATIVE", "1")
    scene = Scene(2, ball_centres=[[1.0, 0.0]], ball_radii=[0.5])
    assert native.kernel(scene) is None and native.library() is None
    called = []
    reference = bubbles._find_free_bubble_python
    monkeypatch.setattr(
        bubbles, "_find_free_bubble_python", lambda *a, **k: called.append(1) or reference(*a, **k)
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # turned off on purpose: no warning
        centre = bubbles.find_free_bubble(
            scene, np.zeros(2), np.array([2.0, 0.0]), radius=0.3, step=0.2, directions=16,
            radial_steps=3,
        )
    assert called == [1] and centre is not None


def test_without_a_compiler_the_python_search_runs_with_one_warning(monkeypatch):
    def no_compiler():
        raise CCompilerError("no C compiler found (tried $CC, cc, gcc, clang)")

    monkeypatch.setattr(native_module, "find_compiler", no_compiler)
    monkeypatch.setattr(native_module, "_warned", set())
    monkeypatch.setattr(native, "_state", {})
    monkeypatch.setattr(native, "_kernels", native.weakref.WeakKeyDictionary())
    kw = dict(radius=0.3, step=0.2, directions=16, radial_steps=3)
    scene = Scene(2, ball_centres=[[1.0, 0.0]], ball_radii=[0.5])
    with pytest.warns(CacheWarning, match="bubble search runs in Python"):
        first = bubbles.find_free_bubble(scene, np.zeros(2), np.array([2.0, 0.0]), **kw)
    assert native.kernel(scene) is None
    other = Scene(2, ball_centres=[[1.0, 1.0]], ball_radii=[0.5])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # once only
        bubbles.find_free_bubble(other, np.zeros(2), np.array([2.0, 0.0]), **kw)
    assert _same(first, bubbles._find_free_bubble_python(
        scene, np.zeros(2), np.array([2.0, 0.0]), **kw))


def test_the_c_source_ships_beside_its_module():
    from importlib import resources

    source = resources.files("switchpot.navigation").joinpath("bubbles.c").read_text()
    assert "switchpot_find_sized" in source and "switchpot_find_free" in source


def test_switchpot_no_native_search_keeps_the_python_search_only(monkeypatch):
    monkeypatch.setenv("SWITCHPOT_NO_NATIVE_SEARCH", "1")
    assert not native.search_enabled() and native_module.enabled()
    assert native.kernel(Scene(2, ball_centres=[[1.0, 0.0]], ball_radii=[0.5])) is None


def test_the_plan_lookup_in_c_is_enclosing_to_the_bit(rng):
    from switchpot.kinds.navigation import navigator_for
    from switchpot.scenario import default_scenario

    scenario = default_scenario()  # the maze: 60-odd plan bubbles
    plan = navigator_for(scenario).plan(scenario.start[:2], scenario.goal[:2])
    lo, hi = scenario.scene.extent(0.5)
    points = list(rng.uniform(lo, hi, (3000, 2)))
    # on the bubbles' boundaries (the comparison is <=) and at their centres
    points += [b.centre + b.radius * np.array([1.0, 0.0]) for b in plan.bubbles]
    points += [b.centre for b in plan.bubbles]
    found = 0
    for p in points:
        got = native.enclosing(plan, float(p[0]), float(p[1]))
        assert got == plan.enclosing(p)
        found += got is not None
    assert 100 < found < len(points)


def test_certified_gain_is_gain_interval_pick_to_the_bit(rng):
    from switchpot.bounds import gain_interval
    from switchpot.navigation.parameters import UNICYCLE_CONTROL_TABLE_3_1 as P

    hits = 0
    for _ in range(3000):
        U_sigma = float(rng.choice([0.0, 1.0, rng.uniform(-0.1, 1.1)]))
        U_KE = float(rng.uniform(0.0, 1.5 * P.U_KE_max))
        B, chi, f, margin = rng.uniform(0.5, 2), rng.uniform(0.1, 5), rng.uniform(0.05, 0.95), 0.0
        if rng.random() < 0.3:
            margin = float(rng.uniform(0.0, 0.2))
        want = gain_interval(U_sigma + margin, U_KE, U_KE_max=P.U_KE_max, tau_max=P.tau_max,
                             B_norm=B, chi_m=chi)
        got = bubbles.certified_gain(U_sigma, U_KE, P, B_norm=B, chi_m=chi, kp_fraction=f,
                                     margin=margin)
        assert got == (want.pick(f) if want.feasible else None)
        hits += want.feasible
    assert 100 < hits < 2900


def test_wrap_angle_of_a_number_is_the_arrays_value_and_sign(rng):
    import math

    from switchpot.potentials import wrap_angle

    values = [*rng.uniform(-40.0, 40.0, 5000), 0.0, -0.0, math.pi, -math.pi, 1e300, -1e-300]
    values += [k * math.pi for k in range(-9, 10)]
    for v in values:
        arrays = float(np.asarray(v) - 2 * np.pi * np.ceil((np.asarray(v) - np.pi) / (2 * np.pi)))
        got = wrap_angle(float(v))
        assert got == arrays and math.copysign(1.0, got) == math.copysign(1.0, arrays)
    assert math.isnan(wrap_angle(float("nan")))


def test_fast_function_scalars_are_the_first_entries_of_a_call(rng):
    import casadi as ca

    from switchpot.simulate import FastFunction

    x = ca.SX.sym("x", 3)
    f = FastFunction(ca.Function("f", [x], [ca.sin(x[0]) * x[1], ca.vertcat(x[2] ** 2, x[0])]))
    for _ in range(20):
        v = rng.normal(size=3)
        a, b = f(v)
        assert f.scalars(v) == [a[0, 0], b[0, 0]]


def _bits(segment) -> tuple:
    b = segment.bubble
    return (segment.t0, segment.kind, segment.mode, segment.switched, float(segment.Kp).hex(),
            *(float(v).hex() for v in (b.x, b.y, b.angle, b.R)))


@pytest.mark.parametrize("size", ["adaptive", "fixed"])
def test_the_c_decision_is_the_python_decision_to_the_bit(size, rng):
    import dataclasses

    from switchpot.kinds.navigation import navigator_for
    from switchpot.scenario import default_scenario

    scenario = default_scenario()
    settings = dataclasses.replace(scenario.settings, bubble_size=size)
    navigator = navigator_for(dataclasses.replace(scenario, settings=settings))
    navigator.prepare()
    plan = navigator.plan(scenario.start[:2], scenario.goal[:2])
    result = navigator.run(scenario.start, scenario.goal, plan=plan)
    goal = np.asarray(scenario.goal, dtype=float)
    assert navigator._decision(plan, goal) is not None  # the C decision serves this run
    steps = navigator.settings.steps
    tally: dict[tuple, int] = {}
    outside = 0
    for i, segment in enumerate(result.segments[:-1]):
        if segment.mode != "run" or i % 3:
            continue
        for trial in range(4):
            x = result.x[(i + 1) * steps].copy()
            if trial:  # off the trajectory: other positions, headings and speeds
                x[:2] += rng.normal(0.0, 0.05, 2)
                x[2] += rng.normal(0.0, 1.0)
                x[3:] += rng.normal(0.0, 0.3, 2)
            current = segment
            if trial == 3:  # a bubble moved off, often outside the plan's union
                moved = dataclasses.replace(segment.bubble, x=segment.bubble.x + 0.5)
                current = dataclasses.replace(segment, bubble=moved)
                outside += plan.enclosing((moved.x, moved.y)) is None
            got = navigator.decide(current, x, 1.5, plan, goal)
            # an explicit bubble_axis takes the Python decision
            want = navigator.decide(current, x, 1.5, plan, goal,
                                    bubble_axis=navigator.settings.bubble_axis)
            assert _bits(got) == _bits(want)
            key = (want.switched, want.mode)
            tally[key] = tally.get(key, 0) + 1
    # kept, switched, and the goal bubble reached; bubbles outside the plan
    assert {(False, "run"), (True, "run"), (True, "goal")} <= set(tally), tally
    assert outside > 5


def test_without_the_native_search_the_python_decision_runs(monkeypatch):
    from switchpot.kinds.navigation import navigator_for
    from switchpot.scenario import default_scenario

    monkeypatch.setenv("SWITCHPOT_NO_NATIVE_SEARCH", "1")
    scenario = default_scenario()
    navigator = navigator_for(scenario)
    navigator.scene = Scene(2, ball_centres=scenario.scene.ball_centres,
                            ball_radii=scenario.scene.ball_radii,
                            segments=scenario.scene.segments, bounds=scenario.scene.bounds)
    plan = navigator.plan(scenario.start[:2], scenario.goal[:2])
    assert navigator._decision(plan, np.asarray(scenario.goal, dtype=float)) is None


def test_a_lyapunov_function_of_another_shape_keeps_the_python_decision():
    """The C decision fills a state of nx and the parameters [Kp, x0, y0, angle, R]: a native
    Lyapunov function with another parameter layout would be read out of bounds."""
    import casadi as ca

    from switchpot.kinds.navigation import navigator_for
    from switchpot.scenario import default_scenario

    scenario = default_scenario()
    navigator = navigator_for(scenario)
    navigator.prepare()
    plan = navigator.plan(scenario.start[:2], scenario.goal[:2])
    goal = np.asarray(scenario.goal, dtype=float)
    assert navigator._build_decision(plan, goal) is not None
    x, theta = ca.SX.sym("x", navigator.model.nx), ca.SX.sym("theta", 6)
    from switchpot.codegen.native import native as native_code

    # compiled like the real one (a function the C could call): only its shape differs
    other = native_code(ca.Function("other_shape", [x, theta], [theta[0], theta[5], x[0]]))
    assert native._casadi_entry(other) is not None
    navigator._native_lyapunov = {**navigator._native_lyapunov, "A": other}
    assert navigator._build_decision(plan, goal) is None
