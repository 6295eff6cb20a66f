"""From ``sympy.physics.mechanics`` to the reduced nonholonomic model (issue 13).

A vehicle set up with ``sympy.physics.mechanics`` (frames, points, bodies, loads, a
``LagrangesMethod`` or a ``KanesMethod`` with nonholonomic constraints) becomes an ordinary
:class:`~switchpot.models.core.NonholonomicModel`: the adapters read what the method holds, turn
it into the pieces :func:`~switchpot.models.core.reduce_lagrangian` takes and call it, so the
rest of the toolkit (``codegen.compile``, the bounds, the controllers) sees a model like the
built-in ones.

What is read from the method, and why:

* **the Lagrangian.** ``reduce_lagrangian`` reduces the *unconstrained* Lagrangian
  (Lagrange-d'Alembert): terms of ``L`` that vanish on the constraints still enter the reduced
  dynamics through their derivatives (the tricycle's centre of mass ahead of the axle, see
  :mod:`switchpot.models.tricycle`). ``LagrangesMethod`` holds that ``L``. ``KanesMethod`` holds no
  Lagrangian, and its ``mass_matrix`` / ``forcing`` are already reduced to the independent
  speeds, which ``reduce_lagrangian`` cannot take; so ``L = T`` is rebuilt from the method's
  bodies (their kinetic energy, with every speed written back in ``qdot`` through the kinematic
  differential equations). This is why a Kane setup must declare the dependent speeds with
  ``u_dependent`` and ``velocity_constraints`` and write the velocities with all of them: if the
  constraints are built into the velocities, ``T`` is known on the constraints only and the
  reduction would be wrong. ``check=True`` (the default) compares the result with the method's
  own equations and catches that mistake.
* **the input map.** ``E(q)`` is the derivative with respect to the inputs of the generalised
  forces of the loads, ``Q_j = sum_loads F . dv/dqdot_j`` (torques with angular velocities).
  Loads free of the inputs (gravity) must derive from a potential ``U(q)``, which is integrated
  and added to the potential of the Lagrangian; velocity-dependent loads (friction, damping)
  have no place in the model and are refused.
* **the constraints.** ``A(q)`` is the Jacobian of the velocity constraints with respect to
  ``qdot``; for Kane ``qdot = S(q) nu`` with ``nu`` the independent speeds follows from the
  kinematic differential equations and the solution for the dependent speeds.

Coordinates and speeds are ``dynamicsymbols`` in the method; in the model they become plain
symbols of the same names (``theta(t)`` -> ``theta``, ``theta'(t)`` -> ``theta_dot``), or the ones
passed as ``coordinates`` / ``velocities`` / ``speeds``.

What reaches :func:`reduce_lagrangian` is ``M(q)`` and ``U(q)`` (split off the Lagrangian here,
where a cheap exact check suffices: see :func:`_split_lagrangian`), ``A(q)``, ``S(q)`` and
``E(q)``.

``sympy.physics.mechanics`` keeps some of what is read here private: of a ``LagrangesMethod`` its
Lagrangian and holonomic constraints (``_L``, ``_hol_coneqs``); of a ``KanesMethod`` its frame
(``_inertial``), its dependent speeds and velocity constraints (``_udep``, ``_k_nh``, ``_f_nh``),
its dependent coordinates and auxiliary speeds (``_qdep``, ``_uaux``). Each is read through
:func:`_private`, which names the attribute if a sympy release renames it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np
import sympy as sp
import sympy.physics.mechanics as me

from switchpot.errors import ModelDefinitionError
from switchpot.models.core import NonholonomicModel, _tidy, reduce_lagrangian
from switchpot.models.parameters import PhysicalParameters

__all__ = ["from_kanes_method", "from_lagranges_method"]

_T = me.dynamicsymbols._t


def _light(expr: sp.Expr) -> sp.Expr:
    """Cancel the fractions, then collapse the trigonometry: as good as ``simplify`` on
    kinematics, in a fraction of its time."""
    return sp.trigsimp(sp.cancel(expr))


def _private(method: object, attribute: str) -> object:
    try:
        return getattr(method, attribute)
    except AttributeError:
        raise ModelDefinitionError(
            f"{type(method).__name__} of sympy {sp.__version__} has no attribute "
            f"{attribute!r}, which switchpot.models.mechanics reads; use a sympy release it "
            "supports (>= 1.14) or build the model with reduce_lagrangian."
        ) from None


def _name_of(item: sp.Expr) -> str:
    """``theta`` for ``theta(t)`` or a plain ``theta``."""
    if isinstance(item, sp.Symbol):
        return item.name
    if isinstance(item, sp.core.function.AppliedUndef) and item.args == (_T,):
        return item.func.__name__
    raise ModelDefinitionError(
        f"{item} is neither a symbol nor a dynamic symbol of t; coordinates, speeds and inputs "
        "must be made with sympy.symbols or sympy.physics.mechanics.dynamicsymbols."
    )


def _plain_symbols(
    items: Sequence[sp.Expr], given: Sequence[sp.Symbol] | None, label: str, name: str
) -> tuple[sp.Symbol, ...]:
    if given is None:
        return tuple(sp.Symbol(_name_of(i), real=True) for i in items)
    given = tuple(given)
    if len(given) != len(items) or not all(isinstance(g, sp.Symbol) for g in given):
        raise ModelDefinitionError(
            f"{name}: `{label}` must be {len(items)} plain sympy symbols, one per "
            f"{[str(i) for i in items]}; got {list(given)}."
        )
    return given


class _Pieces:
    """What both adapters hand to :func:`reduce_lagrangian`, in plain symbols."""

    def __init__(
        self,
        name: str,
        q: Sequence[sp.Expr],
        coordinates: Sequence[sp.Symbol] | None,
        velocities: Sequence[sp.Symbol] | None,
        inputs: Sequence[sp.Expr],
    ) -> None:
        self.name = name
        self.q_dyn = tuple(q)
        self.qd_dyn = tuple(qi.diff(_T) for qi in self.q_dyn)
        self.coordinates = _plain_symbols(self.q_dyn, coordinates, "coordinates", name)
        if velocities is None:
            velocities = tuple(sp.Symbol(f"{c.name}_dot", real=True) for c in self.coordinates)
        self.velocities = _plain_symbols(self.q_dyn, velocities, "velocities", name)
        self.inputs_given = tuple(inputs)
        self.inputs = tuple(
            i if isinstance(i, sp.Symbol) else sp.Symbol(_name_of(i), real=True)
            for i in self.inputs_given
        )
        if len(set(self.inputs)) != len(self.inputs):
            raise ModelDefinitionError(f"{name}: `inputs` {list(self.inputs)} repeat a name.")
        # xreplace matches a whole Derivative(q(t), t) before it descends into it, so one
        # pass renames qdot and q apart
        self.rename: dict[sp.Expr, sp.Expr] = {
            **dict(zip(self.qd_dyn, self.velocities, strict=True)),
            **dict(zip(self.q_dyn, self.coordinates, strict=True)),
            **{
                given: plain
                for given, plain in zip(self.inputs_given, self.inputs, strict=True)
                if given is not plain
            },
        }

    def plain(
        self, expr: sp.Expr | sp.MatrixBase, what: str, also: Mapping | None = None
    ) -> sp.Expr | sp.MatrixBase:
        """``expr`` in the model's plain symbols (and ``also``'s); dynamic symbols left over
        are refused."""
        out = sp.sympify(expr).xreplace({**self.rename, **(also or {})})
        left = me.find_dynamicsymbols(out)
        if left:
            raise ModelDefinitionError(
                f"{self.name}: {what} contains the dynamic symbol(s) "
                f"{sorted(map(str, left))}, which are neither coordinates nor declared inputs; "
                "add an input to `inputs`, or make a constant a plain symbol."
            )
        if _T in out.free_symbols:
            raise ModelDefinitionError(
                f"{self.name}: {what} depends on the time t explicitly; the reduced model is "
                "autonomous: remove the time dependence."
            )
        return out

    def coordinate_list(self, items: Iterable[sp.Expr], label: str) -> tuple[sp.Symbol, ...]:
        """Coordinates given as ``q(t)`` or as their plain symbols, as plain symbols."""
        out = []
        for item in items:
            plain = self.rename.get(item, item)
            if plain not in self.coordinates:
                raise ModelDefinitionError(
                    f"{self.name}: `{label}` entry {item} is not one of the coordinates "
                    f"{list(self.q_dyn)}."
                )
            out.append(plain)
        return tuple(out)


def _split_lagrangian(pieces: _Pieces, lagrangian: sp.Expr) -> tuple[sp.Matrix, sp.Expr]:
    """``(M(q), U(q))`` of ``L = 1/2 qdot^T M qdot - U``; ``M`` shape ``(n, n)``.

    Read here rather than by :attr:`NonholonomicModel.M`, whose check of a general Lagrangian
    ``simplify``-s the remainder (seconds on a vehicle with wheel coordinates): ``L`` is a
    polynomial in ``qdot`` of degree 2 at most, and it has the form exactly when its gradient
    in ``qdot`` vanishes at ``qdot = 0``.
    """
    qd = pieces.velocities
    at_rest = dict.fromkeys(qd, 0)
    lagrangian = sp.expand(lagrangian)
    try:
        degree = sp.Poly(lagrangian, *qd).total_degree()
    except sp.PolynomialError:
        degree = None
    linear = [sp.simplify(sp.diff(lagrangian, v).xreplace(at_rest)) for v in qd]
    if degree is None or degree > 2 or any(linear):
        raise ModelDefinitionError(
            f"{pieces.name}: the Lagrangian is not of the form 1/2 qdot^T M(q) qdot - U(q) "
            + (f"(terms linear in qdot: {linear})" if degree is not None and degree <= 2 else
               "(not quadratic in qdot)")
            + "; gyroscopic terms and velocity-dependent potentials have no place in the "
            "reduced model (2.5)."
        )
    M = sp.hessian(lagrangian, qd).applyfunc(_tidy)
    return M, -lagrangian.xreplace(at_rest)


def _generalised_forces(
    pieces: _Pieces,
    loads: Iterable,
    frame: me.ReferenceFrame,
    to_qdot: Mapping[sp.Expr, sp.Expr],
) -> sp.Matrix:
    """``Q_j = sum F . dv/dqdot_j`` over forces and torques, in plain symbols, shape ``(n, 1)``.

    ``to_qdot`` writes Kane's speeds in ``qdot`` first, so that the partial velocities are those
    of the coordinates whatever speeds the velocities were written with.
    """
    Q = sp.zeros(len(pieces.q_dyn), 1)
    for load in loads:
        try:
            location, vector = load
        except (TypeError, ValueError):
            raise ModelDefinitionError(
                f"{pieces.name}: load {load!r} is not a (Point, Vector) force or a "
                "(ReferenceFrame, Vector) torque."
            ) from None
        if isinstance(location, me.Point):
            velocity = location.vel(frame)
        elif isinstance(location, me.ReferenceFrame):
            velocity = location.ang_vel_in(frame)
        else:
            raise ModelDefinitionError(
                f"{pieces.name}: load {load!r} acts on a {type(location).__name__}; a load acts "
                "on a Point (force) or a ReferenceFrame (torque)."
            )
        velocity = velocity.subs(dict(to_qdot))
        vector = vector.subs(dict(to_qdot))
        for j, qd in enumerate(pieces.qd_dyn):
            Q[j] += velocity.diff(qd, frame).dot(vector)
    return sp.Matrix(pieces.plain(Q, "the loads"))


def _potential(pieces: _Pieces, Q0: sp.Matrix) -> sp.Expr:
    """``U(q)`` with ``-dU/dq = Q0``: the loads that no input drives (gravity)."""
    q = pieces.coordinates
    if any(Q0.has(v) for v in pieces.velocities):
        raise ModelDefinitionError(
            f"{pieces.name}: a load not driven by the inputs depends on the velocities "
            f"(generalised forces {list(Q0)}); friction and damping have no place in the reduced "
            "model (2.8): remove those loads or make them inputs."
        )
    U = sp.Integer(0)
    for i, qi in enumerate(q):
        rest = sp.simplify(-Q0[i] - sp.diff(U, qi))
        if rest == 0:
            continue
        # what is left of -Q0_i must be free of the coordinates already integrated
        if rest.free_symbols & set(q[:i]):
            break
        term = sp.integrate(rest, qi)
        if term.has(sp.Integral):
            break
        U += term
    residual = [sp.simplify(-Q0[i] - sp.diff(U, qi)) for i, qi in enumerate(q)]
    if any(r != 0 for r in residual):
        raise ModelDefinitionError(
            f"{pieces.name}: the loads not driven by the inputs give generalised forces "
            f"{list(Q0)}, which are not the gradient of a potential U(q) (or one sympy could "
            "not integrate); the reduced model has room only for E(q) tau and U(q): put "
            "gravity in the Lagrangian as -U, or remove those loads."
        )
    return sp.expand(U)


def _input_map(
    pieces: _Pieces, Q: sp.Matrix, input_map: sp.MatrixBase | None
) -> tuple[sp.Matrix, sp.Matrix]:
    """``(E, Q0)``: the input map and the part of the generalised forces no input drives."""
    n, m = len(pieces.coordinates), len(pieces.inputs)
    tau = sp.Matrix(m, 1, list(pieces.inputs))
    Q0 = Q.xreplace(dict.fromkeys(pieces.inputs, 0))
    if input_map is not None:
        E = sp.Matrix(input_map)
        if E.shape != (n, m):
            raise ModelDefinitionError(
                f"{pieces.name}: `input_map` has shape {E.shape} but there are n = {n} "
                f"coordinates and {m} inputs {list(pieces.inputs)}: give E(q) with shape "
                f"({n}, {m}), one column per input."
            )
        if any(E.has(v) for v in (*pieces.velocities, *pieces.inputs)):
            raise ModelDefinitionError(
                f"{pieces.name}: `input_map` {list(E)} depends on the velocities or the inputs; "
                "E(q) may depend on the configuration only."
            )
        driven = [t for t in pieces.inputs if Q.has(t)]
        if driven:
            raise ModelDefinitionError(
                f"{pieces.name}: the inputs {driven} appear both in the loads and in "
                "`input_map`: drop their loads or the input_map."
            )
        return E, Q0
    E = Q.jacobian(tau) if m else sp.zeros(n, 0)
    if any(sp.expand(r) != 0 for r in Q - E * tau - Q0) or any(
        E.has(t) for t in pieces.inputs
    ):
        raise ModelDefinitionError(
            f"{pieces.name}: the generalised forces of the loads {list(Q)} are not linear in "
            f"the inputs {list(pieces.inputs)}; write each load as a linear combination of them."
        )
    if any(E.has(v) for v in pieces.velocities):
        raise ModelDefinitionError(
            f"{pieces.name}: the input map read off the loads depends on the velocities "
            f"({list(E)}); the model's E(q) may depend on the configuration only."
        )
    idle = [t for j, t in enumerate(pieces.inputs) if all(e == 0 for e in E[:, j])]
    if idle:
        raise ModelDefinitionError(
            f"{pieces.name}: the input(s) {idle} appear in no load, so they drive nothing; "
            "remove them from `inputs` or add their forces or torques to the loads."
        )
    return E, Q0


def _parameter_symbols(
    pieces: _Pieces,
    parameters: PhysicalParameters,
    given: Sequence[sp.Symbol] | None,
    exprs: Sequence[sp.Basic],
) -> tuple[sp.Symbol, ...]:
    """The parameter symbols, by default those of the method named as ``parameters``' fields;
    every other free symbol of the pieces is refused."""
    fields = list(parameters.as_dict())
    found: dict[str, set[sp.Symbol]] = {}
    for expr in exprs:
        for s in expr.free_symbols:
            found.setdefault(s.name, set()).add(s)
    known = set(pieces.coordinates) | set(pieces.velocities) | set(pieces.inputs)
    if given is None:
        positive = set(type(parameters).positive_fields())
        symbols = []
        for f in fields:
            candidates = found.get(f, set()) - known
            if len(candidates) > 1:
                raise ModelDefinitionError(
                    f"{pieces.name}: the method has {len(candidates)} different symbols named "
                    f"{f!r} (different assumptions: {sorted(map(sp.srepr, candidates))}); make "
                    "them one symbol."
                )
            symbols.append(
                candidates.pop()
                if candidates
                else sp.Symbol(f, positive=True) if f in positive else sp.Symbol(f, real=True)
            )
        given = tuple(symbols)
    given = tuple(given)
    if len(given) != len(fields):
        raise ModelDefinitionError(
            f"{pieces.name}: {len(given)} parameter symbols for the {len(fields)} fields "
            f"{fields} of {type(parameters).__name__}; give one symbol per field, same order."
        )
    allowed = known | set(given)
    unknown = sorted(
        {s for expr in exprs for s in expr.free_symbols} - allowed, key=lambda s: s.name
    )
    if unknown:
        twins = [s for s in unknown if any(s.name == a.name for a in allowed)]
        hint = (
            f" ({twins} share a name with a declared symbol but not its assumptions: "
            "Symbol('m') != Symbol('m', positive=True))"
            if twins
            else ""
        )
        raise ModelDefinitionError(
            f"{pieces.name}: the symbol(s) {unknown} of the method are neither coordinates, "
            f"inputs nor parameters{hint}; add them to `inputs`, or to `parameters` and "
            "`parameter_symbols`."
        )
    return given


def _present(*items: sp.Basic | sp.MatrixBase | None) -> list[sp.Basic]:
    return [sp.sympify(i) for i in items if i is not None]


def _check_against(
    model: NonholonomicModel,
    reference,  # (q, nu, tau) -> nudot of the method's own equations, numpy arrays
    what: str,
    hint: str,
    samples: int,
    seed: int,
) -> None:
    """Raise unless the model's ``nudot`` equals the method's at random states and inputs."""
    values = model.parameter_values
    args = (list(model.coordinates), list(model.speeds), list(model.inputs))
    STMS, STE, bias = (
        sp.lambdify(args, sp.Matrix(m).xreplace(values), "numpy", cse=True)
        for m in (model.STMS, model.STE, model.bias)
    )
    rng = np.random.default_rng(seed)
    for _ in range(samples):
        q = rng.uniform(-1.0, 1.0, model.n)
        nu = rng.uniform(-1.0, 1.0, len(model.speeds))
        tau = rng.uniform(-1.0, 1.0, len(model.inputs))
        rhs = np.asarray(STE(q, nu, tau), float) @ tau - np.asarray(bias(q, nu, tau), float).ravel()
        ours = np.linalg.solve(np.asarray(STMS(q, nu, tau), float), rhs)
        theirs = reference(q, nu, tau)
        if not np.allclose(ours, theirs, rtol=1e-8, atol=1e-10 * max(1.0, np.abs(theirs).max())):
            raise ModelDefinitionError(
                f"{model.name}: the reduced dynamics disagree with the {what}'s own equations: "
                f"at q = {np.round(q, 3).tolist()}, nu = {np.round(nu, 3).tolist()}, tau = "
                f"{np.round(tau, 3).tolist()} the speeds' rates are {ours.tolist()} here and "
                f"{np.asarray(theirs).tolist()} there. {hint}"
            )


def _lambdify_numeric(pieces: _Pieces, expr: sp.MatrixBase, values: Mapping, extra: Sequence):
    args = [list(pieces.coordinates), *extra, list(pieces.inputs)]
    return sp.lambdify(args, sp.Matrix(expr).xreplace(dict(values)), "numpy", cse=True)


def from_lagranges_method(
    method: me.LagrangesMethod,
    *,
    name: str,
    speeds: Sequence[sp.Symbol],
    inputs: Sequence[sp.Expr],
    parameters: PhysicalParameters,
    parameter_symbols: Sequence[sp.Symbol] | None = None,
    null_space: sp.MatrixBase | None = None,
    input_map: sp.MatrixBase | None = None,
    coordinates: Sequence[sp.Symbol] | None = None,
    velocities: Sequence[sp.Symbol] | None = None,
    cyclic: Sequence[sp.Expr] = (),
    description: str = "",
    validate: bool = True,
    check: bool = True,
    samples: int = 3,
    seed: int = 0,
) -> NonholonomicModel:
    """The reduced model of a ``LagrangesMethod`` with nonholonomic constraints.

    Parameters
    ----------
    method : sympy.physics.mechanics.LagrangesMethod
        Built with the Lagrangian ``L = T - U`` of the unconstrained system, the coordinates
        ``q`` (``n`` dynamic symbols), ``nonhol_coneqs`` (``k`` constraints linear in ``qdot``),
        and, for the inputs, ``forcelist`` with ``frame``. Its equations need not be formed.
    name : str
        Model name.
    speeds : sequence of sympy.Symbol or dynamic symbols
        Reduced speeds ``nu``, length ``n - k``, the columns of ``null_space`` (a dynamic
        symbol ``v(t)`` becomes the plain symbol ``v``).
    inputs : sequence of sympy.Symbol or dynamic symbols
        Inputs ``tau`` (e.g. wheel torques [N m]), length ``m``, in the order of the model's
        inputs; dynamic symbols ``T(t)`` become plain symbols ``T``.
    parameters : PhysicalParameters
        Numeric defaults (SI) of the constants in the method.
    parameter_symbols : sequence of sympy.Symbol, optional
        One symbol per field of ``parameters``, same order; by default the method's symbols
        named as the fields (a field the method does not use gets a fresh symbol).
    null_space : sympy matrix, optional
        ``S(q)``, shape ``(n, n - k)``, in ``q(t)`` or in the plain coordinates, with
        ``A(q) S(q) = 0``; computed from the constraints when omitted.
    input_map : sympy matrix, optional
        ``E(q)``, shape ``(n, m)``, instead of reading it off the loads (which must then not
        contain the inputs; loads free of them, like gravity, are still read).
    coordinates, velocities : sequence of sympy.Symbol, optional
        Plain symbols for ``q`` and ``qdot``; default the names of ``q(t)`` and ``<name>_dot``.
    cyclic : sequence of sympy.Symbol or dynamic symbols, optional
        Coordinates left out of the state (wheel angles).
    description : str, optional
        One-line description.
    validate : bool, optional
        Run :meth:`NonholonomicModel.validate` (rank of ``A``, ``A S = 0`` numerically).
    check : bool, optional
        If the method's equations are formed (``form_lagranges_equations()``), compare the
        model's ``nudot`` with the method's (with multipliers) at ``samples`` random states
        and inputs, with the default parameters. Derives the reduced dynamics (a few seconds
        for a large model).
    samples, seed : int, optional
        Number of random states of ``check`` and the seed of their generator.

    Returns
    -------
    NonholonomicModel
        State ``[q without cyclic, nu]``, built by :func:`reduce_lagrangian`.

    Raises
    ------
    ModelDefinitionError
        No nonholonomic constraints, holonomic constraints, constraints not linear in ``qdot``,
        a wrong number of speeds, a null space that does not annihilate the constraints,
        inputs missing from (or not linear in) the loads, velocity-dependent or
        non-conservative loads, symbols that are neither coordinates, inputs nor parameters,
        or a model that disagrees with the method's own equations.
    """
    if not isinstance(method, me.LagrangesMethod):
        raise ModelDefinitionError(
            f"{name}: from_lagranges_method takes a sympy.physics.mechanics.LagrangesMethod, not "
            f"a {type(method).__name__}" + (
                "; use from_kanes_method." if isinstance(method, me.KanesMethod) else "."
            )
        )
    pieces = _Pieces(name, list(method.q), coordinates, velocities, inputs)
    n = len(pieces.coordinates)
    holonomic = _private(method, "_hol_coneqs")
    if holonomic is not None and len(holonomic):
        raise ModelDefinitionError(
            f"{name}: the method has holonomic constraints {list(holonomic)}; the reduced model "
            "takes velocity constraints only: eliminate the dependent coordinates first."
        )
    coneqs = sp.Matrix(method.coneqs)
    if not len(coneqs):
        raise ModelDefinitionError(
            f"{name}: the LagrangesMethod has no nonholonomic constraints; give them as "
            "LagrangesMethod(..., nonhol_coneqs=[...]) (expressions in qdot that vanish, e.g. "
            "the lateral velocity of a wheel's contact point)."
        )
    coneqs = sp.Matrix(pieces.plain(coneqs, "the constraints"))
    A = coneqs.jacobian(pieces.velocities)
    if any(sp.expand(r) != 0 for r in coneqs - A * sp.Matrix(pieces.velocities)) or any(
        A.has(v) for v in pieces.velocities
    ):
        raise ModelDefinitionError(
            f"{name}: the constraints {list(coneqs)} are not of the form A(q) qdot = 0 "
            "(a term without velocities, or a nonlinear one); the reduced model needs "
            "constraints linear and homogeneous in qdot."
        )
    k = A.shape[0]
    speeds = tuple(
        s if isinstance(s, sp.Symbol) else sp.Symbol(_name_of(s), real=True) for s in speeds
    )
    if len(speeds) != n - k:
        raise ModelDefinitionError(
            f"{name}: {len(speeds)} speeds {list(speeds)} for n - k = {n} - {k} = {n - k} "
            "independent velocities; give one speed per column of the null space."
        )
    lagrangian = pieces.plain(_private(method, "_L")[0], "the Lagrangian")
    loads = list(method.forcelist or ())
    frame = method.inertial
    if loads and frame is None:
        raise ModelDefinitionError(
            f"{name}: the LagrangesMethod has loads but no frame; give "
            "LagrangesMethod(..., frame=N) with the inertial frame."
        )
    Q = _generalised_forces(pieces, loads, frame, {}) if loads else sp.zeros(n, 1)
    E_given = None if input_map is None else pieces.plain(sp.Matrix(input_map), "`input_map`")
    S = None if null_space is None else sp.Matrix(pieces.plain(null_space, "`null_space`"))
    # unknown symbols first: an undeclared input would otherwise look like a bad potential
    symbols = _parameter_symbols(
        pieces, parameters, parameter_symbols, _present(lagrangian, Q, A, S, E_given)
    )
    E, Q0 = _input_map(pieces, Q, E_given)
    mass_matrix, potential = _split_lagrangian(pieces, lagrangian)
    model = reduce_lagrangian(
        name,
        pieces.coordinates,
        velocities=pieces.velocities,
        mass_matrix=mass_matrix,
        potential=potential + (_potential(pieces, Q0) if any(Q0) else 0),
        constraints=A,
        null_space=S,
        speeds=tuple(speeds),
        inputs=pieces.inputs,
        input_map=E,
        parameters=parameters,
        parameter_symbols=symbols,
        cyclic=pieces.coordinate_list(cyclic, "cyclic"),
        description=description,
        validate=validate,
    )
    if check and method.eom is not None:
        _check_against(
            model,
            _lagrange_reference(pieces, method, model),
            "LagrangesMethod",
            "Report this: the adapter read the method wrongly.",
            samples,
            seed,
        )
    return model


def _lagrange_reference(pieces: _Pieces, method: me.LagrangesMethod, model: NonholonomicModel):
    """``(q, nu, tau) -> nudot`` from the method's equations with their multipliers."""
    values = model.parameter_values
    extra = [list(pieces.velocities)]
    mass = _lambdify_numeric(pieces, pieces.plain(method.mass_matrix_full, "the equations"),
                             values, extra)
    forcing = _lambdify_numeric(pieces, pieces.plain(method.forcing_full, "the equations"),
                                values, extra)
    S = _lambdify_numeric(pieces, model.S, values, [])
    Sdot = _lambdify_numeric(pieces, model.Sdot, values, [list(model.speeds)])
    n = model.n

    def nudot(q: np.ndarray, nu: np.ndarray, tau: np.ndarray) -> np.ndarray:
        Sq = np.asarray(S(q, tau), float)
        qdot = Sq @ nu
        z = np.linalg.solve(np.asarray(mass(q, qdot, tau), float),
                            np.asarray(forcing(q, qdot, tau), float).ravel())
        # qddot = S nudot + Sdot nu, and S has full column rank
        rest = z[n : 2 * n] - np.asarray(Sdot(q, nu, tau), float) @ nu
        return np.linalg.lstsq(Sq, rest, rcond=None)[0]

    return nudot


def from_kanes_method(
    method: me.KanesMethod,
    *,
    name: str,
    inputs: Sequence[sp.Expr],
    parameters: PhysicalParameters,
    parameter_symbols: Sequence[sp.Symbol] | None = None,
    speeds: Sequence[sp.Symbol] | None = None,
    bodies: Sequence[me.RigidBody | me.Particle] | None = None,
    loads: Sequence | None = None,
    input_map: sp.MatrixBase | None = None,
    coordinates: Sequence[sp.Symbol] | None = None,
    velocities: Sequence[sp.Symbol] | None = None,
    cyclic: Sequence[sp.Expr] = (),
    description: str = "",
    validate: bool = True,
    check: bool = True,
    samples: int = 3,
    seed: int = 0,
) -> NonholonomicModel:
    """The reduced model of a ``KanesMethod`` with nonholonomic constraints.

    The independent speeds ``u_ind`` are the model's reduced speeds ``nu``;
    ``qdot = S(q) nu`` follows from the kinematic differential equations with the dependent
    speeds solved from the velocity constraints. The unconstrained kinetic energy is rebuilt
    from the bodies (see the module docstring), so the velocities of the bodies must be written
    with every speed, the dependent ones too.

    Parameters
    ----------
    method : sympy.physics.mechanics.KanesMethod
        Built with ``q_ind`` (``n`` coordinates), ``u_ind`` (``n - k`` speeds), ``u_dependent``
        (``k`` speeds), ``kd_eqs`` (``n`` equations, linear and homogeneous in ``qdot`` and
        the speeds) and ``velocity_constraints`` (``k``, homogeneous in the speeds). Its
        bodies and loads are those given to ``kanes_equations`` or to the constructor.
    name : str
        Model name.
    inputs : sequence of sympy.Symbol or dynamic symbols
        Inputs ``tau``, length ``m``; dynamic symbols ``T(t)`` become plain symbols ``T``.
    parameters : PhysicalParameters
        Numeric defaults (SI) of the constants in the method.
    parameter_symbols : sequence of sympy.Symbol, optional
        One symbol per field of ``parameters``, same order; by default the method's symbols
        named as the fields.
    speeds : sequence of sympy.Symbol, optional
        Plain symbols for ``nu``; default the names of ``u_ind``.
    bodies, loads : sequence, optional
        Instead of the method's (``RigidBody`` / ``Particle``; ``(Point, Vector)`` forces and
        ``(ReferenceFrame, Vector)`` torques).
    input_map : sympy matrix, optional
        ``E(q)``, shape ``(n, m)``, instead of reading it off the loads.
    coordinates, velocities : sequence of sympy.Symbol, optional
        Plain symbols for ``q`` and ``qdot``; default the names of ``q(t)`` and ``<name>_dot``.
    cyclic : sequence of sympy.Symbol or dynamic symbols, optional
        Coordinates left out of the state (wheel angles).
    description : str, optional
        One-line description.
    validate : bool, optional
        Run :meth:`NonholonomicModel.validate`.
    check : bool, optional
        If ``kanes_equations`` has been called, compare the model's ``nudot`` with the
        method's ``mass_matrix`` / ``forcing`` at ``samples`` random states and inputs (default
        parameters). It catches velocities written without the dependent speeds.
    samples, seed : int, optional
        Number of random states of ``check`` and the seed of their generator.

    Returns
    -------
    NonholonomicModel
        State ``[q without cyclic, nu]``, built by :func:`reduce_lagrangian`.

    Raises
    ------
    ModelDefinitionError
        No dependent speeds or velocity constraints, configuration constraints, auxiliary
        speeds, no bodies, kinematic equations that are not ``qdot = K(q) u``, constraints
        with a term free of the speeds, inputs missing from (or not linear in) the loads,
        velocity-dependent or non-conservative loads, unknown symbols, or a model that
        disagrees with the method's own equations.
    """
    if not isinstance(method, me.KanesMethod):
        raise ModelDefinitionError(
            f"{name}: from_kanes_method takes a sympy.physics.mechanics.KanesMethod, not a "
            f"{type(method).__name__}" + (
                "; use from_lagranges_method." if isinstance(method, me.LagrangesMethod) else "."
            )
        )
    if len(_private(method, "_qdep")):
        raise ModelDefinitionError(
            f"{name}: the KanesMethod has dependent coordinates (configuration constraints); "
            "the reduced model takes velocity constraints only: eliminate them first."
        )
    if len(_private(method, "_uaux")):
        raise ModelDefinitionError(
            f"{name}: the KanesMethod has auxiliary speeds; build it without u_auxiliary."
        )
    u_dep = list(_private(method, "_udep"))
    u_all = list(method.u)
    p = len(u_all) - len(u_dep)
    q_dyn = list(method.q)
    n = len(q_dyn)
    if not u_dep:
        raise ModelDefinitionError(
            f"{name}: the KanesMethod has no nonholonomic constraints (no u_dependent); declare "
            "the dependent speeds with KanesMethod(..., u_dependent=[...], "
            "velocity_constraints=[...]) and write the velocities with all the speeds"
            + (
                f" (it has {len(u_all)} speeds for {n} coordinates: constraints built into "
                "the kinematic equations leave the unconstrained kinetic energy unknown)."
                if len(u_all) < n
                else "."
            )
        )
    if len(u_all) != n:
        raise ModelDefinitionError(
            f"{name}: the KanesMethod has {len(u_all)} speeds for {n} coordinates; give one "
            "speed per coordinate (the dependent ones in u_dependent)."
        )
    pieces = _Pieces(name, q_dyn, coordinates, velocities, inputs)
    nu = _plain_symbols(u_all[:p], speeds, "speeds", name)
    try:
        kd = method.kindiffdict()
    except AttributeError:
        raise ModelDefinitionError(
            f"{name}: the KanesMethod has no kinematic differential equations; build it with "
            "kd_eqs=[...]."
        ) from None
    # qdot = K(q) u; Kane allows a term free of the speeds (moving supports), we do not
    qdot_of_u = sp.Matrix([kd[qd] for qd in pieces.qd_dyn])
    K = qdot_of_u.jacobian(u_all)
    if any(sp.expand(r) != 0 for r in qdot_of_u - K * sp.Matrix(u_all)) or any(
        K.has(u) for u in u_all
    ):
        raise ModelDefinitionError(
            f"{name}: the kinematic differential equations give qdot = {list(qdot_of_u)}, not "
            "K(q) u: a term free of the speeds (time-dependent kinematics) has no place in the "
            "reduced model."
        )
    if sp.simplify(K.det()) == 0:
        raise ModelDefinitionError(
            f"{name}: the kinematic differential equations do not determine the speeds from "
            "qdot (det K(q) = 0); choose independent speeds."
        )
    # u = K^{-1} qdot writes every speed in qdot; the kinetic energy then is T(q, qdot)
    K_inv = K.inv(method="LU").applyfunc(_tidy)
    to_qdot = dict(zip(u_all, K_inv * sp.Matrix(pieces.qd_dyn), strict=True))
    k_nh = sp.Matrix(_private(method, "_k_nh"))
    f_nh = sp.Matrix(_private(method, "_f_nh"))
    if any(sp.simplify(f) != 0 for f in f_nh):
        raise ModelDefinitionError(
            f"{name}: the velocity constraints have a term free of the speeds ({list(f_nh)}); "
            "the reduced model needs constraints homogeneous in the speeds."
        )
    A = sp.Matrix(pieces.plain(k_nh * K_inv, "the velocity constraints")).applyfunc(_light)
    # u_dep = Ars u_ind, so qdot = K [I; Ars] nu; the LU solution is a tower of fractions
    # that every later derivative would carry: simplify it once here
    Ars = -k_nh[:, p:].LUsolve(k_nh[:, :p])
    S = sp.Matrix(pieces.plain(K * sp.Matrix.vstack(sp.eye(p), Ars), "the kinematics"))
    S = S.applyfunc(_light)
    frame = _private(method, "_inertial")
    bodies = list(bodies if bodies is not None else (method.bodies or ()))
    if not bodies:
        raise ModelDefinitionError(
            f"{name}: the KanesMethod holds no bodies; call method.kanes_equations(bodies, "
            "loads) first, or pass bodies=[...]."
        )
    kinetic = me.kinetic_energy(frame, *bodies).xreplace(to_qdot)
    kinetic = sp.expand(pieces.plain(kinetic, "the kinetic energy of the bodies"))
    mass_matrix, _ = _split_lagrangian(pieces, kinetic)
    loads = list(loads if loads is not None else (method.loads or ()))
    Q = _generalised_forces(pieces, loads, frame, to_qdot) if loads else sp.zeros(n, 1)
    E_given = None if input_map is None else pieces.plain(sp.Matrix(input_map), "`input_map`")
    symbols = _parameter_symbols(
        pieces, parameters, parameter_symbols, _present(kinetic, Q, A, S, E_given)
    )
    E, Q0 = _input_map(pieces, Q, E_given)
    model = reduce_lagrangian(
        name,
        pieces.coordinates,
        velocities=pieces.velocities,
        mass_matrix=mass_matrix,
        potential=_potential(pieces, Q0) if any(Q0) else 0,
        constraints=A,
        null_space=S,
        speeds=nu,
        inputs=pieces.inputs,
        input_map=E,
        parameters=parameters,
        parameter_symbols=symbols,
        cyclic=pieces.coordinate_list(cyclic, "cyclic"),
        description=description,
        validate=validate,
    )
    if check:
        try:
            mass, forcing = method.mass_matrix, method.forcing
        except ValueError:  # kanes_equations not called: nothing to compare with
            return model
        _check_against(
            model,
            _kane_reference(pieces, u_all, K, mass, forcing, model),
            "KanesMethod",
            "Write the velocities of the bodies with every speed (the dependent ones too): "
            "the unconstrained kinetic energy, not the one on the constraints, is reduced.",
            samples,
            seed,
        )
    return model


def _kane_reference(
    pieces: _Pieces,
    u_all: list,
    K: sp.Matrix,
    mass: sp.Matrix,
    forcing: sp.Matrix,
    model: NonholonomicModel,
):
    """``(q, nu, tau) -> nudot`` from Kane's ``mass_matrix udot = forcing`` (all the speeds)."""
    values = model.parameter_values
    u_plain = [sp.Dummy(_name_of(u)) for u in u_all]
    speeds = dict(zip(u_all, u_plain, strict=True))
    M, F, Kq = (
        _lambdify_numeric(pieces, pieces.plain(expr, what, speeds), values, extra)
        for expr, what, extra in (
            (mass, "Kane's mass matrix", [u_plain]),
            (forcing, "Kane's forcing", [u_plain]),
            (K, "the kinematics", []),
        )
    )
    S = _lambdify_numeric(pieces, model.S, values, [])
    p = len(model.speeds)

    def nudot(q: np.ndarray, nu: np.ndarray, tau: np.ndarray) -> np.ndarray:
        qdot = np.asarray(S(q, tau), float) @ nu
        u = np.linalg.solve(np.asarray(Kq(q, tau), float), qdot)
        udot = np.linalg.solve(np.asarray(M(q, u, tau), float),
                               np.asarray(F(q, u, tau), float).ravel())
        return udot[:p]

    return nudot

