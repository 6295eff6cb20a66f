# ---
# jupyter:
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 02 · Switched bounded potentials for the unicycle
#
# Controllers A and B of Ch. 3 as bounded potentials in a bubble, the torque bound `chi_m` of Fig.
# 3.2, and the switching navigation of Alg. 3.5.1 through the default maze with a certificate of
# every bound.

# %%
# %matplotlib inline

from switchpot.vehicles.unicycle import plots
from switchpot.vehicles.unicycle.gains import UNICYCLE_CONTROL_TABLE_3_1 as P

# %% [markdown]
# ## The potentials
# `U_Sigma = h_lam(U_inf)` with `h_lam(x) = x/(lam + x)` stays below 1 inside the bubble and tends
# to 1 at its rim; shown at heading `theta = 0`.

# %%
plots.plot_potential_surfaces();

# %% [markdown]
# ## Fig. 3.2: the torque bound `chi_m`
# The dissertation reports 30.74 (A) and 24.80 (B); in the last bubble of radius `(1 + delta) Ri`,
# 82.04.

# %%
fig_a = plots.plot_chi('A')
fig_b = plots.plot_chi('B')
from switchpot.vehicles.unicycle.gains import unicycle_chi_m

values = {'A': unicycle_chi_m('A').value, 'B': unicycle_chi_m('B').value,
          'B last': unicycle_chi_m('B', R=P.R_last).value}
print({k: round(v, 4) for k, v in values.items()})
assert abs(values['B'] - 24.80) < 0.05 and abs(values['B last'] - 82.04) < 0.05

# %% [markdown]
# ## Navigating the default maze (Alg. 3.5.1)
# The robot lives in a bubble of radius `Ro = 2 Ri`, switched every 0.15 s when the next one is
# dynamically feasible; the closed loop between decisions is one compiled CasADi call.

# %%
from switchpot.kinds.navigation import navigate
from switchpot.scenario import default_scenario

scenario = default_scenario()
result = navigate(scenario)
print(f'real-time factor: {result.real_time_factor:.0f}')
result.certificate.as_dict()

# %%
assert result.certificate.holds
plots.plot_navigation_map(scenario.scene, result)
plots.plot_limits(result);

# %% [markdown]
# ## Several robots under localisation noise (Sec. 3.6)
# Three robots whose routes cross see each other only through their range sensors; with 1 cm / 1 deg
# of noise on the measured pose that reactive avoidance can let two of them touch (the certificate
# says so). With `reserve_bubbles=True` they share their active bubbles and switch only to bubbles
# that stay `reservation_margin` off the others': each stays in its own, so no contact is possible.

# %%
import math

from switchpot import codegen, models
from switchpot.vehicles.unicycle import experiment_plots
from switchpot.vehicles.unicycle.experiment import (
    Experiment,
    ExperimentSettings,
    Faults,
    multi_robot_problem,
)

unicycle = codegen.compile(models.get('unicycle'))
known, tasks = multi_robot_problem()
noise = Faults(position_noise=0.01, heading_noise=math.radians(1.0), seed=3)
runs = {}
for reserve in (False, True):
    settings = ExperimentSettings(t_max=120.0, faults=noise, reserve_bubbles=reserve)
    runs[reserve] = Experiment(unicycle, known, settings=settings).run(tasks)
    print(f'reserve_bubbles={reserve}: closest approach '
          f'{100 * runs[reserve].min_robot_distance():.1f} cm (contact below {200 * P.Ri:.1f} cm)')
assert runs[True].min_robot_distance() > 2 * P.Ri
experiment_plots.plot_robot_separation(runs[True]);

# %% [markdown]
# ## Explore: a room, a bubble size, a controller
#
# With ipywidgets (`pip install 'switchpot[notebooks]'`) the next cell shows a room seed (the
# random rooms of `switchpot sweep random:N`), the bubble size and the controller (the dynamic A/B
# switching above, or the kinematic law (3.26) switched on geometric feasibility); each change
# plans the chain of bubbles, drives the robot through it and shows the map and the certificate's
# checks. The cells after it call the same callback with set values: room 0 has no path for the
# fixed bubble (the planner says so), adaptive bubbles pass it.

# %%
from IPython.display import display

from switchpot.explore.navigation import NavigationExplorer

rooms = NavigationExplorer()
rooms.widgets(seed=2)

# %%
fixed = rooms.update(0, bubble_size='fixed')
print(fixed.text)
assert fixed.plan is None and 'no path' in fixed.error

# %%
adaptive = rooms.update(0, bubble_size='adaptive')
print(adaptive.text)
assert adaptive.holds
display(adaptive.figure)
