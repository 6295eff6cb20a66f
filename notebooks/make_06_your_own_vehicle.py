"""Writes 06_your_own_vehicle.ipynb (kept as a script so the notebook's source is reviewable)."""

from pathlib import Path

import nbformat as nbf

cells = [
    nbf.v4.new_markdown_cell(
        "# 06 · Your own vehicle: from a Lagrangian to certified navigation and an NMPC plan\n\n"
        "A vehicle switchpot does not ship: a differential drive whose centre of mass lies a "
        "distance `d` *ahead* of its wheel axle (a caster-wheel robot with its battery in front). "
        "We write its Lagrangian, let the toolkit reduce and compile it, then drive it through "
        "the default maze with the switched bounded potentials of Ch. 2-3 (every bound "
        "certified) and plan a sinc-collocation NMPC trajectory through the same map."
    ),
    nbf.v4.new_code_cell(
        "%matplotlib inline\n"
        "import dataclasses, math\n"
        "import numpy as np\nimport sympy as sp\nfrom IPython.display import display\n\n"
        "from switchpot import codegen\n"
        "from switchpot.fields import field\n"
        "from switchpot.models import reduce_lagrangian\n"
        "from switchpot.models.parameters import PhysicalParameters"
    ),
    nbf.v4.new_markdown_cell(
        "## 1. The model\n\n"
        "`q = [x, y, theta]` (axle midpoint, heading), `nu = [v, thetadot]`, wheel torques "
        "`[tau_r, tau_l]`. The kinetic energy uses the true velocity of the centre of mass "
        "`C = O + d e(theta)`; the axle does not slip sideways. The parameters are a frozen "
        "dataclass: each field declares its unit and bound (a negative mass is refused), and "
        "`Ri`, the radius of the disc that encloses the robot, is what the navigator's bubbles "
        "need."
    ),
    nbf.v4.new_code_cell(
        "@dataclasses.dataclass(frozen=True)\n"
        "class OffsetDriveParameters(PhysicalParameters):\n"
        "    m: float = field(12.0, gt=0, unit='kg', doc='Mass.')\n"
        "    Ic: float = field(0.25, gt=0, unit='kg m^2', doc='Yaw inertia about C.')\n"
        "    d: float = field(0.08, ge=0, unit='m', doc='C ahead of the axle.')\n"
        "    rw: float = field(0.08, gt=0, unit='m', doc='Wheel radius.')\n"
        "    bw: float = field(0.17, gt=0, unit='m', doc='Half the track.')\n"
        "    Ri: float = field(0.20, gt=0, unit='m', doc='Enclosing disc radius.')\n\n\n"
        "def offset_drive(parameters=OffsetDriveParameters()):\n"
        "    x, y, th = sp.symbols('x y theta', real=True)\n"
        "    xd, yd, thd = sp.symbols('x_dot y_dot theta_dot', real=True)\n"
        "    v, w = sp.symbols('v thetadot', real=True)\n"
        "    tau_r, tau_l = sp.symbols('tau_r tau_l', real=True)\n"
        "    dx, dy, dth = sp.symbols('delta_x delta_y delta_theta', real=True)\n"
        "    m, Ic, d, rw, bw, Ri = sp.symbols('m Ic d rw bw Ri', positive=True)\n"
        "    vC = sp.Matrix([xd - d * sp.sin(th) * thd, yd + d * sp.cos(th) * thd])\n"
        "    kinetic = m * (vC.T * vC)[0] / 2 + Ic * thd**2 / 2\n"
        "    rolling = sp.cos(th) * dx + sp.sin(th) * dy\n"
        "    work = tau_r * (rolling + bw * dth) / rw + tau_l * (rolling - bw * dth) / rw\n"
        "    return reduce_lagrangian(\n"
        "        'offset_drive', (x, y, th), velocities=(xd, yd, thd), lagrangian=kinetic,\n"
        "        constraints=sp.Matrix([[sp.sin(th), -sp.cos(th), 0]]),\n"
        "        null_space=sp.Matrix([[sp.cos(th), 0], [sp.sin(th), 0], [0, 1]]),\n"
        "        speeds=(v, w), inputs=(tau_r, tau_l), virtual_work=work,\n"
        "        variations=(dx, dy, dth), parameters=parameters,\n"
        "        parameter_symbols=(m, Ic, d, rw, bw, Ri),\n"
        "        description='differential drive, centre of mass ahead of the axle')\n\n\n"
        "symbolic = offset_drive()\n"
        "compiled = codegen.compile(symbolic)     # cached on disk after the first run\n"
        "print(compiled.state_names, compiled.input_names)\n"
        "display(sp.simplify(symbolic.STMS), sp.simplify(symbolic.bias))   # S^T M S, S^T (M Sdot nu + C)"
    ),
    nbf.v4.new_markdown_cell(
        "The offset centre of mass couples the two speeds: with `d > 0` driving forward while "
        "turning needs a centripetal force `m d thetadot^2`. A check against the unicycle "
        "shipped with switchpot: with `d = 0` (and the same mass and yaw inertia about the axle) "
        "the two models have the same dynamics."
    ),
    nbf.v4.new_code_cell(
        "from switchpot import models\n"
        "uni = codegen.compile(models.get('unicycle'))\n"
        "p = models.default_parameters('unicycle')\n"
        "same = codegen.compile(offset_drive(OffsetDriveParameters(\n"
        "    m=p.m, Ic=p.Iz, d=0.0, rw=p.rw, bw=p.bw, Ri=p.Ri)))\n"
        "rng = np.random.default_rng(0)\n"
        "worst = max(np.abs(np.array(same.dynamics(x, u)) - np.array(uni.dynamics(x, u))).max()\n"
        "            for x, u in zip(rng.normal(size=(20, 5)), rng.normal(size=(20, 2))))\n"
        "print(f'|f_offset(d=0) - f_unicycle| = {worst:.1e}')\n"
        "assert worst < 1e-12"
    ),
    nbf.v4.new_markdown_cell(
        "## 2. Certified navigation of the maze\n\n"
        "`planar_vehicle` finds the position (`x, y`) and heading (`theta`) by name and the "
        "radius from `Ri`, and checks the model is fully actuated (`B = (S^T E)^-1` exists). "
        "The navigator then builds controllers A and B for *this* model and computes `chi_m`, "
        "`|B|_m`, `mu` and the `Kp` interval from its own matrices (2.24, 2.34, 2.46); the "
        "control entries are Table 3.1's."
    ),
    nbf.v4.new_code_cell(
        "from switchpot.maps import default_maze\n"
        "from switchpot.navigation import Navigator, planar_vehicle\n"
        "from switchpot.vehicles.unicycle import plots\n\n"
        "vehicle = planar_vehicle(compiled)\nprint(vehicle.describe())\n"
        "maze = default_maze()\nnavigator = Navigator(vehicle, maze.scene)\n"
        "start, goal = [*maze.start, 0.0], [*maze.goal, math.pi / 2]\n"
        "result = navigator.run(start, goal)\n"
        "c = result.certificate\n"
        "print(f'goal reached {c.goal_reached} in {result.t[-1]:.1f} s, {c.switches} switches; '\n"
        "      f'|tau|/tau_max {c.max_torque_ratio:.3f}, U_KE/U_KE_max {c.max_kinetic_ratio:.3f}, '\n"
        "      f'clearance {100 * c.min_clearance:.1f} cm')\n"
        "print('chi_m of the run bubble (A, B):', round(navigator.controllers['A'].chi_m(navigator.parameters.R), 2),\n"
        "      round(navigator.controllers['B'].chi_m(navigator.parameters.R), 2))\n"
        "assert c.holds and c.goal_reached\n"
        "display(plots.plot_navigation_map(maze.scene, result))\ndisplay(plots.plot_limits(result))"
    ),
    nbf.v4.new_markdown_cell(
        "## 3. Sinc-NMPC plans through the same map\n\n"
        "The bubble chain of Alg. 1.2.1, shrunk by the robot's radius, becomes a corridor of "
        "convex constraints `|p(t) - c_k| <= R_k` on the time slots given to each bubble; the "
        "planner takes the states, inputs and dynamics from the compiled model, bounds "
        "`|tau|_2 <= 0.7 N m` at the nodes and between them (one check point per interval), "
        "and rests at both ends. The whole 10 m route (66 bubbles) in one plan of 30-60 nodes "
        "is beyond IPOPT from our initial guess (it reports the problem infeasible), so the "
        "route is planned in three legs of about 3 m, each from rest to rest, cut at points of "
        "the chain."
    ),
    nbf.v4.new_code_cell(
        "import matplotlib.pyplot as plt\n"
        "from switchpot.kinds.nmpc_vehicle import default_horizon, plan_corridor\n"
        "from switchpot.nmpc.vehicle import VehiclePlanParameters, plan_vehicle\n"
        "from switchpot.plots import draw_scene\n\n"
        "corridor, _ = plan_corridor(maze.scene, np.array(start[:2]), np.array(goal[:2]),\n"
        "                            vehicle.radius)\n"
        "points = np.vstack([start[:2], corridor.centres, goal[:2]])\n"
        "s = np.r_[0, np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))]\n"
        "cuts = [int(np.searchsorted(s, s[-1] * k / 3)) for k in (1, 2)]\n"
        "way = [np.array(start)] + [np.r_[points[c], math.atan2(*(points[c + 1] - points[c - 1])[::-1])]\n"
        "                           for c in cuts] + [np.array(goal)]\n"
        "fig, ax = plt.subplots(figsize=(7, 5))\ndraw_scene(ax, maze.scene)\n"
        "for a, b in zip(way[:-1], way[1:]):\n"
        "    leg, _ = plan_corridor(maze.scene, a[:2], b[:2], vehicle.radius)\n"
        "    route = np.vstack([a[:2], leg.centres, b[:2]])\n"
        "    length = float(np.linalg.norm(np.diff(route, axis=0), axis=1).sum())\n"
        "    parameters = VehiclePlanParameters(N=30, T=default_horizon(length) / 30, u_max=0.7)\n"
        "    plan = plan_vehicle(compiled, a, b, parameters, corridor=leg)\n"
        "    summary = plan.summary()\n"
        "    print(f\"{len(leg):2d} bubbles, {length:.2f} m: {summary['status']} in \"\n"
        "          f\"{summary['solve_time_ms']:.0f} ms, every bound on the whole plan: {plan.holds}\")\n"
        "    assert plan.holds\n"
        "    X = plan.dense_states(np.linspace(plan.t_start, plan.t_end, 601))\n"
        "    ax.plot(X[:, 0], X[:, 1], lw=2)\n"
        "    for c, r in zip(leg.centres, leg.radii):\n"
        "        ax.add_patch(plt.Circle(c, r, fill=False, lw=0.4, color='tab:blue', alpha=0.4))\n"
        "ax.plot(*result.positions.T, 'k:', lw=1, label='switched potentials')\n"
        "ax.set_aspect('equal'); ax.set_xlabel('x [m]'); ax.set_ylabel('y [m]'); ax.legend()\n"
        "ax.set_title('NMPC legs (colours) and the certified navigation (dotted)')\nplt.show()"
    ),
    nbf.v4.new_markdown_cell(
        "## Where to go from here\n\n"
        "- Put `offset_drive` in a module of your own package and declare it as an entry point "
        "of the group `switchpot.models` (or name it `my_package.vehicles:offset_drive`): "
        "`switchpot run maze --vehicle my_package.vehicles:offset_drive`, `switchpot nmpc plan "
        "--vehicle ...` and `[vehicle] model = ...` in scenario files then use it "
        "(docs/ADDING_A_VEHICLE.md).\n"
        "- A steered vehicle (such as the shipped tricycle) is navigated at its steered wheel; "
        "see `switchpot.vehicles.tricycle`."
    ),
]

notebook = nbf.v4.new_notebook(cells=cells, metadata={"kernelspec": {
    "display_name": "Python 3", "language": "python", "name": "python3"}})
Path(__file__).with_name("06_your_own_vehicle.ipynb").write_text(nbf.writes(notebook))
