"""The experiment loop of Sec. 3.6: speed set-points, range sensors, reactive multi-robot avoidance.

The Magellan Pro robots of the dissertation accept only speed set-points ``(v, thetadot)``. Each
robot therefore runs, every sample period ``Ts = 0.075 s``, the *dynamic* closed loop (unicycle
model + controller B or A of its active bubble, Sec. 3.3) from its measured state over one
period by fixed-step RK4 (one compiled CasADi call), and sends the speeds at the end of that
integration as the set-points for the interval that starts now. A slower process, every
``0.15 s``, runs one decision of Alg. 3.5.1
(:meth:`switchpot.navigation.navigator.UnicycleNavigator.decide`) and so creates new
feasible bubbles.

The *physical* robot (the plant) is the same unicycle driven by a wheel-speed loop. Both wheels
have the same first-order loop, so ``v`` and ``thetadot`` (linear combinations of the wheel
speeds, (3.24)) follow their set-points with one time constant ``T`` (default 0.02 s)::

    xdot = v cos theta,  ydot = v sin theta,  thetadot' = w,
    vdot = (v_sp - v) / T,  wdot = (w_sp - w) / T,

integrated by RK4 (one compiled call per sample). ``T = 0`` is exact set-point following:
the speeds jump to the set-points and the pose moves along the arc of constant speeds. Because
both speeds share ``T``, the plant's ``(v, w)`` is always a convex combination of past set-points,
so its kinetic energy never exceeds the largest set-point energy (``U_KE`` is convex in ``nu``).

The robot measures its full state (pose and speeds; odometry corrected by the overhead cameras
in the experiment) at every sample, and the onboard integration restarts from it. The onboard
model's Lyapunov function can therefore jump at a sample (the plant lags the model). Two things
keep the bounds: ``CheckDynamicFeasibility`` is run with a containment margin (a new bubble is
taken only if ``V0 <= (1 - margin) Kp``, :meth:`Experiment.check_feasibility`), and the
certificate measures the largest level ``V / Kp`` the onboard model reached (containment needs
``< 1``) and checks containment, energy and clearance on the *plant's* trajectory too. The
speed loop must be fast against the sample period: with ``T = 0.05 s`` the jumps in the final
bubble (radius ``(1 + delta) Ri``, where a millimetre is a large fraction of ``R``) exceed the
margin and the certificate fails there.

Obstacles the global planner does not know (and other robots) are seen only by a ring of
infrared range sensors (:class:`SensorRing`: 16 rays from the robot's rim, computed by the
vectorised ray caster :func:`cast_rays` against the true scene). Hits that the known map does
not explain become obstacles for ``FindFreeBubble`` (:func:`sensed_obstacles`): a small disc at
each such hit of the last few seconds (the sparse ring sweeps over an object as the robot moves,
so a short memory fills in its outline) and segments joining neighbouring hits, so a new bubble
never intersects what the sensors saw. New travelling bubbles point their X axis along the step
from the robot to their centre (``bubble_axis="step"`` of
:meth:`~switchpot.navigation.navigator.UnicycleNavigator.decide`, the direction ``v`` of
Fig. 3.4): with the X axis at the target, a detour step sideways leaves a slow robot on
controller B's equilibrium line and it stalls in front of the obstacle.

Several robots (Sec. 3.6.1, Figs. 3.9, 3.10) each have their own plan (made on the known map
only), their own bubble and scan; they are stepped in lock-step by sample periods and see each
other only through their sensors (each robot's disc is an obstacle in the others' ray casting).
Reactive avoidance does not guarantee that every robot reaches its goal; each robot's
:class:`RobotCertificate` says whether it did and whether every bound held.

Faults (:class:`Faults`, ``ExperimentSettings(faults=...)``; the default injects none, and the
loop is then exactly the one described above):

* localisation noise: the measured pose is the true one plus Gaussian noise (seeded; std in m
  and rad), fresh at every sample. The onboard model restarts from it, the decisions use it, and
  the sensor ring's hits are placed on the map from it (the rays themselves are cast from the
  true pose: the sensors are on the physical robot);
* a plant whose parameters differ from the controller's model: the physical robot becomes the
  *dynamic* unicycle (``compiled.parametric["dynamics"]`` with its own ``m``, ``Iz``...) behind a
  wheel-speed loop designed on the nominal model, ``tau = B (S^T M S) (nu_sp - nu) / T``; with
  nominal parameters and no torque limit this is exactly the first-order speed loop above;
* actuator saturation: that speed loop's torque is clipped at ``|tau|_2 <= torque_limit``, and/or
  the set-points at ``|v_sp| <= v_lim``, ``|thetadot_sp| <= w_lim``; the certificate reports how
  often and how far beyond the limit the command went, and what was applied;
* sampled/delayed control: each set-point reaches the plant ``setpoint_delay`` samples late;
* an obstacle (:class:`InjectedObstacle`) that appears in the true scene at a given time, inside
  the robot's next bubble but outside its current one; only the sensors can see it.

One safeguard serves every fault: a measured state outside the level set ``V < Kp`` of its
bubble (where containment and the torque bound are proven; without faults the containment margin
keeps every sample below ``1 - margin``) is not fed to the law, and the speeds of an onboard
integration that is not itself certified (``V`` rose, or it ended outside that set: RK4 from a
state near the boundary of the small final bubble) are not sent. The robot brakes for that
sample (zero set-points) and the next decision looks for a bubble the state is feasible in. The
certificate never hides a consequence: it counts these stops, includes their levels in
``max_lyapunov_level``, and :attr:`RobotCertificate.violations` names every bound that failed
and by how much.

The modules, from the bottom up: :mod:`.sensing` (ray casting, the ring, the sensed obstacles),
:mod:`.plant` (the physical robot), :mod:`.settings` (settings, faults, tasks),
:mod:`.certificate` (:class:`RobotCertificate`), :mod:`.results` (:class:`RobotRun`,
:class:`ExperimentResult`), :mod:`.records` (what a run records, and its bookkeeping into the
results), :mod:`.loop` (:class:`Experiment`) and :mod:`.problems` (the built-in problems). This
package re-exports their public names; the runs that draw and write files are in
:mod:`switchpot.vehicles.unicycle.jobs`.
"""

from switchpot.vehicles.unicycle.experiment.certificate import RobotCertificate
from switchpot.vehicles.unicycle.experiment.loop import Experiment
from switchpot.vehicles.unicycle.experiment.plant import (
    dynamic_speed_loop_plant,
    speed_loop_plant,
)
from switchpot.vehicles.unicycle.experiment.problems import (
    experiment_problem,
    fig3_8_limits,
    multi_robot_problem,
)
from switchpot.vehicles.unicycle.experiment.results import ExperimentResult, RobotRun
from switchpot.vehicles.unicycle.experiment.sensing import (
    Scan,
    SensorRing,
    cast_rays,
    cast_rays_in_scene,
    sensed_obstacles,
)
from switchpot.vehicles.unicycle.experiment.settings import (
    ExperimentSettings,
    Faults,
    InjectedObstacle,
    RobotTask,
)

__all__ = [
    "Experiment",
    "ExperimentResult",
    "ExperimentSettings",
    "Faults",
    "InjectedObstacle",
    "RobotCertificate",
    "RobotRun",
    "RobotTask",
    "Scan",
    "SensorRing",
    "cast_rays",
    "cast_rays_in_scene",
    "dynamic_speed_loop_plant",
    "experiment_problem",
    "fig3_8_limits",
    "multi_robot_problem",
    "sensed_obstacles",
    "speed_loop_plant",
]
