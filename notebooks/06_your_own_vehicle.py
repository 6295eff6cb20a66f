# ---
# jupyter:
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 06 · Your own vehicle: from a Lagrangian to certified navigation and an NMPC plan
#
# A vehicle switchpot does not ship: a differential drive whose centre of mass lies a distance `d`
# *ahead* of its wheel axle (a caster-wheel robot with its battery in front). We write its
# Lagrangian, let the toolkit reduce and compile it, then drive it through the default maze with the
# switched bounded potentials of Ch. 2-3 (every bound certified) and plan a sinc-collocation NMPC
# trajectory through the same map.

# %%
# %matplotlib inline
import dataclasses
import math

import numpy as np
import sympy as sp
from IPython.display import display

from switchpot import codegen
from switchpot.fields import field
from switchpot.models import reduce_lagrangian
from switchpot.models.parameters import PhysicalParameters

# %% [markdown]
# ## 1. The model
#
# `q = [x, y, theta]` (axle midpoint, heading), `nu = [v, thetadot]`, wheel torques
# `[tau_r, tau_l]`. The kinetic energy uses the true velocity of the centre of mass
# `C = O + d e(theta)`; the axle does not slip sideways. The parameters are a frozen dataclass: each
# field declares its unit and bound (a negative mass is refused), and `Ri`, the radius of the disc
# that encloses the robot, is what the navigator's bubbles need.

# %%
@dataclasses.dataclass(frozen=True)
class OffsetDriveParameters(PhysicalParameters):
    m: float = field(12.0, gt=0, unit='kg', doc='Mass.')
    Ic: float = field(0.25, gt=0, unit='kg m^2', doc='Yaw inertia about C.')
    d: float = field(0.08, ge=0, unit='m', doc='C ahead of the axle.')
    rw: float = field(0.08, gt=0, unit='m', doc='Wheel radius.')
    bw: float = field(0.17, gt=0, unit='m', doc='Half the track.')
    Ri: float = field(0.20, gt=0, unit='m', doc='Enclosing disc radius.')


def offset_drive(parameters=OffsetDriveParameters()):
    x, y, th = sp.symbols('x y theta', real=True)
    xd, yd, thd = sp.symbols('x_dot y_dot theta_dot', real=True)
    v, w = sp.symbols('v thetadot', real=True)
    tau_r, tau_l = sp.symbols('tau_r tau_l', real=True)
    dx, dy, dth = sp.symbols('delta_x delta_y delta_theta', real=True)
    m, Ic, d, rw, bw, Ri = sp.symbols('m Ic d rw bw Ri', positive=True)
    vC = sp.Matrix([xd - d * sp.sin(th) * thd, yd + d * sp.cos(th) * thd])
    kinetic = m * (vC.T * vC)[0] / 2 + Ic * thd**2 / 2
    rolling = sp.cos(th) * dx + sp.sin(th) * dy
    work = tau_r * (rolling + bw * dth) / rw + tau_l * (rolling - bw * dth) / rw
    return reduce_lagrangian(
        'offset_drive', (x, y, th), velocities=(xd, yd, thd), lagrangian=kinetic,
        constraints=sp.Matrix([[sp.sin(th), -sp.cos(th), 0]]),
        null_space=sp.Matrix([[sp.cos(th), 0], [sp.sin(th), 0], [0, 1]]),
        speeds=(v, w), inputs=(tau_r, tau_l), virtual_work=work,
        variations=(dx, dy, dth), parameters=parameters,
        parameter_symbols=(m, Ic, d, rw, bw, Ri),
        description='differential drive, centre of mass ahead of the axle')


symbolic = offset_drive()
compiled = codegen.compile(symbolic)     # cached on disk after the first run
print(compiled.state_names, compiled.input_names)
display(sp.simplify(symbolic.STMS), sp.simplify(symbolic.bias))   # S^T M S, S^T (M Sdot nu + C)

# %% [markdown]
# The offset centre of mass couples the two speeds: with `d > 0` driving forward while turning needs
# a centripetal force `m d thetadot^2`. A check against the unicycle shipped with switchpot: with
# `d = 0` (and the same mass and yaw inertia about the axle) the two models have the same dynamics.

# %%
from switchpot import models

uni = codegen.compile(models.get('unicycle'))
p = models.default_parameters('unicycle')
same = codegen.compile(offset_drive(OffsetDriveParameters(
    m=p.m, Ic=p.Iz, d=0.0, rw=p.rw, bw=p.bw, Ri=p.Ri)))
rng = np.random.default_rng(0)
worst = max(np.abs(np.array(same.dynamics(x, u)) - np.array(uni.dynamics(x, u))).max()
            for x, u in zip(rng.normal(size=(20, 5)), rng.normal(size=(20, 2)), strict=True))
print(f'|f_offset(d=0) - f_unicycle| = {worst:.1e}')
assert worst < 1e-12

# %% [markdown]
# ## 2. Certified navigation of the maze
#
# `planar_vehicle` finds the position (`x, y`) and heading (`theta`) by name and the radius from
# `Ri`, and checks the model is fully actuated (`B = (S^T E)^-1` exists). The navigator then builds
# controllers A and B for *this* model and computes `chi_m`, `|B|_m`, `mu` and the `Kp` interval
# from its own matrices (2.24, 2.34, 2.46); the control entries are Table 3.1's.

# %%
from switchpot.maps import default_maze
from switchpot.navigation import Navigator, planar_vehicle
from switchpot.vehicles.unicycle import plots

vehicle = planar_vehicle(compiled)
print(vehicle.describe())
maze = default_maze()
navigator = Navigator(vehicle, maze.scene)
start, goal = [*maze.start, 0.0], [*maze.goal, math.pi / 2]
result = navigator.run(start, goal)
c = result.certificate
print(f'goal reached {c.goal_reached} in {result.t[-1]:.1f} s, {c.switches} switches; '
      f'|tau|/tau_max {c.max_torque_ratio:.3f}, U_KE/U_KE_max {c.max_kinetic_ratio:.3f}, '
      f'clearance {100 * c.min_clearance:.1f} cm')
R = navigator.parameters.R
print('chi_m of the run bubble (A, B):', round(navigator.controllers['A'].chi_m(R), 2),
      round(navigator.controllers['B'].chi_m(R), 2))
assert c.holds and c.goal_reached
plots.plot_navigation_map(maze.scene, result)
plots.plot_limits(result);

# %% [markdown]
# ## 3. Sinc-NMPC plans through the same map
#
# The bubble chain of Alg. 1.2.1, shrunk by the robot's radius, becomes a corridor of convex
# constraints `|p(t) - c_k| <= R_k` on the time slots given to each bubble; the planner takes the
# states, inputs and dynamics from the compiled model, bounds `|tau|_2 <= 0.7 N m` at the nodes and
# between them (one check point per interval), and rests at both ends. The whole 10 m route (66
# bubbles) in one plan of 30-60 nodes is beyond IPOPT from our initial guess (it reports the problem
# infeasible), so the route is planned in three legs of about 3 m, each from rest to rest, cut at
# points of the chain.

# %%
import matplotlib.pyplot as plt

from switchpot.kinds.nmpc_vehicle import default_horizon, plan_corridor
from switchpot.nmpc.vehicle import VehiclePlanParameters, plan_vehicle
from switchpot.plots import draw_scene

corridor, _ = plan_corridor(maze.scene, np.array(start[:2]), np.array(goal[:2]),
                            vehicle.radius)
points = np.vstack([start[:2], corridor.centres, goal[:2]])
s = np.r_[0, np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))]
cuts = [int(np.searchsorted(s, s[-1] * k / 3)) for k in (1, 2)]
way = [np.array(start)] + [np.r_[points[c], math.atan2(*(points[c + 1] - points[c - 1])[::-1])]
                           for c in cuts] + [np.array(goal)]
fig, ax = plt.subplots(figsize=(7, 5))
draw_scene(ax, maze.scene)
for a, b in zip(way[:-1], way[1:], strict=True):
    leg, _ = plan_corridor(maze.scene, a[:2], b[:2], vehicle.radius)
    route = np.vstack([a[:2], leg.centres, b[:2]])
    length = float(np.linalg.norm(np.diff(route, axis=0), axis=1).sum())
    parameters = VehiclePlanParameters(N=30, T=default_horizon(length) / 30, u_max=0.7)
    plan = plan_vehicle(compiled, a, b, parameters, corridor=leg)
    summary = plan.summary()
    print(f"{len(leg):2d} bubbles, {length:.2f} m: {summary['status']} in "
          f"{summary['solve_time_ms']:.0f} ms, every bound on the whole plan: {plan.holds}")
    assert plan.holds
    X = plan.dense_states(np.linspace(plan.t_start, plan.t_end, 601))
    ax.plot(X[:, 0], X[:, 1], lw=2)
    for c, r in zip(leg.centres, leg.radii, strict=True):
        ax.add_patch(plt.Circle(c, r, fill=False, lw=0.4, color='tab:blue', alpha=0.4))
ax.plot(*result.positions.T, 'k:', lw=1, label='switched potentials')
ax.set_aspect('equal')
ax.set_xlabel('x [m]')
ax.set_ylabel('y [m]')
ax.legend()
ax.set_title('NMPC legs (colours) and the certified navigation (dotted)')
plt.show()

# %% [markdown]
# ## Where to go from here
#
# - Put `offset_drive` in a module of your own package and declare it as an entry point of the group
#   `switchpot.models` (or name it `my_package.vehicles:offset_drive`):
#   `switchpot run maze --vehicle my_package.vehicles:offset_drive`,
#   `switchpot nmpc plan --vehicle ...` and `[vehicle] model = ...` in scenario files then use it
#   (docs/ADDING_A_VEHICLE.md).
# - A steered vehicle (such as the shipped tricycle) is navigated at its steered wheel; see
#   `switchpot.vehicles.tricycle`.
