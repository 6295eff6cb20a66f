# ---
# jupyter:
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 04 · Hover-mode helicopter: two-time-scale control and 3-D bubble switching
#
# Dissertation Ch. 5 (SPEC section 8): the hover trim, the lower-level attitude controller on SO(3)
# (no Euler angles), the higher-level bubble controller, and a 3-D path of bubbles flown
# continuously and with sampled LLC/HLC (`dTl = 0.03 s`, `dTh = 0.3 s`).

# %%
import math

import numpy as np
from scipy.spatial.transform import Rotation

from switchpot import codegen, models
from switchpot.vehicles import helicopter as hc
from switchpot.vehicles.helicopter import plots as plots_heli

ctrl = hc.controller_for(codegen.compile(models.get('helicopter')))
P = ctrl.params
P

# %% [markdown]
# ## Hover trim
#
# Steady hover `R f_b + m g e3 = 0`, `tau_b = 0` (Fig. 5.4's check: `Tm = 48.04 N`, `Tt = 2.41 N`,
# `a = -2.91 deg`, `b = -0.69 deg`). The controllers warm-start from it.

# %%
trim = ctrl.trim
a, b = math.degrees(trim.a), math.degrees(trim.b)
print(f'Tm = {trim.Tm:.2f} N, Tt = {trim.Tt:.2f} N, a = {a:.2f} deg, b = {b:.2f} deg')
assert abs(trim.Tm - 48.04) < 0.01 and abs(trim.Tt - 2.41) < 0.01
print(f'(5.42): kt <= {ctrl.kt_bound(P.Rb):.3f} J in a {P.Rb} m bubble '
      f'(Table: kt = {P.kt}); (5.45): gamma_i = {math.degrees(P.gamma_i):.2f} deg')

# %% [markdown]
# ## The LLC alone
#
# `tau = -kr s_delta - k_w Im Omega` from a 30 deg attitude error and a spin. `Wf = kr Vr + Vk`
# never increases and `Vr` decays exponentially. (Here the torque is applied directly: 30 deg asks
# about 25 N m, which the rotor delivers only with the disc nearly on its side; errors of a few
# degrees go through the torque inversion, see the second run.)

# %%
axis = np.array([1.0, -0.6, 0.4]) / np.linalg.norm([1.0, -0.6, 0.4])
R0 = trim.R @ Rotation.from_rotvec(math.radians(30) * axis).as_matrix()
att = hc.simulate_attitude(ctrl, R0, [0.4, -0.3, 0.8], duration=2.0, actuation='torque')
rate, _ = att.decay_rate()
assert np.all(np.diff(att.Wf) <= 1e-12 * att.Wf[0]) and rate >= P.lambda_f
print(f'Vr decays at {rate:.1f} 1/s (App. B guarantees >= lambda_f = {P.lambda_f})')
R0 = trim.R @ Rotation.from_rotvec(math.radians(5) * axis).as_matrix()
rotor = hc.simulate_attitude(ctrl, R0, [0.1, -0.1, 0.2], duration=2.0)
print(f'through the rotor model: torque residual <= {rotor.residual.max():.1e} N m, '
      f'rate {rotor.decay_rate()[0]:.1f} 1/s')
plots_heli.plot_attitude(att);

# %% [markdown]
# ## One bubble (Fig. 5.4)
#
# Offset start, initial velocity `[0.05, -0.05, 0.04]` m/s, yaw target 5 deg, `Rb = 2 m`.

# %%
one = hc.fly_bubble(ctrl, duration=40.0)
cert = hc.certificate(one)
assert not cert['left_bubble'] and cert['tilt_within_bound']
c = cert
print(f"max |rho| {c['max_rho']:.3f}, "
      f"final offset {100 * c['final_position_error_m']:.1f}"
      f" cm, heading {c['final_heading_deg']:.2f} deg; thrust tilt"
      f" <= {c['max_thrust_tilt_deg']:.2f} deg (trim {c['trim_thrust_tilt_deg']:.2f}"
      f" + gamma_i {c['gamma_i_deg']:.2f})")
plots_heli.plot_states(one)
plots_heli.plot_inputs(one);

# %% [markdown]
# ## The 3-D path (Figs. 5.5-5.7)
#
# Plan among spheres above a terrain mesh for a half length of 1 m, shrink the radii by it, add
# auxiliary bubbles, then switch from bubble to bubble by (5.25) at constant `kt`, heading for the
# next centre.

# %%
scene, start, goal = hc.default_path_problem()
path = hc.plan_heli_path(scene, start, goal, goal_yaw=math.radians(10))
print(f'{len(path.raw)} planner bubbles -> {len(path)} after augmentation, radii '
      f'{path.radii.min():.2f}-{path.radii.max():.2f} m')
runs = {mode: hc.fly_path(ctrl, path, sampled=(mode == 'sampled'))
        for mode in ('continuous', 'sampled')}
for mode, run in runs.items():
    c = hc.certificate(run, path)
    assert c['reached'] and not c['left_bubble'] and not c['collision']
    assert c['inputs_within_limits'] and c['W_path_drops_at_switches']
    print(f"{mode:10s}: {c['simulated_time_s']:.0f} s, {c['switches']} switches, "
          f"Tm {c['Tm_range_N'][0]:.2f}-{c['Tm_range_N'][1]:.2f} N, "
          f"Tt {c['Tt_range_N'][0]:.2f}-{c['Tt_range_N'][1]:.2f} N, "
          f"clearance margin {c['min_clearance_margin_m']:.2f} m, "
          f"RTF {c['real_time_factor']:.0f}")
plots_heli.plot_path_3d(path, runs['continuous']);

# %%
plots_heli.plot_states(runs['sampled'])
plots_heli.plot_inputs(runs['sampled'])
plots_heli.plot_lyapunov(runs['sampled']);

# %% [markdown]
# ## Explore: `kt` and `kv` against their certified intervals
#
# With ipywidgets (`pip install 'switchpot[notebooks]'`) the next cell shows `kt` and `kv` sliders
# with their certified intervals beside them (`kt` above (5.25) for the start of Fig. 5.4 and at
# most (5.42) for its bubble, `kv` below (B.38)), and continuous or sampled control; each change
# flies the bubble of Fig. 5.4 and shows its states and certificate. The cells after it: Table
# 5.1's gains; a `kv` beyond (B.38), which is flagged and flies, but so overdamped that it has not
# arrived after 40 s; a `kt` beyond (5.42), which the flight refuses.

# %%
from IPython.display import display

from switchpot.explore.helicopter import HelicopterGainExplorer

flights = HelicopterGainExplorer(ctrl.compiled)
flights.widgets()

# %%
table = flights.update(P.kt, P.kv)
print(table.text)
assert not table.flagged and table.certificate['holds']

# %%
damped = flights.update(P.kt, 3.0)
print(damped.text)
assert damped.flagged == ('kv',) and not damped.certificate['reached']
display(damped.figure)

# %%
steep = flights.update(2.0, P.kv)
print(steep.text)
assert 'kt' in steep.flagged and steep.run is None and '(5.42)' in steep.error
