"""The dense interior-point solver (issue 17, item 1): the same plans as IPOPT, IPOPT's status on
failure, and its compiled functions built once and loaded from the disk cache by a second process.

No timings are asserted (the benchmark measures them: ``benchmarks/bench_nmpc.py``).
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from switchpot.errors import ProblemDefinitionError
from switchpot.nmpc.planners import UnicyclePlanner, WheeledPendulumPlanner
from switchpot.nmpc.problems import IWP_PLAN_TABLE_6_1, IWP_STATE, UnicyclePlanParameters
from switchpot.nmpc.transcription import Transcription
from tests.conftest import compiled_model

#: Relative difference of the two solvers' plan costs: IPOPT stops at tol = 1e-6, the dense
#: solver at a tenth of it, on a cost that is flat along re-timings of the path (measured on the
#: Table 6.1 plan: 3.8e-7; each within 2e-7 of the optimum).
COST_TOLERANCE = 1e-5


@pytest.fixture(scope="module")
def planners():
    compiled = compiled_model("wheeled_pendulum")
    dense = WheeledPendulumPlanner(IWP_PLAN_TABLE_6_1, compiled)
    ipopt = WheeledPendulumPlanner(
        dataclasses.replace(IWP_PLAN_TABLE_6_1, solver="ipopt"), compiled
    )
    return dense, ipopt


def assert_within_bounds(plan, parameters) -> None:
    tol = 1e-6
    tau = np.hypot(plan.nodes["tau_r"], plan.nodes["tau_l"])
    assert tau.max() <= parameters.tau_max * (1 + tol)
    assert np.abs(plan.nodes["alpha"]).max() <= parameters.alpha_max * (1 + tol)
    assert np.abs(plan.nodes["thetadot"]).max() <= parameters.thetadot_max * (1 + tol)
    assert np.hypot(*(np.array(plan.summary()["end_point"]) - plan.goal)) < 1e-6
    for name in ("v", "alpha", "alphadot", "thetadot"):
        assert abs(plan.nodes[name][-1]) < 1e-6, name


def test_dense_is_the_default_and_gives_ipopts_cold_plan(planners):
    dense, ipopt = planners
    assert IWP_PLAN_TABLE_6_1.solver == "dense"
    a, b = dense.plan(), ipopt.plan()
    assert a.success and b.success
    assert (a.result.solver, b.result.solver) == ("dense", "ipopt")
    assert abs(a.result.cost - b.result.cost) <= COST_TOLERANCE * b.result.cost
    np.testing.assert_allclose(a.summary()["end_point"], b.summary()["end_point"], atol=1e-6)
    assert_within_bounds(a, dense.parameters)
    # the same plan, not only the same cost: the node samples agree to solver tolerance
    for name in ("theta", "v", "xo", "yo"):
        np.testing.assert_allclose(a.nodes[name], b.nodes[name], atol=5e-3)


def test_ipopt_solves_report_ipopts_own_wall_time(planners):
    """``record_time``: without it CasADi 3.8 leaves ``t_wall_total`` out of the stats, and the
    benchmark printed IPOPT's own wall time as 0.0 ms."""
    _, ipopt = planners
    r = ipopt.plan().result
    assert r.solver == "ipopt"
    t = r.solver_timing
    assert 0.0 < t["total"] <= r.solve_time
    assert 0.0 < t["functions"] < t["total"]
    assert r.ipopt_time == t["total"]


def test_dense_warm_re_plans_match_ipopts_from_the_same_start(planners):
    """Warm re-plans (continuation guess, first inputs fixed, multipliers) of one IPOPT plan."""
    dense, ipopt = planners
    p0 = ipopt.plan()
    for k in (1, 4):
        t1 = 0.5 * k
        x1 = p0.state_at(t1)
        goal = (IWP_PLAN_TABLE_6_1.goal[0] + 0.03 * k, IWP_PLAN_TABLE_6_1.goal[1] + 0.015 * k)
        plans = []
        for pl in (dense, ipopt):
            guess = pl.continuation_guess(p0, x1, t1, goal)
            plans.append(pl.plan(x1, goal, t_start=t1, guess=guess, warm=p0,
                                 first_inputs=p0.inputs_at(t1)))
        a, b = plans
        assert a.success and b.success and a.result.solver == "dense"
        assert abs(a.result.cost - b.result.cost) <= COST_TOLERANCE * b.result.cost
        assert_within_bounds(a, dense.parameters)
        np.testing.assert_allclose(a.nodes["thetaddot"][0], p0.inputs_at(t1)[0], atol=1e-9)


def test_a_failed_dense_solve_reports_ipopts_status(planners):
    dense, _ = planners
    capped = WheeledPendulumPlanner(
        dataclasses.replace(dense.parameters, max_iter=1), dense.compiled
    )
    plan = capped.plan()
    assert not plan.success
    assert plan.result.status == "Maximum_Iterations_Exceeded"
    assert plan.result.solver == "dense+ipopt"
    far = dense.plan(goal=(1e3, 0.0))  # far beyond what Tp allows
    assert not far.success
    assert far.result.solver == "dense+ipopt"
    assert far.result.status in ("Infeasible_Problem_Detected", "Restoration_Failed",
                                 "Maximum_Iterations_Exceeded", "Local_Infeasibility")


def test_dense_solver_with_check_points_and_lifted(planners):
    """The condensation handles the check values (extra dense rows) and the lifted NLP."""
    dense, _ = planners
    for change in ({"check_points": 1}, {"formulation": "lifted"}):
        pp = dataclasses.replace(dense.parameters, **change)
        a = WheeledPendulumPlanner(pp, dense.compiled).plan()
        b = WheeledPendulumPlanner(dataclasses.replace(pp, solver="ipopt"), dense.compiled).plan()
        assert a.success and a.result.solver == "dense", change
        assert abs(a.result.cost - b.result.cost) <= COST_TOLERANCE * b.result.cost, change


def test_restricted_derivatives_are_the_full_ones_cut_and_scaled(planners):
    """What each iteration uses (free variables, rows (E, I), scaled) equals the full
    derivatives restricted, whichever variables are fixed (the sinc columns included)."""
    dense, _ = planners
    nlp = dense.transcription._dense.nlp
    rng = np.random.default_rng(5)
    p = dense.parameter_vector(np.zeros(7), (0.5, 1.3), None)
    for cols in (np.arange(nlp.nz), np.r_[0:60, 62:120, 122:124], np.r_[1:30, 33:nlp.nz:2]):
        rows = rng.permutation(nlp.m)[: nlp.m - 3]
        row_scale, f_scale = rng.uniform(0.1, 1.0, rows.size), 0.37
        z, lam = 0.1 * rng.normal(size=nlp.nz), rng.normal(size=nlp.m)
        grad, jac, hess = nlp.derivatives(z, p, lam)
        for _ in range(2):  # the second time from the kept index work
            gf, J, W = nlp.restricted(rows, cols, row_scale, f_scale)(z, p, lam)
            np.testing.assert_allclose(gf, f_scale * grad[cols], rtol=1e-13, atol=1e-13)
            np.testing.assert_allclose(J, row_scale[:, None] * jac[np.ix_(rows, cols)],
                                       rtol=1e-13, atol=1e-12)
            np.testing.assert_allclose(W, f_scale * hess[np.ix_(cols, cols)], rtol=1e-13,
                                       atol=1e-9 * np.abs(hess).max())
        g2, j2, h2 = nlp.derivatives(z, p, lam, hessian=False)
        assert h2 is None
        np.testing.assert_array_equal(g2, grad)
        np.testing.assert_array_equal(j2, jac)
        # unscaled, they are the full arrays cut, to the bit (what the solver's start and its
        # fixed variables' multipliers use instead of the full arrays)
        unit = nlp.restricted_unit(rows, cols)
        gu, ju, hu = unit(z, p, lam)
        np.testing.assert_array_equal(gu, grad[cols])
        np.testing.assert_array_equal(ju, jac[np.ix_(rows, cols)])
        np.testing.assert_allclose(hu, hess[np.ix_(cols, cols)], rtol=1e-14,
                                   atol=1e-12 * np.abs(hess).max())
        gn, jn, hn = unit(z, p, lam, hessian=False)
        assert hn is None
        np.testing.assert_array_equal(gn, gu)
        np.testing.assert_array_equal(jn, ju)


def test_node_functions_mapped_give_the_straight_line_values_to_the_bit(planners, monkeypatch):
    """The node-local functions evaluated as one function per distinct node (CasADi's map,
    condensed._node_parts) equal the one straight-line function of all nodes, every output
    entry, and the IWP does take that path (8 node functions, one of them for 29 nodes)."""
    from switchpot.nmpc import condensed

    dense, _ = planners
    parts = dense.transcription._dense_parts
    mapped = condensed.CondensedNLP(**parts, compiled=False)
    monkeypatch.setattr(condensed, "NODE_PARTS", False)
    plain = condensed.CondensedNLP(**parts, compiled=False)
    assert isinstance(mapped._local, condensed._Scattered)
    assert isinstance(plain._local, condensed._Buffered)
    rng = np.random.default_rng(11)
    p = dense.parameter_vector(np.zeros(7), (0.5, 1.3), None)
    for _ in range(3):
        z, lam = 0.3 * rng.normal(size=mapped.nz), rng.normal(size=mapped.m)
        w, mu = mapped.lifted(z, p), mapped._CfT @ np.r_[1.0, lam]
        for a, b in zip(mapped._local.views(w, p, mu), plain._local.views(w, p, mu), strict=True):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(mapped._values.views(w, p)[0], plain._values.views(w, p)[0])
        for a, b in zip(mapped.derivatives(z, p, lam), plain.derivatives(z, p, lam), strict=True):
            np.testing.assert_array_equal(a, b)


def test_inertia_from_the_pivots_counts_the_eigenvalues():
    """1x1 and 2x2 pivots of dsytrf, singular matrices included."""
    from scipy.linalg import lapack

    from switchpot.nmpc.interior import _inertia

    rng = np.random.default_rng(0)
    two_by_two = 0
    for trial in range(300):
        n = int(rng.integers(1, 25))
        A = rng.normal(size=(n, n))
        A = A + A.T
        if trial % 3 == 0:  # low rank: zero eigenvalues
            r = int(rng.integers(0, n))
            U = rng.normal(size=(n, r))
            A = U @ np.diag(rng.choice([-1.0, 1.0], r)) @ U.T
            A = np.round(A * 8) / 8  # exact arithmetic keeps the zeros zero
        if trial % 5 == 0:
            A[np.diag_indices(n)] = 0.0
        ldu, ipiv, _ = lapack.dsytrf(A, lower=1)
        two_by_two += bool(np.any(ipiv < 0))
        eig = np.linalg.eigvalsh(A)
        tol = 1e-9 * max(1.0, np.abs(eig).max())
        pos, neg, zero = _inertia(ldu, ipiv)
        if np.all(np.abs(eig) > tol):  # the counts are unambiguous
            assert (pos, neg, zero) == (np.sum(eig > 0), np.sum(eig < 0), 0), trial
        assert pos + neg + zero <= n
    assert two_by_two > 100


def test_least_squares_multipliers_match_an_svd():
    from switchpot.nmpc.interior import _least_squares

    rng = np.random.default_rng(1)
    for m, k in ((37, 120), (128, 211)):
        A, r = rng.normal(size=(m, k)), rng.normal(size=k)
        np.testing.assert_allclose(_least_squares(A, r), -np.linalg.lstsq(A.T, r, rcond=None)[0],
                                   rtol=1e-10, atol=1e-12)
    A = rng.normal(size=(6, 10))
    A[3] = A[1]  # rank deficient: the least-norm solution, as lstsq
    r = rng.normal(size=10)
    np.testing.assert_allclose(_least_squares(A, r), -np.linalg.lstsq(A.T, r, rcond=None)[0],
                               rtol=1e-10, atol=1e-12)
    assert _least_squares(np.zeros((0, 4)), np.ones(4)).shape == (0,)


def test_unknown_solver_is_refused():
    planner = UnicyclePlanner(UnicyclePlanParameters(N=6))
    with pytest.raises(ProblemDefinitionError, match="solver"):
        Transcription(planner.problem(), solver="snopt")


def test_iwp_state_order_is_what_the_bounds_read():
    assert IWP_STATE.index("alpha") == 3 and IWP_STATE.index("thetadot") == 6


_SECOND_PROCESS = textwrap.dedent(
    """
    import json, warnings
    from switchpot.nmpc import condensed
    from switchpot.nmpc.planners import UnicyclePlanner
    from switchpot.nmpc.problems import UnicyclePlanParameters
    from switchpot.nmpc.transcription import Transcription
    warnings.simplefilter("error")  # a failed compilation would warn
    pl = UnicyclePlanner(UnicyclePlanParameters(N=8))
    tr = Transcription(pl.problem(), solver="dense")
    r = tr.solve(tr.parameter_vector(x0=[0, 0, 0], p=[0.4, 0.2, 0]),
                 guess={"xc": [0.2] * 9, "yc": [0.1] * 9})
    print(json.dumps({"counts": condensed.COUNTS, "compiled": tr._dense.nlp.compiled,
                      "status": r.status, "solver": r.solver}))
    """
)


def test_compiled_functions_are_built_once_and_loaded_by_a_second_process(tmp_path):
    """The first process compiles the NLP's node-local functions into the cache's
    ``native/`` folder (switchpot.codegen.native); a second one, with the same problem, loads
    them and compiles nothing."""
    pytest.importorskip("casadi")
    from switchpot.codegen import find_compiler

    try:
        find_compiler()
    except Exception:
        pytest.skip("no C compiler")
    env = {**os.environ, "SWITCHPOT_CACHE_DIR": str(tmp_path)}
    env.pop("SWITCHPOT_NO_NATIVE", None)
    env.pop("SWITCHPOT_NO_NATIVE_NLP", None)
    runs = []
    for _ in range(2):
        done = subprocess.run([sys.executable, "-c", _SECOND_PROCESS], env=env,
                              capture_output=True, text=True, check=False, timeout=600)
        assert done.returncode == 0, done.stderr[-2000:]
        runs.append(json.loads(done.stdout.strip().splitlines()[-1]))
    first, second = runs
    assert first["compiled"] and second["compiled"]
    assert first["counts"] == {"built": 2, "loaded": 0}
    assert second["counts"] == {"built": 0, "loaded": 2}
    assert first["status"] == second["status"] == "Solve_Succeeded"
    libraries = sorted(p.name for p in (tmp_path / "native").glob("*.so"))
    assert len(libraries) == 2
