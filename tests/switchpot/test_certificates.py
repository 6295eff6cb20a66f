"""One certificate protocol: named checks whose verdicts make up ``holds`` exactly, the same JSON
table for every vehicle and for NMPC plans, and a command-line verdict that never guesses."""

from __future__ import annotations

import itertools
import math

import pytest

from switchpot import certificates
from switchpot.certificates import Check, as_table, verdict
from switchpot.errors import CertificateMissingError
from switchpot.nmpc.jobs import plan_certificate
from switchpot.nmpc.problems import IWP_PLAN_TABLE_6_1
from switchpot.vehicles.unicycle import Certificate

KEYS = {"name", "value", "limit", "holds", "unit", "meaning"}


def _navigation(fail: set[str], tolerance: float = 1e-6) -> Certificate:
    """A navigation certificate at the edge of each bound: on it where it holds, just past it
    where ``fail`` names it."""
    past = 1e-12
    return Certificate(
        max_torque_ratio=1.0 + past if "torque" in fail else 1.0,
        max_kinetic_ratio=1.0 + past if "kinetic_energy" in fail else 1.0,
        min_clearance=0.0 if "clearance" in fail else past,
        left_bubble="left_bubble" in fail,
        max_lyapunov_increase=tolerance + past if "lyapunov_increase" in fail else tolerance,
        lyapunov_tolerance=tolerance,
        goal_reached="goal" not in fail,
        final_position_error=0.02 if "goal" in fail else 0.0,
        final_heading_error=0.0,
        switches=3,
        time=10.0,
    )


NAMES = ("torque", "kinetic_energy", "clearance", "left_bubble", "lyapunov_increase", "goal")


FAILURES = [set(c) for n in range(3) for c in itertools.combinations(NAMES, n)]


@pytest.mark.parametrize("failing", FAILURES)
def test_navigation_checks_are_exactly_holds_and_violations_at_the_edges(failing):
    c = _navigation(failing)
    assert [check.name for check in c.checks] == list(NAMES)
    assert c.holds == all(check.holds for check in c.checks) == (not failing)
    assert {check.name for check in c.checks if not check.holds} == failing
    assert set(c.violations) == failing
    table = c.as_dict()
    assert all(set(check) == KEYS for check in table["checks"])
    assert [check["holds"] for check in table["checks"]] == [check.holds for check in c.checks]
    assert verdict({"certificate": table}) == (not failing)


def test_a_table_holds_when_every_check_does_and_names_the_failures():
    checks = [
        Check("a", 0.5, 1.0, True),
        Check("b", 2.0, 1.0, False, "m"),
        Check("c", True, None, True),
    ]
    table = as_table(checks, measured=3.0)
    assert table["holds"] is False and table["violations"] == ["b"]
    assert table["measured"] == 3.0 and [c["name"] for c in table["checks"]] == ["a", "b", "c"]
    assert as_table(checks[::2])["holds"] is True
    assert as_table([])["holds"] is True  # no check, nothing failed
    assert Check("x", float("inf"), 1.0, False).as_dict()["value"] is None  # JSON has no inf
    with pytest.raises(ValueError, match="holds"):
        as_table(checks, holds=True)


def test_the_verdict_reads_every_certificate_of_a_summary_and_refuses_none():
    good, bad = as_table([Check("a", 1, 2, True)]), as_table([Check("a", 3, 2, False)])
    assert verdict({"certificate": good, "robots": [{"name": "r", "certificate": good}]})
    assert not verdict({"certificate": good, "robots": [{"name": "r", "certificate": bad}]})
    assert not verdict({"runs": {"one": {"certificate": good}, "two": {"certificate": bad}}})
    labels = [label for label, _ in certificates.certificates_in(
        {"certificate": good, "robots": [{"name": "r", "certificate": bad}],
         "runs": {"run": {"certificate": good}}})]  # fmt: skip
    assert labels == ["", "r", "run"]
    with pytest.raises(CertificateMissingError, match="no certificate"):
        verdict({"runs": {"one": {"alpha_within_limit": True}}})  # flags are no certificate
    with pytest.raises(CertificateMissingError, match="no `holds`"):
        verdict({"certificate": {"checks": []}})


def test_describe_shows_value_limit_and_verdict():
    line = certificates.describe(Check("tilt", 12.3456, 15.0, True, "deg").as_dict())
    assert line == "tilt: 12.35 (limit 15 deg) ok"
    assert certificates.describe(Check("goal", 0.1, None, False, "m").as_dict()) == (
        "goal: 0.1 m FAILED"
    )


def _plan(torque: float, alpha: float, success: bool = True) -> dict:
    return {
        "success": success, "status": "Solve_Succeeded" if success else "Infeasible",
        "iterations": 20, "solve_time_ms": 1.0, "end_point_error_m": 0.0,
        "max_abs_alpha_dense": alpha, "alpha_max_rad": 0.1,
        "normalised_torque_max_nodes": torque, "normalised_torque_max_dense": torque,
        "at_rest_at_end": True,
    }  # fmt: skip


def test_an_nmpc_plan_writes_the_same_table_with_its_bounds_at_the_edge():
    p = IWP_PLAN_TABLE_6_1
    edge = p.tau_max / p.tau_norm
    on = plan_certificate(_plan(edge, 0.1), p)
    assert on["holds"] and verdict({"certificate": on})
    assert [c["name"] for c in on["checks"]] == ["ipopt", "torque", "pitch"]
    assert all(set(c) == KEYS for c in on["checks"])
    assert on["checks"][1]["limit"] == pytest.approx(edge)
    # 1e-6 past: IPOPT's tolerance and the refined peaks; 1e-5 past is a violation
    for plan, failed in (
        (_plan(edge * (1 + 1e-5), 0.1), ["torque"]),
        (_plan(edge, 0.1 * (1 + 1e-5)), ["pitch"]),
        (_plan(edge, 0.1, success=False), ["ipopt"]),
    ):
        table = plan_certificate(plan, p)
        assert not table["holds"] and table["violations"] == failed
        assert [c["name"] for c in table["checks"] if not c["holds"]] == failed


ROBOT_NAMES = (
    "torque", "kinetic_energy", "plant_kinetic_energy", "lyapunov_level", "lyapunov_increase",
    "containment", "clearance", "robot_distance", "goal",
)  # fmt: skip


def _robot(fail: set[str]):
    from switchpot.vehicles.unicycle.experiment import RobotCertificate

    past, ri, tol = 1e-12, 0.2, 1e-6
    return RobotCertificate(
        max_torque_ratio=1.0 + past if "torque" in fail else 1.0,
        max_kinetic_ratio=1.0 + past if "kinetic_energy" in fail else 1.0,
        max_plant_kinetic_ratio=1.0 + past if "plant_kinetic_energy" in fail else 1.0,
        max_lyapunov_level=1.0 if "lyapunov_level" in fail else 1.0 - past,
        max_lyapunov_increase=tol + past if "lyapunov_increase" in fail else tol,
        max_reset_increase=0.0,
        max_rho_ratio=1.0 if "containment" in fail else 1.0 - past,
        left_bubble="containment" in fail,
        min_clearance=0.0 if "clearance" in fail else past,
        min_unknown_clearance=math.inf,
        min_robot_distance=2 * ri if "robot_distance" in fail else 2 * ri + past,
        unsafe_bubbles=0,
        goal_reached="goal" not in fail,
        final_position_error=0.0,
        final_heading_error=0.0,
        switches=1,
        time=5.0,
        robot_radius=ri,
        lyapunov_tolerance=tol,
    )


@pytest.mark.parametrize(
    "failing", [set(c) for n in range(3) for c in itertools.combinations(ROBOT_NAMES, n)]
)
def test_robot_checks_are_exactly_holds_and_violations_at_the_edges(failing):
    c = _robot(failing)
    assert [check.name for check in c.checks] == list(ROBOT_NAMES)
    assert c.holds == all(check.holds for check in c.checks) == (not failing)
    assert {check.name for check in c.checks if not check.holds} == failing
    assert set(c.violations) == failing - {"goal"}  # violations are the bounds, not the goal
    assert verdict({"robots": [{"name": "r", "certificate": c.as_dict()}]}) == (not failing)


KINEMATIC_NAMES = ("speed", "turn_rate", "left_bubble", "potential_increase", "clearance", "goal")


@pytest.mark.parametrize(
    "failing", [set(c) for n in range(3) for c in itertools.combinations(KINEMATIC_NAMES, n)]
)
def test_kinematic_checks_are_exactly_holds_and_violations_at_the_edges(failing):
    from switchpot.vehicles.unicycle.kinematic import KinematicCertificate

    past, tol = 1e-12, 1e-9
    c = KinematicCertificate(
        max_speed_ratio=1.0 + past if "speed" in failing else 1.0,
        max_turn_ratio=1.0 + past if "turn_rate" in failing else 1.0,
        max_rho_ratio=1.0 if "left_bubble" in failing else 1.0 - past,
        left_bubble="left_bubble" in failing,
        max_potential_increase=tol + 1e-15 if "potential_increase" in failing else tol,
        min_clearance=0.0 if "clearance" in failing else past,
        goal_reached="goal" not in failing,
        final_position_error=0.0,
        final_heading_error=0.0,
        switches=1,
        time=5.0,
        potential_tolerance=tol,
    )
    table = c.as_dict()
    assert c.holds == all(check.holds for check in c.checks) == (not failing)
    assert set(table["violations"]) == failing
    assert [check["name"] for check in table["checks"]] == list(KINEMATIC_NAMES)
