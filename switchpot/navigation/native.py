"""``FindFreeBubble`` in compiled C: the bubble searches of
:mod:`~switchpot.navigation.bubbles` for a small 2-D scene in one call.

A decision's search asks the clearance of up to ``sizes x (directions x (radial_steps + 1) + 1)``
points (the maze: 5 x 295); in NumPy that is ~40-100 us of array overhead per decision, in C a
few microseconds (a centre no closer to the target than the best free one so far is not
measured, and a measurement stops at the first obstacle too close: neither changes the
choice). ``bubbles.c`` (shipped beside this module) repeats the Python reference's arithmetic
operation by operation (compiled with ``-ffp-contract=off``), so a search returns the same
centre and radius to the bit; the grid's cosines and sines are NumPy's, computed here and
passed in, only when the straight step is not free.

:class:`Decision` goes one step further for :meth:`Navigator.decide
<switchpot.navigation.navigator.Navigator.decide>` in mode "run" with the navigator's own
scene, feasibility test and bubble axis: the plan's target, the search, the new bubble's frame
and ``CheckDynamicFeasibility`` (the controller's Lyapunov function through its native code
from :func:`switchpot.codegen.native.native`, ``certified_gain``'s arithmetic) in one call;
what it does not cover (a ``chi_m`` not computed yet, a distance to
the goal within a factor 2 of the ``1e-12`` test, where CPython's ``math.hypot`` and libm's
might disagree) it hands back to the Python decision.

The library is compiled once per machine by :func:`switchpot.codegen.native.shared_library`
(kept in ``<model cache>/native/``). Without a compiler (one warning), with
``SWITCHPOT_NO_NATIVE=1`` (or ``SWITCHPOT_NO_NATIVE_SEARCH=1``: the searches only), for 3-D
scenes and for scenes whose clearance goes through a KD-tree (more than ``kdtree_threshold``
obstacles of one kind), :func:`kernel` returns ``None`` and the Python code runs. The
environment is read when a scene is first searched (:func:`reset` forgets every scene's
choice).
"""

from __future__ import annotations

import ctypes
import math
import os
import threading
import weakref
from collections.abc import Sequence
from importlib import resources

import numpy as np
from numpy.typing import ArrayLike

from switchpot.codegen.native import enabled, shared_library
from switchpot.geometry import Scene

__all__ = ["Kernel", "enclosing", "kernel", "library", "reset", "search_enabled"]

#: Status codes of the C searches.
_FOUND, _NONE, _NEED_TRIG = 1, 0, 2
#: Most sizes the C search takes (``MAX_SIZES`` in bubbles.c).
MAX_SIZES = 64

_state: dict[str, ctypes.CDLL | None] = {}
_lock = threading.Lock()  # building a library, kernel or plan entry (threads of a Dask worker)
_kernels: weakref.WeakKeyDictionary[Scene, Kernel | None] = weakref.WeakKeyDictionary()
_plans: weakref.WeakKeyDictionary[object, tuple | None] = weakref.WeakKeyDictionary()

_D, _L, _P, _I = ctypes.c_double, ctypes.c_long, ctypes.c_void_p, ctypes.c_int


class _Search(ctypes.Structure):
    """``switchpot_search`` of bubbles.c: a search's constant arguments."""

    _fields_ = [
        ("scene", _P),
        ("Ri", _D),
        ("n", _L),
        ("radii", _P),
        ("steps", _P),
        ("directions", _L),
        ("radial_steps", _L),
        ("preference", _D),
        ("fractions", _P),
        ("cosb", _P),
        ("sinb", _P),
        ("out", _P),
    ]


def search_enabled() -> bool:
    """Whether the searches may be compiled: native code on (:func:`switchpot.codegen.native.
    enabled`) and ``SWITCHPOT_NO_NATIVE_SEARCH`` unset or ``0`` (that one keeps the closed loops
    native and only the searches in Python: the comparison the benchmarks make)."""
    return enabled() and os.environ.get("SWITCHPOT_NO_NATIVE_SEARCH", "0") in ("", "0")


def library() -> ctypes.CDLL | None:
    """The compiled ``bubbles.c`` (compiled or loaded on the first call of the process), or
    ``None`` when native code is off or cannot be built."""
    if not search_enabled():
        return None
    if "lib" in _state:
        return _state["lib"]
    with _lock:
        return _load()


def _load() -> ctypes.CDLL | None:
    if "lib" not in _state:
        source = resources.files(__package__).joinpath("bubbles.c").read_text()
        lib = shared_library(source, "bubbles", fallback="the bubble search runs in Python")
        if lib is not None:
            lib.switchpot_clearance.argtypes = [_P, _L, _P, _P]
            lib.switchpot_clearance.restype = None
            for name in ("switchpot_search_free", "switchpot_search_sized"):
                function = getattr(lib, name)
                function.argtypes = [ctypes.POINTER(_Search), _D, _D, _D, _D, _I]
                function.restype = _I
            lib.switchpot_enclosing.argtypes = [_P, _P, _L, _D, _D]
            lib.switchpot_enclosing.restype = _L
            lib.switchpot_decide_run.argtypes = [ctypes.POINTER(_Decide), _D, _D, _I]
            lib.switchpot_decide_run.restype = _I
        _state["lib"] = lib
    return _state["lib"]


def reset() -> None:
    """Forget the compiled searches of every scene and plan (and the library): the next
    search reads ``SWITCHPOT_NO_NATIVE`` again. Whether a scene's search is compiled is
    decided when it is first searched (as a closed loop is compiled when it is built)."""
    _state.clear()
    _kernels.clear()
    _plans.clear()


def kernel(scene: Scene) -> Kernel | None:
    """The compiled searches for ``scene`` (built on its first search), or ``None`` where the
    Python code must run (see the module's notes)."""
    try:
        return _kernels[scene]
    except KeyError:
        pass
    lib = library()
    with _lock:
        found = _kernels.get(scene, False)
        if found is False:
            single = getattr(scene, "_point_clearance", None)
            found = Kernel(lib, single) if lib is not None and single is not None else None
            _kernels[scene] = found
    return found


def enclosing(plan: object, x: float, y: float) -> int | None | type[NotImplemented]:
    """:meth:`switchpot.planner.BubbleChain.enclosing` of the point ``(x, y)`` of a 2-D plan
    in C (the same comparisons), or ``NotImplemented`` where the NumPy code must run."""
    entry = _plans.get(plan, False)
    if entry is False:
        lib = library()
        with _lock:
            entry = None
            centres, radii = plan._arrays()  # type: ignore[attr-defined]
            if lib is not None and centres.ndim == 2 and centres.shape[1] == 2:
                c = np.ascontiguousarray(centres, dtype=np.float64)
                r = np.ascontiguousarray(radii, dtype=np.float64)
                entry = (lib.switchpot_enclosing, c, r, _pointer(c), _pointer(r), len(r))
            _plans[plan] = entry
    if entry is None or not math.isfinite(x + y):
        return NotImplemented
    i = entry[0](entry[3], entry[4], entry[5], x, y)
    return None if i < 0 else int(i)


def _pointer(a: np.ndarray) -> int:
    return a.ctypes.data


class Kernel:
    """The C searches of one scene: its packed obstacles and the buffers of a call.

    Not thread-safe (one set of buffers per kernel): two threads must not search one scene at
    the same time (the navigators of a sweep's threads have scenes of their own).
    """

    def __init__(self, lib: ctypes.CDLL, single: object) -> None:
        balls = single.balls  # type: ignore[attr-defined]
        segments = single.segments  # type: ignore[attr-defined]
        bounds = single.bounds  # type: ignore[attr-defined]
        head = [
            float(len(balls)),
            float(len(segments)),
            0.0 if bounds is None else 1.0,
            *((0.0,) * 4 if bounds is None else bounds),
        ]
        flat = [v for ball in balls for v in ball] + [v for s in segments for v in s]
        self._scene = np.array(head + flat, dtype=np.float64)
        self._clearance = lib.switchpot_clearance
        self._free = lib.switchpot_search_free
        self._sized = lib.switchpot_search_sized
        # per sampling: the search's arguments and the arrays they point into
        self._searches: dict[tuple, tuple] = {}
        self._last_free: tuple | None = None
        self._last_sized: tuple | None = None

    def clearance(self, points: ArrayLike) -> np.ndarray:
        """:meth:`Scene.clearance` of finite points, shape ``(N, 2)``."""
        p = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
        out = np.empty(len(p))
        self._clearance(_pointer(self._scene), len(p), _pointer(p), _pointer(out))
        return out

    def _search(
        self,
        Ri: float,
        radii: Sequence[float],
        steps: Sequence[float],
        directions: int,
        radial_steps: int,
        preference: float,
        fractions: np.ndarray,
    ) -> tuple:
        key = (Ri, tuple(radii), tuple(steps), directions, radial_steps, preference,
               fractions.tobytes())
        entry = self._searches.get(key)
        if entry is None:
            beta = np.linspace(-np.pi, np.pi, directions, endpoint=False)
            angles, cos, sin = np.empty(directions), np.empty(directions), np.empty(directions)
            r = np.array(radii, dtype=np.float64)
            s = np.array(steps, dtype=np.float64)
            f = np.array(fractions, dtype=np.float64)
            out = np.zeros(3)
            search = _Search(
                _pointer(self._scene), Ri, len(r), _pointer(r), _pointer(s), directions,
                radial_steps, preference, _pointer(f), _pointer(cos), _pointer(sin),
                _pointer(out),
            )
            # the arrays are kept with the structure that points into them
            entry = (ctypes.byref(search), beta, angles, cos, sin, out, search, r, s, f)
            self._searches[key] = entry
        return entry

    @staticmethod
    def _trig(entry: tuple, rx: float, ry: float, gx: float, gy: float) -> None:
        # the reference's beta + atan2(gap[1], gap[0]), then NumPy's cos and sin
        _, beta, angles, cos, sin = entry[:5]
        np.add(beta, math.atan2(gy - ry, gx - rx), out=angles)
        np.cos(angles, out=cos)
        np.sin(angles, out=sin)

    def find_free(
        self,
        position: ArrayLike,
        target: ArrayLike,
        radius: float,
        step: float,
        directions: int,
        radial_steps: int,
    ) -> np.ndarray | None | type[NotImplemented]:
        """:func:`~switchpot.navigation.bubbles.find_free_bubble`; ``NotImplemented`` for a
        point that is not finite (the Python code's NaN rules)."""
        last = self._last_free
        if last is not None and last[0] == (radius, step, directions, radial_steps):
            entry = last[1]
        else:
            xi = np.linspace(0.0, step, radial_steps + 1)
            entry = self._search(radius, (0.0,), (step,), directions, radial_steps, 0.0, xi)
            self._last_free = ((radius, step, directions, radial_steps), entry)
        rx, ry = float(position[0]), float(position[1])  # type: ignore[index]
        gx, gy = float(target[0]), float(target[1])  # type: ignore[index]
        status = self._free(entry[0], rx, ry, gx, gy, 0)
        if status == _NEED_TRIG:
            self._trig(entry, rx, ry, gx, gy)
            status = self._free(entry[0], rx, ry, gx, gy, 1)
        if status == _FOUND:
            return entry[5][:2].copy()
        if status == _NONE:
            return None
        return NotImplemented

    def find_sized(
        self,
        position: ArrayLike,
        target: ArrayLike,
        Ri: float,
        radii: Sequence[float],
        steps: Sequence[float],
        directions: int,
        radial_steps: int,
        preference: float,
        fractions: np.ndarray,
    ) -> tuple[np.ndarray, float] | None | type[NotImplemented]:
        """:func:`~switchpot.navigation.bubbles.find_sized_bubble` (``fractions``: its step
        fractions); ``NotImplemented`` for a point that is not finite or too many sizes."""
        last = self._last_sized
        # a navigator passes the same tuples every time: compared by identity first
        if (
            last is not None
            and last[0] is radii
            and last[1] is steps
            and last[2] is fractions
            and last[3] == (Ri, directions, radial_steps, preference)
        ):
            entry = last[4]
        else:
            if not 0 < len(radii) <= MAX_SIZES:
                return NotImplemented
            entry = self._search(Ri, radii, steps, directions, radial_steps, preference,
                                 fractions)
            self._last_sized = (radii, steps, fractions, (Ri, directions, radial_steps,
                                                          preference), entry)
        rx, ry = float(position[0]), float(position[1])  # type: ignore[index]
        gx, gy = float(target[0]), float(target[1])  # type: ignore[index]
        status = self._sized(entry[0], rx, ry, gx, gy, 0)
        if status == _NEED_TRIG:
            self._trig(entry, rx, ry, gx, gy)
            status = self._sized(entry[0], rx, ry, gx, gy, 1)
        if status == _FOUND:
            out = entry[5]
            return out[:2].copy(), radii[int(out[2])]
        if status == _NONE:
            return None
        return NotImplemented


# -- one "run" decision ------------------------------------------------------------------------
STAY, SWITCH, PYTHON = 0, 1, -1


class _Decide(ctypes.Structure):
    """``switchpot_decide`` of bubbles.c."""

    _fields_ = [
        ("search", _P),
        ("adaptive", _I),
        ("fixed_R", _D),
        ("plan_centres", _P),
        ("plan_radii", _P),
        ("plan_target", _P),
        ("n_plan", _L),
        ("x", _P),
        ("px", _L),
        ("py", _L),
        ("heading", _L),
        ("goal_x", _D),
        ("goal_y", _D),
        ("step_axis", _I),
        ("lyapunov", _P * 2),
        ("arg", _P * 2),
        ("res", _P * 2),
        ("iw", _P * 2),
        ("w", _P * 2),
        ("theta", _P),
        ("n_chi", _L * 2),
        ("chi_R", _P * 2),
        ("chi_value", _P * 2),
        ("B_norm", _D),
        ("U_KE_max", _D),
        ("tau_max", _D),
        ("kp_fraction", _D),
        ("out", _P),
    ]


def _casadi_entry(compiled: object) -> tuple | None:
    """The C entry point of a function compiled by :func:`switchpot.codegen.native.native` and
    buffers for one call: ``(address, arg, res, iw, w, inputs, outputs, keep)``, or ``None``."""
    from switchpot.codegen.native import library_path

    path = library_path(compiled)  # type: ignore[arg-type]
    if path is None:
        return None
    lib = ctypes.CDLL(str(path))  # the library CasADi has loaded: the same handle
    name = compiled.name()  # type: ignore[attr-defined]
    size = getattr(lib, f"{name}_casadi_int_size", None)
    if size is None:
        return None
    size.restype = _I
    if size() != 8:
        return None
    entry = getattr(lib, name)
    inputs = [np.zeros(compiled.nnz_in(i)) for i in range(compiled.n_in())]  # type: ignore
    outputs = [np.zeros(compiled.nnz_out(i)) for i in range(compiled.n_out())]  # type: ignore
    arg = (_P * max(compiled.sz_arg(), 1))(*[_pointer(a) for a in inputs])  # type: ignore
    res = (_P * max(compiled.sz_res(), 1))(*[_pointer(r) for r in outputs])  # type: ignore
    iw = np.zeros(max(compiled.sz_iw(), 1), dtype=np.int64)  # type: ignore[attr-defined]
    w = np.zeros(max(compiled.sz_w(), 1))  # type: ignore[attr-defined]
    address = ctypes.cast(entry, _P).value
    return address, arg, res, iw, w, inputs, outputs, (lib, entry)


class Decision:
    """``Navigator.decide`` in mode "run" for one scene, plan and goal, in one C call (see
    ``switchpot_decide_run`` in bubbles.c); built by :func:`decision`."""

    def __init__(self, lib, kernel, entry, search_args, plan, goal, lyapunov, chi, layout,
                 constants) -> None:
        self._call = lib.switchpot_decide_run
        self._kernel = kernel
        self._entry = entry  # the search's structure, arrays and trig buffers
        centres, radii = plan._arrays()
        self._centres = np.ascontiguousarray(centres, dtype=np.float64)
        self._radii = np.ascontiguousarray(radii, dtype=np.float64)
        self._targets = np.array(
            [b.parent if b.parent is not None else i for i, b in enumerate(plan.bubbles)],
            dtype=np.int64,
        )
        nx, px, py, heading = layout
        self._x = np.zeros(nx)
        self._theta = np.zeros(5)
        self._out = np.zeros(8)
        self._lyapunov = lyapunov
        self._chi = [
            (np.array([R for R, _ in table], dtype=np.float64),
             np.array([v for _, v in table], dtype=np.float64))
            for table in chi
        ]
        adaptive, fixed_R, step_axis = search_args
        B_norm, U_KE_max, tau_max, kp_fraction = constants
        d = _Decide()
        d.search = ctypes.addressof(entry[6])
        d.adaptive = int(adaptive)
        d.fixed_R = fixed_R
        d.plan_centres = _pointer(self._centres)
        d.plan_radii = _pointer(self._radii)
        d.plan_target = _pointer(self._targets)
        d.n_plan = len(self._radii)
        d.x = _pointer(self._x)
        d.px, d.py, d.heading = px, py, heading
        d.goal_x, d.goal_y = float(goal[0]), float(goal[1])
        d.step_axis = int(step_axis)
        for k, (address, arg, res, iw, w, _, _, _) in enumerate(lyapunov):
            d.lyapunov[k] = address
            d.arg[k] = ctypes.addressof(arg)
            d.res[k] = ctypes.addressof(res)
            d.iw[k] = _pointer(iw)
            d.w[k] = _pointer(w)
            arg[0] = _pointer(self._x)  # the state and theta: this object's own buffers
            arg[1] = _pointer(self._theta)
            d.n_chi[k] = len(self._chi[k][0])
            d.chi_R[k] = _pointer(self._chi[k][0])
            d.chi_value[k] = _pointer(self._chi[k][1])
        d.theta = _pointer(self._theta)
        d.B_norm, d.U_KE_max, d.tau_max, d.kp_fraction = B_norm, U_KE_max, tau_max, kp_fraction
        d.out = _pointer(self._out)
        self._struct = d
        self._ref = ctypes.byref(d)

    def __call__(self, x: np.ndarray, bx: float, by: float) -> tuple[int, np.ndarray]:
        """``(status, out)``: :data:`STAY`, :data:`SWITCH` (``out``: kind 0 = B / 1 = A, centre
        x, y, angle, radius index, Kp, at_goal) or :data:`PYTHON` (decide in Python)."""
        self._x[:] = x
        status = self._call(self._ref, bx, by, 0)
        if status == _NEED_TRIG:
            out = self._out
            self._kernel._trig(self._entry, float(x[int(self._struct.px)]),
                               float(x[int(self._struct.py)]), float(out[0]), float(out[1]))
            status = self._call(self._ref, bx, by, 1)
            if status == _NEED_TRIG:
                status = PYTHON
        return status, self._out
