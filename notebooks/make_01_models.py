"""Writes 01_models.ipynb (kept as a script so the notebook's source is reviewable)."""

import nbformat as nbf

cells = [
    nbf.v4.new_markdown_cell(
        "# 01 · Models: from a Lagrangian to compiled dynamics\n\n"
        "Derive the inverted wheeled pendulum (dissertation Sec. 4.2, Table 4.1) with the general "
        "nonholonomic reduction, look at its reduced inertia `S^T M S`, compile it to CasADi and "
        "time one call."
    ),
    nbf.v4.new_code_cell(
        "import time\n\nimport numpy as np\nimport sympy as sp\n\nfrom switchpot import codegen\nfrom switchpot import models\n\n"
        "models.available()"
    ),
    nbf.v4.new_code_cell(
        "iwp = models.get('wheeled_pendulum')          # Table 4.1, cz = R\n"
        "print(iwp.description)\n"
        "print('q  =', iwp.coordinates)\nprint('nu =', iwp.speeds)\nprint('x  =', iwp.state)\n"
        "iwp.S"
    ),
    nbf.v4.new_markdown_cell("The reduced inertia `S^T M S` (symmetric, positive definite):"),
    nbf.v4.new_code_cell(
        "start = time.perf_counter()\nSTMS = iwp.STMS\n"
        "print(f'derived in {time.perf_counter() - start:.2f} s')\nSTMS"
    ),
    nbf.v4.new_code_cell(
        "# numerically at alpha = 0.1 rad with Table 4.1: positive definite\n"
        "numeric = np.array(STMS.subs(iwp.parameter_values).subs({sp.Symbol('alpha', real=True): 0.1}),"
        " dtype=float)\n"
        "eigenvalues = np.linalg.eigvalsh(numeric)\nassert (eigenvalues > 0).all()\neigenvalues"
    ),
    nbf.v4.new_markdown_cell(
        "Compile: the result is cached on disk, keyed by a hash of the symbolic definition, so "
        "the second call skips the derivation."
    ),
    nbf.v4.new_code_cell(
        "start = time.perf_counter()\ncm = codegen.compile(iwp)\n"
        "print(f'compile: {1e3 * (time.perf_counter() - start):.0f} ms (from cache: {cm.from_cache})')\n"
        "start = time.perf_counter()\ncm = codegen.compile(models.get('wheeled_pendulum'))\n"
        "print(f'second compile: {1e3 * (time.perf_counter() - start):.0f} ms "
        "(from cache: {cm.from_cache})')\n"
        "cm.state_names, cm.input_names"
    ),
    nbf.v4.new_code_cell(
        "x = np.array([0.0, 0.0, 0.0, 0.1, 0.0, 0.5, 0.0])   # leaning 0.1 rad, rolling at 0.5 m/s\n"
        "u = np.array([0.5, 0.5])                            # wheel torques [N m]\n"
        "xdot = np.array(cm.dynamics(x, u)).ravel()\n"
        "n = 20000\nstart = time.perf_counter()\nfor _ in range(n):\n    cm.dynamics(x, u)\n"
        "print(f'one call from Python: {1e6 * (time.perf_counter() - start) / n:.1f} us')\n"
        "dict(zip(cm.state_names, xdot.round(4)))"
    ),
    nbf.v4.new_markdown_cell(
        "Check against the dissertation's App. A: the coefficient of `tau_r` in `alphaddot` is "
        "`g1[5]/D_alpha`."
    ),
    nbf.v4.new_code_cell(
        "from switchpot.models import wheeled_pendulum as wp\n\n"
        "alpha = sp.Symbol('alpha', real=True)\n"
        "expected = float((wp.g1_5(wp.WHEELED_PENDULUM_TABLE_4_1) / "
        "wp.D_alpha(wp.WHEELED_PENDULUM_TABLE_4_1)).subs(alpha, x[3]))\n"
        "du = np.array(cm.dynamics(x, u + np.array([1.0, 0.0]))).ravel() - xdot\n"
        "print(f'compiled: {du[4]:.9f}   App. A: {expected:.9f}')\n"
        "assert abs(du[4] - expected) < 1e-9 * abs(expected)"
    ),
]
notebook = nbf.v4.new_notebook(cells=cells, metadata={"kernelspec": {"name": "python3",
                                                                     "display_name": "Python 3",
                                                                     "language": "python"}})
nbf.write(notebook, "01_models.ipynb")
