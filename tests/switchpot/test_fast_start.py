"""Remark 2.2: a start too fast for its first bubble brakes (``fast_start="brake"``) with the
torque bound held until CheckDynamicFeasibility opens the ``Kp`` interval, then switches and
navigates; refusing stays the default, and a start too fast to stop before a wall is refused."""

from __future__ import annotations

import dataclasses
import functools
import re

import numpy as np
import pytest

from switchpot.kinds.navigation import navigator_for
from switchpot.maps import default_maze
from switchpot.navigation.braking import (
    BRAKE_TORQUE_FRACTION,
    braking_law,
    kinetic_energy_rate,
)
from switchpot.navigation.settings import NavigationSettings
from switchpot.scenario import default_scenario, load_scenario
from switchpot.vehicles.unicycle import (
    UNICYCLE_CONTROL_TABLE_3_1,
    NavigationError,
    UnicycleNavigator,
)
from tests.conftest import compiled_model

P = UNICYCLE_CONTROL_TABLE_3_1
#: 0.5 m/s along +x from the maze's start: U_KE = 2.3 J, 16.7 U_KE_max
FAST = np.array([*default_scenario().start, 0.5, 0.0])


@functools.cache
def braking_navigator() -> UnicycleNavigator:
    return UnicycleNavigator(
        compiled_model("unicycle"),
        default_maze().scene,
        settings=NavigationSettings(fast_start="brake"),
    )


@functools.cache
def braked_run():
    return braking_navigator().run(FAST, default_scenario().goal)


def test_a_too_fast_start_is_still_refused_by_default_and_the_error_names_the_brake():
    nav = UnicycleNavigator(compiled_model("unicycle"), default_maze().scene)
    assert nav.settings.fast_start == "refuse"
    with pytest.raises(NavigationError, match='infeasible.*fast_start="brake"'):
        nav.run(FAST, default_scenario().goal)


def test_fast_start_is_validated():
    with pytest.raises(ValueError, match="fast_start"):
        NavigationSettings(fast_start="coast")


@pytest.mark.parametrize(
    ("name", "kwargs", "control"),
    [("unicycle", {}, P), ("tricycle", "layout", "control")],
)
def test_the_brake_lowers_the_kinetic_energy_with_the_torque_bound_held(name, kwargs, control, rng):
    """Along the model's own compiled dynamics and STMS: dU_KE/dt < 0 at every sampled moving
    state and |tau|_2 <= 0.95 |tau|max (the tricycle's kinetic energy departs from (2.15): its
    own model decides)."""
    from switchpot.navigation import planar_vehicle
    from switchpot.vehicles.tricycle import TRICYCLE_CONTROL, TRICYCLE_LAYOUT

    kwargs = TRICYCLE_LAYOUT if kwargs == "layout" else kwargs
    control = TRICYCLE_CONTROL if control == "control" else control
    model = compiled_model(name)
    vehicle = planar_vehicle(model, **kwargs)
    law = braking_law(model, vehicle.n, control.tau_max, 0.01)
    rate = kinetic_energy_rate(model, vehicle.n, law)
    for scale in (1e-3, 1.0, 10.0):  # the linear floor near rest, and the saturated law
        for x in rng.normal(size=(300, model.nx)):
            x[vehicle.n :] *= scale
            assert float(rate(x)) < 0.0
            tau = np.asarray(law(x, 0.0)).ravel()
            assert np.linalg.norm(tau) <= BRAKE_TORQUE_FRACTION * control.tau_max * (1 + 1e-12)


def test_a_fast_start_brakes_then_switches_and_reaches_the_goal_with_every_bound():
    result = braked_run()
    c, b = result.certificate, result.certificate.braking
    assert c.holds, c.as_dict()
    assert b is not None and b.check.holds and "braking_energy" in [k.name for k in c.checks]
    kinds = [s.kind for s in result.segments]
    k = kinds.index("B")  # braking periods first, then the first bubble, never a brake again
    assert k > 0 and set(kinds[:k]) == {"brake"} and "brake" not in kinds[k:]
    assert result.segments[k].switched and result.mode_times()["brake"] == 0.0
    braking = result.segment_index < k
    # the torque bound at every sample, the brake's own below 0.95 |tau|max
    torque = np.linalg.norm(result.tau, axis=1)
    assert torque.max() <= P.tau_max
    assert torque[braking].max() <= BRAKE_TORQUE_FRACTION * P.tau_max * (1 + 1e-12)
    # U_KE recomputed from the states never rises while braking (up to the switch's sample)
    model = compiled_model("unicycle")
    U_KE = np.array([0.5 * nu @ np.asarray(model.STMS(x[:3])) @ nu for x, nu in
                     zip(result.x, result.x[:, 3:], strict=True)])  # fmt: skip
    np.testing.assert_allclose(U_KE, result.kinetic_energy, rtol=1e-12, atol=1e-15)
    end = int(np.argmin(braking))
    assert (np.diff(U_KE[: end + 1]) <= 1e-15).all()
    # the start exceeds U_KE_max; from the switch on the bound holds
    assert U_KE[0] > 10 * P.U_KE_max and U_KE[end:].max() <= P.U_KE_max
    assert b.start_kinetic_ratio == pytest.approx(U_KE[0] / P.U_KE_max)
    # the certificate's braking entries are the samples'
    assert b.time == pytest.approx(result.t[end]) == pytest.approx(result.segments[k].t0)
    path = np.linalg.norm(np.diff(result.positions[: end + 1], axis=0), axis=1).sum()
    assert b.distance == pytest.approx(path)
    assert np.isnan(result.rho_ratio[braking]).all() and not np.isnan(result.rho_ratio[end:]).any()
    assert b.min_clearance > 0 and c.min_clearance > 0
    # the README's numbers
    assert (b.time, b.decisions, round(100 * b.distance, 1)) == (0.75, 5, 19.9)
    assert (round(b.start_kinetic_ratio, 1), round(b.switch_kinetic_ratio, 3)) == (16.7, 0.061)
    assert round(float(result.t[-1]), 1) == 217.8


def _conditions(nav, x, bubble):
    """(2.34) and (2.46), and the largest feasible ``Kp`` interval's lower end, from the
    formulas of SPEC section 2 (not the navigator's check)."""
    controller = nav.controllers["B"]
    _, U_sigma, U_KE = (float(v[0, 0]) for v in nav.energies("B", x, controller.params(0, bubble)))
    lower = U_KE / (1.0 - U_sigma)
    torque_upper = P.tau_max / (controller.B_norm * controller.chi_m(bubble.R))
    return U_sigma, U_KE, lower < P.U_KE_max, torque_upper > lower


def test_the_switch_happens_at_the_first_decision_where_the_interval_opens():
    nav, result = braking_navigator(), braked_run()
    kinds = [s.kind for s in result.segments]
    k = kinds.index("B")
    first, before = result.segments[k], result.segments[k - 1]
    at = lambda t0: result.x[int(round(t0 / nav.settings.dt))]  # noqa: E731
    U_sigma, U_KE, ke_ok, torque_ok = _conditions(nav, at(first.t0), first.bubble)
    assert U_sigma < 1 and ke_ok and torque_ok  # (2.34), (2.46)
    assert first.Kp * (1 - U_sigma) > U_KE  # (2.24) with the gain it runs
    assert first.Kp * U_sigma + U_KE < P.U_KE_max  # (2.33)
    assert first.Kp * nav._B_norm * nav.controllers["B"].chi_m(first.bubble.R) <= P.tau_max
    _, _, ke_ok, torque_ok = _conditions(nav, at(before.t0), before.bubble)
    assert not (ke_ok and torque_ok)  # the decision before: the interval was still closed


def test_a_start_too_fast_to_stop_before_a_wall_is_refused():
    towards_wall = np.array([0.8, 0.8, np.pi, 1.0, 0.0])  # 0.6 m from the wall at x = 0
    with pytest.raises(NavigationError, match="braking .* into an obstacle"):
        braking_navigator().run(towards_wall, default_scenario().goal)


def test_a_start_that_is_already_slow_is_the_same_run_with_brake():
    """``fast_start="brake"`` changes nothing for a feasible start: no braking record, the
    default maze's trajectory bit for bit (tests/switchpot/test_switching.py pins its numbers)."""
    scenario = default_scenario()
    settings = dataclasses.replace(scenario.settings, t_max=20.0)
    scene = default_maze().scene
    model = compiled_model("unicycle")
    a = UnicycleNavigator(model, scene, settings=settings).run(scenario.start, scenario.goal)
    b = UnicycleNavigator(
        model, scene, settings=dataclasses.replace(settings, fast_start="brake")
    ).run(scenario.start, scenario.goal)
    assert b.certificate.braking is None and "braking" not in b.certificate.as_dict()
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.tau, b.tau)


def test_a_scenario_file_reads_fast_start(tmp_path):
    text = open("scenarios/tricycle_two_rooms.toml").read()
    text = re.sub(r"\[simulation\]\n", '[simulation]\nfast_start = "brake"\nt_max = 6.0\n', text)
    text = re.sub(r"\nt_max = 400.0[^\n]*", "", text)
    path = tmp_path / "fast.toml"
    path.write_text(text)
    scenario = load_scenario(path)
    assert scenario.settings.fast_start == "brake"
    # the tricycle [x, y, theta, beta, v, betadot] at 0.6 m/s: it brakes, then switches into
    # its first bubble
    fast = np.array([*scenario.start, 0.0, 0.6, 0.0])
    result = navigator_for(scenario).run(fast, scenario.goal)
    b = result.certificate.braking
    assert b is not None and b.time > 0 and b.check.holds
    assert b.max_torque_ratio <= BRAKE_TORQUE_FRACTION * (1 + 1e-12)
    assert "B" in [s.kind for s in result.segments]
    assert np.linalg.norm(result.tau, axis=1).max() <= scenario.control.tau_max
