"""General nonholonomic Lagrangian reduction (SPEC section 1, dissertation Sec. 2.2).

A model is data you build once and query. :func:`reduce_lagrangian` takes what a control engineer
writes down about a vehicle (coordinates, a Lagrangian or a mass matrix and potential, the
velocity constraints ``A(q) qdot = 0`` or their null space ``S(q)``, the input map ``E(q)`` or the
virtual work of the inputs) and returns a :class:`NonholonomicModel` whose derived quantities
(``M``, the Christoffel matrix ``C``, gravity, ``S^T M S``, ``S^T M Sdot nu + S^T V``, ``S^T E``,
the state-space form (2.9), ``B = (S^T E)^{-1}``) are computed lazily, once, on first use.

The definition is hashed (:meth:`VehicleModel.fingerprint`) without deriving anything, so the
compiled-function cache in :mod:`codegen` can skip the derivation entirely on a hit.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
import sympy as sp

from switchpot.errors import ModelDefinitionError, SingularInputMatrixError
from switchpot.models.parameters import PhysicalParameters

Matrix = sp.ImmutableMatrix

#: Part of every model's fingerprint. The model cache also hashes this package's source
#: (``codegen.compiled.DERIVING_PACKAGES``), so a change of the derivation needs no bump here.
DERIVATION_VERSION = "1"


def _column(symbols: Iterable[sp.Symbol]) -> Matrix:
    return Matrix(list(symbols))


def _tidy(expr: sp.Expr) -> sp.Expr:
    """Cheap simplification that pays: collapse ``cos^2 + sin^2`` and cancel, nothing costlier."""
    expr = sp.expand(expr)
    if expr.has(sp.sin, sp.cos):
        expr = sp.trigsimp(expr)
    return sp.cancel(expr) if expr.has(sp.Pow) else expr


@dataclasses.dataclass(frozen=True, eq=False)
class VehicleModel:
    """What every vehicle model offers the compiler.

    Attributes
    ----------
    name : str
        Registry name, e.g. ``"unicycle"``.
    state : tuple of sympy.Symbol
        State vector ``x`` in SPEC order, shape ``(nx,)``.
    inputs : tuple of sympy.Symbol
        Input vector ``u``, shape ``(nu,)``.
    parameter_symbols : tuple of sympy.Symbol
        Symbols of the physical parameters, in the order of ``parameters``' fields.
    parameters : PhysicalParameters
        Numeric values (SI) baked into compiled functions by default.
    description : str
        One line for ``switchpot models``.
    """

    name: str
    state: tuple[sp.Symbol, ...]
    inputs: tuple[sp.Symbol, ...]
    parameter_symbols: tuple[sp.Symbol, ...]
    parameters: PhysicalParameters
    description: str = ""

    # -- what subclasses provide -------------------------------------------------------------
    @property
    def rhs(self) -> Matrix:
        """``xdot = f(x, u)`` as a column matrix of sympy expressions, shape ``(nx, 1)``."""
        raise NotImplementedError

    def implicit_form(self) -> tuple[Matrix, Matrix]:
        """``(W, F)`` with ``W(x) xdot = F(x, u)``; by default ``(I, rhs)``."""
        return Matrix(sp.eye(len(self.state))), self.rhs

    def functions(self) -> dict[str, tuple[tuple[tuple[str, Matrix], ...], Matrix]]:
        """Extra named matrices to compile: ``name -> ((arg_name, arg_symbols), ...), expr)``.

        ``dynamics`` is always compiled from :attr:`rhs`; this adds the model's other matrices.
        """
        return {}

    def _definition(self) -> tuple:
        """Everything the user wrote down; hashed by :meth:`fingerprint`."""
        raise NotImplementedError

    # -- shared ------------------------------------------------------------------------------
    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.state)

    @property
    def input_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.inputs)

    @property
    def parameter_values(self) -> dict[sp.Symbol, float]:
        """Symbol -> default value, for substitution."""
        return dict(zip(self.parameter_symbols, self.parameters.as_dict().values(), strict=True))

    def fingerprint(self) -> str:
        """SHA-256 of the symbolic definition and the parameter values (no derivation)."""
        payload = repr(
            (
                DERIVATION_VERSION,
                type(self).__name__,
                self.name,
                [sp.srepr(s) for s in self.state],
                [sp.srepr(s) for s in self.inputs],
                [sp.srepr(s) for s in self.parameter_symbols],
                sorted(self.parameters.as_dict().items()),
                self._definition(),
            )
        )
        return hashlib.sha256(payload.encode()).hexdigest()


def _srepr_all(*items: object) -> tuple:
    out = []
    for item in items:
        if item is None:
            out.append(None)
        elif isinstance(item, (tuple, list)):
            out.append(tuple(sp.srepr(i) for i in item))
        else:
            out.append(sp.srepr(item))
    return tuple(out)


@dataclasses.dataclass(frozen=True, eq=False)
class NonholonomicModel(VehicleModel):
    """A Lagrangian system with ``k`` nonholonomic constraints, reduced by ``qdot = S(q) nu``.

    Build it with :func:`reduce_lagrangian`. Derived quantities are lazy ``functools``
    cached properties: each is computed once, on first access.
    The attributes below are those it adds to :class:`VehicleModel`'s.

    Attributes
    ----------
    coordinates : tuple of sympy.Symbol
        Configuration ``q``, shape ``(n,)``.
    velocities : tuple of sympy.Symbol
        Symbols standing for ``qdot``, shape ``(n,)``.
    speeds : tuple of sympy.Symbol
        Reduced speeds ``nu``, shape ``(n - k,)``.
    cyclic : tuple of sympy.Symbol
        Coordinates left out of the state (e.g. wheel angles); the reduced dynamics must not
        depend on them.
    """

    coordinates: tuple[sp.Symbol, ...] = ()
    velocities: tuple[sp.Symbol, ...] = ()
    speeds: tuple[sp.Symbol, ...] = ()
    cyclic: tuple[sp.Symbol, ...] = ()
    lagrangian: sp.Expr | None = None
    mass_matrix: Matrix | None = None
    potential: sp.Expr = sp.Integer(0)
    constraints: Matrix | None = None
    null_space: Matrix | None = None
    input_map: Matrix | None = None
    virtual_work: sp.Expr | None = None
    variations: tuple[sp.Symbol, ...] = ()

    # -- definition ----------------------------------------------------------------------------
    def _definition(self) -> tuple:
        return _srepr_all(
            self.coordinates,
            self.velocities,
            self.speeds,
            self.cyclic,
            self.lagrangian,
            self.mass_matrix,
            self.potential,
            self.constraints,
            self.null_space,
            self.input_map,
            self.virtual_work,
            self.variations,
        )

    @property
    def n(self) -> int:
        """Number of generalised coordinates."""
        return len(self.coordinates)

    @property
    def q(self) -> Matrix:
        return _column(self.coordinates)

    @property
    def qdot(self) -> Matrix:
        return _column(self.velocities)

    @property
    def nu(self) -> Matrix:
        return _column(self.speeds)

    @property
    def tau(self) -> Matrix:
        return _column(self.inputs)

    # -- Lagrangian pieces --------------------------------------------------------------------
    @functools.cached_property
    def M(self) -> Matrix:
        """Inertia matrix ``M(q)``, shape ``(n, n)``."""
        if self.mass_matrix is not None:
            return Matrix(self.mass_matrix)
        qd = list(self.velocities)
        M = sp.hessian(sp.expand(self.lagrangian), qd)
        M = Matrix(M.applyfunc(_tidy))
        # T - U must be quadratic in qdot: anything else (gyroscopic terms linear in qdot,
        # velocity-dependent potentials) is outside the classical form (2.5).
        at_rest = {v: 0 for v in qd}
        residual = sp.expand(
            self.lagrangian
            - (sp.Rational(1, 2) * (self.qdot.T * M * self.qdot)[0, 0])
            - self.lagrangian.subs(at_rest)
        )
        if residual != 0 and sp.simplify(residual) != 0:
            raise ModelDefinitionError(
                f"{self.name}: the Lagrangian is not of the form 1/2 qdot^T M(q) qdot - U(q) "
                f"(left over: {sp.simplify(residual)}); rewrite it without terms linear in qdot."
            )
        return M

    @functools.cached_property
    def U(self) -> sp.Expr:
        """Potential energy ``U(q)``."""
        if self.lagrangian is not None:
            return sp.expand(-self.lagrangian.subs({v: 0 for v in self.velocities}))
        return sp.sympify(self.potential)

    @functools.cached_property
    def gravity(self) -> Matrix:
        """``dU/dq``, shape ``(n, 1)``."""
        return Matrix([sp.diff(self.U, qi) for qi in self.coordinates])

    @functools.cached_property
    def C(self) -> Matrix:
        """Christoffel matrix ``C(q, qdot)``, with ``Mdot - 2C`` skew-symmetric (2.6)."""
        q, qd, M, n = self.coordinates, self.velocities, self.M, self.n
        dM = [M.diff(qi) for qi in q]
        C = sp.zeros(n, n)
        for k in range(n):
            for j in range(n):
                C[k, j] = sum(
                    sp.Rational(1, 2) * (dM[i][k, j] + dM[j][k, i] - dM[k][i, j]) * qd[i]
                    for i in range(n)
                )
        return Matrix(C)

    # -- constraints --------------------------------------------------------------------------
    @functools.cached_property
    def A(self) -> Matrix | None:
        """Constraint matrix ``A(q)``, shape ``(k, n)``, or None when only ``S`` was given."""
        return None if self.constraints is None else Matrix(self.constraints)

    @functools.cached_property
    def S(self) -> Matrix:
        """Null-space matrix ``S(q)`` of ``A(q)``, shape ``(n, n - k)``."""
        if self.null_space is not None:
            return Matrix(self.null_space)
        basis = Matrix(self.constraints).nullspace(simplify=True)
        return Matrix(sp.Matrix.hstack(*basis).applyfunc(sp.simplify))

    @functools.cached_property
    def Sdot(self) -> Matrix:
        """``Sdot = sum_k dS/dq_k (S nu)_k``, shape ``(n, n - k)``."""
        qdot = self.S * self.nu
        out = sp.zeros(*self.S.shape)
        for k, qk in enumerate(self.coordinates):
            out += self.S.diff(qk) * qdot[k]
        return Matrix(out)

    # -- inputs -------------------------------------------------------------------------------
    @functools.cached_property
    def E(self) -> Matrix:
        """Input transformation ``E(q)``, shape ``(n, m)``: from ``input_map`` or, as in
        (2.20)-(2.21), from the virtual work ``dW = dq^T E(q) tau``."""
        if self.input_map is not None:
            return Matrix(self.input_map)
        dW = sp.expand(self.virtual_work)
        E = Matrix([[sp.diff(dW, dq, t) for t in self.inputs] for dq in self.variations])
        rebuilt = sp.expand((Matrix(self.variations).T * E * self.tau)[0, 0])
        if sp.simplify(rebuilt - dW) != 0:
            raise ModelDefinitionError(
                f"{self.name}: the virtual work is not bilinear in the variations "
                f"{list(self.variations)} and the inputs {list(self.inputs)}; "
                "write it as sum_i dq_i * (linear combination of the inputs)."
            )
        return E

    # -- reduced dynamics (2.8) ---------------------------------------------------------------
    @functools.cached_property
    def STMS(self) -> Matrix:
        """Reduced inertia ``S^T M S``, shape ``(n-k, n-k)``, symmetric positive definite."""
        return Matrix((self.S.T * self.M * self.S).applyfunc(_tidy))

    @functools.cached_property
    def bias(self) -> Matrix:
        """``S^T M Sdot nu + S^T V(q, S nu)`` with ``V = C qdot + dU/dq``, shape ``(n-k, 1)``."""
        qdot = self.S * self.nu
        on_constraint = dict(zip(self.velocities, qdot, strict=True))
        V = self.C.subs(on_constraint) * qdot + self.gravity
        expr = self.S.T * self.M * self.Sdot * self.nu + self.S.T * V
        return Matrix(expr.applyfunc(_tidy))

    @functools.cached_property
    def STE(self) -> Matrix:
        """Reduced input matrix ``S^T E``, shape ``(n-k, m)``."""
        return Matrix((self.S.T * self.E).applyfunc(_tidy))

    @functools.cached_property
    def B(self) -> Matrix:
        """``B = (S^T E)^{-1}``; raises :class:`SingularInputMatrixError` when it does not exist."""
        STE = self.STE
        if STE.shape[0] != STE.shape[1]:
            raise SingularInputMatrixError(
                f"{self.name}: S^T E is {STE.shape[0]}x{STE.shape[1]}, not square, so "
                "B = (S^T E)^{-1} does not exist; this system is "
                + ("underactuated (m < n - k)" if STE.shape[1] < STE.shape[0] else "over-actuated")
                + ". Use the state-space form (drift, input_matrix) instead."
            )
        det = sp.simplify(STE.det())
        if det == 0:
            raise SingularInputMatrixError(
                f"{self.name}: det(S^T E) is identically zero, so B = (S^T E)^{{-1}} does not "
                "exist; check the input map E(q) (two inputs acting the same way?)."
            )
        return Matrix(STE.inv().applyfunc(sp.simplify))

    # -- state-space form (2.9) ---------------------------------------------------------------
    @property
    def kept_coordinates(self) -> tuple[sp.Symbol, ...]:
        return tuple(c for c in self.coordinates if c not in self.cyclic)

    @functools.cached_property
    def _kept_rows(self) -> list[int]:
        return [i for i, c in enumerate(self.coordinates) if c not in self.cyclic]

    def _check_cyclic(self) -> None:
        used = set().union(*(m.free_symbols for m in (self.STMS, self.bias, self.STE, self.S)))
        bad = [c for c in self.cyclic if c in used]
        if bad:
            raise ModelDefinitionError(
                f"{self.name}: the reduced dynamics depend on {bad}, so they cannot be "
                "dropped from the state; remove them from `cyclic`."
            )

    @functools.cached_property
    def drift(self) -> Matrix:
        """Drift ``f(x)`` of ``xdot = f(x) + g(x) tau`` (2.9), shape ``(nx, 1)``."""
        self._check_cyclic()
        kinematics = (self.S * self.nu).extract(self._kept_rows, [0])
        # No simplification here: it is the expensive step and compiled code does not need it
        # (codegen solves S^T M S nudot = ... numerically, see `implicit_form`).
        accel = -self.STMS.LUsolve(self.bias)
        return Matrix(sp.Matrix.vstack(kinematics, accel))

    @functools.cached_property
    def input_matrix(self) -> Matrix:
        """Input matrix ``g(x)`` of ``xdot = f(x) + g(x) tau`` (2.9), shape ``(nx, m)``."""
        self._check_cyclic()
        top = sp.zeros(len(self._kept_rows), len(self.inputs))
        bottom = self.STMS.LUsolve(self.STE)
        return Matrix(sp.Matrix.vstack(top, bottom))

    @property
    def rhs(self) -> Matrix:
        """``xdot = f(x) + g(x) tau``, shape ``(nx, 1)``."""
        return Matrix(self.drift + self.input_matrix * self.tau)

    def implicit_form(self) -> tuple[Matrix, Matrix]:
        """``(W, F)`` with ``W(x) xdot = F(x, tau)``: ``W = diag(I, S^T M S)``,
        ``F = [S nu; S^T E tau - bias]``. Cheaper to derive than :attr:`rhs` (no symbolic
        inverse); :mod:`codegen` solves it numerically."""
        self._check_cyclic()
        nk = len(self._kept_rows)
        W = sp.diag(sp.eye(nk), self.STMS)
        F = sp.Matrix.vstack(
            (self.S * self.nu).extract(self._kept_rows, [0]), self.STE * self.tau - self.bias
        )
        return Matrix(W), Matrix(F)

    def kinetic_energy(self) -> sp.Expr:
        """``U_KE = 1/2 nu^T S^T M S nu``."""
        return (sp.Rational(1, 2) * (self.nu.T * self.STMS * self.nu))[0, 0]

    def functions(self) -> dict[str, tuple[tuple[tuple[str, Matrix], ...], Matrix]]:
        q, qd, nu = (
            (("q", self.q),),
            (("q", self.q), ("qdot", self.qdot)),
            (
                ("q", self.q),
                ("nu", self.nu),
            ),
        )
        out = {
            "M": (q, self.M),
            "C": (qd, self.C),
            "gravity": (q, self.gravity),
            "S": (q, self.S),
            "E": (q, self.E),
            "STMS": (q, self.STMS),
            "STE": (q, self.STE),
            "bias": (nu, self.bias),
            "kinetic_energy": (nu, Matrix([self.kinetic_energy()])),
        }
        if self.A is not None:
            out["A"] = (q, self.A)
        if self.STE.shape[0] == self.STE.shape[1]:
            out["B"] = (q, self.B)
        return out

    # -- checks -------------------------------------------------------------------------------
    def validate(self, samples: int = 3, seed: int = 0) -> None:
        """Numeric checks at random configurations, with the default parameters.

        Raises
        ------
        ModelDefinitionError
            ``A`` rank-deficient, ``S`` not a null space of ``A`` (``A S != 0``) or of the wrong
            width. (Cyclic coordinates are checked when the dynamics are derived.)
        """
        rng = np.random.default_rng(seed)
        values = self.parameter_values
        for _ in range(samples):
            point = dict(values)
            point.update({c: float(rng.uniform(-1.0, 1.0)) for c in self.coordinates})
            S = np.array(self.S.subs(point).evalf(), dtype=float)
            if np.linalg.matrix_rank(S) < S.shape[1]:
                raise ModelDefinitionError(
                    f"{self.name}: S(q) has rank {np.linalg.matrix_rank(S)} < {S.shape[1]} "
                    "columns at a generic q; its columns must be independent."
                )
            if self.A is None:
                continue
            A = np.array(self.A.subs(point).evalf(), dtype=float)
            k = A.shape[0]
            if np.linalg.matrix_rank(A) < k:
                raise ModelDefinitionError(
                    f"{self.name}: the constraint matrix A(q) has rank "
                    f"{np.linalg.matrix_rank(A)} < {k} rows at a generic q; remove the "
                    "dependent constraint rows."
                )
            if S.shape[1] != self.n - k:
                raise ModelDefinitionError(
                    f"{self.name}: S(q) has {S.shape[1]} columns but n - k = {self.n - k}."
                )
            residual = np.abs(A @ S).max()
            if residual > 1e-9 * max(1.0, np.abs(A).max() * np.abs(S).max()):
                raise ModelDefinitionError(
                    f"{self.name}: S(q) is not a null space of A(q): max |A S| = "
                    f"{residual:.3g} at a random q; give S with A(q) S(q) = 0 or omit it "
                    "to have it computed."
                )


def reduce_lagrangian(
    name: str,
    coordinates: Sequence[sp.Symbol],
    *,
    parameters: PhysicalParameters,
    parameter_symbols: Sequence[sp.Symbol],
    inputs: Sequence[sp.Symbol],
    speeds: Sequence[sp.Symbol],
    velocities: Sequence[sp.Symbol] | None = None,
    lagrangian: sp.Expr | None = None,
    mass_matrix: sp.MatrixBase | None = None,
    potential: sp.Expr | float = 0,
    constraints: sp.MatrixBase | None = None,
    null_space: sp.MatrixBase | None = None,
    input_map: sp.MatrixBase | None = None,
    virtual_work: sp.Expr | None = None,
    variations: Sequence[sp.Symbol] | None = None,
    cyclic: Sequence[sp.Symbol] = (),
    description: str = "",
    validate: bool = True,
) -> NonholonomicModel:
    """Build a reduced nonholonomic model (SPEC section 1).

    Parameters
    ----------
    name : str
        Model name.
    coordinates : sequence of sympy.Symbol
        Generalised coordinates ``q``, length ``n``.
    parameters : PhysicalParameters
        Numeric defaults of the physical parameters (SI), validated on construction.
    parameter_symbols : sequence of sympy.Symbol
        One symbol per field of ``parameters``, same order.
    inputs : sequence of sympy.Symbol
        Input symbols ``tau``, length ``m``.
    speeds : sequence of sympy.Symbol
        Reduced speed symbols ``nu``, length ``n - k`` (columns of ``S``).
    velocities : sequence of sympy.Symbol, optional
        Symbols for ``qdot`` used in ``lagrangian``; default ``<q>_dot``.
    lagrangian : sympy.Expr, optional
        ``L = T - U`` with ``T`` quadratic in ``velocities``. Give this or ``mass_matrix``.
    mass_matrix : sympy matrix, optional
        ``M(q)``, shape ``(n, n)``, used with ``potential``.
    potential : sympy.Expr, optional
        ``U(q)`` when ``mass_matrix`` is given.
    constraints : sympy matrix, optional
        ``A(q)``, shape ``(k, n)``, full row rank. Give this, ``null_space``, or both (then
        ``A S = 0`` is checked).
    null_space : sympy matrix, optional
        ``S(q)``, shape ``(n, n - k)``; computed from ``constraints`` when omitted.
    input_map : sympy matrix, optional
        ``E(q)``, shape ``(n, m)``. Give this or ``virtual_work``.
    virtual_work : sympy.Expr, optional
        ``dW = sum_i dq_i (E tau)_i`` in the symbols ``variations``; ``E`` is read off it
        (Eq. 2.20-2.21).
    variations : sequence of sympy.Symbol, optional
        The virtual displacements ``dq`` used in ``virtual_work``, same order as ``coordinates``.
    cyclic : sequence of sympy.Symbol, optional
        Coordinates to leave out of the state (checked absent from the reduced dynamics).
    description : str, optional
        One-line description.
    validate : bool, optional
        Run :meth:`NonholonomicModel.validate` (numeric rank and null-space checks).

    Returns
    -------
    NonholonomicModel

    Raises
    ------
    ModelDefinitionError
        Missing or inconsistent pieces of the definition.
    """
    coordinates = tuple(coordinates)
    if velocities is None:
        velocities = tuple(sp.Symbol(f"{c.name}_dot", real=True) for c in coordinates)
    if (lagrangian is None) == (mass_matrix is None):
        raise ModelDefinitionError(
            f"{name}: give exactly one of `lagrangian` (T - U) or `mass_matrix` (with `potential`)."
        )
    if constraints is None and null_space is None:
        raise ModelDefinitionError(
            f"{name}: give the constraint matrix `constraints` (A) or its null space "
            "`null_space` (S)."
        )
    if (input_map is None) == (virtual_work is None):
        raise ModelDefinitionError(
            f"{name}: give exactly one of `input_map` (E) or `virtual_work` (with `variations`)."
        )
    if virtual_work is not None and (variations is None or len(variations) != len(coordinates)):
        raise ModelDefinitionError(
            f"{name}: `virtual_work` needs `variations`, one symbol per coordinate "
            f"({len(coordinates)})."
        )
    if len(parameter_symbols) != len(parameters.as_dict()):
        raise ModelDefinitionError(
            f"{name}: {len(parameter_symbols)} parameter symbols for "
            f"{len(parameters.as_dict())} parameter values."
        )
    n = len(coordinates)
    for label, mat, shape in (
        ("mass_matrix", mass_matrix, (n, n)),
        ("null_space", null_space, (n, len(speeds))),
        ("input_map", input_map, (n, len(inputs))),
    ):
        if mat is not None and tuple(mat.shape) != shape:
            raise ModelDefinitionError(
                f"{name}: `{label}` has shape {mat.shape}, expected {shape}."
            )
    if constraints is not None and constraints.shape[1] != n:
        raise ModelDefinitionError(
            f"{name}: `constraints` has {constraints.shape[1]} columns, expected n = {n}."
        )
    state = tuple(c for c in coordinates if c not in tuple(cyclic)) + tuple(speeds)
    model = NonholonomicModel(
        name=name,
        state=state,
        inputs=tuple(inputs),
        parameter_symbols=tuple(parameter_symbols),
        parameters=parameters,
        description=description,
        coordinates=coordinates,
        velocities=tuple(velocities),
        speeds=tuple(speeds),
        cyclic=tuple(cyclic),
        lagrangian=None if lagrangian is None else sp.sympify(lagrangian),
        mass_matrix=None if mass_matrix is None else Matrix(mass_matrix),
        potential=sp.sympify(potential),
        constraints=None if constraints is None else Matrix(constraints),
        null_space=None if null_space is None else Matrix(null_space),
        input_map=None if input_map is None else Matrix(input_map),
        virtual_work=None if virtual_work is None else sp.sympify(virtual_work),
        variations=tuple(variations or ()),
    )
    if validate:
        model.validate()
    return model


def substitute_parameters(expr: sp.MatrixBase, values: Mapping[sp.Symbol, float]) -> Matrix:
    """``expr`` with the parameter symbols replaced by numbers (for tests and notebooks)."""
    return Matrix(expr.subs(dict(values)))
