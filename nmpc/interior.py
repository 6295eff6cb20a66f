"""A primal-dual interior-point method on dense linear algebra, for small dense NLPs.

The condensed sinc NLP is small (124 variables for the IWP) but dense: the sinc basis couples
every node, so its KKT matrix has no sparsity for a sparse solver to exploit, and IPOPT spends
most of a solve in MUMPS and its own bookkeeping for a 300-row system (issue 17). This is the
same algorithm as IPOPT's (Wächter & Biegler 2006) on dense arrays, with LAPACK's Bunch-Kaufman
factorisation (``dsytrf``) of the reduced KKT system:

- slacks for the inequality rows, the fixed variables (``lbx == ubx``) taken out, bounds
  relaxed by ``1e-8`` (IPOPT's ``bound_relax_factor``), IPOPT's gradient-based scaling of the
  objective and the rows at the start point, its start-point push and least-squares
  multipliers (cold), or the given primal-dual point (warm);
- the exact Hessian with IPOPT's inertia correction: the reduced system
  ``[W + Sigma + J_I^T Q J_I + dw I, J_E^T; J_E, -dc I]`` (slacks and inequality multipliers
  eliminated) must have ``n`` positive and ``m_E`` negative eigenvalues, counted from the
  factor's 1x1 and 2x2 pivots, else ``dw`` grows as in IPOPT;
- the barrier parameter: IPOPT's monotone Fiacco-McCormick rule, or (default) Mehrotra's
  probing rule (an affine-scaling step with the same factorisation gives the centring
  ``sigma = (mu_aff / mu)^3``), which falls back to the monotone rule when the filter rejects
  its step;
- IPOPT's filter line search (switching condition, Armijo for f-type steps, second-order
  corrections, fraction to the boundary ``max(0.99, 1 - mu)``), the bound-multiplier
  safeguard, and IPOPT's convergence test (scaled NLP error, unscaled constraint violation,
  dual infeasibility and complementarity).

What it does not have: IPOPT's feasibility restoration phase and its infeasibility detection.
It says so (status ``"Restoration_Needed"``, ``"Maximum_Iterations_Exceeded"``, ...) and the
caller re-solves with IPOPT (:class:`~switchpot.nmpc.transcription.Transcription`), whose
status is then the one reported.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import time
from collections.abc import Iterator

import numpy as np
from scipy.linalg import lapack

from switchpot.nmpc.condensed import CondensedNLP


@functools.cache
def _blas_controller() -> object | None:
    try:
        from threadpoolctl import ThreadpoolController
    except ImportError:  # a dependency; without it the environment decides
        return None
    return ThreadpoolController()


@contextlib.contextmanager
def single_blas_thread() -> Iterator[None]:
    """NumPy's and SciPy's BLAS on one thread inside the block (threadpoolctl).

    The dense solver's matrices are 100-200 wide: a second BLAS thread cannot speed them up,
    and when the cores are busy (another process, a test worker) OpenBLAS's threads wait for
    each other: measured on the 2-core machine under load, one factorisation of the IWP's
    161-row KKT matrix took 67 ms with the default two threads and 0.4 ms with one. With one
    thread the results are also reproducible to the bit (no thread-dependent summation order).
    """
    controller = _blas_controller()
    if controller is None:
        yield
        return
    with controller.limit(limits=1, user_api="blas"):
        yield


#: Statuses of a converged solve (IPOPT's names, so callers treat both solvers alike).
CONVERGED = ("Solve_Succeeded",)


@dataclasses.dataclass(frozen=True)
class InteriorPointOptions:
    """Options of :class:`DenseInteriorPoint` (IPOPT's names and defaults where it has them)."""

    tol: float = 1e-6
    constr_viol_tol: float = 1e-6
    dual_inf_tol: float = 1.0
    compl_inf_tol: float = 1e-4
    max_iter: int = 100
    mu_init: float = 0.1
    mu_strategy: str = "mehrotra"  # or "monotone"
    bound_push: float = 1e-2
    bound_frac: float = 1e-2
    slack_bound_push: float = 1e-2
    slack_bound_frac: float = 1e-2
    mult_bound_push: float = 1e-8  # warm start: least bound multiplier
    bound_relax_factor: float = 1e-8
    nlp_scaling_max_gradient: float = 100.0
    warm_start: bool = False


@dataclasses.dataclass
class InteriorPointResult:
    """Outcome of :meth:`DenseInteriorPoint.solve` (CasADi's conventions for the multipliers:
    ``lam_g > 0`` at an active upper bound)."""

    status: str
    iterations: int
    x: np.ndarray
    f: float
    g: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    factorizations: int = 0
    #: wall time [s] in ``"derivatives"`` (gradient, Jacobian, Hessian), ``"fg"`` (line-search
    #: trials), ``"factorizations"`` (KKT assembly and LAPACK) and ``"total"``
    timing: dict[str, float] = dataclasses.field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status in CONVERGED


class _Fail(Exception):
    """Ends a solve with an IPOPT-like status."""


def _inertia(ldu: np.ndarray, ipiv: np.ndarray) -> tuple[int, int, int]:
    """(positive, negative, zero) eigenvalue counts of ``L D L^T`` from ``dsytrf`` (lower)."""
    n = ldu.shape[0]
    d = np.diagonal(ldu)
    if np.all(ipiv > 0):  # 1x1 pivots only (most factors): signs of the diagonal
        return int(np.sum(d > 0)), int(np.sum(d < 0)), int(np.sum(d == 0))
    pos = neg = zero = 0
    k = 0
    while k < n:
        if ipiv[k] > 0:
            pos += d[k] > 0
            neg += d[k] < 0
            zero += d[k] == 0
            k += 1
        else:  # 2x2 block
            a, b, c = d[k], ldu[k + 1, k], d[k + 1]
            det = a * c - b * b
            if det < 0:
                pos, neg = pos + 1, neg + 1
            elif det > 0:
                if a + c > 0:
                    pos += 2
                else:
                    neg += 2
            else:
                zero += 1
                pos += a + c > 0
                neg += a + c < 0
            k += 2
    return pos, neg, zero


class DenseInteriorPoint:
    """IPOPT's interior-point algorithm on dense arrays for ``min f(z)`` s.t.
    ``lbg <= g(z) <= ubg``, ``lbx <= z <= ubx`` (module docstring).

    Parameters
    ----------
    nlp : CondensedNLP
        Its ``fg(z, p) -> (f, g)`` and ``derivatives(z, p, lam_g) -> (grad f (n,), jac g
        (m, n), hess (n, n))``, the Hessian of ``f + lam_g^T g`` (:mod:`.condensed`).
    """

    def __init__(self, nlp: CondensedNLP) -> None:
        self.nlp = nlp
        self.n = nlp.nz
        self.m = nlp.m

    def solve(  # noqa: C901 - one algorithm, its steps in order
        self,
        z0: np.ndarray,
        p: np.ndarray,
        lbx: np.ndarray,
        ubx: np.ndarray,
        lbg: np.ndarray,
        ubg: np.ndarray,
        *,
        lam_x0: np.ndarray | None = None,
        lam_g0: np.ndarray | None = None,
        options: InteriorPointOptions = InteriorPointOptions(),
    ) -> InteriorPointResult:
        """Solve from ``z0`` (and, with ``options.warm_start``, the multipliers given)."""
        o = options
        n_all, m_all = self.n, self.m
        z_full = np.clip(np.asarray(z0, dtype=float).copy(), lbx, ubx)
        fixed = lbx >= ubx
        free = ~fixed
        z_full[fixed] = lbx[fixed]
        F = np.flatnonzero(free)
        eq = (lbg == ubg) & np.isfinite(lbg)
        ineq = ~eq & (np.isfinite(lbg) | np.isfinite(ubg))
        E, I = np.flatnonzero(eq), np.flatnonzero(ineq)
        n, mE, mI = F.size, E.size, I.size

        clock = time.perf_counter
        started = clock()
        timing = {"derivatives": 0.0, "fg": 0.0, "factorizations": 0.0}

        def fg(x: np.ndarray) -> tuple[float, np.ndarray]:
            t0 = clock()
            z_full[F] = x
            out = self.nlp.fg(z_full, p)
            timing["fg"] += clock() - t0
            return out

        def derivatives(x: np.ndarray, lam: np.ndarray):
            t0 = clock()
            z_full[F] = x
            out = self.nlp.derivatives(z_full, p, lam)
            timing["derivatives"] += clock() - t0
            return out

        # bounds, relaxed like IPOPT's
        def relax(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            r = o.bound_relax_factor
            lo = np.where(np.isfinite(lo), lo - r * np.maximum(1.0, np.abs(lo)), lo)
            hi = np.where(np.isfinite(hi), hi + r * np.maximum(1.0, np.abs(hi)), hi)
            return lo, hi

        def push(v: np.ndarray, lo: np.ndarray, hi: np.ndarray, k1: float, k2: float) -> None:
            """Move ``v`` inside ``[lo, hi]`` as IPOPT does (``bound_push``, ``bound_frac``)."""
            low, up = np.isfinite(lo), np.isfinite(hi)
            both = low & up
            lo_, hi_ = np.where(low, lo, 0.0), np.where(up, hi, 0.0)
            width = np.where(both, hi_ - lo_, np.inf)
            pl = np.minimum(k1 * np.maximum(1.0, np.abs(lo_)), k2 * width)
            pu = np.minimum(k1 * np.maximum(1.0, np.abs(hi_)), k2 * width)
            v[low] = np.maximum(v[low], (lo_ + pl)[low])
            v[up] = np.minimum(v[up], (hi_ - pu)[up])
            mid = both & (lo_ + pl > hi_ - pu)
            v[mid] = 0.5 * (lo_ + hi_)[mid]

        x = z_full[F].copy()
        xl, xu = relax(lbx[F].copy(), ubx[F].copy())
        ixl, ixu = np.flatnonzero(np.isfinite(xl)), np.flatnonzero(np.isfinite(xu))
        push(x, xl, xu, o.bound_push, o.bound_frac)
        warm = o.warm_start and lam_g0 is not None
        lam = np.asarray(lam_g0, dtype=float).copy() if warm else np.zeros(m_all)
        # -- scaling at the start point (IPOPT's gradient-based scaling), scaled rows
        grad, jac, hess = derivatives(x, lam)
        gmax = o.nlp_scaling_max_gradient
        df = min(1.0, gmax / max(np.max(np.abs(grad[F]), initial=0.0), 1e-300))
        row_max = np.max(np.abs(jac[:, F]), axis=1, initial=0.0)
        dc = np.minimum(1.0, gmax / np.maximum(row_max, 1e-300))
        bE = lbg[E] * dc[E]
        sl, su = relax(lbg[I] * dc[I], ubg[I] * dc[I])
        isl, isu = np.flatnonzero(np.isfinite(sl)), np.flatnonzero(np.isfinite(su))

        def scaled(f: float, g: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
            gs = g * dc
            return df * f, gs[E] - bE, gs[I]

        f, g = fg(x)
        fs, cE, gI = scaled(f, g)
        s = gI.copy()
        push(s, sl, su, o.slack_bound_push, o.slack_bound_frac)
        mu = o.mu_init
        if warm:
            y = lam * df / dc
            yE, yI = y[E].copy(), y[I].copy()
            lx = np.zeros(n) if lam_x0 is None else np.asarray(lam_x0, dtype=float)[F] * df
            zl = np.maximum(-lx[ixl], o.mult_bound_push)
            zu = np.maximum(lx[ixu], o.mult_bound_push)
            vl = np.maximum(-yI[isl], o.mult_bound_push)
            vu = np.maximum(yI[isu], o.mult_bound_push)
        else:
            zl, zu = np.ones(ixl.size), np.ones(ixu.size)
            vl, vu = np.ones(isl.size), np.ones(isu.size)
            yE, yI = np.zeros(mE), np.zeros(mI)
        gf = df * grad[F]
        JE = jac[np.ix_(E, F)] * dc[E, None]
        JI = jac[np.ix_(I, F)] * dc[I, None]
        W = df * hess[np.ix_(F, F)]
        if not warm:
            # least-squares multipliers: min |grad L| over y (IPOPT's, with constr_mult_init_max)
            rx = gf.copy()
            rx[ixl] -= zl
            rx[ixu] += zu
            rs = np.zeros(mI)
            rs[isl] -= vl
            rs[isu] += vu
            A = np.zeros((mE + mI, n + mI))
            A[:mE, :n], A[mE:, :n] = JE, JI
            A[mE:, n:] = -np.eye(mI)
            try:
                yy = -np.linalg.lstsq(A.T, np.concatenate([rx, rs]), rcond=None)[0]
            except np.linalg.LinAlgError:
                yy = np.zeros(mE + mI)
            if yy.size and np.max(np.abs(yy)) <= 1e3:
                yE, yI = yy[:mE], yy[mE:]
            lam[E], lam[I] = yE * dc[E] / df, yI * dc[I] / df
            grad, jac, hess = derivatives(x, lam)
            W = df * hess[np.ix_(F, F)]

        filt: list[tuple[float, float]] = []
        lwork = max(1, 64 * (n + mE))
        dw_last = 0.0
        factorizations = 0
        tiny = 10 * np.finfo(float).eps
        n_bounds = ixl.size + ixu.size + isl.size + isu.size
        status = "Maximum_Iterations_Exceeded"
        iteration = 0
        theta0 = np.sum(np.abs(cE)) + np.sum(np.abs(gI - s))
        theta_max = 1e4 * max(1.0, theta0)
        theta_min = 1e-4 * max(1.0, theta0)
        filt.append((theta_max, -np.inf))
        monotone = o.mu_strategy == "monotone"
        kappa_sigma = 1e10

        def theta_of(cE_: np.ndarray, gI_: np.ndarray, s_: np.ndarray) -> float:
            return float(np.sum(np.abs(cE_)) + np.sum(np.abs(gI_ - s_)))

        def barrier(fs_: float, x_: np.ndarray, s_: np.ndarray, mu_: float) -> float:
            with np.errstate(divide="ignore", invalid="ignore"):
                b = (np.sum(np.log(x_[ixl] - xl[ixl])) + np.sum(np.log(xu[ixu] - x_[ixu]))
                     + np.sum(np.log(s_[isl] - sl[isl])) + np.sum(np.log(su[isu] - s_[isu])))
            return fs_ - mu_ * b if np.isfinite(b) else np.inf

        try:
            while True:
                # -- residuals and convergence
                dxl, dxu = x[ixl] - xl[ixl], xu[ixu] - x[ixu]
                dsl, dsu = s[isl] - sl[isl], su[isu] - s[isu]
                rx = gf + JE.T @ yE + JI.T @ yI
                rx[ixl] -= zl
                rx[ixu] += zu
                rs = -yI.copy()
                rs[isl] -= vl
                rs[isu] += vu
                cI = gI - s
                compl = np.concatenate([dxl * zl, dxu * zu, dsl * vl, dsu * vu])
                s_max = 100.0
                z_sum = np.sum(zl) + np.sum(zu) + np.sum(vl) + np.sum(vu)
                sd = max(s_max, (np.sum(np.abs(yE)) + np.sum(np.abs(yI)) + z_sum)
                         / max(1, mE + mI + n_bounds)) / s_max
                sc = max(s_max, z_sum / max(1, n_bounds)) / s_max
                dual_inf = max(np.max(np.abs(rx), initial=0.0), np.max(np.abs(rs), initial=0.0))
                primal_inf = max(np.max(np.abs(cE), initial=0.0), np.max(np.abs(cI), initial=0.0))
                compl_inf = np.max(compl, initial=0.0)
                err0 = max(dual_inf / sd, primal_inf, compl_inf / sc)
                # unscaled violation of the original constraints
                viol = max(
                    np.max(np.abs(g[E] - lbg[E]), initial=0.0),
                    np.max(np.maximum(lbg[I] - g[I], 0), initial=0.0),
                    np.max(np.maximum(g[I] - ubg[I], 0), initial=0.0),
                )
                if (err0 <= o.tol and viol <= o.constr_viol_tol
                        and dual_inf / df <= o.dual_inf_tol and compl_inf / df <= o.compl_inf_tol):
                    status = "Solve_Succeeded"
                    break
                if iteration >= o.max_iter:
                    break
                if not np.isfinite(err0):
                    raise _Fail("Invalid_Number_Detected")

                # -- the Newton matrix, with inertia correction
                Sx = np.zeros(n)
                Sx[ixl] += zl / dxl
                Sx[ixu] += zu / dxu
                Ss = np.zeros(mI)
                Ss[isl] += vl / dsl
                Ss[isu] += vu / dsu

                def factor(dw: float, dcr: float):
                    t0 = clock()
                    Ds = 1.0 / (Ss + dw)
                    Q = 1.0 / (Ds + dcr)
                    K = np.empty((n + mE, n + mE))
                    K[:n, :n] = W + (JI.T * Q) @ JI
                    K[np.diag_indices(n)] += Sx + dw
                    K[n:, :n] = JE
                    K[:n, n:] = JE.T
                    K[n:, n:] = -dcr * np.eye(mE)
                    ldu, ipiv, info = lapack.dsytrf(K, lower=1, lwork=lwork)
                    timing["factorizations"] += clock() - t0
                    return ldu, ipiv, info, Ds, Q

                def correct_inertia():
                    nonlocal dw_last, factorizations
                    dw, dcr = 0.0, 0.0
                    first = True
                    while True:
                        ldu, ipiv, info, Ds, Q = factor(dw, dcr)
                        factorizations += 1
                        pos, neg, zero = _inertia(ldu, ipiv)
                        if info < 0:
                            raise _Fail("Error_In_Step_Computation")
                        if zero == 0 and pos == n and neg == mE:
                            if dw > 0:
                                dw_last = dw
                            return ldu, ipiv, Ds, Q, dw, dcr
                        if zero > 0 and dcr == 0.0 and mE:
                            dcr = 1e-8 * mu**0.25
                            if pos + zero == n or first:
                                first = False
                                continue
                        if dw == 0.0:
                            dw = 1e-4 if dw_last == 0.0 else max(1e-20, dw_last / 3)
                        else:
                            dw *= 100.0 if dw_last == 0.0 else 8.0
                        first = False
                        if dw > 1e40:
                            raise _Fail("Error_In_Step_Computation")

                ldu, ipiv, Ds, Q, dw, dcr = correct_inertia()

                def direction(mu_: float, cE_: np.ndarray, cI_: np.ndarray,
                              extra: tuple[np.ndarray, ...] | None = None):
                    """Newton step for barrier ``mu_`` (``extra``: Mehrotra's corrector terms,
                    products of the affine step added to the complementarity targets)."""
                    # targets of the complementarity rows: (x - l) z = mu - corr
                    cxl = np.full(ixl.size, mu_)
                    cxu = np.full(ixu.size, mu_)
                    csl = np.full(isl.size, mu_)
                    csu = np.full(isu.size, mu_)
                    if extra is not None:
                        cxl, cxu, csl, csu = cxl - extra[0], cxu - extra[1], csl - extra[2], \
                            csu - extra[3]
                    # gradient of the barrier Lagrangian with the multipliers eliminated
                    ax = gf + JE.T @ yE + JI.T @ yI
                    ax[ixl] -= cxl / dxl
                    ax[ixu] += cxu / dxu
                    as_ = -yI.copy()
                    as_[isl] -= csl / dsl
                    as_[isu] += csu / dsu
                    rhs = np.empty(n + mE)
                    rhs[:n] = -ax - JI.T @ (Q * (cI_ + Ds * as_))
                    rhs[n:] = -cE_
                    sol, info = lapack.dsytrs(ldu, ipiv, rhs, lower=1)
                    ddx, dyE = sol[:n], sol[n:]
                    dyI = Q * (JI @ ddx + cI_ + Ds * as_)
                    dds = Ds * (dyI - as_)
                    dzl = (cxl - zl * dxl - zl * ddx[ixl]) / dxl
                    dzu = (cxu - zu * dxu + zu * ddx[ixu]) / dxu
                    dvl = (csl - vl * dsl - vl * dds[isl]) / dsl
                    dvu = (csu - vu * dsu + vu * dds[isu]) / dsu
                    return ddx, dds, dyE, dyI, dzl, dzu, dvl, dvu

                def max_step(tau_: float, d: tuple[np.ndarray, ...]) -> tuple[float, float]:
                    ddx, dds, _, _, dzl, dzu, dvl, dvu = d
                    ap = 1.0
                    for gap, step in ((dxl, ddx[ixl]), (dxu, -ddx[ixu]), (dsl, dds[isl]),
                                      (dsu, -dds[isu])):
                        neg = step < 0
                        if np.any(neg):
                            ap = min(ap, float(np.min(-tau_ * gap[neg] / step[neg])))
                    ad = 1.0
                    for val, step in ((zl, dzl), (zu, dzu), (vl, dvl), (vu, dvu)):
                        neg = step < 0
                        if np.any(neg):
                            ad = min(ad, float(np.min(-tau_ * val[neg] / step[neg])))
                    return ap, ad

                # -- barrier parameter
                if monotone:
                    kappa_eps = 10.0
                    while mu > o.tol / 10:
                        err_mu = max(dual_inf / sd, primal_inf,
                                     np.max(np.abs(compl - mu), initial=0.0) / sc)
                        if err_mu > kappa_eps * mu:
                            break
                        mu = max(o.tol / 10, min(0.2 * mu, mu**1.5))
                        filt = [(theta_max, -np.inf)]
                    corr = None
                else:
                    avg = float(np.mean(compl)) if compl.size else 0.0
                    d_aff = direction(0.0, cE, cI)
                    ap, ad = max_step(1.0, d_aff)
                    ddx, dds, _, _, dzl, dzu, dvl, dvu = d_aff
                    gaps = np.concatenate([dxl + ap * ddx[ixl], dxu - ap * ddx[ixu],
                                           dsl + ap * dds[isl], dsu - ap * dds[isu]])
                    mults = np.concatenate([zl + ad * dzl, zu + ad * dzu, vl + ad * dvl,
                                            vu + ad * dvu])
                    mu_aff = float(np.mean(gaps * mults)) if gaps.size else 0.0
                    sigma = min((mu_aff / avg) ** 3, 1.0) if avg > 0 else 0.0
                    mu_new = max(sigma * avg, o.tol / 10)
                    mu = min(mu_new, 1e5)
                    corr = (ddx[ixl] * dzl, -ddx[ixu] * dzu, dds[isl] * dvl, -dds[isu] * dvu)
                    corr = tuple(ap * ad * c for c in corr)
                    filt = [(theta_max, -np.inf)]  # a new barrier problem each iteration
                tau = max(0.99, 1.0 - mu)
                d = direction(mu, cE, cI, corr)
                ddx, dds, dyE, dyI, dzl, dzu, dvl, dvu = d
                ap, ad = max_step(tau, d)

                # -- filter line search
                theta = theta_of(cE, gI, s)
                phi = barrier(fs, x, s, mu)
                gphi = gf.copy()
                gphi[ixl] -= mu / dxl
                gphi[ixu] += mu / dxu
                gphs = np.zeros(mI)
                gphs[isl] -= mu / dsl
                gphs[isu] += mu / dsu
                dphi = float(gphi @ ddx + gphs @ dds)
                alpha = ap
                accepted = False
                soc_tried = False
                step_tiny = np.max(np.abs(ddx) / (1 + np.abs(x)), initial=0.0) < tiny and \
                    np.max(np.abs(dds) / (1 + np.abs(s)), initial=0.0) < tiny
                gamma_theta, gamma_phi, eta_phi = 1e-5, 1e-8, 1e-8
                if dphi < 0:
                    alpha_min = 0.05 * min(gamma_theta, -gamma_phi * theta / dphi,
                                           theta**1.1 / (-dphi) ** 2.3 if theta > 0 else np.inf)
                else:
                    alpha_min = 0.05 * gamma_theta
                alpha_min = max(alpha_min, 1e-12)

                def filter_accepts(theta_t: float, phi_t: float, step: float) -> tuple[bool, bool]:
                    """IPOPT's filter test of a trial point at step length ``step``:
                    ``(acceptable, f-type step)``; an f-type step leaves the filter as it is."""
                    if not (np.isfinite(phi_t) and theta_t <= theta_max and all(
                        theta_t < th or phi_t < ph for th, ph in filt
                    )):
                        return False, False
                    switching = dphi < 0 and step * (-dphi) ** 2.3 > theta**1.1
                    if theta <= theta_min and switching:
                        return phi_t <= phi + eta_phi * step * dphi, True
                    return (theta_t <= (1 - gamma_theta) * theta
                            or phi_t <= phi - gamma_phi * theta), False

                trial_x, trial_s = x, s
                while True:
                    trial_x = x + alpha * ddx
                    trial_s = s + alpha * dds
                    f_t, g_t = fg(trial_x)
                    fs_t, cE_t, gI_t = scaled(f_t, g_t)
                    theta_t = theta_of(cE_t, gI_t, trial_s)
                    phi_t = barrier(fs_t, trial_x, trial_s, mu)
                    if step_tiny:
                        accepted = True
                        break
                    ok, f_type = filter_accepts(theta_t, phi_t, alpha)
                    if ok:
                        if not f_type:
                            filt.append(((1 - gamma_theta) * theta, phi - gamma_phi * theta))
                        accepted = True
                        break
                    # second-order correction after a rejected full step that raised theta
                    if not soc_tried and alpha == ap and theta_t >= theta and np.isfinite(phi_t):
                        soc_tried = True
                        cE_soc, cI_soc = ap * cE + cE_t, ap * cI + (gI_t - trial_s)
                        theta_old = theta
                        for _ in range(4):
                            dsoc = direction(mu, cE_soc, cI_soc, corr)
                            ap_soc, _ = max_step(tau, dsoc)
                            tx, ts = x + ap_soc * dsoc[0], s + ap_soc * dsoc[1]
                            f_c, g_c = fg(tx)
                            fs_c, cE_c, gI_c = scaled(f_c, g_c)
                            theta_c = theta_of(cE_c, gI_c, ts)
                            phi_c = barrier(fs_c, tx, ts, mu)
                            good, f_type = filter_accepts(theta_c, phi_c, ap)
                            if good:
                                if not f_type:
                                    filt.append(((1 - gamma_theta) * theta,
                                                 phi - gamma_phi * theta))
                                d = dsoc
                                ddx, dds, dyE, dyI, dzl, dzu, dvl, dvu = d
                                alpha = ap_soc
                                _, ad = max_step(tau, d)
                                trial_x, trial_s = tx, ts
                                f_t, g_t, fs_t, cE_t, gI_t = f_c, g_c, fs_c, cE_c, gI_c
                                accepted = True
                                break
                            if theta_c > 0.99 * theta_old:
                                break
                            theta_old = theta_c
                            cE_soc, cI_soc = ap_soc * cE_soc + cE_c, ap_soc * cI_soc + (gI_c - ts)
                        if accepted:
                            break
                    alpha *= 0.5
                    if alpha < alpha_min:
                        break
                if not accepted:
                    if not monotone:
                        # the predictor-corrector's barrier value did not give an acceptable
                        # step: go on with IPOPT's monotone rule from the current point
                        monotone = True
                        mu = max(mu, min(0.1, float(np.mean(compl)) if compl.size else 0.1))
                        filt = [(theta_max, -np.inf)]
                        iteration += 1
                        continue
                    raise _Fail("Restoration_Needed")

                # -- accept
                x, s = trial_x, trial_s
                f, g = f_t, g_t
                fs, cE, gI = fs_t, cE_t, gI_t
                yE = yE + alpha * dyE
                yI = yI + alpha * dyI
                zl, zu = zl + ad * dzl, zu + ad * dzu
                vl, vu = vl + ad * dvl, vu + ad * dvu
                # bound-multiplier safeguard
                for val, gap in ((zl, x[ixl] - xl[ixl]), (zu, xu[ixu] - x[ixu]),
                                 (vl, s[isl] - sl[isl]), (vu, su[isu] - s[isu])):
                    np.clip(val, mu / (kappa_sigma * gap), kappa_sigma * mu / gap, out=val)
                lam[E], lam[I] = yE * dc[E] / df, yI * dc[I] / df
                grad, jac, hess = derivatives(x, lam)
                gf = df * grad[F]
                JE = jac[np.ix_(E, F)] * dc[E, None]
                JI = jac[np.ix_(I, F)] * dc[I, None]
                W = df * hess[np.ix_(F, F)]
                iteration += 1
        except _Fail as exc:
            status = str(exc)
        except np.linalg.LinAlgError:
            status = "Error_In_Step_Computation"

        # -- the result in the caller's terms (unscaled, CasADi's signs)
        z_full[F] = x
        lam_g = np.zeros(m_all)
        lam_g[E], lam_g[I] = yE * dc[E] / df, yI * dc[I] / df
        lam_x = np.zeros(n_all)
        bound = np.zeros(n)
        bound[ixu] += zu
        bound[ixl] -= zl
        lam_x[F] = bound / df
        if np.any(fixed):
            # the fixed variables' multipliers from stationarity of the Lagrangian
            full_grad, full_jac, _ = self.nlp.derivatives(z_full, p, lam_g)
            r = full_grad + full_jac.T @ lam_g
            lam_x[fixed] = -r[fixed]
        return InteriorPointResult(
            status=status,
            iterations=iteration,
            x=z_full.copy(),
            f=float(f),
            g=np.asarray(g, dtype=float).copy(),
            lam_x=lam_x,
            lam_g=lam_g,
            factorizations=factorizations,
            timing={**timing, "total": clock() - started},
        )
