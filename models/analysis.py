"""Differential-geometric analysis of input-affine models (dissertation Sec. 4.3).

For ``xdot = f(x) + sum_j g_j(x) u_j`` this module computes Lie brackets, ``ad_f^i g``, spans
and involutive closures of distributions, and the construction of Marino's largest
feedback-linearisable subsystem used in Sec. 4.3:

* ``G_0 = span{g_1 .. g_m}``, ``Gf = {f + g, g in G_0}``;
* ``G_i = span{G_{i-1}, [Gf, Gbar_{i-1}]}`` with ``Gbar`` the involutive closure;
* ``Q_i = span{ad_f^i G_0, Gbar_{i-1}}``;
* ``r_0 = dim G_0``, ``r_i = dim Q_i - dim Gbar_{i-1}`` (``i >= 1``), ``K_j = #{i : r_i >= j}``;
  the largest feedback-linearisable subsystem has dimension ``sum_j K_j = sum_i r_i``.

(The PDF extraction lost the overbars of (4.19)-(4.21); the reading above is the only one that
reproduces the text's own numbers, ``r_1 = dim Q_1 - dim G_0 = 2`` and ``r_2 = dim Q_2 -
dim Gbar_1 = 0`` with ``Gbar_1 = R^7``.) The strong-accessibility distribution ``C`` of (4.16) is
the limit of ``Gbar_i``.

How ranks are computed. The brackets are symbolic (sympy, with the parameter values substituted
first, which keeps the expressions small); the *generic* rank of a set of vector fields is the
largest numeric rank of the matrix of their values at several random states (columns normalised,
singular values below ``rtol`` times the largest treated as zero). A rank drop on a thin set
(``alpha = 0``, say) cannot fool it, because a random state avoids such sets with probability one
and several are tried. Spans keep only the fields that raise the generic rank, so closures work
on a basis, never on a growing list of dependent brackets.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import sympy as sp

from switchpot.errors import AnalysisError

Matrix = sp.ImmutableMatrix

__all__ = [
    "AccessibilityReport",
    "Distribution",
    "InputAffineSystem",
    "accessibility_report",
    "ad",
    "generic_rank",
    "involutive_closure",
    "lie_bracket",
    "span",
]


# ------------------------------------------------------------------------------------------------
# Brackets
# ------------------------------------------------------------------------------------------------


def _col(field: sp.MatrixBase, n: int) -> Matrix:
    field = Matrix(field)
    if field.shape == (1, n):
        field = field.T
    if field.shape != (n, 1):
        raise AnalysisError(f"a vector field must have shape ({n}, 1), got {field.shape}.")
    return field


def lie_bracket(X: sp.MatrixBase, Y: sp.MatrixBase, state: Sequence[sp.Symbol]) -> Matrix:
    """Lie bracket ``[X, Y] = (dY/dx) X - (dX/dx) Y``.

    Parameters
    ----------
    X, Y : sympy matrix, shape (n, 1)
        Vector fields in the symbols ``state``.
    state : sequence of sympy.Symbol
        Coordinates ``x``, length ``n``.

    Returns
    -------
    sympy.ImmutableMatrix, shape (n, 1)
        Entries expanded only where cheap (no ``simplify``: ranks are numeric anyway).
    """
    n = len(state)
    X, Y = _col(X, n), _col(Y, n)
    x = Matrix(list(state))
    out = Y.jacobian(x) * X - X.jacobian(x) * Y
    return Matrix(out.applyfunc(_tidy))


def _tidy(expr: sp.Expr) -> sp.Expr:
    # No ``simplify``/``cancel``: exact but slow on the nested quotients of (S^T M S)^-1, and the
    # ranks are numeric anyway. sympy's automatic evaluation already drops ``0 * x`` terms, which
    # keeps structurally zero entries (e.g. of ``[g1, g2]``) exactly zero.
    return expr


def ad(f: sp.MatrixBase, g: sp.MatrixBase, state: Sequence[sp.Symbol], order: int = 1) -> Matrix:
    """``ad_f^order g``: ``ad_f^0 g = g``, ``ad_f^i g = [f, ad_f^{i-1} g]``.

    Parameters
    ----------
    f, g : sympy matrix, shape (n, 1)
        Drift and input vector field.
    state : sequence of sympy.Symbol
        Coordinates, length ``n``.
    order : int, optional
        ``i >= 0``.

    Returns
    -------
    sympy.ImmutableMatrix, shape (n, 1)
    """
    if order < 0:
        raise AnalysisError(f"ad_f^i needs i >= 0, got {order}.")
    out = _col(g, len(state))
    for _ in range(order):
        out = lie_bracket(f, out, state)
    return out


# ------------------------------------------------------------------------------------------------
# Numeric generic rank
# ------------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class _Sampler:
    """Random states (one row each) and a cache of each field's values at them."""

    state: tuple[sp.Symbol, ...]
    points: np.ndarray  # (samples, n)
    cache: dict = dataclasses.field(default_factory=dict)

    def values(self, field: Matrix) -> np.ndarray:
        """Values of ``field`` at every sample, shape ``(samples, n)``."""
        key = field  # ImmutableMatrix is hashable
        if key not in self.cache:
            leftover = field.free_symbols - set(self.state)
            if leftover:
                raise AnalysisError(
                    f"vector field has symbols {sorted(map(str, leftover))} that are neither "
                    "states nor substituted parameters; pass their values."
                )
            fn = sp.lambdify(self.state, list(field), modules="numpy", cse=True)
            with np.errstate(all="ignore"):
                cols = fn(*self.points.T)
            out = np.empty(self.points.shape, dtype=float)
            for i, c in enumerate(cols):
                out[:, i] = np.broadcast_to(np.asarray(c, dtype=float), (self.points.shape[0],))
            self.cache[key] = out
        return self.cache[key]


def _rank(columns: np.ndarray, rtol: float) -> int:
    """Numeric rank of ``columns`` (shape (n, k)) after normalising each column."""
    if columns.size == 0:
        return 0
    norms = np.linalg.norm(columns, axis=0)
    keep = norms > 1e-300
    if not keep.any():
        return 0
    c = columns[:, keep] / norms[keep]
    s = np.linalg.svd(c, compute_uv=False)
    return int((s > rtol * s[0]).sum())


def _generic_rank(fields: Sequence[Matrix], sampler: _Sampler, rtol: float) -> int:
    if not fields:
        return 0
    vals = np.stack([sampler.values(f) for f in fields], axis=2)  # (samples, n, k)
    best = 0
    finite = 0
    for k in range(vals.shape[0]):
        block = vals[k]
        if not np.isfinite(block).all():
            continue  # a singular state (division by zero): another sample decides
        finite += 1
        best = max(best, _rank(block, rtol))
    if finite == 0:
        raise AnalysisError(
            "every sampled state gives a non-finite vector field value; widen the sampling "
            "ranges away from the singularities."
        )
    return best


def generic_rank(
    fields: Sequence[sp.MatrixBase],
    state: Sequence[sp.Symbol],
    *,
    values: Mapping[sp.Symbol, float] | None = None,
    samples: int = 5,
    seed: int = 0,
    ranges: Mapping[sp.Symbol, tuple[float, float]] | None = None,
    rtol: float = 1e-9,
) -> int:
    """Generic rank of the span of ``fields``: the largest numeric rank at random states.

    Parameters
    ----------
    fields : sequence of sympy matrix, each shape (n, 1)
        Vector fields.
    state : sequence of sympy.Symbol
        Coordinates, length ``n``.
    values : mapping, optional
        Values substituted for the remaining (parameter) symbols first.
    samples : int, optional
        Random states tried (the rank is their maximum).
    seed : int, optional
        Seed of the random states.
    ranges : mapping of symbol to (lo, hi), optional
        Sampling interval per state; default ``(-1, 1)``.
    rtol : float, optional
        Relative singular-value threshold.

    Returns
    -------
    int
    """
    n = len(state)
    cols = [_col(f, n) for f in fields]
    if values:
        cols = [Matrix(c.subs(dict(values))) for c in cols]
    sampler = _make_sampler(tuple(state), samples, seed, ranges)
    return _generic_rank(cols, sampler, rtol)


def _make_sampler(
    state: tuple[sp.Symbol, ...],
    samples: int,
    seed: int,
    ranges: Mapping[sp.Symbol, tuple[float, float]] | None,
) -> _Sampler:
    if samples < 1:
        raise AnalysisError(f"samples must be >= 1, got {samples}.")
    rng = np.random.default_rng(seed)
    ranges = dict(ranges or {})
    lo = np.array([ranges.get(s, (-1.0, 1.0))[0] for s in state], dtype=float)
    hi = np.array([ranges.get(s, (-1.0, 1.0))[1] for s in state], dtype=float)
    points = lo + (hi - lo) * rng.random((samples, len(state)))
    return _Sampler(state, points)


# ------------------------------------------------------------------------------------------------
# Distributions
# ------------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class Distribution:
    """A distribution given by a generically independent basis of vector fields.

    Attributes
    ----------
    basis : tuple of sympy.ImmutableMatrix
        Fields, each shape ``(n, 1)``, generically independent (``len(basis) == dim``).
    dim : int
        Generic dimension.
    labels : tuple of str
        How each basis field was obtained, e.g. ``"[f, g1]"``.
    """

    basis: tuple[Matrix, ...]
    dim: int
    labels: tuple[str, ...]


def _span(
    candidates: Sequence[tuple[str, Matrix]],
    sampler: _Sampler,
    rtol: float,
    n: int,
    start: Distribution | None = None,
) -> Distribution:
    basis = list(start.basis) if start else []
    labels = list(start.labels) if start else []
    rank = start.dim if start else 0
    for label, field in candidates:
        if rank == n:
            break
        if all(e == 0 for e in field):
            continue
        new = _generic_rank([*basis, field], sampler, rtol)
        if new > rank:
            basis.append(field)
            labels.append(label)
            rank = new
    return Distribution(tuple(basis), rank, tuple(labels))


def span(
    fields: Sequence[sp.MatrixBase],
    state: Sequence[sp.Symbol],
    *,
    labels: Sequence[str] | None = None,
    samples: int = 5,
    seed: int = 0,
    rtol: float = 1e-9,
) -> Distribution:
    """A generically independent basis of ``span(fields)`` (greedy, in the given order).

    Parameters
    ----------
    fields : sequence of sympy matrix, each shape (n, 1)
        Vector fields with numeric parameters.
    state : sequence of sympy.Symbol
        Coordinates, length ``n``.
    labels : sequence of str, optional
        Names for the fields.
    samples, seed, rtol
        See :func:`generic_rank`.

    Returns
    -------
    Distribution
    """
    n = len(state)
    cols = [_col(f, n) for f in fields]
    labels = list(labels) if labels is not None else [f"X{i + 1}" for i in range(len(cols))]
    sampler = _make_sampler(tuple(state), samples, seed, None)
    return _span(list(zip(labels, cols, strict=True)), sampler, rtol, n)


def _closure(
    dist: Distribution, state: Sequence[sp.Symbol], sampler: _Sampler, rtol: float
) -> Distribution:
    """Involutive closure: add brackets of basis pairs until every bracket is in the span."""
    n = len(state)
    done: set[tuple[int, int]] = set()
    while dist.dim < n:
        pairs = [
            (i, j)
            for j in range(len(dist.basis))
            for i in range(j)
            if (i, j) not in done
        ]
        if not pairs:
            break
        # brackets of the oldest (shortest) fields first: they are the cheapest to derive
        pairs.sort(key=lambda ij: (max(ij), ij))
        grown = False
        for i, j in pairs:
            done.add((i, j))
            bracket = lie_bracket(dist.basis[i], dist.basis[j], state)
            label = f"[{dist.labels[i]}, {dist.labels[j]}]"
            bigger = _span([(label, bracket)], sampler, rtol, n, start=dist)
            if bigger.dim > dist.dim:
                dist = bigger
                grown = True
                break  # restart with the new field in the basis
            if dist.dim == n:
                break
        if not grown:
            break
    return dist


def involutive_closure(
    fields: Sequence[sp.MatrixBase],
    state: Sequence[sp.Symbol],
    *,
    labels: Sequence[str] | None = None,
    samples: int = 5,
    seed: int = 0,
    rtol: float = 1e-9,
) -> Distribution:
    """Smallest involutive distribution containing ``fields`` (generic dimension and a basis).

    Parameters
    ----------
    fields : sequence of sympy matrix, each shape (n, 1)
        Vector fields with numeric parameters.
    state : sequence of sympy.Symbol
        Coordinates, length ``n``.
    labels : sequence of str, optional
        Names for the fields (brackets are labelled ``[a, b]``).
    samples, seed, rtol
        See :func:`generic_rank`.

    Returns
    -------
    Distribution
    """
    n = len(state)
    cols = [_col(f, n) for f in fields]
    labels = list(labels) if labels is not None else [f"X{i + 1}" for i in range(len(cols))]
    sampler = _make_sampler(tuple(state), samples, seed, None)
    start = _span(list(zip(labels, cols, strict=True)), sampler, rtol, n)
    return _closure(start, state, sampler, rtol)


# ------------------------------------------------------------------------------------------------
# The report
# ------------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class InputAffineSystem:
    """``xdot = f(x) + sum_j g_j(x) u_j`` with numeric parameters.

    Attributes
    ----------
    state : tuple of sympy.Symbol
        Coordinates ``x``, length ``n``.
    drift : sympy.ImmutableMatrix, shape (n, 1)
        ``f(x)``.
    inputs : tuple of sympy.ImmutableMatrix, each shape (n, 1)
        ``g_1 .. g_m``.
    name : str
        For messages and the report.
    """

    state: tuple[sp.Symbol, ...]
    drift: Matrix
    inputs: tuple[Matrix, ...]
    name: str = ""

    @classmethod
    def from_model(
        cls,
        model: object,
        *,
        input_transform: sp.MatrixBase | None = None,
        parameter_values: Mapping[sp.Symbol, float] | None = None,
    ) -> InputAffineSystem:
        """From any model with sympy ``drift`` ``(n, 1)``, ``input_matrix`` ``(n, m)`` and
        ``state`` (e.g. :class:`switchpot.models.NonholonomicModel`).

        Parameters
        ----------
        model : object
            The symbolic model.
        input_transform : sympy matrix, shape (m, m), optional
            Static input feedback ``u = beta(x) v``: the analysed input fields are the columns
            of ``g(x) beta(x)`` (e.g. (4.23) for the wheeled pendulum). Ranks do not change.
        parameter_values : mapping, optional
            Parameter values to substitute; default ``model.parameter_values``.

        Returns
        -------
        InputAffineSystem
        """
        values = dict(
            parameter_values
            if parameter_values is not None
            else getattr(model, "parameter_values", {})
        )
        f = Matrix(model.drift).subs(values)
        g = Matrix(model.input_matrix)
        if input_transform is not None:
            g = Matrix(g * Matrix(input_transform))
        g = g.subs(values)
        return cls(
            state=tuple(model.state),
            drift=Matrix(f),
            inputs=tuple(Matrix(g[:, j]) for j in range(g.shape[1])),
            name=str(getattr(model, "name", "")),
        )


@dataclasses.dataclass(frozen=True, eq=False)
class AccessibilityReport:
    """Results of :func:`accessibility_report` (Sec. 4.3).

    Attributes
    ----------
    name : str
        System name.
    n, m : int
        State and input dimensions.
    dim_G0 : int
        ``dim G_0``.
    inputs_commute : bool
        ``[g_i, g_j] = 0`` for every pair (checked exactly, after expansion).
    G0_involutive : bool
        ``dim Gbar_0 == dim G_0``.
    dim_G : tuple of int
        ``dim G_i`` for ``i = 0, 1, ...`` as computed.
    dim_G_closure : tuple of int
        ``dim Gbar_i``.
    dim_Q : tuple of int
        ``dim Q_i`` for ``i = 1, 2, ...`` (``dim_Q[0]`` is ``Q_1``).
    r : tuple of int
        ``(r_0, r_1, ...)``, ending at the first zero (or at ``r_n``).
    K : tuple of int
        ``(K_1, K_2, ...)``, ending at the first zero.
    largest_linearisable : int
        ``sum(K)``: dimension of the largest feedback-linearisable subsystem.
    accessibility_dim : int
        Dimension of the strong-accessibility distribution ``C`` (the limit of ``Gbar_i``).
    strongly_accessible : bool
        ``accessibility_dim == n``.
    closure_labels : tuple of tuple of str
        How each ``Gbar_i`` basis was built.
    elapsed_s : float
        Wall time [s].
    samples : int
        Random states per rank.
    """

    name: str
    n: int
    m: int
    dim_G0: int
    inputs_commute: bool
    G0_involutive: bool
    dim_G: tuple[int, ...]
    dim_G_closure: tuple[int, ...]
    dim_Q: tuple[int, ...]
    r: tuple[int, ...]
    K: tuple[int, ...]
    largest_linearisable: int
    accessibility_dim: int
    strongly_accessible: bool
    closure_labels: tuple[tuple[str, ...], ...]
    elapsed_s: float
    samples: int

    def as_dict(self) -> dict:
        """JSON-able copy (tuples become lists)."""
        out = {}
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name == "closure_labels":
                value = [list(labels) for labels in value]
            elif isinstance(value, tuple):
                value = list(value)
            out[field.name] = value
        return out

    def summary(self) -> str:
        """Human-readable lines."""
        verdict = "strongly accessible" if self.strongly_accessible else "NOT strongly accessible"
        return "\n".join(
            [
                f"system {self.name or '?'}: n = {self.n}, m = {self.m}",
                f"dim G0 = {self.dim_G0}; inputs commute: {self.inputs_commute}; "
                f"G0 involutive: {self.G0_involutive}",
                f"dim G_i = {list(self.dim_G)}, dim closure(G_i) = {list(self.dim_G_closure)}, "
                f"dim Q_i (i>=1) = {list(self.dim_Q)}",
                f"r = {tuple(self.r)}, K = {tuple(self.K)}, "
                f"largest feedback-linearisable subsystem: {self.largest_linearisable}",
                f"strong accessibility distribution: dim {self.accessibility_dim} -> "
                + verdict,
                f"({self.elapsed_s:.2f} s, generic ranks from {self.samples} random states)",
            ]
        )


def _brackets_vanish(
    X: Matrix, Y: Matrix, state: Sequence[sp.Symbol], sampler: _Sampler
) -> bool:
    """``[X, Y] == 0``: structurally (every entry the zero expression) or, when sympy has not
    cancelled it, numerically at every sample relative to ``|X| |Y|``-sized terms."""
    bracket = lie_bracket(X, Y, state)
    if all(e == 0 for e in bracket):
        return True
    values = sampler.values(bracket)
    scale = np.abs(sampler.values(X)).max() * np.abs(sampler.values(Y)).max() + 1.0
    finite = np.isfinite(values).all(axis=1)
    return bool(finite.any() and np.abs(values[finite]).max() <= 1e-10 * scale)


def accessibility_report(
    model: object,
    *,
    input_transform: sp.MatrixBase | None = None,
    parameter_values: Mapping[sp.Symbol, float] | None = None,
    samples: int = 5,
    seed: int = 0,
    ranges: Mapping[sp.Symbol, tuple[float, float]] | None = None,
    rtol: float = 1e-9,
    progress: Callable[[str], None] | None = None,
) -> AccessibilityReport:
    """Strong accessibility and the integers ``r_i``, ``K_j`` of Sec. 4.3 for an input-affine
    model.

    Parameters
    ----------
    model : NonholonomicModel or InputAffineSystem
        Anything with sympy ``drift``, ``input_matrix`` and ``state`` (parameters substituted
        from ``parameter_values`` / the model's defaults), or an :class:`InputAffineSystem`.
    input_transform : sympy matrix, shape (m, m), optional
        Static feedback ``u = beta(x) v`` applied first (see :meth:`InputAffineSystem.from_model`).
    parameter_values : mapping, optional
        Parameter values; default the model's.
    samples : int, optional
        Random states per generic rank.
    seed : int, optional
        Seed of the random states (the same for every rank, so results are reproducible).
    ranges : mapping of symbol to (lo, hi), optional
        Sampling interval per state, default ``(-1, 1)`` (keep angles away from singular values,
        e.g. a pitch of ``pi/2``).
    rtol : float, optional
        Relative singular-value threshold of the numeric ranks.
    progress : callable, optional
        Called with a short message at each stage (for notebooks).

    Returns
    -------
    AccessibilityReport
    """
    t0 = time.perf_counter()
    system = (
        model
        if isinstance(model, InputAffineSystem)
        else InputAffineSystem.from_model(
            model, input_transform=input_transform, parameter_values=parameter_values
        )
    )
    state, f, gs = system.state, system.drift, system.inputs
    n, m = len(state), len(gs)
    sampler = _make_sampler(tuple(state), samples, seed, ranges)
    say = progress or (lambda _msg: None)

    commute = all(
        _brackets_vanish(gs[i], gs[j], state, sampler) for j in range(m) for i in range(j)
    )
    g_labels = [f"g{j + 1}" for j in range(m)]
    G = _span(list(zip(g_labels, gs, strict=True)), sampler, rtol, n)
    Gbar = _closure(G, state, sampler, rtol)
    say(f"dim G0 = {G.dim}, dim closure(G0) = {Gbar.dim}")
    dim_G, dim_Gbar, labels = [G.dim], [Gbar.dim], [Gbar.labels]
    dim_Q: list[int] = []
    r = [G.dim]
    ad_fields = list(gs)  # ad_f^i g_j, updated in place
    accessibility = Gbar.dim
    i = 0
    while True:
        i += 1
        # r_i: Q_i = span{ad_f^i G0, Gbar_{i-1}}; when Gbar_{i-1} is everything, r_i = 0 without
        # deriving ad_f^i (the expensive part).
        if Gbar.dim == n:
            dim_Q.append(n)
            r.append(0)
        else:
            ad_fields = [lie_bracket(f, a, state) for a in ad_fields]
            Q = _span(
                [(f"ad_f^{i} g{j + 1}", a) for j, a in enumerate(ad_fields)],
                sampler,
                rtol,
                n,
                start=Gbar,
            )
            dim_Q.append(Q.dim)
            r.append(Q.dim - Gbar.dim)
        say(f"r_{i} = {r[-1]}")
        # G_i = span{Gbar_{i-1}, [f, Gbar_{i-1}]} (the [g_k, .] part of [Gf, .] lies in Gbar_{i-1}
        # already, because Gbar_{i-1} is involutive and contains G_0)
        if Gbar.dim < n:
            candidates = [
                (f"[f, {lab}]", lie_bracket(f, X, state))
                for lab, X in zip(Gbar.labels, Gbar.basis, strict=True)
            ]
            G = _span(candidates, sampler, rtol, n, start=Gbar)
            previous = Gbar.dim
            Gbar = _closure(G, state, sampler, rtol)
            dim_G.append(G.dim)
            dim_Gbar.append(Gbar.dim)
            labels.append(Gbar.labels)
            say(f"dim G{i} = {G.dim}, dim closure(G{i}) = {Gbar.dim}")
            accessibility = Gbar.dim
            stalled = Gbar.dim == previous
        else:
            stalled = True
        if r[-1] == 0 or i >= n:
            if not stalled:
                # keep growing the G sequence for the accessibility distribution only
                while Gbar.dim < n:
                    candidates = [
                        (f"[f, {lab}]", lie_bracket(f, X, state))
                        for lab, X in zip(Gbar.labels, Gbar.basis, strict=True)
                    ]
                    G = _span(candidates, sampler, rtol, n, start=Gbar)
                    if G.dim == Gbar.dim:
                        break
                    Gbar = _closure(G, state, sampler, rtol)
                accessibility = Gbar.dim
            break
    K: list[int] = []
    j = 1
    while True:
        K.append(sum(1 for ri in r if ri >= j))
        if K[-1] == 0:
            break
        j += 1
    return AccessibilityReport(
        name=system.name,
        n=n,
        m=m,
        dim_G0=dim_G[0],
        inputs_commute=commute,
        G0_involutive=dim_Gbar[0] == dim_G[0],
        dim_G=tuple(dim_G),
        dim_G_closure=tuple(dim_Gbar),
        dim_Q=tuple(dim_Q),
        r=tuple(r),
        K=tuple(K),
        largest_linearisable=int(sum(K)),
        accessibility_dim=accessibility,
        strongly_accessible=accessibility == n,
        closure_labels=tuple(labels),
        elapsed_s=time.perf_counter() - t0,
        samples=samples,
    )
