"""The notebooks' explorers (switchpot.explore): their callbacks without a browser, and their
widgets driven by setting a control's value.

05: moving the goal re-solves warm (no more iterations than a cold solve), the plan ends at the
new goal and holds the pitch bound at the nodes, moving the pitch bound moves the binding
constraint, a refused bound gives our message. 02: the room seed changes the chain. 03, 04: a
gain is flagged just outside its certified interval and not just inside (1 -+ 1e-6 of each end),
and what the wing does there agrees.
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import ipywidgets
import numpy as np
import pytest

from switchpot.explore.helicopter import HelicopterGainExplorer
from switchpot.explore.navigation import NavigationExplorer
from switchpot.explore.nmpc import PlanExplorer
from switchpot.explore.pendulum import PendulumGainExplorer
from switchpot.explore.ui import ExplorerUI, GainInterval
from switchpot.nmpc.planners import WheeledPendulumPlanner
from switchpot.nmpc.problems import IWP_PLAN_TABLE_6_1
from tests.conftest import compiled_model

ALPHA_M = math.radians(20.0)
EDGE = 1e-6  # probe each end of a certified interval at (1 -+ EDGE) times it


@pytest.fixture(scope="module")
def planner():
    # as PlanExplorer builds its own: Table 6.1 with one check point per interval
    return WheeledPendulumPlanner(
        dataclasses.replace(IWP_PLAN_TABLE_6_1, check_points=1), compiled_model("wheeled_pendulum")
    )


@pytest.fixture(scope="module")
def heli():
    return HelicopterGainExplorer(compiled_model("helicopter"))


# -- 05: the plan -------------------------------------------------------------------------------
def test_moving_the_goal_re_solves_warm_and_redraws_in_place(planner):
    explorer = PlanExplorer(planner)
    first = explorer.update(0.5, 1.3, math.pi / 9)
    assert first.success and not first.warm
    moved = explorer.update(0.6, 1.2, math.pi / 9)
    assert moved.success and moved.warm and explorer.last is moved.plan
    cold = planner.plan(goal=(0.6, 1.2), alpha_max=math.pi / 9)
    assert cold.success and moved.plan.result.iterations <= cold.result.iterations
    n = moved.plan.nodes
    assert math.hypot(n["xo"][-1] - 0.6, n["yo"][-1] - 1.2) < 1e-6
    assert np.abs(n["alpha"]).max() <= math.pi / 9
    assert moved.certificate["holds"] and moved.certificate["end_point_error_m"] < 1e-6
    # one figure, redrawn: Fig. 6.3's four panels, the path ending at the new goal
    assert moved.figure is first.figure is explorer.figure and len(moved.figure.axes) == 4
    path = moved.figure.axes[0].lines[0].get_xydata()
    assert np.allclose(path[-1], (0.6, 1.2), atol=1e-6)
    assert "warm-started" in moved.text and "Solve_Succeeded" in moved.text


def test_moving_the_pitch_bound_moves_the_binding_constraint(planner):
    explorer = PlanExplorer(planner)
    wide = explorer.update(1.0, 0.5, math.pi / 9)
    assert wide.success and "torque" in wide.active and "pitch" not in wide.active
    tight = explorer.update(1.0, 0.5, 0.01)
    assert tight.success and tight.warm and "pitch" in tight.active
    assert np.abs(tight.plan.nodes["alpha"]).max() <= 0.01 * (1 + 1e-8)
    assert tight.certificate["pitch_bound_whole_plan"]
    assert tight.certificate["alpha_max_rad"] == 0.01
    assert tight.notes["pitch_bound"] == "0.57 deg, binds"
    assert wide.notes["pitch_bound"] == "20.00 deg, does not bind"


def test_a_refused_or_failed_setting_is_reported_not_raised(planner):
    explorer = PlanExplorer(planner)
    good = explorer.update(0.6, 1.2, math.pi / 9)
    for bound in (0.0, math.pi / 2):
        refused = explorer.update(0.6, 1.2, bound)
        assert refused.plan is None and "alpha_max" in refused.error
        assert refused.text.startswith("refused: ") and explorer.last is good.plan
        assert any("alpha_max" in t.get_text() for t in refused.figure.texts)
    # no plan keeps the pitch within 0.003 rad (IPOPT reports it), the warm start stays
    failed = explorer.update(0.6, 1.2, 0.003)
    assert not failed.success and failed.error is None and failed.active == ()
    assert not failed.certificate["holds"] and "no plan" in failed.text
    assert explorer.last is good.plan


# -- 02: rooms ----------------------------------------------------------------------------------
def test_the_room_seed_changes_the_chain():
    rooms = NavigationExplorer()
    a, b = rooms.update(2), rooms.update(3)
    assert a.holds and b.holds, (a.text, b.text)
    assert a.scenario.name == "random-2" and b.scenario.name == "random-3"
    assert a.plan.centres().shape != b.plan.centres().shape or not np.allclose(
        a.plan.centres(), b.plan.centres()
    )
    assert [c.name for c in a.checks] == [
        "torque", "kinetic_energy", "clearance", "left_bubble", "lyapunov_increase", "goal",
    ]  # fmt: skip
    assert a.figure.axes and "certificate holds" in a.figure.axes[0].get_title()


def test_bubble_size_and_controller():
    rooms = NavigationExplorer()
    fixed = rooms.update(0, bubble_size="fixed")
    assert fixed.plan is None and fixed.result is None and "no path" in fixed.error
    assert fixed.checks == () and not fixed.holds and "refused: no path" in fixed.text
    adaptive = rooms.update(0, bubble_size="adaptive", min_fraction=0.1)
    assert adaptive.holds and min(adaptive.plan.radii()) < 0.406  # smaller than Ro somewhere
    kinematic = rooms.update(2, controller="kinematic")
    assert kinematic.holds and kinematic.scenario.settings.bubble_size == "fixed"
    assert "speed" in [c.name for c in kinematic.checks]
    assert "fixed bubbles" in kinematic.notes["bubble_size"]
    unknown = rooms.update(2, controller="pid")
    assert unknown.result is None and "controller 'pid'" in unknown.error


# -- 03, 04: gains against their certified intervals --------------------------------------------
def test_gain_interval_ends():
    closed = GainInterval("k", 1.0, 0.0, 1.0)
    assert closed.inside and closed.interval == "[0, 1]"
    assert not dataclasses.replace(closed, high_strict=True).inside
    assert not dataclasses.replace(closed, value=0.0, low_strict=True).inside
    assert not dataclasses.replace(closed, value=float("nan")).inside
    assert not dataclasses.replace(closed, value=2.0).inside
    assert dataclasses.replace(closed, high=math.inf, value=2.0).inside


def test_k_sigma_is_flagged_outside_its_certified_interval():
    tuner = PendulumGainExplorer()
    k_lo, k_hi, chosen = tuner.certified(ALPHA_M)
    assert k_lo == 0.0 and 0.0 < chosen < k_hi
    inside = tuner.update(k_hi * (1 - EDGE), ALPHA_M)
    outside = tuner.update(k_hi * (1 + EDGE), ALPHA_M)
    assert inside.gain.inside and "inside" in inside.notes["k_sigma"]
    assert not outside.gain.inside and "OUTSIDE" in outside.notes["k_sigma"]
    assert inside.reached and inside.saturated_s == 0.0  # what the interval certifies
    assert inside.run.monitor["k_sigma"][0] == pytest.approx(k_hi * (1 - EDGE))
    # far outside: (4.76) loses its root inside the pitch bound for a while
    far = tuner.update(20 * k_hi, ALPHA_M)
    assert not far.gain.inside and far.saturated_s > 0.0
    assert far.run.max_abs_alpha <= ALPHA_M
    refused = tuner.update(0.2, math.pi / 2)
    assert refused.gain is None and "alpha_m" in refused.error


def test_kt_and_kv_are_flagged_outside_their_certified_intervals(heli):
    kt, kv = heli.intervals(heli.parameters.kt, heli.parameters.kv)
    assert kt.inside and kv.inside and kt.low > 0.0 and kt.high > kt.low
    inside = [heli.intervals(k, kv.value)[0].inside for k in (
        kt.low * (1 - EDGE), kt.low * (1 + EDGE), kt.high * (1 - EDGE), kt.high * (1 + EDGE),
    )]  # fmt: skip
    assert inside == [False, True, True, False]
    assert not heli.intervals(kt.low, kv.value)[0].inside  # (5.25) is strict
    assert heli.intervals(kt.high, kv.value)[0].inside  # (5.42) is not
    # the flight agrees with the interval at each end of kt: it refuses just outside
    low = heli.update(kt.low * (1 - EDGE), kv.value)
    assert low.flagged[0] == "kt" and low.run is None and "(5.25)" in low.error
    above_low = heli.update(kt.low * (1 + EDGE), kv.value)
    assert "kt" not in above_low.flagged and above_low.run is not None
    high = heli.update(kt.high * (1 + EDGE), kv.value)
    assert high.flagged == ("kt",) and high.run is None and "(5.42)" in high.error
    assert "the flight refuses" in high.text and "OUTSIDE" in high.notes["kt"]
    inside = heli.update(kt.high * (1 - EDGE), kv.value)
    assert inside.flagged == () and inside.run is not None and not inside.certificate["left_bubble"]
    # kv beyond (B.38) at the table's kt flies, flagged
    assert heli.intervals(kt.value, kv.high * (1 - EDGE))[1].inside
    damped = heli.update(kt.value, kv.high * (1 + EDGE))
    assert damped.flagged == ("kv",) and damped.run is not None
    assert not damped.certificate["left_bubble"]


# -- the widgets ----------------------------------------------------------------------------------
def test_widgets_build_and_a_control_change_calls_the_callback(planner, heli):
    ui = NavigationExplorer().widgets(seed=2)
    assert isinstance(ui, ExplorerUI) and isinstance(ui.box, ipywidgets.VBox)
    before = (ui.report.value, ui.image.value)
    assert ui.result.scenario.name == "random-2" and before[1][:4] == b"\x89PNG"
    ui.controls["seed"].value = 3
    assert ui.result.scenario.name == "random-3"
    assert ui.report.value != before[0] and ui.image.value != before[1]

    ui = PlanExplorer(planner).widgets()
    assert ui.result.goal == IWP_PLAN_TABLE_6_1.goal and not ui.result.warm
    ui.controls["goal_x"].value = 0.6
    assert ui.result.goal == (0.6, 1.3) and ui.result.warm and ui.result.success
    ui.controls["pitch_bound"].value = 0.01
    assert "pitch" in ui.result.active and ui.notes["pitch_bound"].value == "0.57 deg, binds"

    ui = PendulumGainExplorer().widgets(alpha_m=ALPHA_M)
    assert "inside" in ui.notes["k_sigma"].value
    ui.controls["k_sigma"].value = 5.0
    assert ui.result.gain.value == 5.0 and "OUTSIDE" in ui.notes["k_sigma"].value

    ui = heli.widgets()
    assert "inside" in ui.notes["kt"].value and "inside" in ui.notes["kv"].value
    ui.controls["kt"].value = 2.0
    assert "OUTSIDE" in ui.notes["kt"].value and "the flight refuses" in ui.report.value


def test_the_explorers_import_without_ipywidgets(tmp_path):
    code = (
        "import sys\n"
        "import switchpot.explore.helicopter, switchpot.explore.navigation\n"
        "import switchpot.explore.nmpc, switchpot.explore.pendulum, switchpot.explore.ui\n"
        "assert 'ipywidgets' not in sys.modules, 'ipywidgets imported'\n"
    )
    # from a folder outside the checkout: the installed package, as every test imports it
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path
    )
    assert done.returncode == 0, done.stderr
