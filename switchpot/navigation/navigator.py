"""Switching navigation of any planar vehicle (Alg. 3.5.1, SPEC section 3): :class:`Navigator`.

The robot is always inside a bubble of fixed radius ``Ro = sigma_o Ri`` (or, with
``NavigationSettings(bubble_size="adaptive")``, of one of a few radii up to ``Ro``, each with
its own ``chi_m``) and runs controller B (or A in the goal bubble) of
:mod:`switchpot.navigation.controller`, built for its
:class:`~switchpot.navigation.vehicle.PlanarVehicle` (any compiled, fully actuated reduced model
with a planar position and a heading), with a gain ``Kp`` from the certified interval of
:mod:`switchpot.bounds`. Every decision period ``Delta Ts`` it

1. ``FindFreeBubble``: proposes the obstacle-free bubble of radius ``Ro`` centred within
   ``xi_m = sigma_s (sigma_o - 1) Ri`` of the robot that is closest to the *target* (the parent,
   in the plan, of the plan bubble enclosing the current bubble's centre; Fig. 3.5), with its X
   axis pointing at the target (adaptive: the largest size free at the centre, within that
   size's step ``sigma_s R_k``, see :meth:`Navigator.find_sized_bubble`);
2. ``CheckDynamicFeasibility``: (2.24), (2.34) and (2.46) for the robot's state in that bubble;
3. ``SwitchTo`` it with a feasible ``Kp`` if so, otherwise keeps the current bubble, whose
   Lyapunov function keeps decreasing (damping slows the robot until a switch is feasible);
4. ``HandleLastBubble``: in the bubble centred at the goal, controller A until
   ``rho < delta Ri``, then controller B in a bubble of radius ``(1 + delta) Ri`` whose X axis
   is the goal heading, as soon as that is feasible.

A start too fast for its first bubble is refused, or, with
``NavigationSettings(fast_start="brake")``, braked first (Remark 2.2,
:mod:`~switchpot.navigation.braking`): one decision period of the torque-bounded brake at a
time, until ``CheckDynamicFeasibility`` certifies the first bubble at the robot's position then.

Between decisions the closed loop runs inside one compiled CasADi function
(:func:`switchpot.simulate.closed_loop`). The run returns the trajectory and a
:class:`~switchpot.navigation.certificate.Certificate` of every bound.

This module holds the switching loop (:class:`Navigator`: its decisions and the run); the
bubble procedures it calls are functions of :mod:`~switchpot.navigation.bubbles`, its plan comes
from :mod:`~switchpot.navigation.planning` (with :class:`NavigationError`), and its settings,
certificate and results are in :mod:`~switchpot.navigation.settings`,
:mod:`~switchpot.navigation.certificate` and :mod:`~switchpot.navigation.results`. The unicycle's
navigator of Ch. 3 is this one with the unicycle
(:class:`switchpot.vehicles.unicycle.UnicycleNavigator`).
"""

from __future__ import annotations

import collections
import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from typing import Literal

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from switchpot.control import BubbleFrame
from switchpot.errors import shown
from switchpot.geometry import Scene
from switchpot.navigation import braking, bubbles, native
from switchpot.navigation.certificate import Certificate
from switchpot.navigation.controller import bubble_controller
from switchpot.navigation.parameters import UNICYCLE_CONTROL_TABLE_3_1, BubbleControlParameters
from switchpot.navigation.planning import NavigationError, plan_route
from switchpot.navigation.results import NavigationResult, Segment
from switchpot.navigation.settings import NavigationSettings
from switchpot.navigation.vehicle import PlanarVehicle
from switchpot.planner import BubbleChain
from switchpot.potentials import wrap_angle
from switchpot.simulate import ClosedLoop, FastFunction, SimulationError, closed_loop

__all__ = ["Feasibility", "NavigationError", "Navigator"]

#: ``(x, bubble, kind) -> gain or None``: the feasibility test of a prospective bubble.
Feasibility = Callable[[np.ndarray, BubbleFrame, str], float | None]


class Navigator:
    """Alg. 3.5.1 for a planar vehicle among known obstacles.

    Parameters
    ----------
    vehicle : PlanarVehicle
        The compiled model with its layout and radius
        (:func:`~switchpot.navigation.vehicle.planar_vehicle`).
    scene : Scene
        2-D obstacles.
    parameters : BubbleControlParameters, optional
        Table 3.1 by default; its ``Ri`` is replaced by the vehicle's radius.
    settings : NavigationSettings, optional
    """

    def __init__(
        self,
        vehicle: PlanarVehicle,
        scene: Scene,
        parameters: BubbleControlParameters = UNICYCLE_CONTROL_TABLE_3_1,
        settings: NavigationSettings | None = None,
    ) -> None:
        if scene.dim != 2:
            raise NavigationError(
                f"the {vehicle.name} navigates in the plane; the scene is {scene.dim}-D."
            )
        if parameters.Ri != vehicle.radius:
            parameters = dataclasses.replace(parameters, Ri=vehicle.radius)
        self.vehicle = vehicle
        self.model = vehicle.model
        self.scene = scene
        self.parameters = parameters
        self.settings = settings or NavigationSettings()
        self.controllers = {k: bubble_controller(k, vehicle, parameters) for k in ("A", "B")}
        # where the position and heading sit in the state (a slice, x[:2], for the unicycle)
        px, py = vehicle.layout.position
        self._h = vehicle.layout.heading
        self._pos: slice | None = (
            slice(px, px + 2) if py == px + 1 and not vehicle.offset else None
        )
        # |B|_m is a bound over the vehicle's configurations and chi_m depends only on the
        # controller and R: compute them once, not at every decision
        self._B_norm = self.controllers["B"].B_norm
        self._chi_m: dict[tuple[str, float], float] = {}
        self._lyapunov = {k: FastFunction(c.lyapunov) for k, c in self.controllers.items()}
        self._loops: dict[str, ClosedLoop] = {}
        self._radii = bubbles.bubble_radii(parameters, self.settings)
        self._steps = tuple(self.step_limit(R) for R in self._radii)
        # (plan, x, y, target) of the last target(): it changes only when the bubble does
        self._last_target: tuple | None = None
        # (plan, scene, goal x, goal y, native.Decision or None) of the last run decision
        self._last_decision: tuple | None = None
        self._native_lyapunov: dict[str, ca.Function] = {}

    @property
    def bubble_radii(self) -> tuple[float, ...]:
        """Free radii ``R_k`` (robot-centre radii, workspace radius ``Ri + R_k``) a travelling
        bubble may have, largest first: ``(R,)`` with ``bubble_size="fixed"``."""
        return self._radii

    @property
    def min_bubble_radius(self) -> float:
        """Workspace radius of the smallest travelling bubble, ``Ri + min R_k`` [m] (``Ro``
        with ``bubble_size="fixed"``): the clearance the start, the goal and every bubble of a
        ``plan_for="bubble"`` plan need."""
        return bubbles.min_bubble_radius(self.parameters, self._radii)

    def step_limit(self, R: float) -> float:
        """Largest step of a new bubble's centre from the robot for a bubble of free radius
        ``R``, ``sigma_s R`` [m] (:func:`~switchpot.navigation.bubbles.step_limit`)."""
        return bubbles.step_limit(self.parameters, R)

    def prepare(self) -> None:
        """Compile both closed loops and compute ``chi_m`` for the run and last bubbles (done
        once, before a run is timed; the first time about 0.5 s, and an adaptive navigator
        adds about 0.4 s per extra bubble radius; later runs load every ``chi_m`` from the
        cache: :func:`switchpot.bounds.maximise`)."""
        for kind in ("A", "B"):
            self.loop(kind)
        # the compiled bubble search and, for the decisions in C, the Lyapunov functions as
        # native code: compiled once per machine, never inside a timed run
        if native.kernel(self.scene) is not None and not self._native_lyapunov:
            from switchpot.codegen.native import native as native_code

            for kind in ("B", "A"):
                self._native_lyapunov[kind] = native_code(self.controllers[kind].lyapunov)
        needed = [
            ("B", self.parameters.R),
            ("A", self.parameters.R),
            (self._final_kind, self.parameters.R_last),
        ]
        needed += [(kind, R) for R in self._radii[1:] for kind in ("B", "A")]
        for kind, R in needed:
            if (kind, R) not in self._chi_m:
                self._chi_m[(kind, R)] = self.controllers[kind].chi_m(R)

    # -- compiled loops ---------------------------------------------------------------------
    def loop(self, kind: str) -> ClosedLoop:
        """The compiled closed loop of controller ``kind`` over one decision period."""
        if kind not in self._loops:
            controller = self.controllers[kind]
            x, u = ca.SX.sym("x", self.model.nx), ca.SX.sym("u", self.model.nu)
            theta = ca.SX.sym("theta", controller.law.size1_in(1))
            V, _, U_KE = controller.lyapunov(x, theta)
            monitor = ca.Function("monitor", [x, u, theta], [ca.vertcat(ca.norm_2(u), U_KE, V)])
            self._loops[kind] = closed_loop(
                self.model.dynamics,
                controller.law,
                self.settings.dt,
                self.settings.steps,
                monitor,
                ("tau_norm", "U_KE", "V"),
            )
        return self._loops[kind]

    def energies(self, kind: str, x: np.ndarray, params: np.ndarray) -> list[np.ndarray]:
        """Controller ``kind``'s Lyapunov function and its parts at state ``x``, by a fast call of
        its compiled :attr:`~switchpot.navigation.controller.BubbleController.lyapunov`.

        Parameters
        ----------
        kind : {"A", "B"}
        x : numpy.ndarray, shape (nx,)
            The state ``[q; nu]`` (unicycle ``[xc, yc, theta, v, thetadot]``).
        params : numpy.ndarray
            The controller's parameters, ``controllers[kind].params(Kp, bubble)``.

        Returns
        -------
        list of numpy.ndarray, each shape (1, 1)
            ``V`` [J], ``U_Sigma`` and ``U_KE`` [J].
        """
        return self._lyapunov[kind](x, params)

    # -- Alg. 3.5.1 procedures ----------------------------------------------------------------
    @property
    def xi_m(self) -> float:
        """Largest step of a new full-size bubble's centre from the robot, ``sigma_s (sigma_o -
        1) Ri`` (a smaller adaptive bubble's is :meth:`step_limit`)."""
        return self.parameters.xi_m

    def find_free_bubble(
        self, position: ArrayLike, target: ArrayLike, *, scene: Scene | None = None
    ) -> np.ndarray | None:
        """``FindFreeBubble``: the free bubble centre within ``xi_m`` of ``position`` closest to
        ``target`` (``None`` if no sampled centre is free), for the full-size bubble ``Ro`` and
        the settings' sampling (:func:`~switchpot.navigation.bubbles.find_free_bubble`).

        Parameters
        ----------
        position : array_like, shape (2,)
            Robot centre [m].
        target : array_like, shape (2,)
            Target bubble centre [m].
        scene : Scene, optional
            Obstacles the bubble must not intersect; default the navigator's known scene. The
            experiment loop (:mod:`switchpot.vehicles.unicycle.experiment`) passes the known
            scene extended with the obstacles its range sensors see.

        Returns
        -------
        numpy.ndarray or None
            Shape ``(2,)``.
        """
        s = self.settings
        return bubbles.find_free_bubble(
            self.scene if scene is None else scene,
            position,
            target,
            radius=self.parameters.Ro,
            step=self.xi_m,
            directions=s.directions,
            radial_steps=s.radial_steps,
        )

    def find_sized_bubble(
        self, position: ArrayLike, target: ArrayLike, *, scene: Scene | None = None
    ) -> tuple[np.ndarray, float] | None:
        """``FindFreeBubble`` with the bubble's size: a free centre and its free radius ``R``.

        With ``bubble_size="fixed"`` this is :meth:`find_free_bubble` with ``R = Ro - Ri``.
        With "adaptive" it searches every size of :attr:`bubble_radii` within its
        :meth:`step_limit` (:func:`~switchpot.navigation.bubbles.find_sized_bubble`,
        with ``settings.bubble_preference``).

        Parameters
        ----------
        position : array_like, shape (2,)
            Robot centre [m].
        target : array_like, shape (2,)
            Target bubble centre [m].
        scene : Scene, optional
            As in :meth:`find_free_bubble`.

        Returns
        -------
        tuple of (numpy.ndarray, float) or None
            The centre, shape ``(2,)``, and the free radius ``R`` [m] (workspace radius
            ``Ri + R``: the bubble with that radius is obstacle-free), or ``None`` when no
            sampled centre is free for any size.
        """
        p, s = self.parameters, self.settings
        if s.bubble_size == "fixed":
            centre = self.find_free_bubble(position, target, scene=scene)
            return None if centre is None else (centre, p.R)
        return bubbles.find_sized_bubble(
            self.scene if scene is None else scene,
            position,
            target,
            Ri=p.Ri,
            radii=self._radii,
            steps=self._steps,
            directions=s.directions,
            radial_steps=s.radial_steps,
            preference=s.bubble_preference,
        )

    def largest_free_radius(self, centre: ArrayLike, scene: Scene | None = None) -> float | None:
        """The largest of :attr:`bubble_radii` whose bubble centred at ``centre`` is free
        (``None`` if none is; :func:`~switchpot.navigation.bubbles.largest_free_radius`).

        Parameters
        ----------
        centre : array_like, shape (2,)
            [m].
        scene : Scene, optional
            Default the navigator's known scene.

        Returns
        -------
        float or None
            Free radius ``R`` [m].
        """
        scene = self.scene if scene is None else scene
        return bubbles.largest_free_radius(scene, centre, Ri=self.parameters.Ri, radii=self._radii)

    def check_dynamic_feasibility(
        self, x: np.ndarray, bubble: BubbleFrame, kind: str, *, margin: float = 0.0
    ) -> float | None:
        """``CheckDynamicFeasibility``: a certified ``Kp`` for state ``x`` in ``bubble`` under
        controller ``kind``, or ``None`` when (2.24), (2.34) or (2.46) fails
        (:func:`~switchpot.navigation.bubbles.certified_gain` with this controller's
        ``U_Sigma(q0)``, ``U_KE(nu0)`` and ``chi_m``).

        Parameters
        ----------
        x : numpy.ndarray, shape (nx,)
        bubble : BubbleFrame
        kind : {"A", "B"}
        margin : float, optional
            Test the state as if its ``U_Sigma(q0)`` were ``margin`` higher (room for the jumps
            of ``V`` of a sampled loop, see :meth:`switchpot.vehicles.unicycle.experiment.
            Experiment.check_feasibility`); 0 is exactly (2.24), (2.34), (2.46).

        Returns
        -------
        float or None
            ``Kp`` [J] picked at ``settings.kp_fraction`` of the interval.
        """
        controller = self.controllers[kind]
        key = (kind, bubble.R)
        if key not in self._chi_m:
            self._chi_m[key] = controller.chi_m(bubble.R)
        # the energies as floats straight from the compiled function's buffer (energies() would
        # copy its three outputs into arrays first)
        _, U_sigma, U_KE = self._lyapunov[kind].scalars(x, controller.params(0.0, bubble))
        return bubbles.certified_gain(
            U_sigma,
            U_KE,
            self.parameters,
            B_norm=self._B_norm,
            chi_m=self._chi_m[key],
            kp_fraction=self.settings.kp_fraction,
            margin=margin,
        )

    def _point(self, x: np.ndarray) -> np.ndarray:
        """The reference point of state(s) ``x``: a view ``x[..., :2]`` for the unicycle."""
        return x[..., self._pos] if self._pos is not None else self.vehicle.position(x)

    @property
    def _final_kind(self) -> str:
        """The final bubble's controller: B turns to the goal heading, A only holds the goal."""
        return "B" if self.settings.goal_heading == "required" else "A"

    def _heading(self, x: np.ndarray) -> float:
        """The steered heading of state ``x`` (``x[2]`` for the unicycle)."""
        return x[self._h] if not self.vehicle.steering else float(self.vehicle.heading(x))

    def _speeds(self, x: np.ndarray) -> str:
        lay = self.vehicle.layout
        speeds = zip(lay.speeds, x[lay.n :], strict=True)
        return ", ".join(f"{name} = {v:.3f}" for name, v in speeds)

    def _frame(
        self, centre: np.ndarray, axis_towards: np.ndarray, fallback_angle: float, R: float
    ) -> BubbleFrame:
        # in floats: the arrays' subtraction, np.hypot (libm's, not math.hypot's) and atan2
        cx, cy = float(centre[0]), float(centre[1])
        dx, dy = float(axis_towards[0]) - cx, float(axis_towards[1]) - cy
        angle = math.atan2(dy, dx) if np.hypot(dx, dy) > 1e-9 else fallback_angle
        return BubbleFrame(cx, cy, float(wrap_angle(angle)), float(R))

    def target(self, plan: BubbleChain, centre: np.ndarray) -> np.ndarray:
        """The switching target of Fig. 3.5 for a bubble centred at ``centre``: the centre of the
        parent (towards the goal) of the plan bubble nearest the goal that encloses ``centre``
        (:meth:`~switchpot.planner.BubbleChain.enclosing`).

        Parameters
        ----------
        plan : BubbleChain
        centre : numpy.ndarray, shape (2,)
            The current bubble's centre [m].

        Returns
        -------
        numpy.ndarray, shape (2,)
            [m]. The goal bubble's own centre when that is the enclosing one; when ``centre``
            left the plan's union (a detour around a sensed obstacle), the parent of the plan
            bubble whose centre is nearest to it.
        """
        x, y = float(centre[0]), float(centre[1])
        last = self._last_target
        if last is not None and last[0] is plan and last[1] == x and last[2] == y:
            return last[3]
        i = native.enclosing(plan, x, y)  # in C for a 2-D plan (the same comparisons)
        if i is NotImplemented:
            i = plan.enclosing(centre)
        if i is None:
            # the current bubble's centre left the plan's union (a detour around a sensed
            # obstacle): head for the plan bubble nearest to it
            i = int(np.argmin(np.linalg.norm(plan.centres() - centre, axis=1)))
        nxt = plan.bubbles[i].parent
        found = plan.bubbles[nxt if nxt is not None else i].centre
        self._last_target = (plan, x, y, found)
        return found

    def first_segment(
        self, x: np.ndarray, plan: BubbleChain, *, feasibility: Feasibility | None = None
    ) -> Segment:
        """The first bubble of a run: centred on the robot, X axis at the first target, with
        controller B.

        Parameters
        ----------
        x : numpy.ndarray, shape (nx,)
            ``[xc, yc, theta, v, thetadot]`` [m, m, rad, m/s, rad/s].
        plan : BubbleChain
        feasibility : callable, optional
            ``(x, bubble, kind) -> gain or None``; default :meth:`check_dynamic_feasibility`
            (the kinematic navigator passes its geometric check).

        Returns
        -------
        Segment
            Starting at ``t0 = 0``, ``switched=True``.

        Raises
        ------
        NavigationError
            The start state is infeasible in that bubble (too fast).
        """
        bubble, Kp = self._first_bubble(x, plan, feasibility=feasibility)
        if bubble is None:
            centre = np.asarray(self._point(x), dtype=float)
            raise NavigationError(
                f"the start {centre.tolist()} has no free bubble: its clearance is below "
                f"the smallest bubble's radius {self.min_bubble_radius:.3f} m."
            )
        if Kp is None:
            raise NavigationError(
                f"the start state ({self._speeds(x)}) is infeasible for the first bubble "
                "((2.24)/(2.34)/(2.46)); start slower, or brake first "
                '(NavigationSettings(fast_start="brake"), Remark 2.2).'
            )
        return Segment(0.0, "B", bubble, Kp, "run", True)

    def _first_bubble(
        self, x: np.ndarray, plan: BubbleChain, *, feasibility: Feasibility | None = None
    ) -> tuple[BubbleFrame | None, float | None]:
        """The first bubble for state ``x`` (centred on the robot, X axis at the first target,
        controller B) and its certified gain: ``(None, None)`` when no bubble centred there is
        free (adaptive sizes), ``(bubble, None)`` when the state is infeasible in it."""
        feasibility = self.check_dynamic_feasibility if feasibility is None else feasibility
        centre = np.asarray(self._point(x), dtype=float).copy()
        target = self.target(plan, centre)
        R = self.parameters.R
        if self.settings.bubble_size == "adaptive":
            R = self.largest_free_radius(centre)
            if R is None:
                return None, None
        bubble = self._frame(centre, target, self._heading(x), R)
        return bubble, feasibility(x, bubble, "B")

    def decide(
        self,
        current: Segment,
        x: np.ndarray,
        t: float,
        plan: BubbleChain,
        goal: np.ndarray,
        *,
        scene: Scene | None = None,
        feasibility: Feasibility | None = None,
        bubble_axis: Literal["target", "step"] | None = None,
    ) -> Segment | None:
        """One decision of Alg. 3.5.1 (``FindFreeBubble``, ``CheckDynamicFeasibility``,
        ``SwitchTo``, ``HandleLastBubble``) for state ``x`` at time ``t``.

        The navigator keeps no per-run state (it all lives in ``current``), so one instance can
        serve several robots stepped in lock-step. In mode "run", with ``scene``,
        ``feasibility`` and ``bubble_axis`` left at their defaults, the decision runs in
        compiled C (:class:`~switchpot.navigation.native.Decision`: the same doubles); passing
        any of them takes the Python decision.

        Parameters
        ----------
        current : Segment
            The segment that has just run.
        x : numpy.ndarray, shape (nx,)
            State now, ``[xc, yc, theta, v, thetadot]``.
        t : float
            Time now [s] (the new segment's ``t0``).
        plan : BubbleChain
        goal : numpy.ndarray, shape (3,)
            ``[x, y, theta]`` [m, m, rad].
        scene : Scene, optional
            Obstacles for ``FindFreeBubble`` (default the known scene).
        feasibility : callable, optional
            As in :meth:`first_segment`.
        bubble_axis : {"target", "step"}, optional
            Where a new travelling bubble's X axis points (default ``settings.bubble_axis``):
            at the target (Sec. 3.5.1), or along the step from the robot to the new centre
            (the direction ``v`` of Fig. 3.4). Controller B's equilibria fill its bubble's
            whole Y axis, so after a sideways step (a detour the plan did not foresee) a slow
            robot already sits on it and stalls under "target"; under "step" it drives to the
            new centre. The kinematic navigator and the experiment loop use "step".

        Returns
        -------
        Segment or None
            The segment to run next (``switched=False`` when the bubble is kept), or ``None``
            once the robot has settled in the final bubble (the run is over).
        """
        kind, bubble, Kp, mode = current.kind, current.bubble, current.Kp, current.mode
        if mode == "run" and scene is None and feasibility is None and bubble_axis is None:
            # the whole decision in one C call where it can be (the same doubles)
            fast = self._decision(plan, goal)
            if fast is not None:
                status, out = fast(x, bubble.x, bubble.y)
                if status == native.SWITCH:
                    at_goal = bool(out[6])
                    R_new = self._radii[int(out[4])] if self._adaptive else self.parameters.R
                    new_bubble = BubbleFrame(
                        float(out[1]), float(out[2]), float(out[3]), float(R_new)
                    )
                    return Segment(
                        t, "A" if out[0] else "B", new_bubble, float(out[5]),
                        "goal" if at_goal else "run", True,
                    )
                if status == native.STAY:
                    return Segment(t, kind, bubble, Kp, mode, False)
        feasibility = self.check_dynamic_feasibility if feasibility is None else feasibility
        p, s = self.parameters, self.settings
        bubble_axis = s.bubble_axis if bubble_axis is None else bubble_axis
        switched = False
        here = self._point(x)  # the reference point (a view x[:2] for the unicycle)
        if mode == "run":
            target = self.target(plan, (bubble.x, bubble.y))
            found = self.find_sized_bubble(here, target, scene=scene)
            if found is not None:
                candidate, R_new = found
                # in floats: the arrays' elementwise operations, np.hypot (libm's)
                cx, cy = float(candidate[0]), float(candidate[1])
                sx, sy = cx - float(here[0]), cy - float(here[1])  # the step robot -> centre
                # exact: FindFreeBubble returns the target itself when it is in reach (and
                # np.allclose costs ~40 us, a tenth of a decision)
                at_goal = math.hypot(cx - float(goal[0]), cy - float(goal[1])) <= 1e-12
                new_kind = "A" if at_goal else "B"
                towards = target
                # "step": the X axis continues the step robot -> centre (undefined for a
                # zero step, which keeps the target)
                if bubble_axis == "step" and np.hypot(sx, sy) > 1e-9:
                    towards = (cx + sx, cy + sy)
                new_bubble = self._frame(candidate, towards, self._heading(x), R_new)
                if at_goal:  # A is heading-free; orient its frame along the approach
                    approach = (cx + sx, cy + sy)
                    new_bubble = self._frame(candidate, approach, self._heading(x), R_new)
                new_Kp = feasibility(x, new_bubble, new_kind)
                if new_Kp is not None:
                    kind, bubble, Kp, switched = new_kind, new_bubble, new_Kp, True
                    mode = "goal" if at_goal else "run"
        elif mode == "goal":
            rho = float(np.hypot(float(here[0]) - float(goal[0]), float(here[1]) - float(goal[1])))
            if rho < p.delta * p.Ri:
                final = BubbleFrame(
                    float(goal[0]), float(goal[1]), float(wrap_angle(goal[2])), p.R_last
                )
                final_kind = self._final_kind
                new_Kp = feasibility(x, final, final_kind)
                if new_Kp is not None:
                    kind, bubble, Kp, switched, mode = final_kind, final, new_Kp, True, "final"
            if not switched and s.goal_bubble == "shrink":
                # A's pull near the centre is weak in the full bubble, so the robot would creep
                # into the final bubble and enter it at its edge (where B hardly turns it):
                # move A to the smallest concentric (hence obstacle-free) adaptive bubble that
                # holds the robot at the margin a travelling bubble starts with (eps < sigma_s).
                # Radii only shrink, so this switches at most once per radius.
                for R_k in sorted(self._radii):
                    if R_k >= bubble.R:
                        break
                    if rho < p.sigma_s * R_k:
                        smaller = BubbleFrame(bubble.x, bubble.y, bubble.angle, R_k)
                        new_Kp = feasibility(x, smaller, "A")
                        if new_Kp is not None:
                            bubble, Kp, switched = smaller, new_Kp, True
                            break
        elif mode == "final":
            # The final bubble (R = delta Ri) already holds the centre within delta Ri of
            # the goal; controller B's damping is lowest along the heading, so the robot may
            # shuttle inside it for minutes. Done once the heading has converged.
            heading_error = abs(float(wrap_angle(self._heading(x) - goal[2])))
            if s.goal_heading == "reported":
                # only the position is held: done once the vehicle has come to rest
                if float(np.abs(x[self.vehicle.n :]).max()) < s.settle_speed:
                    return None
            elif abs(self.vehicle.heading_rate(x)) < s.settle_speed and (
                heading_error < s.settle_heading
            ):
                return None
        return Segment(t, kind, bubble, Kp, mode, switched)

    @property
    def _adaptive(self) -> bool:
        return self.settings.bubble_size != "fixed"

    def _decision(self, plan: BubbleChain, goal: np.ndarray) -> native.Decision | None:
        """The C decision for this scene, plan and goal (built once per plan and goal), or
        ``None`` where the Python decision must run."""
        gx, gy = float(goal[0]), float(goal[1])
        last = self._last_decision
        if (
            last is not None
            and last[0] is plan
            and last[1] is self.scene
            and last[2] == gx
            and last[3] == gy
        ):
            return last[4]
        found = self._build_decision(plan, goal)
        self._last_decision = (plan, self.scene, gx, gy, found)
        return found

    def _build_decision(self, plan: BubbleChain, goal: np.ndarray) -> native.Decision | None:
        p, s = self.parameters, self.settings
        # a subclass that changes a step of the decision keeps the Python decision
        own = ("check_dynamic_feasibility", "energies", "find_sized_bubble", "find_free_bubble",
               "target", "_frame", "_heading", "_point", "decide")
        if any(getattr(type(self), name) is not getattr(Navigator, name) for name in own):
            return None
        kernel = native.kernel(self.scene)
        lib = native.library()
        if (
            kernel is None
            or lib is None
            or self._pos is None
            or self.vehicle.steering
            or not 0 < s.kp_fraction < 1
            or set(self._native_lyapunov) != {"B", "A"}
            # the C fills a state of nx and the parameters [Kp, x0, y0, angle, R] (params())
            or any(
                f.nnz_in(0) != self.model.nx or f.nnz_in(1) != 5 or f.n_out() != 3
                for f in self._native_lyapunov.values()
            )
            or plan.centres().ndim != 2
            or plan.centres().shape[1] != 2
            or not (math.isfinite(float(goal[0])) and math.isfinite(float(goal[1])))
        ):
            return None
        entries = [native._casadi_entry(self._native_lyapunov[k]) for k in ("B", "A")]
        if any(e is None for e in entries):
            return None
        fractions = bubbles._grid(s.directions, s.radial_steps)[0]
        if self._adaptive:
            if not 0 < len(self._radii) <= native.MAX_SIZES:
                return None
            entry = kernel._search(p.Ri, self._radii, self._steps, s.directions,
                                   s.radial_steps, s.bubble_preference, fractions)
        else:
            xi = np.linspace(0.0, self.xi_m, s.radial_steps + 1)
            entry = kernel._search(p.Ro, (0.0,), (self.xi_m,), s.directions, s.radial_steps,
                                   0.0, xi)
        chi = [
            [(R, float(v)) for (k, R), v in self._chi_m.items() if k == kind]
            for kind in ("B", "A")
        ]
        px = self._pos.start
        return native.Decision(
            lib, kernel, entry, (self._adaptive, float(p.R), s.bubble_axis == "step"), plan,
            goal, entries, chi, (self.model.nx, px, px + 1, self._h),
            (float(self._B_norm), float(p.U_KE_max), float(p.tau_max), float(s.kp_fraction)),
        )

    # -- the run ------------------------------------------------------------------------------
    def plan(self, start: ArrayLike, goal: ArrayLike) -> BubbleChain:
        """Alg. 1.2.1 from ``start`` to ``goal`` for the robot's bubble (radius ``Ro``; with
        ``bubble_size="adaptive"`` the largest of its sizes that has a path, down to
        :attr:`min_bubble_radius`) or its disc (``Ri``), as ``settings.plan_for`` says
        (:func:`~switchpot.navigation.planning.plan_route`)."""
        return plan_route(
            self.scene, start, goal, self.parameters, self.settings, radii=self._radii
        )

    def run(
        self,
        start: Sequence[float],
        goal: Sequence[float],
        *,
        plan: BubbleChain | None = None,
        progress: bool = False,
    ) -> NavigationResult:
        """Navigate from ``start = [x, y, heading]`` (at rest, the other coordinates at their rest
        values) or a whole state to ``goal = [x, y, heading]``.

        Parameters
        ----------
        start : sequence of float
            Initial pose [m, m, rad], or a whole state ``[q; nu]`` (shape ``(nx,)``).
        goal : sequence of float
            Goal position and heading [m, m, rad].
        plan : BubbleChain, optional
            A plan from :meth:`plan`; computed when omitted.
        progress : bool, optional
            Show a tqdm progress bar over simulated time.

        Returns
        -------
        NavigationResult

        Raises
        ------
        NavigationError
            Start or goal too close to an obstacle for the robot's bubble, or a start state that
            is infeasible in its first bubble (too fast; with ``fast_start="brake"``: braking
            would touch an obstacle, or ended at rest with no feasible bubble), or malformed
            ``start`` / ``goal``.
        SimulationError
            The closed loop diverged (a non-finite state).
        """
        s = self.settings
        try:
            start_v = np.asarray(start, dtype=float)
            goal_v = np.asarray(goal, dtype=float)
        except (TypeError, ValueError):
            start_v, goal_v = np.empty(0), np.empty(0)  # not numbers: reported just below
        if (
            start_v.shape not in ((3,), (self.model.nx,))
            or goal_v.shape != (3,)
            or not np.isfinite(goal_v).all()
            or not np.isfinite(start_v).all()
        ):
            raise NavigationError(
                f"start must be [x, y, heading] (at rest) or a whole state "
                f"[{', '.join(self.model.state_names)}] and goal [x, y, heading], all finite; "
                f"got start={shown(start)}, goal={shown(goal)}."
            )
        goal = goal_v
        x = self.vehicle.state(start_v)
        plan = plan if plan is not None else self.plan(self._point(x), goal[:2])

        self.prepare()
        self._decision(plan, goal)  # the C decision's buffers, set up before the clock starts
        started = time.perf_counter()
        chunks_x, chunks_tau, chunks_mon, chunks_seg = [], [], [], []
        segments: list[Segment] = []
        t = 0.0
        if s.fast_start == "brake":
            # Remark 2.2: brake until the first bubble is feasible (nothing when it already is)
            x, t = self._brake(x, plan, segments, (chunks_x, chunks_tau, chunks_mon, chunks_seg))
        else:
            segments.append(self.first_segment(x, plan))
        # (time, centre) at every decision, to notice a robot that no longer makes progress
        track: collections.deque[tuple[float, np.ndarray]] = collections.deque(
            [(t, self._point(x).copy())]
        )
        stalled, next_stall_check = False, t
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(
                total=round(s.t_max), unit="sim s", desc="navigating", leave=False, mininterval=0.25
            )
        ran: tuple | None = None  # (kind, bubble, Kp) of the last period's params
        while t < s.t_max:
            current = segments[-1]
            loop = self.loop(current.kind)
            if ran is None or not (
                ran[0] == current.kind and ran[1] is current.bubble and ran[2] == current.Kp
            ):  # a kept bubble runs with the same parameters
                params = self.controllers[current.kind].params(current.Kp, current.bubble)
                ran = (current.kind, current.bubble, current.Kp)
            X, TAU, MON, x_end = loop(x, params)
            chunks_x.append(X.T)
            chunks_tau.append(TAU.T)
            chunks_mon.append(MON.T)
            chunks_seg.append(len(segments) - 1)
            x, t = x_end, t + loop.period
            if bar is not None and int(t) > bar.n:
                bar.update(min(int(t), bar.total) - bar.n)  # tqdm throttles the redraws
            # a finite sum has finite terms; only an inf / NaN sum needs the exact test
            if not math.isfinite(sum(x.tolist())) and not np.isfinite(x).all():
                if bar is not None:
                    bar.close()
                raise SimulationError(
                    f"the closed loop diverged at t = {t:.4g} s (non-finite state) in bubble "
                    f"{current.bubble}: the RK4 step dt = {s.dt} s is too large for this vehicle "
                    "(a very small mass or inertia makes the dynamics stiff); lower dt or check "
                    "the vehicle parameters."
                )
            following = self.decide(current, x, t, plan, goal)
            if following is None:
                break
            segments.append(following)
            track.append((t, self._point(x).copy()))
            # checked once per simulated second: progress is slow by nature, checks cost time
            if following.mode == "run" and t >= next_stall_check:
                next_stall_check = t + 1.0
                if self._stalled(track, t):
                    stalled = True
                    break
        if bar is not None:
            bar.close()
        wall = time.perf_counter() - started

        # the final state, with the torque and energies of the segment that produced it
        last = chunks_seg[-1]
        active = segments[last]
        theta = self.controllers[active.kind].params(active.Kp, active.bubble)
        tau_end = np.asarray(self.controllers[active.kind].law(x, theta)).ravel()
        V_end, _, U_KE_end = self.energies(active.kind, x, theta)
        X = np.concatenate(chunks_x + [x[None, :]])  # vstack of 2-D chunks, without its atleast_2d
        TAU = np.concatenate(chunks_tau + [tau_end[None, :]])
        end = np.array([[np.linalg.norm(tau_end), U_KE_end[0, 0], V_end[0, 0]]])
        MON = np.concatenate(chunks_mon + [end])
        # each sample's segment: every chunk's index repeated over its samples
        seg = np.repeat(np.array(chunks_seg + [last]), [len(c) for c in chunks_x] + [1])
        times = np.arange(len(X)) * s.dt
        return self._result(times, X, TAU, MON, seg, segments, plan, goal, wall, stalled)

    def braking_loop(self) -> ClosedLoop:
        """The compiled closed loop of the brake (Remark 2.2,
        :func:`~switchpot.navigation.braking.braking_law`) over one decision period."""
        if "brake" not in self._loops:
            s, v = self.settings, self.vehicle
            law = braking.braking_law(self.model, v.n, self.parameters.tau_max, s.dt)
            self._loops["brake"] = braking.braking_loop(self.model, v.n, law, s.dt, s.steps)
        return self._loops["brake"]

    def _brake(
        self, x: np.ndarray, plan: BubbleChain, segments: list[Segment], chunks: tuple
    ) -> tuple[np.ndarray, float]:
        """Brake from state ``x`` one decision period at a time until the first bubble (the one
        :meth:`first_segment` uses, at the robot's position then) is feasible; append a segment
        of kind ``"brake"`` per braking period, then the first bubble's, to ``segments``, and
        the braking samples to ``chunks``. Returns the state and time at the switch.

        Raises
        ------
        NavigationError
            Braking would bring the robot's disc into an obstacle, the robot came to rest with
            no feasible (or no free) bubble, or braking outlasted ``t_max``.
        """
        s, p = self.settings, self.parameters
        chunks_x, chunks_tau, chunks_mon, chunks_seg = chunks
        t = 0.0
        loop = None
        zero = np.zeros(1)
        while True:
            bubble, Kp = self._first_bubble(x, plan)
            if Kp is not None:
                segments.append(Segment(t, "B", bubble, Kp, "run", True))
                return x, t
            here = np.asarray(self._point(x), dtype=float).copy()
            if float(np.abs(x[self.vehicle.n :]).max()) < s.settle_speed:
                why = "no bubble centred there is free" if bubble is None else (
                    "(2.24)/(2.34)/(2.46) still fail there"
                )
                raise NavigationError(
                    f"braking from the too-fast start brought the robot to rest at "
                    f"{here.round(3).tolist()} after {t:.3g} s, and {why}: no first bubble."
                )
            if t >= s.t_max:
                raise NavigationError(
                    f"braking from the too-fast start outlasted t_max = {s.t_max} s "
                    f"({self._speeds(x)})."
                )
            if bubble is None:  # no free bubble here: record the brake around the robot
                bubble = BubbleFrame(float(here[0]), float(here[1]), self._heading(x), p.R)
            loop = loop or self.braking_loop()
            X, TAU, MON, x_end = loop(x, zero)
            # the braking trajectory is checked before it is kept: a start heading into an
            # obstacle too fast to stop is refused, not simulated through the wall
            clearance = self.scene.clearance(self._point(np.vstack([X.T, x_end]))) - p.Ri
            if not np.isfinite(x_end).all() or float(clearance.min()) <= 0.0:
                hit = int(np.argmax(clearance <= 0.0)) if (clearance <= 0.0).any() else 0
                raise NavigationError(
                    f"the start ({self._speeds(chunks_x[0][0] if chunks_x else x)}) is too "
                    f"fast for its first bubble, and braking with |tau| <= "
                    f"{braking.BRAKE_TORQUE_FRACTION:g} |tau|max would bring the robot's disc "
                    f"into an obstacle at t = {t + hit * s.dt:.3g} s: start slower or farther "
                    "from the obstacle."
                )
            segments.append(Segment(t, "brake", bubble, 0.0, "brake", False))
            chunks_x.append(X.T)
            chunks_tau.append(TAU.T)
            chunks_mon.append(MON.T)
            chunks_seg.append(len(segments) - 1)
            x, t = x_end, t + loop.period

    def _stalled(self, track: collections.deque[tuple[float, np.ndarray]], t: float) -> bool:
        """Whether the centre moved less than ``Ri`` during the last ``stall_time`` seconds;
        drops the samples older than that window from ``track`` (so each check is cheap)."""
        window = self.settings.stall_time
        while track and track[0][0] < t - window - 1e-9:
            track.popleft()
        if t < window:
            return False
        # the oldest sample (the one most likely to be far) alone decides most checks: when it
        # lies Ri or more from the latest the spread does too (the same distance as below)
        (_, (x0, y0)), (_, (x1, y1)) = track[0], track[-1]
        dx, dy = float(x0) - float(x1), float(y0) - float(y1)
        if math.sqrt(dx * dx + dy * dy) >= self.parameters.Ri:
            return False
        recent = np.array([xy for _, xy in track])
        spread = np.linalg.norm(recent - recent[-1], axis=1).max()
        return bool(spread < self.parameters.Ri)

    def _clearance(self, points: np.ndarray) -> np.ndarray:
        """:meth:`Scene.clearance` of the known scene at many finite points, in C when the
        compiled bubble search serves this scene (the same doubles, ~10x faster)."""
        compiled = native.kernel(self.scene)
        if compiled is not None and np.isfinite(points).all():
            return compiled.clearance(points)
        return self.scene.clearance(points)

    def _braking_record(
        self, times: np.ndarray, X: np.ndarray, MON: np.ndarray, braked: np.ndarray
    ) -> braking.BrakingRecord:
        """The braking phase's entries of the certificate, from its samples (``braked``, a
        leading run of samples) and the first sample after it (the switch)."""
        p = self.parameters
        end = int(np.argmin(braked))  # the first sample of the first bubble
        points = self._point(X[: end + 1])
        U_KE = MON[: end + 1, 1]
        rise = (U_KE[1:] - U_KE[:-1]) / np.maximum(np.abs(U_KE[:-1]), 1e-300)
        return braking.BrakingRecord(
            time=float(times[end]),
            distance=float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum()),
            start_kinetic_ratio=float(MON[0, 1] / p.U_KE_max),
            switch_kinetic_ratio=float(MON[end, 1] / p.U_KE_max),
            max_torque_ratio=float(MON[:end, 0].max() / p.tau_max),
            min_clearance=float((self.scene.clearance(points) - p.Ri).min()),
            max_kinetic_increase=max(float(rise.max()), 0.0),
            kinetic_tolerance=1e-6,
            decisions=int(round(times[end] / self.settings.decision_period)),
        )

    def _result(
        self, times, X, TAU, MON, seg, segments, plan, goal, wall, stalled=False
    ) -> NavigationResult:
        p = self.parameters
        # each sample's bubble: one row per segment, gathered by the samples' segment index
        centres = np.array([[sg.bubble.x, sg.bubble.y] for sg in segments])[seg]
        radii = np.array([sg.bubble.R for sg in segments])[seg]
        rho_ratio = np.linalg.norm(self._point(X) - centres, axis=1) / radii
        # Remark 2.2's braking phase runs in no bubble: its rho / R is undefined (NaN, so it
        # neither leaves nor stays in one), and its start may exceed U_KE_max (that is why it
        # brakes): the kinetic-energy bound holds from the first switch on, and the braking
        # record reports the start's own energy
        braked = np.array([sg.kind == "brake" for sg in segments])[seg]
        rho_ratio[braked] = np.nan
        bounded = ~braked
        braking_record = self._braking_record(times, X, MON, braked) if braked.any() else None
        V = MON[:, 2]
        # V must not increase while the bubble and gain stay the same: compare consecutive
        # samples that belong to the same bubble (a "stay" decision keeps the bubble)
        bubble_id = np.cumsum([s.switched for s in segments])[seg]
        same = bubble_id[1:] == bubble_id[:-1]
        rise = (V[1:] - V[:-1]) / np.maximum(np.abs(V[:-1]), 1e-300)
        max_rise = float(rise[same].max()) if same.any() else 0.0
        clearance = self._clearance(self._point(X)) - p.Ri
        position_error = float(np.hypot(*(self._point(X[-1]) - goal[:2])))
        heading_error = abs(float(wrap_angle(self._heading(X[-1]) - goal[2])))
        certificate = Certificate(
            max_torque_ratio=float(MON[:, 0].max() / p.tau_max),
            max_kinetic_ratio=float(MON[bounded, 1].max() / p.U_KE_max),
            min_clearance=float(clearance.min()),
            left_bubble=bool((rho_ratio >= 1.0).any()),
            max_lyapunov_increase=max(max_rise, 0.0),
            lyapunov_tolerance=1e-6,
            goal_reached=bool(
                position_error <= p.delta * p.Ri
                and (
                    heading_error <= self.settings.settle_heading
                    or self.settings.goal_heading == "reported"
                )
            ),
            final_position_error=position_error,
            final_heading_error=heading_error,
            switches=int(sum(s.switched for s in segments)) - 1,
            time=float(times[-1]),
            stalled=stalled,
            braking=braking_record,
        )
        return NavigationResult(
            t=times,
            x=X,
            tau=TAU,
            kinetic_energy=MON[:, 1],
            lyapunov=V,
            rho_ratio=rho_ratio,
            segment_index=seg,
            segments=segments,
            plan=plan,
            certificate=certificate,
            wall_time=wall,
            parameters=p,
            state_names=tuple(self.model.state_names),
            input_names=tuple(self.model.input_names),
            position=self.vehicle.layout.position,
            heading=self._h,
            offset=self.vehicle.offset,
        )
