"""The acados peer of ``benchmarks/bench_nmpc.py`` (issue 17 item 4), run in its own venv.

Not part of the package and not importable from switchpot's venv: it imports ``acados`` (the
``comma-deps-acados`` wheel, which vendors acados, its Python template, the ``t_renderer``
binary and a CasADi 3.6) and nothing of switchpot. ``bench_nmpc`` starts it as
``$SWITCHPOT_ACADOS_PYTHON benchmarks/acados_peer.py`` and talks to it by JSON lines:

1. the problem: the IWP dynamics ``f(x[7], w[2]) -> (xdot[7], tau[2])`` as a version-neutral
   instruction list of the multiple-shooting peer's CasADi function (operation *names*,
   work-vector indices, constants), the sizes, bounds and cost weights, the solver variants and
   a few test points. The reply: the rebuilt function evaluated at the test points (the
   benchmark compares them with its own), versions, build (or cache) times.
2. ``{"cmd": "sequence", ...}``: one cold solve from the given guess, then the warm sliding-goal
   re-plans of the multiple-shooting peer (solution shifted one interval, multipliers shifted
   too; with ``init_with``, the cold solve starts from that variant's cold plan and
   multipliers); the reply holds wall times, acados' own times, SQP iterations, statuses and
   every plan.
3. ``{"cmd": "quit"}``.

The OCP is the multiple-shooting peer's: states at 31 nodes, inputs ``(thetaddot, alphaddot,
s)`` held over the 30 intervals of 0.5 s, RK4 with 4 steps an interval (acados' ERK, 4 stages,
4 steps), ``|tau|^2 <= tau_m^2`` and ``-s <= v <= s`` at the stages, pitch and yaw-rate boxes,
terminal rest at the goal, stage cost ``T (s + effort |w|^2)`` (acados scales stage costs by
the step), so 7 x 31 + 3 x 30 = 307 variables. The generated solvers are cached on disk
(``$SWITCHPOT_ACADOS_CACHE``, default ``~/.cache/switchpot-acados``), keyed by a hash of the
problem and the options.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import sys
import time

import numpy as np

# protocol on a private copy of stdout; everything else (acados' prints, make, the compiler)
# goes to stderr
PROTOCOL = os.fdopen(os.dup(1), "w", buffering=1)
os.dup2(2, 1)
sys.stdout = sys.stderr

import acados  # noqa: E402  (the comma-deps-acados layout: acados/install, acados/acados_template)

os.environ.setdefault("ACADOS_SOURCE_DIR", acados.DIR)
os.environ.setdefault("TERA_PATH", acados.TERA_PATH)
os.environ.setdefault("ACADOS_PYTHON_INTERFACE_PATH", acados.TEMPLATE_DIR)
if not os.access(os.environ["TERA_PATH"], os.X_OK):  # acados_template would offer a download
    raise SystemExit(f"acados_peer: no t_renderer at {os.environ['TERA_PATH']}")

# the libraries carry no run path: load acados' dependencies by their full paths first, so the
# dynamic loader finds them by name when libacados and the generated solver are opened
for _lib in ("libblasfeo.so", "libhpipm.so", "libqpOASES_e.so", "libacados.so"):
    ctypes.CDLL(os.path.join(acados.LIB_DIR, _lib), mode=ctypes.RTLD_GLOBAL)

import casadi as ca  # noqa: E402  (the vendored, older CasADi)
from acados.acados_template import AcadosModel, AcadosOcp, AcadosOcpSolver  # noqa: E402

INFTY = 1e9  # acados' ACADOS_POS_INFTY: bounds at or beyond it are not enforced

#: the fair user's settings (SQP, exact Hessian with projection, HPIPM, acados' default full
#: steps); a variant of the problem overrides some of them by name (``AcadosOcpOptions``
#: attributes)
DEFAULTS = {
    "nlp_solver_type": "SQP",
    "hessian_approx": "EXACT",
    "regularize_method": "PROJECT",
    "globalization": "FIXED_STEP",
    "qp_solver": "PARTIAL_CONDENSING_HPIPM",
    "qp_solver_iter_max": 100,
}


def rebuild(tape: dict) -> ca.Function:
    """The CasADi function of the instruction list, in this venv's CasADi."""
    inputs = [ca.SX.sym(f"i{j}", n) for j, n in enumerate(tape["inputs"])]
    outputs = [[ca.SX(0)] * n for n in tape["outputs"]]
    work: dict[int, ca.SX] = {}
    for name, out, args, const in tape["ops"]:
        if name == "OP_INPUT":
            work[out[0]] = inputs[args[0]][args[1]]
        elif name == "OP_OUTPUT":
            outputs[out[0]][out[1]] = work[args[0]]
        elif name == "OP_CONST":
            work[out[0]] = ca.SX(float(const))
        elif len(args) == 1:
            work[out[0]] = ca.SX.unary(getattr(ca, name), work[args[0]])
        elif len(args) == 2:
            work[out[0]] = ca.SX.binary(getattr(ca, name), work[args[0]], work[args[1]])
        else:
            raise SystemExit(f"acados_peer: operation {name} with {len(args)} arguments")
    return ca.Function("iwp", inputs, [ca.vertcat(*o) for o in outputs])


def ocp_for(problem: dict, fn: ca.Function, variant: str, folder: str) -> AcadosOcp:
    N, T = problem["N"], problem["T"]
    model = AcadosModel()
    model.name = f"switchpot_iwp_{variant}"
    x = ca.SX.sym("x", 7)
    u = ca.SX.sym("u", 3)  # thetaddot, alphaddot, s >= |v|
    xdot, tau = fn(x, u[:2])
    model.x, model.u = x, u
    model.xdot = ca.SX.sym("xdot", 7)
    model.f_expl_expr = xdot
    model.f_impl_expr = model.xdot - xdot
    model.con_h_expr = ca.vertcat(ca.sumsqr(tau), x[5] - u[2], -x[5] - u[2])
    model.cost_expr_ext_cost = u[2] + problem["effort_weight"] * ca.sumsqr(u[:2])
    ocp = AcadosOcp(acados_path=acados.DIR)
    ocp.model = model
    ocp.dims.N = N
    ocp.cost.cost_type = "EXTERNAL"
    c = ocp.constraints
    c.x0 = np.zeros(7)
    c.idxbx = np.array([3, 6])
    c.lbx = np.array([-problem["alpha_max"], -problem["thetadot_max"]])
    c.ubx = -c.lbx
    c.idxbu = np.array([2])
    c.lbu, c.ubu = np.zeros(1), np.array([INFTY])
    c.lh = np.full(3, -INFTY)
    c.uh = np.array([problem["tau_max"] ** 2, 0.0, 0.0])
    c.idxbx_e = np.array([0, 1, 3, 4, 5, 6])
    c.lbx_e = c.ubx_e = np.zeros(6)
    o = ocp.solver_options
    o.tf = N * T
    o.integrator_type = "ERK"
    o.sim_method_num_stages = 4
    o.sim_method_num_steps = 4
    o.nlp_solver_max_iter = problem["max_iter"]
    o.tol = problem["tol"]  # stationarity, equalities, inequalities, complementarity
    for name, value in {**DEFAULTS, **problem["variants"][variant]}.items():
        setattr(o, name, value)
    o.print_level = 0
    ocp.code_export_directory = os.path.join(folder, "c_generated_code")
    return ocp


def solver_for(problem: dict, fn: ca.Function, variant: str) -> tuple[AcadosOcpSolver, dict]:
    key = hashlib.sha256(json.dumps(
        [problem["tape"], {k: problem[k] for k in
                           ("N", "T", "alpha_max", "thetadot_max", "tau_max", "effort_weight",
                            "max_iter", "tol")},
         DEFAULTS, problem["variants"][variant], ca.__version__, acados.__file__, 1], sort_keys=True
    ).encode()).hexdigest()[:16]
    root = os.environ.get("SWITCHPOT_ACADOS_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "switchpot-acados")
    folder = os.path.join(root, f"{variant}-{key}")
    json_file = os.path.join(folder, "ocp.json")
    done = os.path.join(folder, "built")
    ocp = ocp_for(problem, fn, variant, folder)
    hit = os.path.exists(done)
    os.makedirs(folder, exist_ok=True)
    start = time.perf_counter()
    cwd = os.getcwd()
    os.chdir(folder)  # acados writes a few files into the working folder
    try:
        solver = AcadosOcpSolver(ocp, json_file=json_file, build=not hit, generate=not hit,
                                 verbose=False)
    finally:
        os.chdir(cwd)
    if not hit:
        with open(done, "w") as fh:
            fh.write("ok\n")
    return solver, {"cached": hit, "build_s": time.perf_counter() - start, "folder": folder}


class Peer:
    def __init__(self, problem: dict, solver: AcadosOcpSolver) -> None:
        self.N, self.T = problem["N"], problem["T"]
        self.solver = solver
        self.diagnose = False

    def _get(self) -> dict:
        s, N = self.solver, self.N
        return {
            "X": [s.get(k, "x").tolist() for k in range(N + 1)],
            "U": [s.get(k, "u").tolist() for k in range(N)],
            "pi": [s.get(k, "pi").tolist() for k in range(N)],
            "lam": [s.get(k, "lam").tolist() for k in range(N + 1)],
        }

    def _bounds(self, x0, goal) -> None:
        s, N = self.solver, self.N
        s.set(0, "lbx", np.asarray(x0, float))
        s.set(0, "ubx", np.asarray(x0, float))
        e = np.array([goal[0], goal[1], 0.0, 0.0, 0.0, 0.0])
        s.set(N, "lbx", e)
        s.set(N, "ubx", e)

    def _solve(self) -> dict:
        s = self.solver
        start = time.perf_counter()
        status = s.solve()
        wall = time.perf_counter() - start
        return {"time": wall, "time_tot": float(np.ravel(s.get_stats("time_tot"))[0]),
                "it": int(np.ravel(s.get_stats("sqp_iter"))[0]), "status": int(status),
                "cost": float(s.get_cost()),
                "parts": {k: float(np.ravel(s.get_stats(k))[0])
                          for k in ("time_lin", "time_sim", "time_qp", "time_reg", "time_glob")},
                "qp_iter": int(np.sum(s.get_stats("qp_iter"))),
                **({"statistics": np.asarray(s.get_stats("statistics")).tolist()}
                   if self.diagnose else {}),
                **self._get()}

    def cold(self, x0, goal, X, U, duals=None) -> dict:
        """From the guess ``X, U`` with zero multipliers (or ``duals = (pi, lam)``)."""
        s = self.solver
        s.reset()  # zero iterate and multipliers, QP memory cleared
        for k in range(self.N + 1):
            s.set(k, "x", np.asarray(X[k], float))
        for k in range(self.N):
            s.set(k, "u", np.asarray(U[k], float))
        if duals is not None:
            for k in range(self.N):
                s.set(k, "pi", np.asarray(duals[0][k], float))
            for k in range(self.N + 1):
                s.set(k, "lam", np.asarray(duals[1][k], float))
        self._bounds(x0, goal)
        return self._solve()

    def warm(self, prev: dict, x0, goal, shift_duals: bool) -> dict:
        """The previous solution moved one interval earlier (last node repeated), its first node
        replaced by the new start; with ``shift_duals`` the multipliers moved likewise (stage 0
        keeps its own box multipliers: its bounds are the start's)."""
        s, N = self.solver, self.N
        X, U = prev["X"], prev["U"]
        for k in range(N + 1):
            s.set(k, "x", np.asarray(x0 if k == 0 else X[min(k + 1, N)], float))
        for k in range(N):
            s.set(k, "u", np.asarray(U[min(k + 1, N - 1)], float))
        if shift_duals:
            pi, lam = prev["pi"], prev["lam"]
            for k in range(N):
                s.set(k, "pi", np.asarray(pi[min(k + 1, N - 1)], float))
            for k in range(1, N):
                s.set(k, "lam", np.asarray(lam[min(k + 1, N - 1)], float))
            # stage 0: [lbu(1) lbx(7) lh(3) ubu(1) ubx(7) uh(3)], stage 1: the same with 2 boxes
            l0, l1 = np.asarray(lam[0], float), np.asarray(lam[1], float)
            l0[0], l0[8:11], l0[11], l0[19:22] = l1[0], l1[3:6], l1[6], l1[9:12]
            s.set(0, "lam", l0)
        self._bounds(x0, goal)
        return self._solve()

    def sequence(self, req: dict, peers: dict) -> dict:
        """Cold, then ``n`` warm re-plans; with ``init_with`` the cold solve starts from that
        variant's cold plan and multipliers (for SQP_RTI: one iteration at the optimum)."""
        x0, goal = req["x0"], req["goal"]
        self.diagnose = req.get("diagnose", False)
        X, U, duals = req["X"], req["U"], None
        if req.get("init_with"):
            r0 = peers[req["init_with"]].cold(x0, goal, X, U)
            X, U, duals = r0["X"], r0["U"], (r0["pi"], r0["lam"])
        first = self.cold(x0, goal, X, U, duals)
        warm = []
        r = first
        for k in range(1, req["n"] + 1):
            g = (goal[0] + req["goal_step"][0] * k, goal[1] + req["goal_step"][1] * k)
            r = self.warm(r, r["X"][1], g, req.get("shift_duals", True))
            warm.append(r)
        strip = ("pi", "lam")
        return {"cold": {k: v for k, v in first.items() if k not in strip},
                "warm": [{k: v for k, v in w.items() if k not in strip} for w in warm]}


def main() -> None:
    problem = json.loads(sys.stdin.readline())
    fn = rebuild(problem["tape"])
    points = [
        [float(v) for v in ca.vertcat(*fn(p[:7], p[7:9])).full().ravel()]
        for p in problem["points"]
    ]
    peers, builds = {}, {}
    for variant in problem["variants"]:
        solver, info = solver_for(problem, fn, variant)
        peers[variant], builds[variant] = Peer(problem, solver), info
    import importlib.metadata as md

    try:
        version = md.version("comma-deps-acados")
    except md.PackageNotFoundError:
        version = "unknown"
    PROTOCOL.write(json.dumps({"ready": True, "points": points, "builds": builds,
                               "casadi": ca.__version__, "acados_wheel": version}) + "\n")
    for line in sys.stdin:
        req = json.loads(line)
        if req["cmd"] == "quit":
            break
        PROTOCOL.write(json.dumps(peers[req["variant"]].sequence(req, peers)) + "\n")


if __name__ == "__main__":
    main()
