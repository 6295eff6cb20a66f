"""Two-time-scale control of the inverted wheeled pendulum (dissertation Secs. 4.4-4.6, SPEC 5).

This package is the pendulum's wing. Everything in it works on compiled CasADi functions: the
symbolic facts of :mod:`switchpot.models.wheeled_pendulum_feedback` are compiled (and cached on
disk) once by :func:`compiled_pendulum`; no sympy runs per step or per decision.

Structure
---------
* **Lower level** (4.49)/(4.78). After the feedback (4.23), (4.32)-(4.33), ``thetaddot = w1``
  and ``alphaddot = w2`` exactly (for the nominal model), so
  ``w2 = -kav alphadot - ka (alpha - alpha_r)`` tracks a reference pitch ``alpha_r`` and, in the
  velocity controller, ``w1 = -kqv thetadot - kq wrap(theta - theta_d)`` a heading. The default
  gains make both loops critically or over-damped (:class:`LowerLevelGains`): the pitch loop's
  impulse response is then non-negative, so ``alpha(t)`` is a weighted mean of ``alpha(t0)`` and
  past ``alpha_r``, ``|alpha| <= max(|alpha(t0)|, sup |alpha_r|)`` for the nominal model: the
  reason a bound on ``alpha_r`` carries over to ``alpha``.
* **Velocity controller** (4.50)-(4.53): ``alpha_r`` is a controller state,
  ``alpha_r' = [-kr f_ss - kv (alpha_m^2 - alpha_r^2)^2 (v - v_d) f_ss/alpha_r]
  exp(-k_hat |alphadot|)`` with ``f_ss = f_ss(alpha_r, 0)`` (4.48); the barrier term of (4.50)
  keeps ``|alpha_r| < alpha_m``.
* **Position controller** (4.61)-(4.77): ``w1 = -(1/c) dV_Sigma/dtheta - kw thetadot`` and
  ``alpha_r`` solving ``f_ss(alpha_r, thetadot) = -kSigma rho (3 xi^2 + 2 sigma xi - 1)/(sigma +
  xi)^2 - kv v`` (4.76) inside ``|alpha_r| <= alpha_max``, by an unrolled safeguarded Newton
  iteration (:func:`fss_inverse_sx`), ``kv`` reduced in closed form when infeasible (``kv = 0``
  always is, by the choice of ``kSigma``: :func:`k_sigma_interval`).

Both controllers are Sec. 2.4's two-time-scale form (:mod:`switchpot.two_time_scale`): the
laws compose the higher level (the reference pitch ``alpha_r`` handed down) and the lower level
(``LowerLevelGains.pitch_loop``) with :class:`~switchpot.two_time_scale.TwoLevelController`,
and :func:`~switchpot.vehicles.wheeled_pendulum.gains.velocity_time_scales` /
:func:`~switchpot.vehicles.wheeled_pendulum.gains.position_time_scales` state their rates and
separation (``eps`` 0.05 and 0.102 for the default gains, 0.0945 for the bubbles').

Design choices for what Sec. 4.6.4 leaves out (its end is missing from the text)
-----------------------------------------------------------------------------------
1. *"The higher level runs only while |alphadot| <= eps."* Implemented smoothly: ``alpha_r`` is a
   controller state that follows the higher level's solution ``alpha_r*`` at rate
   ``tracking_rate``, gated by ``exp(-(alphadot / eps)^2)``: frozen while the pitch moves fast,
   following once it has settled (the idea of the velocity controller's ``exp(-k_hat
   |alphadot|)``, and RK4-friendly where a hard switch is not). Feeding ``alpha_r*`` straight to
   the lower level would close a fast loop through the non-minimum-phase ``g1[6]/g1[5] w2``
   term of ``vdot`` (4.47).
2. *Feasible kv.* The ``kv`` for which (4.76) has a root in ``|alpha_r| <= alpha_max`` form the
   interval ``|A - kv v| <= F`` (``A`` the potential term, ``F = f_ss(alpha_max, thetadot)``),
   which contains 0 whenever ``|A| <= F``; the text's iterative reduction is replaced by its
   limit, the largest feasible value in ``[0, kv]``, in closed form.
3. *kSigma.* (4.77) reads ``kSigma >= f_max / Xi_m``; it must be ``<=`` (an upper bound).
   ``max |h(xi)| = 2 / (sigma - 1)`` for ``sigma > 1`` (the interior critical point
   ``-(sigma^2+1)/(2 sigma)`` lies outside ``[-1, 1]``), and ``rho_m`` comes from the Lyapunov
   function (4.64) itself: ``V(t) <= V(t0)`` and ``V >= kSigma rho^2/(sigma+1)`` give
   ``rho^2 <= (sigma+1) V(t0) / kSigma``, so ``kSigma`` is the largest root of a quadratic
   (:func:`k_sigma_interval`). At decisions the gain may be *raised* to what the current state
   allows (never lowered, at most ``k_sigma_max`` to keep the higher level slow): finitely many
   switches that speed up the approach.
4. *Terminal manoeuvre and final rotation.* Prop. 4.2 converges only asymptotically, and near
   the target slowly: its heading torque is ``O(rho^2)`` and the robot spirals in near
   ``xi ~ 0.215`` (where ``h`` vanishes). So once ``rho < terminal_radius`` the robot turns (the
   linear ``theta`` loop, heading error saturated at ``turn_error_max``) to face, or back onto,
   the target, whichever turn is shorter, while the higher level holds the position along the
   heading, ``f_ss(alpha_r, thetadot) = -k_hold d - c_hold v`` (``d`` the signed distance to
   the target along the heading), which rolls it onto the target; then it rotates in place to
   the goal heading under the same hold (``f_ss(0, thetadot) = 0``: a balanced turn does not
   drift), as Sec. 4.6 prescribes.
5. *Reference pitch bound.* ``alpha_max = alpha_margin * alpha_m``: the lower level lags
   ``alpha_r`` and the plant may differ from the model; the margin keeps ``alpha`` inside
   ``alpha_m``.
6. *Gains that scale.* The dampings are matched to the potential's stiffness (``zeta_v``,
   ``zeta_w``) instead of fixed numbers, so they suit every ``kSigma`` a decision picks.
7. *Bandwidth below the pitch zero.* From ``alpha`` to ``v`` the pendulum has a right-half-plane
   zero (``vdot = f_ss(alpha) + (g1[6]/g1[5]) alphaddot``, ``g1[6] < 0``: to speed up, the wheels
   first roll back) at ``sqrt(f_ss'(0) / |g1[6]/g1[5]|)``, 3.7 rad/s for ``cz = R`` and 3.0
   rad/s for ``cz = 3R`` (:func:`pitch_zero`). Every loop closed through the pitch must stay
   well below it: with ``kv`` or ``c_hold`` near 2.4 rad/s the simulations limit-cycle. Hence
   ``k_sigma_max`` (``kv = 1.63`` 1/s at the default cap), ``c_hold = 1.3`` 1/s, and the
   velocity controller's ``omega = 1`` rad/s.

Beyond the text: bubbles
------------------------
Prop. 4.1 holds for any lower-bounded ``V_Sigma(rho, phi, theta)`` and any yaw weight ``c > 0``
in ``V = V_Sigma + v^2/2 + c thetadot^2/2`` (with ``w1 = -(1/c) dV_Sigma/dtheta - kw
thetadot``; the text's (4.64) has ``c = 1``). For crossing a bubble chain
(:func:`simulate_bubble_chain`) the potential of a bubble is (4.73) plus a heading term
``gamma (1 - cos(theta - theta_b))`` along the plan's direction ``theta_b`` (``gamma = c
heading_stiffness``); it does not depend on the position, so (4.76) and ``max |h|`` are
unchanged, and the certificate of choice 3 only gains the term's initial value.

Closed loops carry the augmented state ``xa = [x (7), alpha_r]`` and input ``ua = [tau_r, tau_l,
alpha_r']``; the plant (:func:`plant_dynamics`) may have other parameters than the controller's
model (model mismatch).

Modules
-------
* :mod:`.gains` - the gain dataclasses, their checks and certified bounds (``kSigma``), and the
  checks of the pitch limit and the centre of mass;
* :mod:`.control` - the compiled model, ``f_ss`` and its inverse, the velocity and position laws,
  the plant and augmented dynamics, the state indices;
* :mod:`.simulation` - :class:`PendulumRun`, the compiled loops and their driver,
  :func:`simulate_velocity`, :func:`simulate_position` (and the ``kSigma`` it certifies,
  :func:`k_sigma_certified`);
* :mod:`.navigation` - bubble chains: :func:`centred_path`, :func:`simulate_bubble_chain`,
  :class:`CrossingSettings`;
* :mod:`.plots` - the figures of Ch. 4 and of the crossing;
* :mod:`.jobs` - the built-in scenarios ``iwp-velocity``, ``iwp-position``, ``iwp-maze`` and
  :func:`~switchpot.vehicles.wheeled_pendulum.jobs.run_crossing`, which draw and write files.

This face re-exports the public names of the first four; :mod:`.plots` and :mod:`.jobs` (which
load matplotlib) are imported by name, so that a controller never imports its plots.
"""

from switchpot.vehicles.wheeled_pendulum.control import (
    ALPHA,
    ALPHA_R,
    ALPHADOT,
    APPROACH,
    POSITION_MONITOR,
    POSITION_THETA,
    TERMINAL,
    THETA,
    THETADOT,
    XO,
    YO,
    V,
    augmented_dynamics,
    compiled_pendulum,
    fss_inverse,
    fss_inverse_function,
    fss_inverse_sx,
    pitch_zero,
    plant_dynamics,
    position_law,
    velocity_law,
)
from switchpot.vehicles.wheeled_pendulum.gains import (
    BUBBLE_GAINS,
    LowerLevelGains,
    PositionGains,
    VelocityGains,
    check_centre_of_mass,
    check_pitch_limit,
    k_sigma_interval,
    max_potential_slope,
    position_time_scales,
    velocity_time_scales,
)
from switchpot.vehicles.wheeled_pendulum.navigation import (
    MAZE_ROBOT_RADIUS,
    CrossingSettings,
    centred_path,
    simulate_bubble_chain,
)
from switchpot.vehicles.wheeled_pendulum.simulation import (
    DEFAULT_DT,
    PendulumRun,
    k_sigma_certified,
    simulate_position,
    simulate_velocity,
)

__all__ = [
    "ALPHA",
    "ALPHADOT",
    "ALPHA_R",
    "APPROACH",
    "BUBBLE_GAINS",
    "CrossingSettings",
    "DEFAULT_DT",
    "LowerLevelGains",
    "MAZE_ROBOT_RADIUS",
    "POSITION_MONITOR",
    "POSITION_THETA",
    "PendulumRun",
    "PositionGains",
    "TERMINAL",
    "THETA",
    "THETADOT",
    "V",
    "VelocityGains",
    "XO",
    "YO",
    "augmented_dynamics",
    "centred_path",
    "check_centre_of_mass",
    "check_pitch_limit",
    "compiled_pendulum",
    "fss_inverse",
    "fss_inverse_function",
    "fss_inverse_sx",
    "k_sigma_certified",
    "k_sigma_interval",
    "max_potential_slope",
    "pitch_zero",
    "plant_dynamics",
    "position_law",
    "position_time_scales",
    "simulate_bubble_chain",
    "simulate_position",
    "simulate_velocity",
    "velocity_law",
    "velocity_time_scales",
]
