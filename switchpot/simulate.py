"""Closed loops compiled into one CasADi function per decision period.

A switching controller makes decisions (which bubble, which gains) every ``decision_period``
seconds; between decisions the loop "controller -> dynamics -> integrator" is a fixed function of
the state and a parameter vector ``theta`` (bubble, gains). :func:`closed_loop` compiles that loop
over ``steps`` fixed RK4 steps into a single ``casadi.Function`` (unrolled SX for short periods,
``mapaccum`` for long ones), so Python runs once per decision, never once per step.
"""

from __future__ import annotations

import dataclasses
import functools

import casadi as ca
import numpy as np

from switchpot.errors import SimulationError
from switchpot.potentials import wrap_angle  # noqa: F401  (re-exported: one wrap for all)


class FastFunction:
    """Call a ``casadi.Function`` through its zero-copy buffer: dense numpy in, numpy out.

    A plain ``Function`` call from Python converts every argument and result (about 25 us per
    call); the buffer path skips that, which matters when a decision loop calls small compiled
    functions thousands of times.

    Parameters
    ----------
    function : casadi.Function
        Dense inputs and outputs.
    """

    def __init__(self, function: ca.Function):
        self.function = function
        self._buffer, self._evaluate = function.buffer()
        self._args = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self._res = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
        self._shapes = [function.size_out(i) for i in range(function.n_out())]
        for i, a in enumerate(self._args):
            if function.nnz_in(i) != function.numel_in(i):
                raise SimulationError(f"input {function.name_in(i)} of {function.name()} is sparse")
            self._buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self._res):
            if function.nnz_out(i) != function.numel_out(i):
                raise SimulationError(
                    f"output {function.name_out(i)} of {function.name()} is sparse"
                )
            self._buffer.set_res(i, memoryview(r))
        # each output buffer viewed in the function's column-major shape, made once: a call
        # copies the views (copying and reshaping anew cost ~1 us an output)
        self._views = [
            r.reshape(shape, order="F") for r, shape in zip(self._res, self._shapes, strict=True)
        ]

    def _set(self, args: tuple) -> None:
        for slot, value in zip(self._args, args, strict=True):
            # a flat array is copied as it is (what ravel would give); anything else flattened
            slot[:] = value if getattr(value, "ndim", 0) == 1 else np.ravel(value, order="F")

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        """Evaluate; outputs are fresh arrays shaped like the function's (column-major)."""
        self._set(args)
        self._evaluate()
        return [view.copy(order="K") for view in self._views]  # column-major, fresh

    def scalars(self, *args: np.ndarray) -> list[float]:
        """Evaluate; the first entry of each output as a float (no arrays copied: for outputs
        of one entry, a decision's energies)."""
        self._set(args)
        self._evaluate()
        return [r[0].item() for r in self._res]


@dataclasses.dataclass(frozen=True)
class ClosedLoop:
    """A compiled closed loop over one decision period.

    Attributes
    ----------
    function : casadi.Function
        ``(x0[nx], theta[ntheta]) -> (X[nx, steps], TAU[nu, steps], MON[nm, steps], x_end[nx])``:
        ``X[:, k]``, ``TAU[:, k]`` and ``MON[:, k]`` at time ``k dt`` (the start of step ``k``),
        ``x_end`` the state after the last step.
    dt : float
        Integration step [s].
    steps : int
        Steps per call.
    monitor_names : tuple of str
        Rows of ``MON``.
    """

    function: ca.Function
    dt: float
    steps: int
    monitor_names: tuple[str, ...]

    @property
    def period(self) -> float:
        """Simulated time per call [s]."""
        return self.dt * self.steps

    @functools.cached_property
    def _fast(self) -> FastFunction:
        # compiled C, cached on disk (the virtual machine when no compiler exists): ~4x faster,
        # the same values to the bit (switchpot.codegen.native)
        from switchpot.codegen.native import native

        return FastFunction(native(self.function))

    def __call__(self, x0: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, ...]:
        """Run one period; returns numpy arrays ``(X, TAU, MON, x_end)``."""
        X, TAU, MON, x_end = self._fast(x0, theta)
        return X, TAU, MON, x_end.ravel()


def rk4_step(
    dynamics: ca.Function, controller: ca.Function, dt: float, *, hold: bool = False
) -> ca.Function:
    """One classical Runge-Kutta step of ``xdot = f(x, k(x, theta))``.

    Parameters
    ----------
    dynamics : casadi.Function
        ``(x, u) -> xdot``.
    controller : casadi.Function
        ``(x, theta) -> u``.
    dt : float
        Step [s], > 0.
    hold : bool, optional
        Zero-order hold: evaluate the controller once at the start of the step (a sampled
        digital controller). Default False: the continuous-time law at every RK4 stage.

    Returns
    -------
    casadi.Function
        ``(x, theta) -> (x_next, u)`` with ``u`` the input at the start of the step.
    """
    if not dt > 0:
        raise SimulationError(f"integration step dt = {dt} must be > 0.")
    x = ca.SX.sym("x", dynamics.size1_in(0))
    theta = ca.SX.sym("theta", controller.size1_in(1))
    u0 = controller(x, theta)

    def f(state):
        return dynamics(state, u0 if hold else controller(state, theta))

    k1 = dynamics(x, u0)
    k2 = f(x + dt / 2 * k1)
    k3 = f(x + dt / 2 * k2)
    k4 = f(x + dt * k3)
    x_next = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("rk4_step", [x, theta], [x_next, u0], ["x", "theta"], ["x_next", "u"])


def closed_loop(
    dynamics: ca.Function,
    controller: ca.Function,
    dt: float,
    steps: int,
    monitor: ca.Function | None = None,
    monitor_names: tuple[str, ...] = (),
    *,
    hold: bool = False,
    unroll_limit: int = 64,
) -> ClosedLoop:
    """Compile ``steps`` RK4 steps of a closed loop into one function.

    Parameters
    ----------
    dynamics : casadi.Function
        ``(x, u) -> xdot``, e.g. ``CompiledModel.dynamics``.
    controller : casadi.Function
        ``(x, theta) -> u``.
    dt : float
        Integration step [s].
    steps : int
        Steps per call (>= 1).
    monitor : casadi.Function, optional
        ``(x, u, theta) -> m`` recorded at every step (e.g. ``|tau|``, ``U_KE``, ``V``, ``rho``).
    monitor_names : tuple of str, optional
        Names of the rows of ``m``.
    hold : bool, optional
        Zero-order hold of the controller over each step (see :func:`rk4_step`).
    unroll_limit : int, optional
        Up to this many steps the loop is unrolled into one SX graph (fastest per call); beyond
        it, ``mapaccum`` keeps the graph size constant.

    Returns
    -------
    ClosedLoop
    """
    if steps < 1:
        raise SimulationError(f"steps = {steps} must be >= 1.")
    step = rk4_step(dynamics, controller, dt, hold=hold)
    nx, ntheta = dynamics.size1_in(0), controller.size1_in(1)
    if monitor is None:
        xs, us, ts = (
            ca.SX.sym("x", nx),
            ca.SX.sym("u", dynamics.size1_in(1)),
            ca.SX.sym("t", ntheta),
        )
        monitor = ca.Function("monitor", [xs, us, ts], [ca.SX.zeros(0, 1)])
    x = ca.SX.sym("x", nx)
    theta = ca.SX.sym("theta", ntheta)
    x_next, u = step(x, theta)
    one = ca.Function("one", [x, theta], [x_next, x, u, monitor(x, u, theta)])
    if steps <= unroll_limit:
        xk, cols_x, cols_u, cols_m = x, [], [], []
        for _ in range(steps):
            xk, xs_, us_, ms_ = one(xk, theta)
            cols_x.append(xs_)
            cols_u.append(us_)
            cols_m.append(ms_)
        outputs = [ca.horzcat(*cols_x), ca.horzcat(*cols_u), ca.horzcat(*cols_m), xk]
        function = ca.Function(
            "closed_loop", [x, theta], outputs, ["x0", "theta"], ["X", "TAU", "MON", "x_end"]
        )
    else:
        acc = one.mapaccum("acc", steps)
        x0, th = ca.MX.sym("x0", nx), ca.MX.sym("theta", ntheta)
        X_next, X, U, M = acc(x0, th)
        function = ca.Function(
            "closed_loop",
            [x0, th],
            [X, U, M, X_next[:, -1]],
            ["x0", "theta"],
            ["X", "TAU", "MON", "x_end"],
        )
    loop = ClosedLoop(
        function=function, dt=float(dt), steps=int(steps), monitor_names=monitor_names
    )
    loop._fast  # noqa: B018  (native code now, part of building the loop: never inside a timed run)
    return loop
