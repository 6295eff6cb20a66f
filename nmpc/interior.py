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
from scipy.linalg import blas, lapack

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
    #: record each iteration in :attr:`InteriorPointResult.trace` (for diagnosis)
    trace: bool = False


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
    #: with ``options.trace``: per iteration ``(mu, error, constraint violation theta, primal
    #: step, dual step, dw, kind)``, kind ``"step"``, ``"soc"`` (a second-order correction
    #: taken) or ``"fallback"`` (no step; the monotone barrier rule from here on)
    trace: list[tuple] = dataclasses.field(default_factory=list)

    @property
    def success(self) -> bool:
        return self.status in CONVERGED


class _Fail(Exception):
    """Ends a solve with an IPOPT-like status."""


def _inertia(ldu: np.ndarray, ipiv: np.ndarray) -> tuple[int, int, int]:
    """(positive, negative, zero) eigenvalue counts of ``L D L^T`` from ``dsytrf`` (lower).

    ``D`` has 1x1 blocks (``ipiv[k] > 0``) and 2x2 blocks (``ipiv[k] = ipiv[k + 1] < 0``): the
    negative entries of ``ipiv`` come in consecutive pairs, one pair a block."""
    d = np.diagonal(ldu)
    if ipiv.min() > 0:  # 1x1 pivots only (most factors): the signs of the diagonal
        pos, neg = int(np.count_nonzero(d > 0)), int(np.count_nonzero(d < 0))
        return pos, neg, int(np.count_nonzero(d == 0))  # a NaN pivot counts nowhere
    one = ipiv > 0
    d1 = d[one]
    pos, neg = int(np.count_nonzero(d1 > 0)), int(np.count_nonzero(d1 < 0))
    zero = int(np.count_nonzero(d1 == 0))
    k = np.flatnonzero(~one)[0::2]
    a, b, c = d[k], ldu[k + 1, k], d[k + 1]
    det = a * c - b * b
    tr = a + c
    indefinite = det < 0
    definite = det > 0
    singular = ~(indefinite | definite)
    pos += int(np.count_nonzero(indefinite) + 2 * np.count_nonzero(definite & (tr > 0))
               + np.count_nonzero(singular & (tr > 0)))
    neg += int(np.count_nonzero(indefinite) + 2 * np.count_nonzero(definite & ~(tr > 0))
               + np.count_nonzero(singular & (tr < 0)))
    zero += int(np.count_nonzero(singular))
    return pos, neg, zero


def _least_squares(A: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``-argmin_y |A^T y - r|`` (the least-squares multipliers), by the normal equations'
    Cholesky factor when ``A`` has full row rank and is not too ill-conditioned (the same
    solution as an SVD, which costs ten times as much here), else by NumPy's SVD ``lstsq``
    (the least-norm solution)."""
    if A.shape[0]:
        factor, info = lapack.dpotrf(A @ A.T, lower=1, clean=1)
        d = np.abs(np.diagonal(factor))
        if info == 0 and d.min() > 1e-6 * d.max():  # cond(A A^T) < 1e12
            y, info = lapack.dpotrs(factor, A @ r, lower=1)
            if info == 0 and np.all(np.isfinite(y)):
                return -y
    try:
        return -np.linalg.lstsq(A.T, r, rcond=None)[0]
    except np.linalg.LinAlgError:
        return np.zeros(A.shape[0])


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
        """Solve from ``z0`` (and, with ``options.warm_start``, the multipliers given).

        The primal variables are ``v = (x, s)``: the free variables and the slacks of the
        inequality rows. Every bound of either (lower and upper alike) is one entry of the
        *bound vectors*: ``ib`` (which entry of ``v``), ``sg`` (+1 lower, -1 upper), ``bnd``
        (its value), so that the gap is ``sg (v[ib] - bnd) > 0`` and its multiplier ``zb > 0``;
        the rows are ``(E, I)`` in one vector with multipliers ``y``. One array operation per
        step then serves all four kinds of bounds.
        """
        o = options
        n_all, m_all = self.n, self.m
        z_full = np.clip(np.asarray(z0, dtype=float).copy(), lbx, ubx)
        fixed = lbx >= ubx
        free = ~fixed
        z_full[fixed] = lbx[fixed]
        F = np.flatnonzero(free)
        all_free = F.size == n_all
        eq = (lbg == ubg) & np.isfinite(lbg)
        ineq = ~eq & (np.isfinite(lbg) | np.isfinite(ubg))
        E, I = np.flatnonzero(eq), np.flatnonzero(ineq)
        EI = np.concatenate([E, I])
        n, mE, mI = F.size, E.size, I.size
        mEI = mE + mI
        nv = n + mI

        clock = time.perf_counter
        started = clock()
        # CondensedNLP can leave the Hessian out; another NLP object may not
        has_hessian_option = isinstance(self.nlp, CondensedNLP)
        timing = {"derivatives": 0.0, "fg": 0.0, "factorizations": 0.0}

        def fg(x: np.ndarray) -> tuple[float, np.ndarray]:
            t0 = clock()
            z_full[F] = x
            out = self.nlp.fg(z_full, p)
            timing["fg"] += clock() - t0
            return out

        def derivatives(x: np.ndarray, lam: np.ndarray, hessian: bool = True):
            t0 = clock()
            z_full[F] = x
            out = (self.nlp.derivatives(z_full, p, lam) if hessian or not has_hessian_option
                   else self.nlp.derivatives(z_full, p, lam, hessian=False))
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

        def restrict(grad: np.ndarray, jac: np.ndarray, hess: np.ndarray):
            """Scaled gradient, rows ``(E, I)`` and Hessian on the free variables."""
            if hess is None:
                W_ = None
            else:
                W_ = df * hess if all_free else df * hess.take(F, axis=0).take(F, axis=1)
            if all_free:
                return df * grad, jac[EI] * dcEI[:, None], W_
            return df * grad[F], jac[EI][:, F] * dcEI[:, None], W_

        x = z_full[F].copy()
        xl, xu = relax(lbx[F].copy(), ubx[F].copy())
        ixl, ixu = np.flatnonzero(np.isfinite(xl)), np.flatnonzero(np.isfinite(xu))
        push(x, xl, xu, o.bound_push, o.bound_frac)
        warm = o.warm_start and lam_g0 is not None
        lam = np.asarray(lam_g0, dtype=float).copy() if warm else np.zeros(m_all)
        # -- scaling at the start point (IPOPT's gradient-based scaling), scaled rows
        # the Hessian at the start only for a warm start (a cold one has new multipliers).
        # A CondensedNLP gives the derivatives on the free variables and the rows (E, I)
        # directly (the same numbers as the full arrays cut, without them)
        unit = (self.nlp.restricted_unit(EI, F)
                if isinstance(self.nlp, CondensedNLP) else None)
        if unit is not None:
            t0 = clock()
            z_full[F] = x
            grad, jac, hess = unit(z_full, p, lam, hessian=warm)
            timing["derivatives"] += clock() - t0
            grad_F, jac_EI = grad, jac
        else:
            grad, jac, hess = derivatives(x, lam, hessian=warm)
            grad_F, jac_EI = grad[F], jac[EI][:, F]
        gmax = o.nlp_scaling_max_gradient
        df = min(1.0, gmax / max(np.max(np.abs(grad_F), initial=0.0), 1e-300))
        row_max = np.max(np.abs(jac_EI), axis=1, initial=0.0)
        dcEI = np.minimum(1.0, gmax / np.maximum(row_max, 1e-300))
        bE = lbg[E] * dcEI[:mE]
        sl, su = relax(lbg[I] * dcEI[mE:], ubg[I] * dcEI[mE:])
        isl, isu = np.flatnonzero(np.isfinite(sl)), np.flatnonzero(np.isfinite(su))
        lbgE, lbgI, ubgI = lbg[E], lbg[I], ubg[I]

        def scaled(f: float, g: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
            """Scaled objective, rows ``(E, I)`` of ``g`` unscaled and scaled."""
            gEI = g[EI]
            return df * f, gEI, gEI * dcEI

        def residual(gs: np.ndarray, v_: np.ndarray) -> np.ndarray:
            """Scaled constraint residuals ``(g_E - b_E, g_I - s)``."""
            c_ = gs.copy()
            c_[:mE] -= bE
            c_[mE:] -= v_[n:]
            return c_

        f, g = fg(x)
        fs, gEI, gs = scaled(f, g)
        s = gs[mE:].copy()
        push(s, sl, su, o.slack_bound_push, o.slack_bound_frac)
        # the bound vectors
        ib = np.concatenate([ixl, n + isl, ixu, n + isu])
        nL = ixl.size + isl.size
        nb = ib.size
        sg = np.ones(nb)
        sg[nL:] = -1.0
        bnd = np.concatenate([xl[ixl], sl[isl], xu[ixu], su[isu]])
        v = np.concatenate([x, s])

        def gaps(v_: np.ndarray) -> np.ndarray:
            return sg * (v_[ib] - bnd)

        def scatter(values: np.ndarray) -> np.ndarray:
            """``sum`` of ``values`` per entry of ``v`` (a variable may have two bounds)."""
            return np.bincount(ib, weights=values, minlength=nv)

        mu = o.mu_init
        if warm:
            y = lam[EI] * df / dcEI
            lx = np.zeros(n) if lam_x0 is None else np.asarray(lam_x0, dtype=float)[F] * df
            zb = np.maximum(-sg * np.concatenate([lx, y[mE:]])[ib], o.mult_bound_push)
        else:
            zb = np.ones(nb)
            y = np.zeros(mEI)
        if unit is not None:  # restrict()'s products on the cut arrays
            gf, J = df * grad_F, jac_EI * dcEI[:, None]
            if not all_free:  # in restrict()'s memory order (jac[EI][:, F] is Fortran-ordered):
                J = np.asfortranarray(J)  # the BLAS products with J then sum as they did
            W = None if hess is None else df * hess
        else:
            gf, J, W = restrict(grad, jac, hess)
        # from here on the derivatives on the free variables and the rows (E, I), scaled
        prepare = getattr(self.nlp, "restricted", None)
        reduced = prepare(EI, F, dcEI, df) if prepare is not None else None

        def restricted(x: np.ndarray, lam: np.ndarray):
            if reduced is None:
                return restrict(*derivatives(x, lam))
            t0 = clock()
            z_full[F] = x
            out = reduced(z_full, p, lam)
            timing["derivatives"] += clock() - t0
            return out

        if not warm:
            # least-squares multipliers: min |grad L| over y (IPOPT's, with constr_mult_init_max)
            rhs = -scatter(sg * zb)
            rhs[:n] += gf
            A = np.zeros((mEI, nv))
            A[:, :n] = J
            A[mE:, n:] = -np.eye(mI)
            yy = _least_squares(A, rhs)
            if yy.size and np.max(np.abs(yy)) <= 1e3:
                y = yy
            lam[EI] = y * dcEI / df
            W = restricted(x, lam)[2]

        filt: list[tuple[float, float]] = []
        N = n + mE
        lwork = max(1, 32 * N)
        K = np.zeros((N, N), order="F")
        dw_last = 0.0
        factorizations = 0
        tiny = 10 * np.finfo(float).eps
        status = "Maximum_Iterations_Exceeded"
        iteration = 0
        trace: list[tuple] = []
        c = residual(gs, v)
        theta0 = float(np.sum(np.abs(c)))
        theta_max = 1e4 * max(1.0, theta0)
        theta_min = 1e-4 * max(1.0, theta0)
        filt.append((theta_max, -np.inf))
        monotone = o.mu_strategy == "monotone"
        kappa_sigma = 1e10
        s_max = 100.0
        gamma_theta, gamma_phi, eta_phi = 1e-5, 1e-8, 1e-8

        def barrier(fs_: float, v_: np.ndarray, mu_: float,
                    gap_: np.ndarray | None = None) -> float:
            if gap_ is None:  # the gaps of v_ (given when known)
                gap_ = gaps(v_)
            if nb and not gap_.min() > 0:  # outside the bounds (or NaN): no barrier value
                return np.inf
            b = np.sum(np.log(gap_))
            return fs_ - mu_ * b if np.isfinite(b) else np.inf

        try:
            while True:
                # -- residuals and convergence
                gap = gaps(v)
                JI = J[mE:]
                r0 = np.empty(nv)
                r0[:n] = gf + J.T @ y
                r0[n:] = -y[mE:]
                r = r0 - scatter(sg * zb)
                compl = gap * zb
                sg_gap = sg / gap
                z_sum = np.sum(zb)
                sd = max(s_max, (np.sum(np.abs(y)) + z_sum) / max(1, mEI + nb)) / s_max
                sc = max(s_max, z_sum / max(1, nb)) / s_max
                dual_inf = np.max(np.abs(r), initial=0.0)
                primal_inf = np.max(np.abs(c), initial=0.0)
                compl_inf = np.max(compl, initial=0.0)
                err0 = max(dual_inf / sd, primal_inf, compl_inf / sc)
                # unscaled violation of the original constraints (only once err0 is small)
                if (err0 <= o.tol and max(
                    np.max(np.abs(gEI[:mE] - lbgE), initial=0.0),
                    np.max(lbgI - gEI[mE:], initial=0.0),
                    np.max(gEI[mE:] - ubgI, initial=0.0),
                ) <= o.constr_viol_tol
                        and dual_inf / df <= o.dual_inf_tol and compl_inf / df <= o.compl_inf_tol):
                    status = "Solve_Succeeded"
                    break
                if iteration >= o.max_iter:
                    break
                if not np.isfinite(err0):
                    raise _Fail("Invalid_Number_Detected")

                # -- the Newton matrix, with inertia correction
                Sigma = scatter(zb / gap)
                Sx, Ss = Sigma[:n], Sigma[n:]

                def factor(dw: float, dcr: float):
                    t0 = clock()
                    Ds = 1.0 / (Ss + dw)
                    Q = 1.0 / (Ds + dcr)
                    # lower triangle only (dsytrf reads no more): W + JI^T Q JI by dsyrk
                    if mI:  # W symmetric: W.T is W in Fortran order, dsyrk adds into a copy
                        A11 = blas.dsyrk(1.0, (JI * np.sqrt(Q)[:, None]).T, beta=1.0, c=W.T,
                                         trans=0, lower=1)
                    else:
                        A11 = W.copy()
                    A11.flat[:: n + 1] += Sx + dw
                    # K is factorised in place: every entry dsytrf reads is written again
                    K[:n, :n] = A11
                    K[n:, :n] = JE
                    if mE:
                        K22 = K[n:, n:]
                        K22[...] = 0.0
                        K22.flat[:: mE + 1] = -dcr
                    ldu, ipiv, info = lapack.dsytrf(K, lower=1, lwork=lwork, overwrite_a=1)
                    timing["factorizations"] += clock() - t0
                    return ldu, ipiv, info, Ds, Q

                JE = J[:mE]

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

                def direction(mu_: float, c_: np.ndarray, extra: np.ndarray | None = None):
                    """Newton step ``(dv, dy, dzb)`` for barrier ``mu_`` and residuals ``c_``
                    (``extra``: Mehrotra's corrector terms, products of the affine step taken
                    from the complementarity targets ``gap zb = mu - extra``)."""
                    cb = np.full(nb, mu_) if extra is None else mu_ - extra
                    # gradient of the barrier Lagrangian with the multipliers eliminated
                    a = r0 - scatter(cb * sg_gap)
                    as_ = a[n:]
                    t = Q * (c_[mE:] + Ds * as_)
                    rhs = np.empty(N)
                    rhs[:n] = -a[:n] - JI.T @ t
                    rhs[n:] = -c_[:mE]
                    sol, _ = lapack.dsytrs(ldu, ipiv, rhs, lower=1, overwrite_b=1)
                    dv = np.empty(nv)
                    dv[:n] = sol[:n]
                    dy = np.empty(mEI)
                    dy[:mE] = sol[n:]
                    dy[mE:] = Q * (JI @ sol[:n]) + t
                    dv[n:] = Ds * (dy[mE:] - as_)
                    step = sg * dv[ib]  # of the gaps
                    dzb = (cb - compl - zb * step) / gap
                    return dv, dy, dzb, step

                def max_step(tau_: float, step: np.ndarray, dzb: np.ndarray) -> tuple[float, float]:
                    """Fraction to the boundary: the largest steps ``<= 1`` that keep a
                    fraction ``1 - tau_`` of every gap and bound multiplier."""
                    if not nb:
                        return 1.0, 1.0
                    ratio = np.divide(gap, step, out=np.full(nb, -np.inf), where=step < 0)
                    ap = min(1.0, float(-tau_ * ratio.max()))
                    ratio = np.divide(zb, dzb, out=np.full(nb, -np.inf), where=dzb < 0)
                    ad = min(1.0, float(-tau_ * ratio.max()))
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
                    avg = float(np.mean(compl)) if nb else 0.0
                    dv_a, _, dz_a, step_a = direction(0.0, c)
                    ap, ad = max_step(1.0, step_a, dz_a)
                    mu_aff = float(np.mean((gap + ap * step_a) * (zb + ad * dz_a))) if nb else 0.0
                    sigma = min((mu_aff / avg) ** 3, 1.0) if avg > 0 else 0.0
                    mu_new = max(sigma * avg, o.tol / 10)
                    mu = min(mu_new, 1e5)
                    corr = ap * ad * (step_a * dz_a)
                    filt = [(theta_max, -np.inf)]  # a new barrier problem each iteration
                tau = max(0.99, 1.0 - mu)
                dv, dy, dzb, step = direction(mu, c, corr)
                ap, ad = max_step(tau, step, dzb)

                # -- filter line search
                theta = float(np.sum(np.abs(c)))
                phi = barrier(fs, v, mu, gap)
                gphi = -scatter(mu * sg_gap)
                gphi[:n] += gf
                dphi = float(gphi @ dv)
                alpha = ap
                accepted = False
                soc_tried = False
                step_tiny = np.max(np.abs(dv) / (1 + np.abs(v)), initial=0.0) < tiny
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

                def trial(v_: np.ndarray):
                    f_, g_ = fg(v_[:n])
                    fs_, gEI_, gs_ = scaled(f_, g_)
                    c_ = residual(gs_, v_)
                    return f_, g_, fs_, gEI_, c_, float(np.sum(np.abs(c_))), barrier(fs_, v_, mu)

                while True:
                    trial_v = v + alpha * dv
                    f_t, g_t, fs_t, gEI_t, c_t, theta_t, phi_t = trial(trial_v)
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
                        c_soc = ap * c + c_t
                        theta_old = theta
                        for _ in range(4):
                            dsoc = direction(mu, c_soc, corr)
                            ap_soc, _ = max_step(tau, dsoc[3], dsoc[2])
                            tv = v + ap_soc * dsoc[0]
                            f_c, g_c, fs_c, gEI_c, c_c, theta_c, phi_c = trial(tv)
                            good, f_type = filter_accepts(theta_c, phi_c, ap)
                            if good:
                                if not f_type:
                                    filt.append(((1 - gamma_theta) * theta,
                                                 phi - gamma_phi * theta))
                                dv, dy, dzb, step = dsoc
                                alpha = ap_soc
                                _, ad = max_step(tau, step, dzb)
                                trial_v = tv
                                f_t, g_t, fs_t, gEI_t, c_t = f_c, g_c, fs_c, gEI_c, c_c
                                accepted = True
                                break
                            if theta_c > 0.99 * theta_old:
                                break
                            theta_old = theta_c
                            c_soc = ap_soc * c_soc + c_c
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
                        mu = max(mu, min(0.1, float(np.mean(compl)) if nb else 0.1))
                        filt = [(theta_max, -np.inf)]
                        if o.trace:
                            trace.append((mu, err0, theta, 0.0, 0.0, dw, "fallback"))
                        iteration += 1
                        continue
                    raise _Fail("Restoration_Needed")
                if o.trace:
                    trace.append((mu, err0, theta, alpha, ad, dw, "soc" if soc_tried and (
                        alpha != ap) else "step"))

                # -- accept
                v = trial_v
                f, g = f_t, g_t
                fs, gEI, c = fs_t, gEI_t, c_t
                y = y + alpha * dy
                zb = zb + ad * dzb
                # bound-multiplier safeguard
                gap = gaps(v)
                np.clip(zb, mu / (kappa_sigma * gap), kappa_sigma * mu / gap, out=zb)
                lam[EI] = y * dcEI / df
                gf, J, W = restricted(v[:n], lam)
                iteration += 1
        except _Fail as exc:
            status = str(exc)
        except np.linalg.LinAlgError:
            status = "Error_In_Step_Computation"

        # -- the result in the caller's terms (unscaled, CasADi's signs)
        z_full[F] = v[:n]
        lam_g = np.zeros(m_all)
        lam_g[EI] = y * dcEI / df
        lam_x = np.zeros(n_all)
        lam_x[F] = -scatter(sg * zb)[:n] / df
        if np.any(fixed):
            # the fixed variables' multipliers from stationarity of the Lagrangian
            if has_hessian_option:  # the gradient and Jacobian columns of those variables
                cut = self.nlp.restricted_unit(np.arange(m_all), np.flatnonzero(fixed))
                g_fx, j_fx, _ = cut(z_full, p, lam_g, hessian=False)
                lam_x[fixed] = -(g_fx + j_fx.T @ lam_g)
            else:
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
            trace=trace,
        )
