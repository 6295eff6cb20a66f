"""Random 2-D scenes (issue 7, "Reliability"): the planner returns a valid chain or our
:class:`NoPathError`, and every closed-loop unicycle run that starts feasibly reaches its goal
with every bound, or stops safely inside its bubble.

Outcomes are counted and printed in pytest's terminal summary (see ``conftest.py``):

* planner: ``planned`` / ``no_path`` over 300 seeded scenes, and 200 more drawn by hypothesis
  (derandomised, no example database);
* navigation (48 seeded scenes with Table 3.1's robot): ``reached`` (the certificate holds),
  ``stopped safely, narrow plan`` / ``stopped safely, other`` (see :func:`classify`),
  ``no_path``.

A *stall* is a run that ends without reaching the goal (the navigator stops it once the robot
has made no progress for ``stall_time``, reporting ``certificate.stalled``, or it reaches
``t_max``) while every bound held and the robot was inside its active bubble all along. It is
the safe outcome Alg. 3.5.1 promises when no feasible bubble leads on; it is split by whether
the plan passes gaps narrower than the full bubble ``Ro = 2 Ri`` (the default adaptive bubbles
shrink there, with a smaller gain) or not. With fixed bubbles (session 1) these 48 rooms gave
32 reached, 16 no path; with adaptive ones 43 reached, 2 stopped safely at ``t_max``, 3 no
path.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import ndimage

from switchpot.errors import NoPathError
from switchpot.geometry import Scene
from switchpot.maps import random_circles
from switchpot.planner import BubbleChain, plan_bubbles
from switchpot.vehicles.unicycle import (
    UNICYCLE_CONTROL_TABLE_3_1,
    NavigationResult,
    NavigationSettings,
    UnicycleNavigator,
)
from tests.conftest import compiled_model
from tests.properties.conftest import record

P = UNICYCLE_CONTROL_TABLE_3_1
DELTA_OFFSET = 0.1  # plan_bubbles' default
#: Grid spacing [m] and clearance margin [m] of the independent reachability check: with a margin
#: of at least the spacing, 8-connected grid cells with clearance > keep + margin prove a free
#: path with clearance > keep exists (the clearance is 1-Lipschitz).
GRID, MARGIN = 0.04, 0.05


def check_chain(chain: BubbleChain, scene: Scene, start, goal, robot_radius: float) -> None:
    """Assert Alg. 1.2.1's guarantees, recomputed from the scene alone.

    Parameters
    ----------
    chain : BubbleChain
    scene : Scene
    start, goal : array_like, shape (2,)
        [m].
    robot_radius : float
        [m].
    """
    centres, radii = chain.centres(), chain.radii()
    n = len(chain)
    assert n >= 2
    np.testing.assert_array_equal(centres[0], start)  # joins the start ...
    np.testing.assert_array_equal(centres[-1], goal)  # ... and the goal
    assert [b.parent for b in chain] == [*range(1, n), None]
    clearance = scene.clearance(centres)
    # every bubble is free: radius <= clearance of its centre (equal: no radius cap here)
    assert (radii > 0).all()
    np.testing.assert_allclose(radii, clearance, rtol=0, atol=1e-12)
    assert (radii <= clearance).all()
    # the start and goal bubbles hold the robot, the others exceed the minimum size
    assert radii[0] > robot_radius and radii[-1] > robot_radius
    assert (radii[1:-1] > (1 + DELTA_OFFSET) * robot_radius).all()
    # consecutive bubbles overlap; in fact each centre lies in the closure of the next bubble
    gaps = np.linalg.norm(np.diff(centres, axis=0), axis=1)
    assert (gaps < radii[:-1] + radii[1:]).all()
    assert (gaps <= radii[1:] * (1 + 1e-12)).all()
    # so the polyline through the centres stays in free space
    assert scene.path_clearance(centres, 0.01) > -1e-12


def wide_path_exists(scene: Scene, start, goal, size: float, keep: float) -> bool:
    """Whether a grid path with clearance ``> keep + MARGIN`` joins ``start`` and ``goal``
    (independent of the planner: a flood fill of the free grid cells)."""
    g = np.arange(GRID / 2, size, GRID)
    X, Y = np.meshgrid(g, g, indexing="ij")
    cl = scene.clearance(np.stack([X.ravel(), Y.ravel()], axis=1)).reshape(X.shape)
    labels, _ = ndimage.label(cl > keep + MARGIN, structure=np.ones((3, 3)))

    def cell(p) -> tuple[int, int]:
        i = np.clip((np.asarray(p) / GRID).astype(int), 0, len(g) - 1)
        return int(i[0]), int(i[1])

    a, b = labels[cell(start)], labels[cell(goal)]
    return bool(a and a == b)


def plan_or_no_path(n, size, coverage, robot_radius, seed) -> str:
    """Plan one random scene and check the outcome; returns ``planned`` or ``no_path``."""
    scene, start, goal = random_circles(n, size, seed, coverage=coverage, robot_radius=robot_radius)
    try:
        chain = plan_bubbles(scene, start, goal, robot_radius)
    except NoPathError as exc:
        assert "max_bubbles" in str(exc) or "no path" in str(exc)
        # a false "no path": a route with a margin exists, the planner must find it
        keep = (1 + DELTA_OFFSET) * robot_radius
        assert not wide_path_exists(scene, start, goal, size, keep), (n, size, seed)
        return "no_path"
    check_chain(chain, scene, start, goal, robot_radius)
    return "planned"


def test_planner_on_300_seeded_random_scenes_returns_a_valid_chain_or_no_path():
    """Explicit seeds, so the scenes (and the tally) are the same in every run."""
    tally: Counter[str] = Counter()
    for seed in range(300):
        rng = np.random.default_rng(seed)
        n = int(rng.integers(0, 41))
        size = float(rng.uniform(3.0, 12.0))
        coverage = float(rng.uniform(0.05, 0.4))
        robot_radius = float(rng.uniform(0.1, 0.45))
        outcome = plan_or_no_path(n, size, coverage, robot_radius, seed)
        tally[outcome] += 1
    record("random scenes: planner (300 seeded)", tally)
    # the generator exercises both outcomes
    assert tally["planned"] >= 150 and tally["no_path"] >= 20, tally


def test_planner_on_200_hypothesis_scenes():
    """The same property on hypothesis' draws (edges: no circles, the smallest rooms, the
    largest robots), derandomised and without an example database."""
    tally: Counter[str] = Counter()

    @settings(
        max_examples=200,
        derandomize=True,
        database=None,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow],
    )
    @given(
        n=st.integers(0, 40),
        size=st.floats(3.0, 12.0),
        coverage=st.floats(0.05, 0.4),
        robot_radius=st.floats(0.1, 0.45),
        seed=st.integers(0, 2**31 - 1),
    )
    def check(n, size, coverage, robot_radius, seed):
        tally[plan_or_no_path(n, size, coverage, robot_radius, seed)] += 1

    check()
    record("random scenes: planner (200 hypothesis)", tally)
    assert sum(tally.values()) == 200 and tally["planned"] and tally["no_path"], tally


# -- closed-loop navigation ------------------------------------------------------------------------
NAVIGATION_SEEDS = range(48)
T_MAX = 400.0  # [s]; the slowest run that reached its goal took 264 s on these scenes


def navigation_scene(seed: int) -> tuple[Scene, np.ndarray, np.ndarray]:
    """A small random room for Table 3.1's robot, with random start and goal headings.

    Returns
    -------
    scene : Scene
    start, goal : numpy.ndarray, shape (3,)
        ``[x, y, theta]`` [m, m, rad]; both at least ``3 Ri > Ro`` from every obstacle and wall,
        so the run starts feasibly.
    """
    rng = np.random.default_rng(10_000 + seed)
    n = int(rng.integers(0, 13))
    size = float(rng.uniform(3.0, 6.0))
    coverage = float(rng.uniform(0.05, 0.3))
    heading, goal_heading = rng.uniform(-math.pi, math.pi, 2)
    scene, start, goal = random_circles(n, size, seed, coverage=coverage, robot_radius=P.Ri)
    return scene, np.array([*start, heading]), np.array([*goal, goal_heading])


def classify(result: NavigationResult, settings_: NavigationSettings) -> str:
    """``reached``, ``stopped safely, narrow plan``, ``stopped safely, other``, or
    ``UNSAFE: ...``.

    Parameters
    ----------
    result : NavigationResult
    settings_ : NavigationSettings

    Returns
    -------
    str
    """
    c = result.certificate
    if c.holds:
        return "reached"
    failed = [
        name
        for name, ok in (
            ("torque", c.max_torque_ratio <= 1.0),
            ("kinetic energy", c.max_kinetic_ratio <= 1.0),
            ("collision", c.min_clearance > 0.0),
            ("left its bubble", not c.left_bubble),
            ("Lyapunov rose", c.lyapunov_monotone),
            # a run that neither reached the goal nor was stopped as stalled (nor ran to t_max)
            # ended for no stated reason
            (
                "ended early without a reason",
                c.stalled or c.time >= settings_.t_max - settings_.decision_period,
            ),
        )
        if not ok
    ]
    if failed:
        return "UNSAFE: " + ", ".join(failed)
    narrow = bool((result.plan.radii() < P.Ro).any())
    return "stopped safely, narrow plan" if narrow else "stopped safely, other"


def test_random_scenes_reach_the_goal_or_stop_safely_inside_the_bubble():
    nav_settings = NavigationSettings(t_max=T_MAX)
    tally: Counter[str] = Counter()
    unsafe = []
    for seed in NAVIGATION_SEEDS:
        scene, start, goal = navigation_scene(seed)
        navigator = UnicycleNavigator(compiled_model("unicycle"), scene, settings=nav_settings)
        try:
            result = navigator.run(start, goal)
        except NoPathError:
            tally["no_path"] += 1
            continue
        outcome = classify(result, nav_settings)
        tally[outcome] += 1
        if outcome.startswith("UNSAFE"):
            unsafe.append((seed, outcome, result.certificate.as_dict()))
            continue
        # recomputed from the trajectory: no collision, inside the active bubble throughout
        assert (scene.clearance(result.x[:, :2]) > P.Ri).all(), seed
        assert (result.rho_ratio < 1.0).all(), seed
        torque = np.linalg.norm(result.tau, axis=1)
        assert torque.max() <= P.tau_max, seed
        if outcome == "reached":
            c = result.certificate
            assert c.final_position_error <= P.delta * P.Ri
            assert [s.mode for s in result.segments][-1] == "final"
    record("random scenes: navigation", tally)
    assert not unsafe, unsafe
    assert sum(tally.values()) == len(NAVIGATION_SEEDS)
    # the safe stops are not a silent majority: most rooms are reached
    assert tally["reached"] >= 0.8 * len(NAVIGATION_SEEDS), tally


@pytest.mark.parametrize("seed", [3, 5])
def test_a_scene_without_a_path_raises_our_no_path_error(seed):
    """The navigation seeds without a path fail with NoPathError, which names the problem."""
    scene, start, goal = navigation_scene(seed)
    navigator = UnicycleNavigator(compiled_model("unicycle"), scene)
    with pytest.raises(NoPathError, match="no path|max_bubbles") as err:
        navigator.run(start, goal)
    assert isinstance(err.value, ValueError)
