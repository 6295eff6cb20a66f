"""Tracking a sinc plan with the linear lower-level controller (Remark 6.1, Fig. 6.6).

The fast subsystem ``(theta, alpha)`` is feedback-linearised by the inverse feedback of
:class:`~switchpot.nmpc.problems.WheeledPendulumMaps` (the controller's *nominal* model), and each
of the
two double integrators is driven by feed-forward plus PD on the planned reference,

    w_theta = thetaddot_r + kv (thetadot_r - thetadot) + kp (theta_r - theta),
    w_alpha = alphaddot_r + kv (alphadot_r - alphadot) + kp (alpha_r - alpha),

with Table 6.1's ``kp = 828.42 1/s^2``, ``kv = 46.052 1/s`` (poles ``-23.0 +- 17.3 j``, a time
constant of 43 ms, well below ``T / 4 = 125 ms``). ``v, xo, yo`` are not controlled: they follow
from the dynamics, which is why the plan must be dynamically consistent. The plant may differ
from the controller's model (``compiled.parametric["dynamics"]`` with other parameters).

The simulation runs inside one compiled CasADi function per chunk of steps (classical RK4
``mapaccum``); Python only prepares the reference samples at the RK4 stage times (vectorised
sinc weights, no per-step loop).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping

import casadi as ca
import numpy as np

from switchpot import codegen
from switchpot.errors import ProblemDefinitionError
from switchpot.nmpc.plan import IWPPlan
from switchpot.nmpc.problems import IWP_STATE, WheeledPendulumMaps, default_wheeled_pendulum

#: Reference rows handed to the controller, per stage time.
REFERENCE = ("theta", "thetadot", "thetaddot", "alpha", "alphadot", "alphaddot")

ReferenceFunction = Callable[[np.ndarray], Mapping[str, np.ndarray]]


@dataclasses.dataclass(frozen=True)
class TrackingGains:
    """Lower-level PD gains on ``theta`` and ``alpha`` (Remark 6.1, Table 6.1).

    Attributes
    ----------
    kp : float
        Position gain [1/s^2].
    kv : float
        Velocity gain [1/s].
    feedforward : bool
        Add the planned accelerations (the plan's pseudo-inputs); without it the loop is the
        pure regulator (4.49) applied to a moving reference.
    """

    kp: float = 828.42
    kv: float = 46.052
    feedforward: bool = True

    def __post_init__(self) -> None:
        if not (self.kp > 0 and self.kv > 0):
            raise ProblemDefinitionError("kp and kv must be positive for a stable tracking loop.")


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """A simulated closed-loop trajectory.

    Attributes
    ----------
    t : numpy.ndarray
        Times [s], shape ``(n + 1,)``.
    x : numpy.ndarray
        States, shape ``(n + 1, 7)`` in :data:`~switchpot.nmpc.problems.IWP_STATE` order.
    tau : numpy.ndarray
        Motor torques applied at the start of each step [N m], shape ``(n, 2)``.
    """

    t: np.ndarray
    x: np.ndarray
    tau: np.ndarray

    def state(self, name: str) -> np.ndarray:
        """One state's time series, shape ``(n + 1,)``."""
        return self.x[:, IWP_STATE.index(name)]

    def concatenate(self, other: Trajectory) -> Trajectory:
        """This trajectory followed by ``other`` (which must start where this one ends)."""
        return Trajectory(
            t=np.concatenate([self.t, other.t[1:]]),
            x=np.vstack([self.x, other.x[1:]]),
            tau=np.vstack([self.tau, other.tau]),
        )


class TrackingSimulator:
    """Compiled RK4 closed loop: the IWP plant under the lower-level controller.

    Parameters
    ----------
    compiled : codegen.CompiledModel
        The controller's nominal model (its default parameters); the plant uses the same
        model's ``parametric["dynamics"]`` with ``plant_parameters``.
    gains : TrackingGains, optional
        Lower-level gains; default Table 6.1.
    dt : float, optional
        RK4 step [s] (default 5 ms: the closed-loop poles have ``|lambda| dt = 0.14``).
    plant_parameters : numpy.ndarray, optional
        Plant parameter vector (``compiled.parameter_vector(**overrides)``); default nominal.
    """

    def __init__(
        self,
        compiled: codegen.CompiledModel,
        gains: TrackingGains | None = None,
        dt: float = 0.005,
        plant_parameters: np.ndarray | None = None,
    ) -> None:
        if not dt > 0:
            raise ProblemDefinitionError(f"dt = {dt} must be positive.")
        self.compiled = compiled
        self.gains = gains or TrackingGains()
        self.dt = float(dt)
        p = compiled.parameter_values if plant_parameters is None else plant_parameters
        self.plant_parameters = np.asarray(p, dtype=float).reshape(-1)
        if self.plant_parameters.size != len(compiled.parameter_names):
            raise ProblemDefinitionError(
                f"plant_parameters must have {len(compiled.parameter_names)} entries "
                f"{compiled.parameter_names}."
            )
        self.maps = WheeledPendulumMaps(compiled)
        self._step = self._build_step()
        self._chunks: dict[int, ca.Function] = {}

    def _build_step(self) -> ca.Function:
        x = ca.SX.sym("x", 7)
        ref = ca.SX.sym("ref", 6, 3)  # REFERENCE rows at stage times t, t + h/2, t + h
        p = ca.SX.sym("p", self.plant_parameters.size)
        g, h = self.gains, self.dt
        i_th, i_thd = IWP_STATE.index("theta"), IWP_STATE.index("thetadot")
        i_al, i_ald = IWP_STATE.index("alpha"), IWP_STATE.index("alphadot")
        ff = 1.0 if g.feedforward else 0.0
        plant = self.compiled.parametric["dynamics"]

        def torque(xs: ca.SX, r: ca.SX) -> ca.SX:
            w_theta = ff * r[2] + g.kv * (r[1] - xs[i_thd]) + g.kp * (r[0] - xs[i_th])
            w_alpha = ff * r[5] + g.kv * (r[4] - xs[i_ald]) + g.kp * (r[3] - xs[i_al])
            return self.maps.torque(xs, ca.vertcat(w_theta, w_alpha))

        def f(xs: ca.SX, r: ca.SX) -> ca.SX:
            return plant(xs, torque(xs, r), p)

        k1 = f(x, ref[:, 0])
        k2 = f(x + h / 2 * k1, ref[:, 1])
        k3 = f(x + h / 2 * k2, ref[:, 1])
        k4 = f(x + h * k3, ref[:, 2])
        x_next = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return ca.Function(
            "iwp_tracking_step", [x, ca.vec(ref), p], [x_next, torque(x, ref[:, 0])]
        )

    def _chunk(self, n: int) -> ca.Function:
        """``n`` RK4 steps as one compiled function (built once per length)."""
        if n not in self._chunks:
            self._chunks[n] = self._step.mapaccum(n)
        return self._chunks[n]

    def simulate(
        self, x0: np.ndarray, reference: ReferenceFunction, t0: float, duration: float
    ) -> Trajectory:
        """Simulate ``duration`` seconds from ``x0`` at time ``t0``.

        Parameters
        ----------
        x0 : array_like
            Initial state (7,).
        reference : callable
            ``times (m,) -> {name: (m,)}`` with the :data:`REFERENCE` names, e.g.
            :meth:`~switchpot.nmpc.plan.IWPPlan.dense`.
        t0 : float
            Start time [s].
        duration : float
            Length [s], rounded to a whole number of steps (at least one).

        Returns
        -------
        Trajectory
        """
        n = max(1, int(round(duration / self.dt)))
        t = t0 + self.dt * np.arange(n + 1)
        stage = np.concatenate([t[:-1], t[:-1] + self.dt / 2, t[1:]])
        r = reference(stage)
        R = np.vstack([np.asarray(r[name], dtype=float) for name in REFERENCE])  # (6, 3n)
        # column layout of vec(ref) per step: stage-major, then the 6 reference rows
        R = R.reshape(6, 3, n).transpose(1, 0, 2).reshape(18, n)
        X, tau = self._chunk(n)(np.asarray(x0, dtype=float), R, self.plant_parameters)
        X = np.hstack([np.asarray(x0, dtype=float).reshape(7, 1), np.array(X)])
        return Trajectory(t=t, x=X.T, tau=np.array(tau).T)


def hold_reference(theta: float) -> ReferenceFunction:
    """Reference of a vehicle kept at rest, upright, heading ``theta`` [rad]."""

    def reference(times: np.ndarray) -> dict[str, np.ndarray]:
        z = np.zeros_like(np.asarray(times, dtype=float))
        return {
            "theta": z + theta,
            "thetadot": z,
            "thetaddot": z,
            "alpha": z,
            "alphadot": z,
            "alphaddot": z,
        }

    return reference


@dataclasses.dataclass(frozen=True)
class TrackingResult:
    """A plan followed by the simulated closed loop.

    Attributes
    ----------
    plan : IWPPlan
        The reference.
    trajectory : Trajectory
        Simulated plant.
    errors : dict of str to numpy.ndarray
        Simulated minus planned ``xo, yo, theta, alpha, v`` at ``trajectory.t``.
    """

    plan: IWPPlan
    trajectory: Trajectory
    errors: dict[str, np.ndarray]

    def summary(self) -> dict[str, float]:
        """Largest absolute errors (JSON-able), and the same over the first 80 % of the plan
        (Fig. 6.6: the Cartesian error grows towards the end, which MPC discards)."""
        t = self.trajectory.t
        early = t <= self.plan.t_start + 0.8 * self.plan.grid.horizon
        out: dict[str, float] = {}
        for name, e in self.errors.items():
            out[f"max_abs_{name}_error"] = float(np.abs(e).max())
            out[f"max_abs_{name}_error_first80"] = float(np.abs(e[early]).max())
        x = self.trajectory.x
        out["final_position_error_m"] = float(
            np.hypot(x[-1, 0] - self.plan.nodes["xo"][-1], x[-1, 1] - self.plan.nodes["yo"][-1])
        )
        out["max_abs_alpha_rad"] = float(np.abs(self.trajectory.state("alpha")).max())
        out["max_torque_norm_Nm"] = float(np.hypot(*self.trajectory.tau.T).max())
        return out


def track_plan(
    plan: IWPPlan,
    simulator: TrackingSimulator | None = None,
    *,
    extra_time: float = 0.0,
) -> TrackingResult:
    """Simulate the plant following ``plan`` from the plan's start state (Fig. 6.6).

    Parameters
    ----------
    plan : IWPPlan
        A plan (usually successful).
    simulator : TrackingSimulator, optional
        Default: nominal plant, Table 6.1 gains.
    extra_time : float, optional
        Keep simulating after the plan's end (reference held at rest) [s].

    Returns
    -------
    TrackingResult
    """
    sim = simulator or TrackingSimulator(default_wheeled_pendulum())
    traj = sim.simulate(plan.start, plan.dense, plan.t_start, plan.grid.horizon + extra_time)
    planned = plan.dense(traj.t)
    errors = {
        name: traj.state(name) - planned[name] for name in ("xo", "yo", "theta", "alpha", "v")
    }
    return TrackingResult(plan=plan, trajectory=traj, errors=errors)

