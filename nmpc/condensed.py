"""The condensed sinc NLP evaluated on dense arrays, for :mod:`switchpot.nmpc.interior`.

:mod:`switchpot.nmpc.collocation` writes every nonlinear function of the NLP node-locally in the
lifted variables ``w = M z + Np P`` and couples the nodes by constant maps:
``f = c_f^T phi(w)``, ``g = C phi(w) + D w + E P``. Here the node-local part ``phi`` with its
sparse Jacobian and Hessian blocks is one small SX function (compiled to C and cached on disk by
:func:`compiled_function` when a compiler is there), and the
condensation with the constant maps is NumPy / SciPy: the rows of ``M`` are unit rows
(``w_r = z_j``) or the dense sinc rows ``B`` (the chain states, check values), which act on a
few columns of ``z`` (the input samples), so

``J = C (Jw_I P_I + Jw_B B) + D M``, ``H = H_II + H_IB B + B^T H_BI + B^T H_BB B``

with the sparse node-local blocks ``Jw_*``, ``H_**`` and the dense ``B`` restricted to its
columns: about 0.3 MFlop a Hessian for the IWP, against CasADi's generic sparse products of
``M^T H_w M`` (3x slower, and a C file that takes a minute to compile).
"""

from __future__ import annotations

import os

import casadi as ca
import numpy as np
import scipy.sparse as sparse

from switchpot.codegen import native as native_code

#: Compiler flags of the compiled NLP functions (part of their key). ``-O1``: ``-O2`` takes 3x
#: as long on these long straight-line functions for 10 % less run time;
#: ``-ffp-contract=off``: no fused multiply-add, so the compiled code rounds as CasADi's
#: virtual machine does (same numbers to the bit, compiled or not).
FLAGS = ("-O1", "-ffp-contract=off", "-fPIC", "-shared")
#: What this process did with native libraries (:data:`switchpot.codegen.native.COUNTS`):
#: ``"built"`` and ``"loaded"`` from the disk cache (tests read it).
COUNTS = native_code.COUNTS


def native_enabled() -> bool:
    """Whether the NLP functions are compiled: ``SWITCHPOT_NO_NATIVE`` (all native code) and
    ``SWITCHPOT_NO_NATIVE_NLP`` (these functions only; the test suite sets it, so that its
    many problem variants do not each compile for seconds) unset, "" or "0"."""
    return native_code.enabled() and os.environ.get("SWITCHPOT_NO_NATIVE_NLP", "0") in ("", "0")


def compiled_function(
    function: ca.Function, cache_dir: str | os.PathLike | None = None
) -> ca.Function:
    """``function`` compiled to C (:func:`switchpot.codegen.native.native`, with :data:`FLAGS`):
    from the disk cache (a few ms) or compiled now (seconds), or ``function`` itself when
    compiling is off or fails (one :class:`~switchpot.errors.CacheWarning`: slower, the same
    numbers)."""
    if not native_enabled():
        return function
    return native_code.native(function, cache_dir=cache_dir, flags=FLAGS)


def _csc(pattern: ca.Sparsity) -> sparse.csc_matrix:
    """A SciPy CSC matrix with CasADi's sparsity (same nonzero order: column-major)."""
    colind, row = pattern.get_ccs()
    return sparse.csc_matrix(
        (np.zeros(len(row)), np.asarray(row, dtype=np.int32), np.asarray(colind, dtype=np.int32)),
        shape=pattern.shape,
    )


def _dense(m: ca.DM) -> np.ndarray:
    return np.array(ca.densify(m), dtype=float).reshape(m.shape)


class CondensedNLP:
    """``f, g`` and their exact derivatives (dense) of the condensed NLP.

    Parameters
    ----------
    w, P, phi : casadi.SX
        Lifted variables, NLP parameters and the node-local functions ``phi(w, P)``.
    M, Np : casadi.DM
        ``w = M z + Np P``.
    C, D, E, c_f : casadi.DM
        ``g = C phi + D w + E P``, ``f = c_f^T phi``.
    name : str
        Name of the compiled library (its cache entry is keyed by the functions themselves).
    compiled : bool
        Compile the node-local functions to C (cached on disk); else CasADi's virtual machine.
    """

    def __init__(
        self,
        w: ca.SX,
        P: ca.SX,
        phi: ca.SX,
        M: ca.DM,
        Np: ca.DM,
        C: ca.DM,
        D: ca.DM,
        E: ca.DM,
        c_f: ca.DM,
        *,
        name: str = "sinc_nlp",
        compiled: bool = True,
    ) -> None:
        Md = _dense(M)
        nw, nz = Md.shape
        self.nz, self.np, self.m = nz, int(P.numel()), int(C.shape[0])
        # unit rows w_r = z_j and the dense rest B (rows of M with anything else)
        unit = (np.count_nonzero(Md, axis=1) == 1) & np.isclose(Md.max(axis=1, initial=0), 1.0)
        unit &= np.count_nonzero(Md == 1.0, axis=1) == 1
        rows_i = np.flatnonzero(unit)
        cols_i = np.argmax(Md[rows_i], axis=1)
        if np.unique(cols_i).size != cols_i.size:  # a z column used twice as a unit row
            keep = np.unique(cols_i, return_index=True)[1]
            rows_i, cols_i = rows_i[keep], cols_i[keep]
            unit = np.zeros(nw, dtype=bool)
            unit[rows_i] = True
        rows_b = np.flatnonzero(~unit)
        cols_b = np.flatnonzero(np.any(Md[rows_b] != 0, axis=0)) if rows_b.size else np.zeros(
            0, dtype=int
        )
        self._rows_i, self._cols_i, self._rows_b, self._cols_b = rows_i, cols_i, rows_b, cols_b
        self._B = np.ascontiguousarray(Md[np.ix_(rows_b, cols_b)])
        self._Np = sparse.csr_matrix(_dense(Np))
        self._C = sparse.csr_matrix(_dense(C))
        self._D = sparse.csr_matrix(_dense(D))
        self._E = sparse.csr_matrix(_dense(E))
        self._DM = _dense(ca.mtimes(D, M))
        self._c_f = _dense(c_f).ravel()
        # node-local functions: values; Jacobian blocks wrt the unit and the B rows of w;
        # Hessian blocks II, IB, BB of mu^T phi
        mu = ca.SX.sym("mu", phi.numel())
        w_i, w_b = w[rows_i.tolist()], w[rows_b.tolist()]
        J_i, J_b = ca.jacobian(phi, w_i), ca.jacobian(phi, w_b)
        lag = ca.dot(mu, phi)
        g_i, g_b = ca.gradient(lag, w_i), ca.gradient(lag, w_b)
        H_ii = ca.jacobian(g_i, w_i)
        H_ib = ca.jacobian(g_i, w_b)
        H_bb = ca.jacobian(g_b, w_b)
        self._patterns = [J_i.sparsity(), J_b.sparsity(), H_ii.sparsity(), H_ib.sparsity(),
                          H_bb.sparsity()]
        # one function per distinct node function (_node_parts), else one straight-line
        # function of all nodes; common subexpressions merged (CasADi's cse: 94k -> 53k
        # instructions for the IWP's straight-line one), the same numbers to the bit
        parts = _node_parts(w, P, phi, rows_i, rows_b, self._patterns) if NODE_PARTS else None
        if parts is not None:  # the same functions, one compiled copy per node form
            (values, v_targets), (local, d_targets) = parts
        else:
            values = ca.Function(f"{name}_phi", [w, P], [phi], {"cse": True})
            local = ca.Function(
                f"{name}_local",
                [w, P, mu],
                [phi, *[ca.densify(e.nz[:]) if e.nnz() else ca.SX(0, 1)
                        for e in (J_i, J_b, H_ii, H_ib, H_bb)]],
                {"cse": True},
            )
        functions = [values, local]
        if compiled:
            functions = [compiled_function(f) for f in functions]
        self.compiled = functions[1] is not local
        if parts is not None:
            self._values = _Scattered(functions[0], v_targets)
            self._local = _Scattered(functions[1], d_targets)
        else:
            self._values = _Buffered(functions[0])
            self._local = _Buffered(functions[1])
        self._mats = [_csc(p) for p in self._patterns]
        # the constant maps, prepared for one call each per evaluation: C with c_f^T as its
        # first row (one product gives f and g, and its transpose the weights mu of phi), dense
        # where dense products are cheaper than SciPy's sparse dispatch
        Cd = _dense(C)
        self._Cf = sparse.csr_matrix(np.vstack([self._c_f[None, :], Cd]))
        self._CfT = np.ascontiguousarray(np.vstack([self._c_f[None, :], Cd]).T)
        self._Npd = np.ascontiguousarray(_dense(Np))
        self._DNp = np.ascontiguousarray(_dense(ca.mtimes(D, Np)))
        self._Ed = np.ascontiguousarray(_dense(E))
        self._p_key = None
        self._w0 = self._g0 = None
        self._restrictions: dict[tuple[bytes, bytes], _RestrictionPattern] = {}
        self._identity = bool(rows_i.size == nz and np.array_equal(cols_i, np.arange(nz)))
        self._sb = _as_slice(cols_b)
        # [grad; jac] (flat) is linear in the unit-row Jacobian block's nonzeros: entry k at
        # (r, c) adds Cf[:, r] to column cols_i[c]
        r, c = self._triplet(self._patterns[0].get_ccs())
        Cc = self._Cf.tocsc()
        starts, ends = Cc.indptr[r], Cc.indptr[r + 1]
        counts = ends - starts
        take = (np.concatenate([np.arange(s, e) for s, e in zip(starts, ends, strict=True)])
                if r.size else np.zeros(0, dtype=np.int64))
        self._T1 = sparse.csr_matrix(
            (Cc.data[take], (Cc.indices[take] * nz + np.repeat(cols_i[c], counts),
                             np.repeat(np.arange(r.size), counts))),
            shape=((self.m + 1) * nz, r.size),
        )
        self._DMf = np.vstack([np.zeros((1, nz)), self._DM])
        self._DM_c = np.ascontiguousarray(self._DM)
        # scatter positions of the unit-row Hessian block into the dense Hessian
        r, c = self._triplet(self._patterns[2].get_ccs())
        self._hflat = cols_i[r] * nz + cols_i[c]
        self._ix_ib = np.ix_(cols_i, cols_b)
        self._ix_bi = np.ix_(cols_b, cols_i)
        self._ix_bb = np.ix_(cols_b, cols_b)

    @staticmethod
    def _triplet(ccs: tuple[list[int], list[int]]) -> tuple[np.ndarray, np.ndarray]:
        colind, row = ccs
        col = np.repeat(np.arange(len(colind) - 1), np.diff(colind))
        return np.asarray(row, dtype=np.int64), col

    def _bind(self, p: np.ndarray) -> None:
        """The parts of ``w`` and ``g`` that depend on ``p`` only (kept while ``p`` is the same)."""
        if self._p_key is not None and np.array_equal(self._p_key, p):
            return
        self._p_key = np.array(p, dtype=float)
        self._w0 = self._Npd @ self._p_key
        self._g0 = self._DNp @ self._p_key + self._Ed @ self._p_key

    def lifted(self, z: np.ndarray, p: np.ndarray) -> np.ndarray:
        """``w = M z + Np P``."""
        self._bind(p)
        w = self._w0.copy()
        if self._identity:
            w[: self.nz] += z
        else:
            w[self._rows_i] += z[self._cols_i]
        if self._rows_b.size:
            w[self._rows_b] += self._B @ z[self._cols_b]
        return w

    def fg(self, z: np.ndarray, p: np.ndarray) -> tuple[float, np.ndarray]:
        """Objective and constraints at ``z``."""
        w = self.lifted(z, p)
        (phi,) = self._values.views(w, p)
        fg = self._Cf @ phi
        g = fg[1:] + self._DM_c @ z + self._g0
        return float(fg[0]), g

    def derivatives(
        self, z: np.ndarray, p: np.ndarray, lam_g: np.ndarray, *, hessian: bool = True
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Gradient of ``f`` (nz,), Jacobian of ``g`` (m, nz) and Hessian of
        ``f + lam_g^T g`` (nz, nz) at ``z``, dense (``None`` without ``hessian``)."""
        w = self.lifted(z, p)
        y = np.empty(self.m + 1)
        y[0] = 1.0
        y[1:] = lam_g
        mu = self._CfT @ y
        _, *nzs = self._local.views(w, p, mu)
        for mat, data in zip(self._mats, nzs, strict=True):
            mat.data[:] = data
        _, J_b, _, H_ib, H_bb = self._mats
        nz = self.nz
        B = self._B
        sb = self._sb
        # [grad; jac]: the unit rows through the map T1, the sinc rows through B
        gj = (self._T1 @ nzs[0]).reshape(self.m + 1, nz)
        gj += self._DMf
        if B.size:
            gj[:, sb] += self._Cf @ (J_b @ B)
        if not hessian:
            return gj[0].copy(), gj[1:], None
        hess = np.zeros((nz, nz))
        hess.flat[self._hflat] = nzs[2]
        if B.size:
            T = H_ib @ B
            if self._identity and isinstance(sb, slice):
                hess[:, sb] += T
                hess[sb, :] += T.T
                hess[sb, sb] += B.T @ (H_bb @ B)
            else:
                hess[self._ix_ib] += T
                hess[self._ix_bi] += T.T
                hess[self._ix_bb] += B.T @ (H_bb @ B)
        return gj[0].copy(), gj[1:], hess

    def restricted(
        self, rows: np.ndarray, cols: np.ndarray, row_scale: np.ndarray, f_scale: float
    ) -> RestrictedDerivatives:
        """:class:`RestrictedDerivatives` on the rows ``rows`` and variables ``cols`` (the index
        work is kept per ``(rows, cols)``: a receding-horizon loop meets the same few)."""
        rows = np.asarray(rows, dtype=np.int64)
        cols = np.asarray(cols, dtype=np.int64)
        return RestrictedDerivatives(self._pattern(rows, cols), row_scale, f_scale)

    def _pattern(self, rows: np.ndarray, cols: np.ndarray) -> _RestrictionPattern:
        key = (rows.tobytes(), cols.tobytes())
        cache = self._restrictions
        pattern = cache.get(key)
        if pattern is None:
            if len(cache) >= 16:
                cache.pop(next(iter(cache)))
            pattern = cache[key] = _RestrictionPattern(self, rows, cols)
        return pattern

    def restricted_unit(self, rows: np.ndarray, cols: np.ndarray) -> RestrictedDerivatives:
        """The unscaled :class:`RestrictedDerivatives` on ``rows`` and ``cols`` (kept with their
        index work): :meth:`derivatives` cut to them, without the full arrays."""
        rows = np.asarray(rows, dtype=np.int64)
        cols = np.asarray(cols, dtype=np.int64)
        return self._pattern(rows, cols).unit()


class _RestrictionPattern:
    """The index work of :class:`RestrictedDerivatives` for one ``(rows, cols)``, unscaled."""

    def __init__(self, nlp: CondensedNLP, rows: np.ndarray, cols: np.ndarray) -> None:
        self.nlp = nlp
        nz = nlp.nz
        n = self.n = cols.size
        pos = np.full(nz, -1, dtype=np.int64)
        pos[cols] = np.arange(n)
        sel = np.concatenate([[0], 1 + rows])  # rows of [c_f^T; C]
        self.k = sel.size
        flat = (sel[:, None] * nz + cols[None, :]).ravel()
        self.T1 = nlp._T1[flat].tocsc()
        self.T1_row = self.T1.indices // n  # the row of [grad; jac] of each nonzero
        self.DM = nlp._DMf[sel][:, cols]
        self.Cf = nlp._Cf[sel].tocsr()
        self.Cf_row = np.repeat(np.arange(self.k), np.diff(self.Cf.indptr))
        cols_b, cols_i = nlp._cols_b, nlp._cols_i
        free_b = pos[cols_b] >= 0
        self.B = np.ascontiguousarray(nlp._B[:, free_b])
        posb = pos[cols_b[free_b]]
        self.pb = _as_slice(posb)
        self.ix_bb = (self.pb, self.pb) if isinstance(self.pb, slice) else np.ix_(posb, posb)
        # unit-row Hessian block: the entries on two free variables
        r, c = CondensedNLP._triplet(nlp._patterns[2].get_ccs())
        zr, zc = cols_i[r], cols_i[c]
        keep = (pos[zr] >= 0) & (pos[zc] >= 0)
        self.hkeep = np.flatnonzero(keep)
        self.hflat = pos[zr[keep]] * n + pos[zc[keep]]
        # H_ib with the rows of the free variables (CSC, the kept nonzeros in their order)
        colind, row = nlp._patterns[3].get_ccs()
        row = np.asarray(row, dtype=np.int64)
        col = np.repeat(np.arange(len(colind) - 1), np.diff(colind))
        keep = pos[cols_i[row]] >= 0
        self.ibkeep = np.flatnonzero(keep)
        indptr = np.concatenate([[0], np.cumsum(np.bincount(col[keep], minlength=len(colind) - 1))])
        self.Hib = sparse.csc_matrix(
            (np.zeros(int(keep.sum())), pos[cols_i[row[keep]]].astype(np.int32),
             indptr.astype(np.int32)),
            shape=(n, len(colind) - 1),
        )
        # the three products with B in one: S = [J_b; H_ib (free rows); H_bb] as CSR, its
        # nonzeros taken from the local outputs (J_b, H_ib, H_bb concatenated) by ``stack``.
        # A CSR row sums its products in increasing column order as CSC @ dense does: the
        # same numbers to the bit as the three products apart
        n_jb = nlp._patterns[1].nnz()
        n_ib = nlp._patterns[3].nnz()
        ids = [sparse.csc_matrix((np.arange(1, m.nnz + 1, dtype=float) + off, m.indices,
                                  m.indptr), shape=m.shape)
               for m, off in ((nlp._mats[1], 0), (self.Hib, 0), (nlp._mats[4], n_jb + n_ib))]
        ids[1] = sparse.csc_matrix((n_jb + self.ibkeep.astype(float) + 1, self.Hib.indices,
                                    self.Hib.indptr), shape=self.Hib.shape)
        S = sparse.vstack(ids, format="csr")
        S.sort_indices()
        self.stack = (S.data - 1).astype(np.int64)
        self.S = sparse.csr_matrix((np.zeros(S.nnz), S.indices, S.indptr), shape=S.shape)
        self.rows_jb = jb = nlp._mats[1].shape[0]
        self.nnz_jb = nnz_jb = int(S.indptr[jb])
        self.Sj = sparse.csr_matrix((np.zeros(nnz_jb), S.indices[:nnz_jb], S.indptr[: jb + 1]),
                                    shape=(jb, S.shape[1]))
        #: the unscaled derivatives on these rows and variables (:meth:`unit`), made once
        self._unit: RestrictedDerivatives | None = None

    def unit(self) -> RestrictedDerivatives:
        """:class:`RestrictedDerivatives` with unit scales: the same numbers to the bit as
        :meth:`CondensedNLP.derivatives` cut to these rows and variables (same sums in the same
        order; only the dense ``B^T H_BB B`` block is BLAS's ``dgemm`` on a narrower matrix)."""
        if self._unit is None:
            self._unit = RestrictedDerivatives(self, np.ones(self.k - 1), 1.0)
        return self._unit


class RestrictedDerivatives:
    """The derivatives of a :class:`CondensedNLP` on some rows and variables, scaled, built
    without the full arrays: what each iteration of :mod:`switchpot.nmpc.interior` uses.

    A call ``(z, p, lam_g)`` returns ``f_scale grad f[cols]`` (n,), ``row_scale[:, None]
    jac[rows][:, cols]`` (len(rows), n) and ``f_scale hess[cols][:, cols]`` (n, n), equal to
    :meth:`CondensedNLP.derivatives` restricted and scaled (up to rounding).
    """

    def __init__(self, pattern: _RestrictionPattern, row_scale: np.ndarray, f_scale: float) -> None:
        self.nlp = pattern.nlp
        self.n, self.k = pattern.n, pattern.k
        self.f_scale = float(f_scale)
        weights = np.concatenate([[self.f_scale], np.asarray(row_scale, dtype=float)])
        T1 = pattern.T1
        self._T1 = sparse.csc_matrix((T1.data * weights[pattern.T1_row], T1.indices, T1.indptr),
                                     shape=T1.shape)
        self._DM = pattern.DM * weights[:, None]
        Cf = pattern.Cf
        self._Cf = sparse.csr_matrix((Cf.data * weights[pattern.Cf_row], Cf.indices, Cf.indptr),
                                     shape=Cf.shape)
        self._B, self._pb, self._ix_bb = pattern.B, pattern.pb, pattern.ix_bb
        self._hkeep, self._hflat = pattern.hkeep, pattern.hflat
        self._S, self._stack, self._rows_jb = pattern.S.copy(), pattern.stack, pattern.rows_jb
        self._Sj, self._stack_j = pattern.Sj.copy(), pattern.stack[: pattern.nnz_jb]
        self._y = np.empty(self.nlp.m + 1)
        self._y[0] = 1.0

    def __call__(
        self, z: np.ndarray, p: np.ndarray, lam_g: np.ndarray, *, hessian: bool = True
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        nlp = self.nlp
        w = nlp.lifted(z, p)
        y = self._y
        y[1:] = lam_g
        mu = nlp._CfT @ y
        _, J_i, J_b, H_ii, H_ib, H_bb = nlp._local.views(w, p, mu)
        n = self.n
        B, pb = self._B, self._pb
        gj = (self._T1 @ J_i).reshape(self.k, n)
        gj += self._DM
        if not hessian:
            if B.size:
                Sj = self._Sj
                np.take(J_b, self._stack_j, out=Sj.data)
                gj[:, pb] += self._Cf @ (Sj @ B)
            return gj[0], gj[1:], None
        hess = np.zeros((n, n))
        hess.flat[self._hflat] = H_ii[self._hkeep]
        if B.size:
            # [J_b; H_ib; H_bb] @ B in one product (_RestrictionPattern.stack)
            S = self._S
            np.take(np.concatenate([J_b, H_ib, H_bb]), self._stack, out=S.data)
            SB = S @ B
            jb, ib = self._rows_jb, self._rows_jb + n
            gj[:, pb] += self._Cf @ SB[:jb]
            T = SB[jb:ib]
            hess[:, pb] += T
            hess[pb, :] += T.T
            hess[self._ix_bb] += B.T @ SB[ib:]
        hess *= self.f_scale
        return gj[0], gj[1:], hess


#: Evaluate the node-local functions as one compiled copy per distinct node function (a loop
#: over the nodes, CasADi's ``map``) instead of one straight-line function of every node.
NODE_PARTS = os.environ.get("SWITCHPOT_NLP_NODE_PARTS", "1") not in ("", "0")


def _node_parts(w: ca.SX, P: ca.SX, phi: ca.SX, rows_i: np.ndarray, rows_b: np.ndarray,
                patterns: list[ca.Sparsity]):
    """``phi`` and its node-local derivative blocks as *node functions* mapped over the nodes.

    The entries of ``phi`` that share variables of ``w`` form a component (one node, the start
    tails, a terminal function); components with the same function of their own variables
    share one CasADi function, evaluated for all of them by ``map``. The generated code is then
    one copy per distinct function (for the IWP: 8 functions, one of them for 29 nodes), about
    1/20 of the straight-line code of all nodes, which is what the solver's caches could not
    hold between two calls. Returns the values function ``(w, P) -> out`` and the derivatives
    function ``(w, P, mu) -> out``, each with its ``targets``: a list (one per output of the
    straight-line functions: phi, then the nonzeros of J_i, J_b, H_ii, H_ib, H_bb) of the
    indices of ``out`` each entry is taken from (``-1``: a structural zero here, 0).
    """
    nphi, nw = int(phi.numel()), int(w.numel())
    if nphi == 0:
        return None
    r, c = (np.asarray(a, dtype=np.int64) for a in ca.jacobian(phi, w).sparsity().get_triplet())
    parent = np.arange(nphi + nw)

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for i, j in zip(r.tolist(), c.tolist(), strict=True):
        a, b = find(i), find(nphi + j)
        if a != b:
            parent[a] = b
    comps: dict[int, list[int]] = {}
    for i in range(nphi):
        comps.setdefault(find(i), []).append(i)
    col_sets: dict[int, set[int]] = {k: set() for k in comps}
    for i, j in zip(r.tolist(), c.tolist(), strict=True):
        col_sets[find(i)].add(j)
    # position of each w entry among the unit rows / the B rows (-1: not one of them)
    pos_i = np.full(nw, -1, dtype=np.int64)
    pos_i[rows_i] = np.arange(rows_i.size)
    pos_b = np.full(nw, -1, dtype=np.int64)
    pos_b[rows_b] = np.arange(rows_b.size)
    # global nonzero index of every (row, col) of the five blocks
    lookup = []
    for pat in patterns:
        rr, cc = pat.get_triplet()
        lookup.append({(a, b): k for k, (a, b) in enumerate(zip(rr, cc, strict=True))})
    forms: dict[str, dict] = {}
    for key, rows in comps.items():
        cols = sorted(col_sets[key])
        wc = ca.SX.sym("w", len(cols))
        expr = ca.substitute(phi[rows], w[cols], wc) if cols else phi[rows]
        if ca.depends_on(expr, w):
            return None  # not separable after all: keep the straight-line functions
        ident = ca.Function("node", [wc, P], [expr]).serialize()
        form = forms.setdefault(ident, {"expr": expr, "wc": wc, "comps": []})
        form["comps"].append((rows, cols))
    wm, Pm, mum = ca.MX.sym("w", nw), ca.MX.sym("P", int(P.numel())), ca.MX.sym("mu", nphi)
    v_outs, d_outs = [], []
    v_size = d_size = 0
    v_targets = [np.full(nphi, -1, dtype=np.int64)]
    d_targets = [np.full(nphi, -1, dtype=np.int64)] + [
        np.full(pat.nnz(), -1, dtype=np.int64) for pat in patterns]
    for form in forms.values():
        expr, wc, cs = form["expr"], form["wc"], form["comps"]
        k, m = int(wc.numel()), int(expr.numel())
        muc = ca.SX.sym("mu", m)
        J = ca.jacobian(expr, wc)
        H = ca.jacobian(ca.gradient(ca.dot(muc, expr), wc), wc)
        fv = ca.Function("node_phi", [wc, P], [expr], {"cse": True})
        fd = ca.Function("node_local", [wc, P, muc],
                         [expr, ca.densify(J.nz[:]) if J.nnz() else ca.SX(0, 1),
                          ca.densify(H.nz[:]) if H.nnz() else ca.SX(0, 1)], {"cse": True})
        count = len(cs)
        cols_all = [j for _, cl in cs for j in cl]
        rows_all = [i for rw, _ in cs for i in rw]
        Wg = ca.reshape(wm[cols_all], k, count) if k else ca.MX(0, count)
        Mg = ca.reshape(mum[rows_all], m, count)
        if count > 1:
            fv = fv.map(count, [False, True], [False])
            fd = fd.map(count, [False, True, False], [False, False, False])
        e_out = fv(Wg, Pm)
        e2, j_out, h_out = fd(Wg, Pm, Mg)
        v_outs.append(ca.vec(e_out))
        d_outs += [ca.vec(e2), ca.vec(j_out), ca.vec(h_out)]
        jr, jc = (np.asarray(a, dtype=np.int64) for a in J.sparsity().get_triplet())
        hr, hc = (np.asarray(a, dtype=np.int64) for a in H.sparsity().get_triplet())
        nj, nh = jr.size, hr.size
        base_e, base_j, base_h = d_size, d_size + m * count, d_size + (m + nj) * count
        for n_c, (rows, cols) in enumerate(cs):
            cols_a = np.asarray(cols, dtype=np.int64)
            rows_a = np.asarray(rows, dtype=np.int64)
            v_targets[0][rows_a] = v_size + n_c * m + np.arange(m)
            d_targets[0][rows_a] = base_e + n_c * m + np.arange(m)
            for q in range(nj):  # Jacobian entry (row, w column): J_i or J_b
                row, col = int(rows_a[jr[q]]), int(cols_a[jc[q]])
                which, at = (1, pos_i[col]) if pos_i[col] >= 0 else (2, pos_b[col])
                hit = lookup[which - 1].get((row, int(at)))
                if hit is None:
                    return None
                d_targets[which][hit] = base_j + n_c * nj + q
            for q in range(nh):  # Hessian entry: H_ii, H_ib (B-I entries are H_ib's transpose)
                a_, b_ = int(cols_a[hr[q]]), int(cols_a[hc[q]])
                if pos_i[a_] >= 0 and pos_i[b_] >= 0:
                    which, key = 3, (int(pos_i[a_]), int(pos_i[b_]))
                elif pos_i[a_] >= 0 and pos_b[b_] >= 0:
                    which, key = 4, (int(pos_i[a_]), int(pos_b[b_]))
                elif pos_b[a_] >= 0 and pos_b[b_] >= 0:
                    which, key = 5, (int(pos_b[a_]), int(pos_b[b_]))
                else:
                    continue
                hit = lookup[which - 1].get(key)
                if hit is None:
                    return None
                d_targets[which][hit] = base_h + n_c * nh + q
        v_size += m * count
        d_size += (m + nj + nh) * count
    if np.any(v_targets[0] < 0) or np.any(d_targets[0] < 0):
        return None
    values = ca.Function("node_parts_phi", [wm, Pm], [ca.vertcat(*v_outs)])
    local = ca.Function("node_parts_local", [wm, Pm, mum], [ca.vertcat(*d_outs)])
    return (values, v_targets), (local, d_targets)


class _Scattered:
    """A function of :func:`_node_parts` called through its buffer, its one output spread over
    the outputs of the straight-line function it replaces (``views`` as :class:`_Buffered`)."""

    def __init__(self, function: ca.Function, targets: list[np.ndarray]) -> None:
        self.function = function
        self._inner = _Buffered(function)
        out = self._inner.res[0]
        self._ext = np.zeros(out.size + 1)  # the last entry: 0, for structural zeros
        self._inner._buffer.set_res(0, memoryview(self._ext[:-1]))
        self._inner.res = [self._ext[:-1]]
        self._targets = [np.where(t < 0, out.size, t) for t in targets]
        self.res = [np.zeros(t.size) for t in targets]

    def views(self, *args: np.ndarray) -> list[np.ndarray]:
        self._inner.views(*args)
        for t, r in zip(self._targets, self.res, strict=True):
            np.take(self._ext, t, out=r)
        return self.res

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        return [r.copy() for r in self.views(*args)]


def _as_slice(index: np.ndarray) -> slice | np.ndarray:
    """``index`` as a slice when it is a contiguous increasing range (a view, not a copy)."""
    if index.size and np.array_equal(index, np.arange(index[0], index[0] + index.size)):
        return slice(int(index[0]), int(index[0]) + index.size)
    return index


class _Buffered:
    """A ``casadi.Function`` called through its zero-copy buffer (dense in, dense out)."""

    def __init__(self, function: ca.Function) -> None:
        self.function = function
        self._buffer, self._evaluate = function.buffer()
        self.args = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self.res = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
        for i, a in enumerate(self.args):
            self._buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self.res):
            self._buffer.set_res(i, memoryview(r))

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        for slot, value in zip(self.args, args, strict=True):
            slot[:] = value
        self._evaluate()
        return [r.copy() for r in self.res]

    def views(self, *args: np.ndarray) -> list[np.ndarray]:
        """Like a call, but the results are the buffers themselves (valid until the next call)."""
        for slot, value in zip(self.args, args, strict=True):
            slot[:] = value
        self._evaluate()
        return self.res
