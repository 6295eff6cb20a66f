"""(2.24), (2.33)/(2.34) and (2.45)/(2.46) at every switch of closed-loop maze runs, recomputed
here from the trajectory: the state at the switch, the printed polar potentials (3.15), (3.19),
the unicycle's kinetic energy, the gain each segment ran with. Two parameter sets: Table 3.1
(the torque bound (2.46) sets every upper end) and ``U_KE_max = 0.03 J`` (the kinetic-energy
bound (2.34) sets it at almost every switch), both with the default ``kp_fraction = 0.95``, so
the gains sit near the upper end: an interval 10 % too loose gives gains that break (2.33) here.

The interval's edges themselves are probed at ``1 -+ 1e-9`` in ``test_bounds.py``.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest

from switchpot import bounds, potentials
from switchpot.maps import default_maze
from switchpot.models.unicycle import UNICYCLE_TABLE_3_1
from switchpot.scenario import default_scenario
from switchpot.vehicles.unicycle import UNICYCLE_CONTROL_TABLE_3_1, UnicycleNavigator, gains
from tests.conftest import compiled_model
from tests.switchpot.test_bounds import _literal_polar

#: the kinetic-energy bound of the run where (2.34) binds [J] (Table 3.1: 0.13644 J)
LOW_U_KE_MAX = 0.03
CASES = {"table_3_1": UNICYCLE_CONTROL_TABLE_3_1.U_KE_max, "low_energy": LOW_U_KE_MAX}


@functools.cache
def maze_run(case: str):
    if case == "table_3_1":  # the default maze run test_switching.py makes (and pins)
        from tests.switchpot.test_switching import maze_run as default_maze_run

        return default_maze_run(), UNICYCLE_CONTROL_TABLE_3_1
    parameters = dataclasses.replace(UNICYCLE_CONTROL_TABLE_3_1, U_KE_max=CASES[case])
    scenario = default_scenario()
    navigator = UnicycleNavigator(compiled_model("unicycle"), default_maze().scene, parameters)
    return navigator.run(scenario.start, scenario.goal), parameters


def _bubble_potential(kind: str, x: np.ndarray, bubble, p) -> float:
    """``U_Sigma`` of (3.15) / (3.19) as printed (``test_bounds._literal_polar``), in the
    bubble's polar coordinates."""
    c, s = math.cos(bubble.angle), math.sin(bubble.angle)
    dx, dy = x[0] - bubble.x, x[1] - bubble.y
    local = (c * dx + s * dy, -s * dx + c * dy)
    polar = np.array([
        math.hypot(*local), math.atan2(local[1], local[0]),
        float(potentials.wrap_angle(x[2] - bubble.angle)),
    ])  # fmt: skip
    unbounded = _literal_polar(kind, polar, bubble.R, p.gamma)
    return float(potentials.analytical_switch(unbounded, p.lam))


def _switch_conditions(case: str) -> list[dict]:
    result, p = maze_run(case)
    m, Iz = UNICYCLE_TABLE_3_1.m, UNICYCLE_TABLE_3_1.Iz
    B_norm = bounds.B_norm_m(compiled_model("unicycle"), [[0.0, 0.0, 0.0]])
    rows = []
    for i, segment in enumerate(result.segments):
        if i and not segment.switched:
            continue
        k0 = int(np.searchsorted(result.segment_index, i))
        assert result.t[k0] == pytest.approx(segment.t0, abs=1e-9)  # accumulated steps
        x = result.x[k0]
        U_sigma0 = _bubble_potential(segment.kind, x, segment.bubble, p)
        U_KE0 = 0.5 * m * x[3] ** 2 + 0.5 * Iz * x[4] ** 2
        chi = gains.unicycle_chi_m(segment.kind, R=segment.bubble.R).value
        rows.append({
            "Kp": segment.Kp, "U_sigma0": U_sigma0, "U_KE0": U_KE0,
            "torque_end": p.tau_max / (B_norm * chi),
            "kinetic_end": (p.U_KE_max - U_KE0) / U_sigma0 if U_sigma0 > 0 else math.inf,
        })  # fmt: skip
    return rows


@pytest.mark.parametrize("case", list(CASES))
def test_every_switch_satisfies_2_24_2_33_and_2_45(case):
    result, p = maze_run(case)
    assert result.certificate.holds, result.certificate.violations
    rows = _switch_conditions(case)
    assert len(rows) == result.certificate.switches + 1  # the first bubble and every switch
    for row in rows:
        Kp, U_sigma0, U_KE0 = row["Kp"], row["U_sigma0"], row["U_KE0"]
        assert 0 <= U_sigma0 < 1, row
        assert Kp * (1 - U_sigma0) > U_KE0, ("(2.24) containment", row)
        assert Kp * U_sigma0 + U_KE0 < p.U_KE_max, ("(2.33) kinetic energy", row)
        assert Kp <= row["torque_end"] * (1 + 1e-12), ("(2.45) torque", row)


def test_the_kinetic_energy_bound_binds_in_the_low_energy_run_and_is_approached():
    """Where (2.34) sets the upper end, the run's kinetic energy comes within 5 % of
    ``U_KE_max`` (measured 0.977) without exceeding it; with Table 3.1 the torque sets every
    upper end (``test_bounds.test_table_3_1_kinetic_energy_bound_never_binds``)."""
    rows = _switch_conditions("low_energy")
    kinetic_binds = [row["kinetic_end"] < row["torque_end"] for row in rows]
    assert np.mean(kinetic_binds) > 0.95  # measured 279 of 281
    result, _ = maze_run("low_energy")
    assert 0.95 < result.certificate.max_kinetic_ratio <= 1.0
    assert result.kinetic_energy.max() <= LOW_U_KE_MAX
    torque_rows = _switch_conditions("table_3_1")
    assert not any(row["kinetic_end"] < row["torque_end"] for row in torque_rows)


@pytest.mark.parametrize("case", list(CASES))
def test_the_robot_never_leaves_its_active_bubble_at_any_step(case):
    """Containment (2.24)'s promise, at every sample (not a subsample); the same check as
    ``test_switching.test_certificate_numbers_are_recomputed_from_the_trajectory`` for Table
    3.1, here also where the kinetic-energy bound binds."""
    result, _ = maze_run(case)
    frames = np.array([[s.bubble.x, s.bubble.y, s.bubble.R] for s in result.segments])
    active = frames[result.segment_index]
    rho = np.hypot(result.x[:, 0] - active[:, 0], result.x[:, 1] - active[:, 1])
    assert (rho < active[:, 2]).all()
    assert np.nanmax(result.rho_ratio) < 1.0
