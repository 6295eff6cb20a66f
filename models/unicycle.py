"""Differentially driven unicycle (dissertation Sec. 3.2, SPEC section 3).

``q = [xc, yc, theta]``, ``nu = [v, thetadot]``, ``tau = [tau_r, tau_l]`` (right and left wheel
torques). The input map is read off the virtual work of the wheel torques, as the dissertation
does for the tricycle (2.20): ``rw dphi_r = cos th dx + sin th dy + bw dth`` and
``rw dphi_l = cos th dx + sin th dy - bw dth``.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

from switchpot.fields import field
from switchpot.models.parameters import PhysicalParameters

if TYPE_CHECKING:
    from switchpot.models.core import NonholonomicModel


@dataclasses.dataclass(frozen=True)
class UnicycleParameters(PhysicalParameters):
    """Physical constants of the unicycle (SI); each field's unit and meaning are declared with
    it."""

    m: float = field(18.2, gt=0, unit="kg", doc="Mass.")
    Iz: float = field(0.39375, gt=0, unit="kg m^2", doc="Yaw inertia about the axle midpoint.")
    rw: float = field(0.0825, gt=0, unit="m", doc="Wheel radius.")
    bw: float = field(0.1624, gt=0, unit="m", doc="Half the distance between the wheels.")
    Ri: float = field(
        0.203,
        gt=0,
        unit="m",
        doc="Radius of the disc that encloses the robot (used by the bubbles, not the dynamics).",
    )


#: Table 3.1 of the dissertation.
UNICYCLE_TABLE_3_1 = UnicycleParameters()


def build(parameters: UnicycleParameters = UNICYCLE_TABLE_3_1) -> NonholonomicModel:
    """The unicycle of Sec. 3.2 as a reduced nonholonomic model.

    Parameters
    ----------
    parameters : UnicycleParameters
        Physical constants; default Table 3.1.

    Returns
    -------
    NonholonomicModel
        State ``x = [xc, yc, theta, v, thetadot]``, input ``[tau_r, tau_l]`` [N m].
    """
    # sympy here, not at import: the parameter set is read by the scenario files and the
    # navigation without deriving anything (a cached model needs no symbols)
    import sympy as sp

    from switchpot.models.core import reduce_lagrangian

    xc, yc, th = sp.symbols("xc yc theta", real=True)
    xd, yd, thd = sp.symbols("xc_dot yc_dot theta_dot", real=True)
    v, w = sp.symbols("v thetadot", real=True)
    tau_r, tau_l = sp.symbols("tau_r tau_l", real=True)
    dx, dy, dth = sp.symbols("delta_xc delta_yc delta_theta", real=True)
    m, Iz, rw, bw, Ri = sp.symbols("m Iz rw bw Ri", positive=True)

    kinetic = sp.Rational(1, 2) * m * (xd**2 + yd**2) + sp.Rational(1, 2) * Iz * thd**2
    rolling = sp.cos(th) * dx + sp.sin(th) * dy
    work = tau_r * (rolling + bw * dth) / rw + tau_l * (rolling - bw * dth) / rw
    return reduce_lagrangian(
        "unicycle",
        (xc, yc, th),
        velocities=(xd, yd, thd),
        lagrangian=kinetic,
        constraints=sp.Matrix([[sp.sin(th), -sp.cos(th), 0]]),
        null_space=sp.Matrix([[sp.cos(th), 0], [sp.sin(th), 0], [0, 1]]),
        speeds=(v, w),
        inputs=(tau_r, tau_l),
        virtual_work=work,
        variations=(dx, dy, dth),
        parameters=parameters,
        parameter_symbols=(m, Iz, rw, bw, Ri),
        description="differential-drive unicycle, Sec. 3.2 / Table 3.1 "
        "(x=[xc,yc,theta,v,thetadot])",
    )
