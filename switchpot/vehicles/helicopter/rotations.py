"""Frames and rotations of the hover-mode helicopter: the map-to-NED map and the SO(3) helpers,
on numpy arrays (analysis, flights and plots) and their CasADi SX twins (inside the controllers).

Frames: NED for the vehicle (``e3`` down). Scenes and plans (``switchpot.maps``) are z-up; the
map-to-NED map is the half turn about x, ``p_ned = diag(1, -1, -1) p_map`` (its own inverse).

Apart because the controller, the flights, the certificate and the plots all read attitudes and
none of these helpers depends on a gain or a model.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: Half turn about x: z-up map coordinates <-> NED (self-inverse, det +1).
MAP_TO_NED = np.diag([1.0, -1.0, -1.0])


# ---------------------------------------------------------------------------------------------
# numpy helpers (analysis and plots; the controllers use the SX twins below)
# ---------------------------------------------------------------------------------------------


def _as_R(R: ArrayLike) -> FloatArray:
    a = np.asarray(R, dtype=float)
    return a.reshape(3, 3, order="F") if a.shape == (9,) else a.reshape(3, 3)


def vr_of(R: ArrayLike, R_r: ArrayLike) -> float:
    """``Vr = 3 - tr(Rr^T R)`` (5.13)/(5.17), in ``[0, 4]``."""
    return float(3.0 - np.trace(_as_R(R_r).T @ _as_R(R)))


def s_delta(R: ArrayLike, R_r: ArrayLike) -> FloatArray:
    """``s_delta = vee(Rr^T R - R^T Rr)``, shape ``(3,)``: ``2 sin(phi) n`` for ``Rr^T R =
    Rot(n, phi)``, so that ``Vr' = Omega^T s_delta``."""
    M = _as_R(R_r).T @ _as_R(R)
    A = M - M.T
    return np.array([A[2, 1], A[0, 2], A[1, 0]])


def rotation_angle(R: ArrayLike, R_r: ArrayLike | None = None) -> float:
    """Angle ``phi`` of ``Rr^T R`` (of ``R`` when ``R_r`` is None) [rad], in ``[0, pi]``."""
    M = _as_R(R) if R_r is None else _as_R(R_r).T @ _as_R(R)
    return float(np.arccos(np.clip((np.trace(M) - 1.0) / 2.0, -1.0, 1.0)))


def heading_of(R: ArrayLike) -> float:
    """Heading (5.35): direction of the body x-axis projected on the horizontal [rad].

    A single angle about the vertical (what the yaw compensator regulates), not an Euler
    decomposition: it never enters the attitude law.
    """
    Rm = _as_R(R)
    return float(math.atan2(Rm[1, 0], Rm[0, 0]))


def _rot_z(phi: float) -> FloatArray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _orthonormalise(R: FloatArray) -> FloatArray:
    """Nearest rotation (polar factor): removes the slow RK4 drift off SO(3)."""
    U, _, Vt = np.linalg.svd(R)
    return U @ Vt


def _tilt(vec: FloatArray) -> FloatArray:
    """Angle of each row of ``vec`` (shape (n, 3)) from the upward vertical ``-e3`` [rad]."""
    n = np.linalg.norm(vec, axis=1)
    return np.arccos(np.clip(-vec[:, 2] / np.where(n > 0, n, 1.0), -1.0, 1.0))


# ---------------------------------------------------------------------------------------------
# SX building blocks
# ---------------------------------------------------------------------------------------------


def _skew(w: ca.SX) -> ca.SX:
    return ca.vertcat(
        ca.horzcat(0, -w[2], w[1]), ca.horzcat(w[2], 0, -w[0]), ca.horzcat(-w[1], w[0], 0)
    )


def _vee(M: ca.SX) -> ca.SX:
    return ca.vertcat(M[2, 1], M[0, 2], M[1, 0])


def _rz(phi: ca.SX) -> ca.SX:
    c, s = ca.cos(phi), ca.sin(phi)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def _wrap(angle: ca.SX) -> ca.SX:
    return ca.atan2(ca.sin(angle), ca.cos(angle))


def _angle_from_down(vec: ca.SX) -> ca.SX:
    """Angle of ``vec`` from ``-e3`` (straight up in NED) [rad]."""
    return ca.atan2(ca.sqrt(vec[0] ** 2 + vec[1] ** 2 + 1e-300), -vec[2])
