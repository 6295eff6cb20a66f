"""A solved IWP plan (:class:`IWPPlan`): its node samples and the plan between the nodes.

The planner (:class:`~switchpot.nmpc.planners.WheeledPendulumPlanner`) returns one per solve; the
tracking controller, the receding-horizon loop and the figures read it. :meth:`IWPPlan.dense`
evaluates the band-limited plan at any time (exact sinc integrals of the pseudo-inputs),
:meth:`IWPPlan.dense_torque` and :meth:`IWPPlan.peak` what it asks of the motors between the
nodes. Apart from the planner: using a plan needs no NLP.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from switchpot.errors import ProblemDefinitionError, shown
from switchpot.nmpc.dense import refined_max
from switchpot.nmpc.problems import IWP_STATE, WheeledPendulumMaps
from switchpot.nmpc.sinc import SincGrid
from switchpot.nmpc.transcription import SolveResult


@dataclasses.dataclass(frozen=True)
class IWPPlan:
    """A solved IWP plan: node samples, the solver report and dense evaluation.

    Attributes
    ----------
    result : SolveResult
        IPOPT's report and the node samples.
    grid : SincGrid
        The plan's grid; ``t_start`` shifts it to absolute time.
    t_start : float
        Absolute time of node 0 [s].
    start : numpy.ndarray
        Start state ``x0`` (7,) in :data:`IWP_STATE` order.
    goal : tuple of float
        Absolute goal ``(xg, yg)`` [m].
    nodes : dict of str to numpy.ndarray
        Node samples of every IWP signal (the 7 states, ``thetaddot``, ``alphaddot``, ``vdot``,
        ``tau_r``, ``tau_l``), each ``(N + 1,)``.
    maps : WheeledPendulumMaps or None
        The planner's model maps (torques between the nodes).
    start_tails : dict of str to numpy.ndarray
        ``v, xo, yo`` -> value, slope and curvature ``(c0, c1, c2)`` of the continuation of their
        integrands (``vdot``, ``v cos(theta)``, ``v sin(theta)``) before the start, when the
        planner integrates with start tails (``IWPPlanParameters.start_tails``); empty: zero
        samples before the start (:func:`~switchpot.nmpc.sinc.start_tail_matrix`).
    """

    result: SolveResult
    grid: SincGrid
    t_start: float
    start: np.ndarray
    goal: tuple[float, float]
    nodes: dict[str, np.ndarray]
    maps: WheeledPendulumMaps | None = dataclasses.field(default=None, repr=False, compare=False)
    start_tails: dict[str, np.ndarray] = dataclasses.field(default_factory=dict, repr=False)

    @property
    def success(self) -> bool:
        """Whether IPOPT reported a usable solution
        (:data:`switchpot.nmpc.transcription.SUCCESS_STATUSES`)."""
        return self.result.success

    @property
    def t_end(self) -> float:
        """Absolute time of the last node [s]."""
        return self.t_start + self.grid.horizon

    def dense(self, times: np.ndarray) -> dict[str, np.ndarray]:
        """The planned trajectory at absolute ``times`` (band-limited between the nodes).

        Chain states are the exact sinc integrals of the pseudo-inputs; ``v`` integrates the
        interpolated ``vdot`` samples; ``xo, yo`` integrate the interpolated ``v cos(theta),
        v sin(theta)`` samples (each with its start tail, as the NLP does). Outside
        ``[t_start, t_end]`` the plan holds its end (at rest) or start values, which is what the
        lower-level controller is given.

        Parameters
        ----------
        times : array_like
            ``(m,)`` absolute times [s].

        Returns
        -------
        dict of str to numpy.ndarray
            The 7 states and ``thetaddot``, ``alphaddot`` [rad/s^2], each ``(m,)``.
        """
        t = np.atleast_1d(np.asarray(times, dtype=float)) - self.t_start
        tau = np.clip(t, 0.0, self.grid.horizon)
        g = SincGrid(self.grid.N, self.grid.T)
        S, I1, I2 = g.interpolation(tau), g.integration(tau, 1), g.integration(tau, 2)
        n, x0 = self.nodes, self.start
        # the integrands' start tails, as in the NLP's dynamics and quadratures (zero if none)
        tail = {name: np.zeros(tau.size) for name in ("v", "xo", "yo")}
        if self.start_tails:
            J = g.start_tail(tau, 1)
            tail = {name: J @ self.start_tails[name] for name in tail}
        out = {
            "theta": x0[2] + x0[6] * tau + I2 @ n["thetaddot"],
            "thetadot": x0[6] + I1 @ n["thetaddot"],
            "thetaddot": S @ n["thetaddot"],
            "alpha": x0[3] + x0[4] * tau + I2 @ n["alphaddot"],
            "alphadot": x0[4] + I1 @ n["alphaddot"],
            "alphaddot": S @ n["alphaddot"],
            "v": x0[5] + I1 @ n["vdot"] + tail["v"],
            "xo": x0[0] + I1 @ (n["v"] * np.cos(n["theta"])) + tail["xo"],
            "yo": x0[1] + I1 @ (n["v"] * np.sin(n["theta"])) + tail["yo"],
        }
        # outside the horizon: accelerations zero (held at rest / not started); the positions
        # were already frozen by clipping the time
        outside = (t < 0.0) | (t > self.grid.horizon)
        for name in ("thetaddot", "alphaddot"):
            out[name] = np.where(outside, 0.0, out[name])
        return out

    def dense_torque(self, times: np.ndarray) -> np.ndarray:
        """Planned motor torques ``(m, 2)`` [N m] at absolute ``times``, through the inverse
        feedback of the planner's model (between the nodes they may exceed the bound, which is
        enforced at the nodes and check points only: the "short wiggle" of Fig. 6.5)."""
        if self.maps is None:
            raise ProblemDefinitionError("this plan carries no model maps to compute torques.")
        d = self.dense(times)
        X = np.vstack([d[name] for name in IWP_STATE])
        W = np.vstack([d["thetaddot"], d["alphaddot"]])
        return np.array(self.maps.torque.map(X.shape[1])(X, W)).T

    def peak(
        self, signal: str = "torque_norm", points_per_interval: int = 40, refine: int = 8
    ) -> tuple[float, float]:
        """Largest ``|signal|`` on the whole plan and when it occurs.

        Evaluated on a uniform grid of ``points_per_interval`` points per node interval, then
        refined by a bounded scalar search around the ``refine`` largest grid maxima
        (:func:`switchpot.nmpc.dense.refined_max`), so the result does not depend on the grid
        hitting the peak (or on it containing the nodes and check points, where the bounds are
        enforced).

        Parameters
        ----------
        signal : str, optional
            ``"torque_norm"`` (``sqrt(tau_r^2 + tau_l^2)`` [N m]) or a key of :meth:`dense`
            (e.g. ``"alpha"`` [rad]).
        points_per_interval : int, optional
            Grid density, ``>= 2``.
        refine : int, optional
            Number of grid maxima refined (0: grid only).

        Returns
        -------
        tuple of float
            ``(max |signal|, absolute time [s])``.

        Raises
        ------
        ProblemDefinitionError
            Unknown signal or bad grid density.
        """

        def value(times: np.ndarray) -> np.ndarray:
            if signal == "torque_norm":
                return np.hypot(*self.dense_torque(times).T)
            d = self.dense(times)
            if signal not in d:
                raise ProblemDefinitionError(
                    f"unknown signal {shown(signal)}; use 'torque_norm' or one of {sorted(d)}."
                )
            return np.abs(d[signal])

        return refined_max(
            value, self.t_start, self.grid.horizon, self.grid.N, points_per_interval, refine
        )

    def state_at(self, t: float) -> np.ndarray:
        """Planned state (7,) at absolute time ``t`` in :data:`IWP_STATE` order."""
        d = self.dense(np.array([t]))
        return np.array([d[name][0] for name in IWP_STATE])

    def inputs_at(self, t: float) -> np.ndarray:
        """Planned pseudo-inputs ``[thetaddot, alphaddot]`` at absolute time ``t`` [rad/s^2]."""
        d = self.dense(np.array([t]))
        return np.array([d["thetaddot"][0], d["alphaddot"][0]])

    def summary(self) -> dict[str, object]:
        """JSON-able summary: solver report, end point, final heading, pitch and torque."""
        n = self.nodes
        tau = np.hypot(n["tau_r"], n["tau_l"])
        return {
            **self.result.summary(),
            "t_start": self.t_start,
            "horizon_s": self.grid.horizon,
            "goal": list(self.goal),
            "end_point": [float(n["xo"][-1]), float(n["yo"][-1])],
            "final_theta": float(n["theta"][-1]),
            "max_abs_alpha": float(np.abs(n["alpha"]).max()),
            "max_abs_v": float(np.abs(n["v"]).max()),
            "max_torque_Nm": float(np.abs(np.r_[n["tau_r"], n["tau_l"]]).max()),
            "max_torque_norm_Nm": float(tau.max()),
        }
