"""Writes 02_unicycle_switched_potentials.ipynb (kept as a script so its source is reviewable)."""

import nbformat as nbf

code, md = nbf.v4.new_code_cell, nbf.v4.new_markdown_cell
cells = [
    md("# 02 · Switched bounded potentials for the unicycle\n\n"
       "Controllers A and B of Ch. 3 as bounded potentials in a bubble, the torque bound "
       "`chi_m` of Fig. 3.2, and the switching navigation of Alg. 3.5.1 through the default maze "
       "with a certificate of every bound."),
    code("%matplotlib inline\nimport numpy as np\nimport matplotlib.pyplot as plt\n"
         "import casadi as ca\n\nfrom switchpot.vehicles.unicycle import plots\n"
         "from switchpot.vehicles.unicycle.gains import UNICYCLE_CONTROL_TABLE_3_1 as P\n"
         "from switchpot.potentials import analytical_switch\n"
         "from switchpot.vehicles.unicycle.potentials import potential_a, potential_b"),
    md("## The potentials\n`U_Sigma = h_lam(U_inf)` with `h_lam(x) = x/(lam + x)` stays below 1 "
       "inside the bubble and tends to 1 at its rim; shown at heading `theta = 0`."),
    code("q, R = ca.SX.sym('q', 3), ca.SX.sym('R')\n"
         "fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), subplot_kw={'projection': '3d'})\n"
         "r = np.linspace(0, 0.98, 40)[:, None] * P.R\nphi = np.linspace(-np.pi, np.pi, 60)[None, :]\n"
         "X, Y = r * np.cos(phi), r * np.sin(phi)\n"
         "for ax, (name, build) in zip(axes, [('A', potential_a), ('B', potential_b)]):\n"
         "    U = ca.Function('U', [q, R], [analytical_switch(build(q, R, P.gamma), P.lam)])\n"
         "    pts = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)])\n"
         "    Z = np.array(U.map(X.size)(pts, P.R)).reshape(X.shape)\n"
         "    assert (Z < 1).all() and Z.min() >= 0\n"
         "    ax.plot_surface(X, Y, Z, cmap='viridis')\n"
         "    ax.set_title(f'controller {name}: U_Sigma at theta = 0')"),
    md("## Fig. 3.2: the torque bound `chi_m`\nThe dissertation reports 30.74 (A) and 24.80 (B); "
       "in the last bubble of radius `(1 + delta) Ri`, 82.04."),
    code("fig_a = plots.plot_chi('A'); fig_b = plots.plot_chi('B')\n"
         "from switchpot.vehicles.unicycle.gains import unicycle_chi_m\n"
         "values = {'A': unicycle_chi_m('A').value, 'B': unicycle_chi_m('B').value,\n"
         "          'B last': unicycle_chi_m('B', R=P.R_last).value}\n"
         "print({k: round(v, 4) for k, v in values.items()})\n"
         "assert abs(values['B'] - 24.80) < 0.05 and abs(values['B last'] - 82.04) < 0.05"),
    md("## Navigating the default maze (Alg. 3.5.1)\nThe robot lives in a bubble of radius "
       "`Ro = 2 Ri`, switched every 0.15 s when the next one is dynamically feasible; the closed "
       "loop between decisions is one compiled CasADi call."),
    code("from switchpot.kinds.navigation import navigate\nfrom switchpot.scenario import default_scenario\n\n"
         "scenario = default_scenario()\nresult = navigate(scenario)\n"
         "print(f'real-time factor: {result.real_time_factor:.0f}')\n"
         "result.certificate.as_dict()"),
    code("assert result.certificate.holds\n"
         "plots.plot_navigation_map(scenario.scene, result);\nplots.plot_limits(result);"),
    md("## Several robots under localisation noise (Sec. 3.6)\nThree robots whose routes cross "
       "see each other only through their range sensors; with 1 cm / 1 deg of noise on the "
       "measured pose that reactive avoidance can let two of them touch (the certificate says "
       "so). With `reserve_bubbles=True` they share their active bubbles and switch only to "
       "bubbles that stay `reservation_margin` off the others': each stays in its own, so no "
       "contact is possible."),
    code("import math\nfrom switchpot.vehicles.unicycle import experiment_plots\n"
         "from switchpot.vehicles.unicycle.experiment import Experiment, ExperimentSettings, Faults, "
         "multi_robot_problem\nfrom switchpot import codegen, models\n\n"
         "unicycle = codegen.compile(models.get('unicycle'))\n"
         "known, tasks = multi_robot_problem()\n"
         "noise = Faults(position_noise=0.01, heading_noise=math.radians(1.0), seed=3)\n"
         "runs = {}\nfor reserve in (False, True):\n"
         "    settings = ExperimentSettings(t_max=120.0, faults=noise, reserve_bubbles=reserve)\n"
         "    runs[reserve] = Experiment(unicycle, known, settings=settings).run(tasks)\n"
         "    print(f'reserve_bubbles={reserve}: closest approach '\n"
         "          f'{100 * runs[reserve].min_robot_distance():.1f} cm (contact below {200 * P.Ri:.1f} cm)')\n"
         "assert runs[True].min_robot_distance() > 2 * P.Ri\n"
         "experiment_plots.plot_robot_separation(runs[True]);"),
]
notebook = nbf.v4.new_notebook(cells=cells, metadata={"kernelspec": {
    "name": "python3", "display_name": "Python 3", "language": "python"}})
nbf.write(notebook, "02_unicycle_switched_potentials.ipynb")
