# ---
# jupyter:
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 01 · Models: from a Lagrangian to compiled dynamics
#
# Derive the inverted wheeled pendulum (dissertation Sec. 4.2, Table 4.1) with the general
# nonholonomic reduction, look at its reduced inertia `S^T M S`, compile it to CasADi and time one
# call.

# %%
import time

import numpy as np
import sympy as sp

from switchpot import codegen, models

models.available()

# %%
iwp = models.get('wheeled_pendulum')          # Table 4.1, cz = R
print(iwp.description)
print('q  =', iwp.coordinates)
print('nu =', iwp.speeds)
print('x  =', iwp.state)
iwp.S

# %% [markdown]
# The reduced inertia `S^T M S` (symmetric, positive definite):

# %%
start = time.perf_counter()
STMS = iwp.STMS
print(f'derived in {time.perf_counter() - start:.2f} s')
STMS

# %%
# numerically at alpha = 0.1 rad with Table 4.1: positive definite
alpha = sp.Symbol('alpha', real=True)
numeric = np.array(STMS.subs(iwp.parameter_values).subs({alpha: 0.1}), dtype=float)
eigenvalues = np.linalg.eigvalsh(numeric)
assert (eigenvalues > 0).all()
eigenvalues

# %% [markdown]
# Compile: the result is cached on disk, keyed by a hash of the symbolic definition, so the second
# call skips the derivation.

# %%
start = time.perf_counter()
cm = codegen.compile(iwp)
print(f'compile: {1e3 * (time.perf_counter() - start):.0f} ms (from cache: {cm.from_cache})')
start = time.perf_counter()
cm = codegen.compile(models.get('wheeled_pendulum'))
print(f'second compile: {1e3 * (time.perf_counter() - start):.0f} ms (from cache: {cm.from_cache})')
cm.state_names, cm.input_names

# %%
x = np.array([0.0, 0.0, 0.0, 0.1, 0.0, 0.5, 0.0])   # leaning 0.1 rad, rolling at 0.5 m/s
u = np.array([0.5, 0.5])                            # wheel torques [N m]
xdot = np.array(cm.dynamics(x, u)).ravel()
n = 20000
start = time.perf_counter()
for _ in range(n):
    cm.dynamics(x, u)
print(f'one call from Python: {1e6 * (time.perf_counter() - start) / n:.1f} us')
dict(zip(cm.state_names, xdot.round(4), strict=True))

# %% [markdown]
# Check against the dissertation's App. A: the coefficient of `tau_r` in `alphaddot` is
# `g1[5]/D_alpha`.

# %%
from switchpot.models import wheeled_pendulum as wp

table = wp.WHEELED_PENDULUM_TABLE_4_1
expected = float((wp.g1_5(table) / wp.D_alpha(table)).subs(alpha, x[3]))
du = np.array(cm.dynamics(x, u + np.array([1.0, 0.0]))).ravel() - xdot
print(f'compiled: {du[4]:.9f}   App. A: {expected:.9f}')
assert abs(du[4] - expected) < 1e-9 * abs(expected)
