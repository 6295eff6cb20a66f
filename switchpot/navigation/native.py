"""``FindFreeBubble`` in compiled C: the bubble searches of
:mod:`~switchpot.navigation.bubbles` for a small 2-D scene in one call.

A decision's search asks the clearance of up to ``sizes x (directions x (radial_steps + 1) + 1)``
points (the maze: 5 x 295); in NumPy that is ~40-100 us of array overhead per decision, in C a
few microseconds. ``bubbles.c`` (shipped beside this module) repeats the Python reference's
arithmetic operation by operation (compiled with ``-ffp-contract=off``), so a search returns
the same centre and radius to the bit; the grid's cosines and sines are NumPy's, computed here
and passed in, only when the straight step is not free.

The library is compiled once per machine by :func:`switchpot.codegen.native.shared_library`
(kept in ``<model cache>/native/``). Without a compiler (one warning), with
``SWITCHPOT_NO_NATIVE=1``, for 3-D scenes and for scenes whose clearance goes through a
KD-tree (more than ``kdtree_threshold`` obstacles of one kind), :func:`kernel` returns ``None``
and the Python code runs.
"""

from __future__ import annotations

import ctypes
import math
import weakref
from collections.abc import Sequence
from importlib import resources

import numpy as np
from numpy.typing import ArrayLike

from switchpot.codegen.native import enabled, shared_library
from switchpot.geometry import Scene

__all__ = ["Kernel", "kernel", "library"]

#: Status codes of the C searches.
_FOUND, _NONE, _NEED_TRIG = 1, 0, 2
#: Most sizes the C search takes (``MAX_SIZES`` in bubbles.c).
MAX_SIZES = 64

_state: dict[str, ctypes.CDLL | None] = {}
_kernels: weakref.WeakKeyDictionary[Scene, Kernel | None] = weakref.WeakKeyDictionary()

_D, _L, _P, _I = ctypes.c_double, ctypes.c_long, ctypes.c_void_p, ctypes.c_int


def library() -> ctypes.CDLL | None:
    """The compiled ``bubbles.c`` (compiled or loaded on the first call of the process), or
    ``None`` when native code is off or cannot be built."""
    if not enabled():
        return None
    if "lib" not in _state:
        source = resources.files(__package__).joinpath("bubbles.c").read_text()
        lib = shared_library(source, "bubbles", fallback="the bubble search runs in Python")
        if lib is not None:
            lib.switchpot_clearance.argtypes = [_P, _L, _P, _P]
            lib.switchpot_clearance.restype = None
            lib.switchpot_find_free.argtypes = [_P, _D, _D, _D, _D, _D, _D, _L, _L, _P, _P, _P,
                                                _I, _P]
            lib.switchpot_find_free.restype = _I
            lib.switchpot_find_sized.argtypes = [_P, _D, _D, _D, _D, _D, _L, _P, _P, _L, _L, _D,
                                                 _P, _P, _P, _I, _P]
            lib.switchpot_find_sized.restype = _I
        _state["lib"] = lib
    return _state["lib"]


def kernel(scene: Scene) -> Kernel | None:
    """The compiled searches for ``scene`` (built once per scene), or ``None`` where the
    Python code must run (see the module's notes)."""
    if not enabled():
        return None
    try:
        return _kernels[scene]
    except KeyError:
        pass
    lib = library()
    single = getattr(scene, "_point_clearance", None)
    found = Kernel(lib, single) if lib is not None and single is not None else None
    _kernels[scene] = found
    return found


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
        self._scene_p = _pointer(self._scene)
        self._out = np.zeros(3)
        self._out_p = _pointer(self._out)
        self._clearance = lib.switchpot_clearance
        self._free = lib.switchpot_find_free
        self._sized = lib.switchpot_find_sized
        # per sampling: (fractions or xi, beta, angles, cos, sin) arrays and their pointers
        self._grids: dict[tuple, tuple] = {}
        self._sizes: dict[tuple, tuple] = {}

    def clearance(self, points: ArrayLike) -> np.ndarray:
        """:meth:`Scene.clearance` of finite points, shape ``(N, 2)``."""
        p = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
        out = np.empty(len(p))
        self._clearance(self._scene_p, len(p), _pointer(p), _pointer(out))
        return out

    def _grid(self, key: tuple, steps: np.ndarray) -> tuple:
        grid = self._grids.get(key)
        if grid is None:
            directions = key[0]
            beta = np.linspace(-np.pi, np.pi, directions, endpoint=False)
            angles, cos, sin = np.empty(directions), np.empty(directions), np.empty(directions)
            steps = np.ascontiguousarray(steps, dtype=np.float64)
            grid = (beta, angles, cos, sin, steps, _pointer(cos), _pointer(sin), _pointer(steps))
            self._grids[key] = grid
        return grid

    @staticmethod
    def _trig(grid: tuple, rx: float, ry: float, gx: float, gy: float) -> None:
        # the reference's beta + atan2(gap[1], gap[0]), then NumPy's cos and sin
        beta, angles, cos, sin = grid[:4]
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
        rx, ry = float(position[0]), float(position[1])  # type: ignore[index]
        gx, gy = float(target[0]), float(target[1])  # type: ignore[index]
        if not math.isfinite(rx + ry + gx + gy):
            return NotImplemented
        key = (directions, radial_steps, step)
        grid = self._grids.get(key)
        if grid is None:
            grid = self._grid(key, np.linspace(0.0, step, radial_steps + 1))
        args = [self._scene_p, rx, ry, gx, gy, radius, step, directions, radial_steps,
                grid[7], grid[5], grid[6], 0, self._out_p]
        status = self._free(*args)
        if status == _NEED_TRIG:
            self._trig(grid, rx, ry, gx, gy)
            args[12] = 1
            status = self._free(*args)
        if status == _FOUND:
            return self._out[:2].copy()
        return None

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
        rx, ry = float(position[0]), float(position[1])  # type: ignore[index]
        gx, gy = float(target[0]), float(target[1])  # type: ignore[index]
        n = len(radii)
        if not math.isfinite(rx + ry + gx + gy) or not 0 < n <= MAX_SIZES:
            return NotImplemented
        size_key = (tuple(radii), tuple(steps))
        sizes = self._sizes.get(size_key)
        if sizes is None:
            r = np.array(radii, dtype=np.float64)
            s = np.array(steps, dtype=np.float64)
            sizes = (r, s, _pointer(r), _pointer(s))
            self._sizes[size_key] = sizes
        key = (directions, radial_steps, None)
        grid = self._grids.get(key)
        if grid is None:
            grid = self._grid(key, fractions)
        args = [self._scene_p, rx, ry, gx, gy, Ri, n, sizes[2], sizes[3], directions,
                radial_steps, preference, grid[7], grid[5], grid[6], 0, self._out_p]
        status = self._sized(*args)
        if status == _NEED_TRIG:
            self._trig(grid, rx, ry, gx, gy)
            args[15] = 1
            status = self._sized(*args)
        if status == _FOUND:
            out = self._out
            return out[:2].copy(), radii[int(out[2])]
        if status == _NONE:
            return None
        return NotImplemented
