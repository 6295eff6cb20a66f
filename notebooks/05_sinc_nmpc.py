# ---
# jupyter:
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 05 · Sinc-collocation NMPC (dissertation Ch. 6)
#
# A planner turns the inverted wheeled pendulum's slow subsystem, with the fast accelerations
# `thetaddot, alphaddot` as pseudo-inputs, into a band-limited, dynamically consistent 15-s
# trajectory, solved by IPOPT in tens of milliseconds; a receding-horizon loop with computation
# delay drives a perturbed plant along way-points. (The dissertation needed about 40 s per plan.)

# %%
# %matplotlib inline
import numpy as np
from IPython.display import display

from switchpot.nmpc import plots
from switchpot.nmpc.planners import WheeledPendulumPlanner
from switchpot.nmpc.receding import scenario
from switchpot.nmpc.sinc import interpolate, lagrange_interpolation_matrix
from switchpot.nmpc.tracking import TrackingGains, TrackingSimulator, track_plan

# %% [markdown]
# ## Runge vs sinc (Fig. 6.2)
#
# On 15 equispaced samples the interpolating polynomial oscillates near the ends; the sinc
# interpolant (band-limited to `1/(2T)`) does not.

# %%
nodes = np.linspace(-1, 1, 15)
x = np.linspace(-1, 1, 1001)
f = plots.runge
poly_err = np.abs(lagrange_interpolation_matrix(x, nodes) @ f(nodes) - f(x)).max()
sinc_err = np.abs(interpolate(f(nodes), x, nodes[1] - nodes[0], t0=-1.0) - f(x)).max()
print(f'max error: polynomial {poly_err:.2f}, sinc {sinc_err:.3f}')
assert sinc_err < 0.05 < 1.0 < poly_err
display(plots.fig6_2())

# %% [markdown]
# ## One plan (Sec. 6.3.1, Table 6.1)
#
# From rest at the origin to (0.5, 1.3) m in `Tp = N T = 30 x 0.5 s`, ending at rest with zero
# pitch, `|alpha| <= pi/9`, `|tau| <= 0.7 N m` at the nodes. The printed cost (6.15) is degenerate
# (standing still costs as much as driving to the goal), so the end point is a terminal *equality*
# and the running cost is the path length `int |v|` (exact, through `v = v+ - v-`) plus a small
# effort term.

# %%
planner = WheeledPendulumPlanner()          # NLP built once
plan = planner.plan()                       # cold: turn-then-drive guess
again = planner.plan(goal=(0.6, 1.2), warm=plan)   # new goal = new parameter
for p in (plan, again):
    r = p.result
    print(f'{r.status}: {r.iterations} iterations, {1e3 * r.solve_time:.0f} ms, '
          f'end ({p.nodes["xo"][-1]:.4f}, {p.nodes["yo"][-1]:.4f}), '
          f'final theta {p.nodes["theta"][-1]:.3f} rad')
assert plan.success and abs(plan.nodes['theta'][-1] - 1.204) < 0.02
display(plots.fig6_3(plan))
display(plots.fig6_5(plan))

# %% [markdown]
# ### Bounds between the nodes
#
# The bounds are enforced at the nodes; between them the band-limited plan overshoots (the wiggle of
# Fig. 6.5: `|tau|` 2.9 % above `tau_m`). `check_points=1` also imposes them at the middle of every
# interval (evaluated through the same sinc maps, so the NLP keeps its 124 variables) and backs them
# off by `0.07 / (c + 1)^2` = 1.75 %, so that the whole plan stays below `tau_m`. A cold solve costs
# about 1.3x and a warm re-plan about 1.8x as much, which is why it is not the default. (A back-off
# alone does not work: the optimum moves its peaks between the nodes.)

# %%
import dataclasses

from switchpot.nmpc.problems import IWP_PLAN_TABLE_6_1

tau_m = IWP_PLAN_TABLE_6_1.tau_max
checked = WheeledPendulumPlanner(
    dataclasses.replace(IWP_PLAN_TABLE_6_1, check_points=1), planner.compiled
)
safe = checked.plan()
for name, p in [('nodes only', plan), ('check points + back-off', safe)]:
    peak, when = p.peak()  # the whole plan: fine grid, then refined maxima
    print(f'{name:24s} max |tau|/tau_m {peak / tau_m:.4f} (t = {when:.2f} s), '
          f'{p.result.iterations} iterations, {1e3 * p.result.solve_time:.0f} ms, '
          f'cost {p.result.cost:.5f}')
assert plan.peak()[0] > tau_m and safe.peak()[0] <= tau_m
display(plots.fig6_5(safe, check_points=1))

# %% [markdown]
# Tracking (Remark 6.1): the full pendulum under the linear lower-level controller (`kp = 828.42`,
# `kv = 46.052`), simulated in one compiled CasADi `mapaccum` of RK4 steps. With feed-forward of the
# planned accelerations the errors vanish; the PD loop alone gives the Fig. 6.6 magnitudes.

# %%
sim = TrackingSimulator(planner.compiled)
pd_only = TrackingSimulator(planner.compiled, TrackingGains(feedforward=False))
runs = [track_plan(plan, sim), track_plan(plan, pd_only)]
for name, run in zip(['feed-forward + PD', 'PD only'], runs, strict=True):
    s = run.summary()
    print(f"{name:18s} alpha {s['max_abs_alpha_error']:.1e} rad, theta "
          f"{s['max_abs_theta_error']:.1e} rad, x/y "
          f"{max(s['max_abs_xo_error'], s['max_abs_yo_error']):.1e} m")
display(plots.fig6_6(runs, ['feed-forward + PD', 'PD only']))

# %% [markdown]
# ## Receding horizon with computation delay (Sec. 6.4, Figs. 6.7-6.8)
#
# Plan `i` is computed during `[i Tc, (i+1) Tc]` for `[(i+1) Tc, (i+1) Tc + Tp]` from an *estimated*
# start state, towards a goal sliding along the way-points; the plant's `Iyy, Izz, cz` are 1.5 %
# off. First the dissertation's `Tc = 7.5 s`, then the real-time mode, where `Tc` is the measured
# solve time.

# %%
fixed = scenario('fig6_8')
s = fixed.summary()
d = 100 * s['final_distance_m']
print(f"reached: {s['reached_last_waypoint']} ({d:.1f} cm), "
      f"max |alpha| {s['max_abs_alpha_rad']:.3f} rad, plans {s['plans']}, "
      f"Tc/Tp = {s['Tc_over_Tp_max']:.2f}")
assert s['reached_last_waypoint'] and s['pitch_bound_respected']
display(plots.fig6_8(fixed))
display(plots.fig6_7(fixed))

# %%
live = scenario('realtime')
s = live.summary()
late = sum(e.reason == 'late' for e in live.events)
print(f"{s['plans']} plans ({late} late, discarded), Tc/Tp max "
      f"{100 * s['Tc_over_Tp_max']:.2f} %, median solve "
      f"{s['solve_time_median_ms']:.0f} "
      f"ms, reached: {s['reached_last_waypoint']}")
display(plots.fig6_8(live))

# %% [markdown]
# A plan that fails (IPOPT infeasible, iteration cap) is not used: the running plan ends at rest, so
# the vehicle stops safely and moves on with the next good plan.

# %%
stop = scenario('safe_stop')
for e in stop.events[:4]:
    print(f'plan {e.index} at {e.t_compute:4.1f} s: {e.status:28s} -> {e.reason}')
assert stop.reached

# %% [markdown]
# ## Explore: drag the goal and the pitch bound
#
# With ipywidgets (`pip install 'switchpot[notebooks]'`) the next cell shows sliders for the goal
# and the pitch bound: each release re-plans warm from the last plan that solved (the NLP is not
# rebuilt: the goal is a parameter, the bound a per-solve bound) and redraws, with IPOPT's status,
# iterations and time, the bounds that bind and the plan's verdict. The cell after it calls the
# same callback with set values, so this page reads without a kernel: at the Table 6.1 bound the
# torque bound binds and the pitch stays near 1 deg; at 0.01 rad the pitch bound binds instead; at
# 0 rad the planner refuses the bound.

# %%
from switchpot.explore.nmpc import PlanExplorer

explorer = PlanExplorer(checked)   # the planner with check points, built above
explorer.widgets()

# %%
import math

wide = explorer.update(1.0, 0.5, math.pi / 9)
print(wide.text)
assert wide.success and wide.warm and wide.certificate['holds'] and 'pitch' not in wide.active
display(wide.figure)

# %%
tight = explorer.update(1.0, 0.5, 0.01)
print(tight.text)
assert tight.success and tight.warm and tight.certificate['holds'] and 'pitch' in tight.active
display(tight.figure)

# %%
print(explorer.update(1.0, 0.5, 0.0).text)
