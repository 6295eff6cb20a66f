# ---
# jupyter:
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 03 · Inverted wheeled pendulum: accessibility, feedback linearisation, control
#
# Dissertation Ch. 4 (SPEC section 5): the strong-accessibility analysis of Sec. 4.3, the
# steady-state acceleration `f_ss` that makes the pitch a gas pedal, the velocity controller (Figs.
# 4.3, 4.4) and the position controller (Sec. 4.6), all as compiled CasADi closed loops.

# %%
import math

import matplotlib.pyplot as plt
import numpy as np

from switchpot import models
from switchpot.models import wheeled_pendulum_feedback as fb
from switchpot.models.analysis import accessibility_report
from switchpot.vehicles import wheeled_pendulum as iwp
from switchpot.vehicles.wheeled_pendulum import plots as plots_iwp

DEG = math.pi / 180

# %% [markdown]
# ## Sec. 4.3: strong accessibility and the largest linearisable subsystem
#
# Symbolic Lie brackets of the reduced model's drift and input fields; generic ranks from random
# states. The text: `dim G0 = 2`, `[g1, g2] = 0`, `dim Q1 = 4`, closure of `G1` = `R^7`,
# `r = (2, 2, 0)`, largest feedback-linearisable subsystem 4.

# %%
report = accessibility_report(models.get('wheeled_pendulum'))
print(report.summary())
print('closure of G1 built from:', report.closure_labels[1])
assert report.r == (2, 2, 0) and report.largest_linearisable == 4
assert report.strongly_accessible and report.dim_Q[0] == 4

# %% [markdown]
# ## Sec. 4.4-4.5: feedback maps and the steady-state acceleration
#
# With `w1 = thetaddot`, `w2 = alphaddot` (4.32)-(4.33), `vdot` at `alphadot = 0`, `alphaddot = 0`
# is `f_ss(alpha_r, thetadot)`; from the input-free combination of the pitch and forward equations
# it has a short closed form:

# %%
f_ss = fb.steady_state_acceleration()
f_ss

# %%
cm = iwp.compiled_pendulum()   # dynamics + feedback maps, compiled and disk-cached
print('slope (4.55):', float(cm.f_ss(1e-6, 0.0)) / 1e-6, 'm/s^2/rad (SPEC: 4.0393)')
print('right-half-plane pitch zero:', round(iwp.pitch_zero(cm), 3), 'rad/s')
x = np.array([0.3, -0.2, 0.4, 0.1, 0.05, 0.7, -0.2])
tau = np.array(cm.tau_from_w(x, [1.0, -2.0])).ravel()
xdot = np.array(cm.dynamics(x, tau)).ravel()
print('tau =', tau.round(3), '-> thetaddot, alphaddot =', xdot[[6, 4]].round(9))

# %%
plots_iwp.plot_fss_cz(cm)
plots_iwp.plot_fss_thetadot(cm, alpha_max=16 * DEG);

# %% [markdown]
# `f_ss` as a surface over pitch and yaw rate (Table 4.1, `cz = R`):

# %%
a = np.linspace(-1.4, 1.4, 61)
w = np.linspace(-5, 5, 41)
A, W = np.meshgrid(a, w)
F = np.array(cm.f_ss.map(A.size)(A.ravel()[None, :], W.ravel()[None, :])).reshape(A.shape)
fig = plt.figure(figsize=(6, 4.5))
ax = fig.add_subplot(projection='3d')
ax.plot_surface(A, W, F, cmap='viridis', linewidth=0)
ax.set_xlabel('alpha_r (rad)')
ax.set_ylabel('thetadot (rad/s)')
ax.set_zlabel('f_ss (m/s^2)');

# %% [markdown]
# ## Velocity controller (4.49)-(4.53): stop command (Fig. 4.3) and step (Fig. 4.4)

# %%
table = models.default_parameters('wheeled_pendulum')
stop = {}
for label, cz in (('cz = R', 0.25), ('cz = 3R', 0.75)):
    stop[label] = iwp.simulate_velocity([0, 0, 0, 10 * DEG, 0, 1.0, 0], 0.0, math.pi / 6,
                                        alpha_m=20 * DEG, duration=25.0,
                                        parameters=table.replace(cz=cz))
    run = stop[label]
    print(f'{label}: max |alpha| = {math.degrees(run.max_abs_alpha):.2f} deg, '
          f'|v| < 1 cm/s after {run.settling_time(run.x[:, 5], 0.01):.1f} s, '
          f'real-time factor {run.real_time_factor:.0f}')
    assert run.max_abs_alpha <= 20 * DEG
plots_iwp.plot_velocity_runs(stop, v_d=0.0, theta_d=math.pi / 6, title='Fig. 4.3');

# %%
step = {f'alpha_m = {am} deg': iwp.simulate_velocity(np.zeros(7), 7.0, math.pi / 6,
                                                     alpha_m=am * DEG, duration=30.0)
        for am in (20, 45)}
for label, run in step.items():
    print(label, f'max |alpha| {math.degrees(run.max_abs_alpha):.1f} deg, '
          f'v(30 s) = {run.x[-1, 5]:.4f} m/s')
plots_iwp.plot_velocity_runs(step, v_d=7.0, theta_d=math.pi / 6, title='Fig. 4.4');

# %% [markdown]
# ## Position controller (4.61)-(4.77), terminal manoeuvre and in-place rotation
#
# `kSigma` is certified from the Lyapunov function (4.64) so that (4.76) always has a root
# `|alpha_r| <= alpha_max`; near the target the robot turns to face (or back onto) it, rolls onto it
# and rotates in place to the goal heading.

# %%
starts = {'(2, 1)': [2, 1, 0, 0, 0, 0, 0], '(0, -2), moving': [0, -2, 2.5, 0, 0, 0.8, 0],
          '(1, 1), reversing, turning': [1, 1, -2, 0.05, 0, -0.5, 0.3]}
position = {k: iwp.simulate_position(x0, (0, 0), 0.0, alpha_m=20 * DEG)
            for k, x0 in starts.items()}
for label, run in position.items():
    e = run.x[-1]
    print(f'{label}: {run.duration:.1f} s, error {1e3 * math.hypot(e[0], e[1]):.2f} mm, '
          f'heading {math.degrees(e[2]):+.3f} deg, max |alpha| '
          f'{math.degrees(run.max_abs_alpha):.2f} deg')
    assert math.hypot(e[0], e[1]) < 0.01 and run.max_abs_alpha <= 20 * DEG
plots_iwp.plot_position_paths(position)
plots_iwp.plot_position_signals(position);

# %% [markdown]
# ## Beyond the text: the position controller as a bubble potential, through the maze

# %%
from switchpot.maps import default_maze
from switchpot.planner import plan_bubbles

scene, start, goal = default_maze()
chain = plan_bubbles(scene, start, goal, 0.3)
maze = iwp.simulate_bubble_chain(chain, scene, alpha_m=20 * DEG, robot_radius=0.3)
print(f'{maze.duration:.0f} s simulated in {maze.wall_time_s:.2f} s, max |alpha| '
      f'{math.degrees(maze.max_abs_alpha):.1f} deg, min clearance '
      f"{maze.monitor['clearance'].min():.3f} m (robot radius 0.3 m)")
plots_iwp.plot_maze(scene, chain, maze, robot_radius=0.3);

# %% [markdown]
# ## Explore: `kSigma` against its certified interval
#
# With ipywidgets (`pip install 'switchpot[notebooks]'`) the next cell shows a `kSigma` slider
# with the interval certified at the start beside it (design choice 3: `kSigma <= k_hi` keeps
# (4.76) solvable inside the pitch bound with `kv = 0`, all the way), and the pitch limit; each
# change runs the position controller from (2, 1) with that `kSigma` for the whole run. The cells
# after it: the controller's own choice, then 20 times the certified bound, which is flagged: the
# reference pitch sits on its bound `alpha_max` for seconds and the robot overshoots the target
# before it settles.

# %%
from IPython.display import display

from switchpot.explore.pendulum import PendulumGainExplorer

tuner = PendulumGainExplorer()
tuner.widgets(alpha_m=20 * DEG)

# %%
k_lo, k_hi, chosen = tuner.certified(20 * DEG)
certified = tuner.update(chosen, 20 * DEG)
print(certified.text)
assert certified.gain.inside and certified.reached and certified.saturated_s == 0.0
display(certified.figure)

# %%
outside = tuner.update(20 * k_hi, 20 * DEG)
print(outside.text)
assert not outside.gain.inside and outside.saturated_s > 0.0
display(outside.figure)
