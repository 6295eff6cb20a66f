"""Props. 3.1 and 3.2 directly, from random starts inside one bubble (not only through the maze
reaching its goal): controller A (3.15) drives the robot to the centre, ``rho -> 0``, with any
heading; controller B (3.19) turns it to the bubble's heading, ``theta -> 0``, and onto its
``Yo`` axis, ``xc -> 0``; ``V = Kp U_Sigma + U_KE`` never rises on the way.

Both are asymptotic, and slow near the goal manifold (the pull there is ``~ Kp rho / R^2``), so
each start runs 240 s (A) or 600 s (B) in the bubble of Table 3.1 (``R = 0.203 m``) and the
test asks for the values measured at the end with a 1.5x margin: ``rho / R`` below 0.077 for A
(measured 0.051), ``|theta|`` below 0.032 rad and ``|xc| / R`` below 0.075 for B (measured 0.021
and 0.049). Starts the gain interval refuses ((2.24), (2.34), (2.46): too fast for where they
are) are not run; most are feasible.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from switchpot.control import BubbleFrame
from switchpot.maps import default_maze
from switchpot.vehicles.unicycle import UNICYCLE_CONTROL_TABLE_3_1 as P
from switchpot.vehicles.unicycle import UnicycleNavigator
from tests.conftest import compiled_model

DURATION = {"A": 240.0, "B": 600.0}  # [s] in the bubble
STARTS = 20
BUBBLE = BubbleFrame(0.0, 0.0, 0.0, P.R)  # the bubble's frame is the world's


@functools.cache
def navigator() -> UnicycleNavigator:
    return UnicycleNavigator(compiled_model("unicycle"), default_maze().scene)


@functools.cache
def runs(kind: str) -> tuple[np.ndarray, int]:
    """``(rho / R, |theta|, |xc| / R, largest relative rise of V, V_end / V_0)`` per feasible
    start, and how many starts were refused."""
    nav = navigator()
    loop = nav.loop(kind)
    periods = int(round(DURATION[kind] / (loop.dt * loop.steps)))
    rng = np.random.default_rng({"A": 31, "B": 32}[kind])
    rows, refused = [], 0
    for _ in range(STARTS):
        radius, angle = P.R * math.sqrt(rng.uniform(0, 0.9**2)), rng.uniform(-math.pi, math.pi)
        x = np.array([radius * math.cos(angle), radius * math.sin(angle),
                      rng.uniform(-math.pi, math.pi), rng.uniform(-0.05, 0.05),
                      rng.uniform(-0.3, 0.3)])  # fmt: skip
        Kp = nav.check_dynamic_feasibility(x, BUBBLE, kind)
        if Kp is None:
            refused += 1
            continue
        params = nav.controllers[kind].params(Kp, BUBBLE)
        levels = []
        for _ in range(periods):
            _, _, monitor, x = loop(x, params)
            levels.append(np.asarray(monitor)[2])
        V = np.concatenate(levels)
        rise = float(np.max(np.diff(V) / np.abs(V[:-1])))
        end = np.asarray(x).ravel()
        rows.append((math.hypot(end[0], end[1]) / P.R, abs(math.remainder(end[2], 2 * math.pi)),
                     abs(end[0]) / P.R, rise, V[-1] / V[0]))  # fmt: skip
    return np.array(rows), refused


@pytest.mark.parametrize("kind", ["A", "B"])
def test_the_lyapunov_function_never_rises_and_most_starts_are_feasible(kind):
    rows, refused = runs(kind)
    assert refused <= 8  # measured 5 (A) and 6 (B) of 20
    assert (rows[:, 3] <= 1e-9).all()  # V rose nowhere beyond round-off
    assert (rows[:, 4] < 1).all()


def test_proposition_3_1_controller_a_reaches_the_centre_with_any_heading():
    rows, _ = runs("A")
    assert rows[:, 0].max() < 0.077  # rho / R; measured max 0.051
    # "though not necessarily with the correct orientation": some end far from theta = 0
    assert rows[:, 1].max() > 1.0
    assert np.median(rows[:, 4]) < 0.05  # V fell by more than 95 % for most starts


def test_proposition_3_2_controller_b_turns_to_the_heading_on_the_y_axis():
    rows, _ = runs("B")
    assert rows[:, 1].max() < 0.032  # |theta| [rad]; measured max 0.021
    assert rows[:, 2].max() < 0.075  # |xc| / R; measured max 0.049
    # B does not pull to the centre: yc stays where the robot settled (|yc| < R)
    assert rows[:, 0].max() < 1.0 and rows[:, 0].max() > 0.2
