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
    single = getattr(scene, "_point_clearance", None)
    found = Kernel(lib, single) if lib is not None and single is not None else None
    _kernels[scene] = found
    return found


def enclosing(plan: object, x: float, y: float) -> int | None | type[NotImplemented]:
    """:meth:`switchpot.planner.BubbleChain.enclosing` of the point ``(x, y)`` of a 2-D plan
    in C (the same comparisons), or ``NotImplemented`` where the NumPy code must run."""
    entry = _plans.get(plan, False)
    if entry is False:
        entry = None
        lib = library()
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

    Not thread-safe (one buffer per kernel); the navigators of a sweep's threads have scenes
    of their own.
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
