"""Back-driven tricycle (dissertation Sec. 2.2.1, Fig. 2.2).

``q = [x, y, theta, beta]`` (rear-axle midpoint ``O``, heading, steering angle),
``nu = [v, betadot]``, ``tau = [tau_s, tau_m]`` (steering torque, drive torque split equally by
a differential to the rear wheels). Kinematics (2.12): ``thetadot = v tan(beta) / l``.

Kinetic energy. The dissertation writes (2.15)-(2.18) in terms of ``v`` and ``thetadot``; here the
frame's translational energy is written with the true velocity of its centre of mass ``C`` (a
distance ``d`` ahead of ``O``), ``1/2 mp |d/dt (O + d e_heading)|^2``. On the constraint the two
agree. Derived both ways, the reduced dynamics are identical (``benchmarks/bench_departures.py``,
``docs/DEPARTURES.md`` entry 7: difference 0.0 at 200 random states): the departure is of form
only; the physical form is kept because it is the one a user extending the model would write.
Wheel spins are eliminated with the rolling relations (2.14); wheel masses sit at the wheel
centres.

The input map ``E`` comes from the virtual work (2.20) and equals (2.21).

Parameters are our choice (a small car-like robot, about the unicycle's size: wheelbase 16 cm,
track 20 cm, 4.6 kg, with a geared steering servo), documented in :class:`TricycleParameters`.
The steering servo's reflected inertia ``Js`` (rotor inertia times the squared gear ratio) is not
in (2.15): without it the steering's inertia is one small wheel's, ``S^T M S`` is nearly singular
and the certified torque bound (2.46) of any potential law becomes useless.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

from switchpot.fields import field
from switchpot.models.parameters import PhysicalParameters

if TYPE_CHECKING:
    from switchpot.models.core import NonholonomicModel


@dataclasses.dataclass(frozen=True)
class TricycleParameters(PhysicalParameters):
    """Physical constants of the back-driven tricycle (SI); defaults: a small car-like robot.
    Each field's unit and meaning are declared with it."""

    mp: float = field(4.0, gt=0, unit="kg", doc="Frame mass without the wheels.")
    Ip: float = field(
        0.04, gt=0, unit="kg m^2", doc="Frame yaw inertia about its centre of mass C."
    )
    mw: float = field(0.2, gt=0, unit="kg", doc="Mass of each wheel.")
    Iw: float = field(
        0.00016, gt=0, unit="kg m^2", doc="Spin inertia of each wheel about its axle."
    )
    Id: float = field(
        0.00008, gt=0, unit="kg m^2", doc="Inertia of each wheel about a diameter."
    )
    Js: float = field(
        0.02,
        gt=0,
        unit="kg m^2",
        doc="Reflected inertia of the steering servo (rotor inertia times the squared gear "
        "ratio), turning with the steering rate ``betadot``.",
    )
    r: float = field(0.04, gt=0, unit="m", doc="Wheel radius.")
    b: float = field(0.10, gt=0, unit="m", doc="Half track: distance from O to each rear wheel.")
    l: float = field(
        0.16, gt=0, unit="m", doc="Wheelbase: distance from O to the steering axis S."
    )
    d: float = field(
        0.07,
        gt=0,
        unit="m",
        doc="Distance from O to the frame's centre of mass C, along the heading.",
    )
    Ri: float = field(
        0.23,
        gt=0,
        unit="m",
        doc="Radius of the enclosing disc, centred at the steering axis S (for bubbles): S is "
        "the point at which the tricycle moves as a unicycle does.",
    )


#: Our default tricycle (the dissertation gives no numbers for it).
TRICYCLE_DEFAULT = TricycleParameters()


def build(parameters: TricycleParameters = TRICYCLE_DEFAULT) -> NonholonomicModel:
    """The back-driven tricycle of Sec. 2.2.1 as a reduced nonholonomic model.

    Returns
    -------
    NonholonomicModel
        State ``x = [x, y, theta, beta, v, betadot]``, input ``[tau_s, tau_m]`` [N m].
    """
    # sympy here, not at import: the parameter set is read by the scenario files and the
    # navigation without deriving anything (a cached model needs no symbols)
    import sympy as sp

    from switchpot.models.core import reduce_lagrangian

    x, y, th, be = sp.symbols("x y theta beta", real=True)
    xd, yd, thd, bed = sp.symbols("x_dot y_dot theta_dot beta_dot", real=True)
    v, betadot = sp.symbols("v betadot", real=True)
    tau_s, tau_m = sp.symbols("tau_s tau_m", real=True)
    dx, dy, dth, dbe = sp.symbols("delta_x delta_y delta_theta delta_beta", real=True)
    mp, Ip, mw, Iw, Id, Js, r, b, l, d, Ri = sp.symbols(
        "mp Ip mw Iw Id Js r b l d Ri", positive=True
    )

    heading = sp.Matrix([sp.cos(th), sp.sin(th)])
    lateral = sp.Matrix([-sp.sin(th), sp.cos(th)])
    vO = sp.Matrix([xd, yd])
    forward = (vO.T * heading)[0, 0]  # rolling speed of O along the heading

    def translational(offset_along: sp.Expr, offset_lateral: sp.Expr) -> sp.Expr:
        vel = vO + thd * (offset_along * lateral - offset_lateral * heading)
        return (vel.T * vel)[0, 0]

    # rolling (2.14): r phil' = v - thd b, r phir' = v + thd b, (r phif')^2 = v^2 + thd^2 l^2
    kinetic = sp.Rational(1, 2) * (
        mp * translational(d, 0) + Ip * thd**2
        + mw * translational(0, b) + Iw * ((forward - thd * b) / r) ** 2 + Id * thd**2
        + mw * translational(0, -b) + Iw * ((forward + thd * b) / r) ** 2 + Id * thd**2
        + mw * translational(l, 0) + Iw * (forward**2 + thd**2 * l**2) / r**2
        + Id * (thd + bed) ** 2
        + Js * bed**2
    )
    # rear axle and front wheel roll without slipping sideways
    constraints = sp.Matrix(
        [
            [sp.sin(th), -sp.cos(th), 0, 0],
            [sp.sin(th + be), -sp.cos(th + be), -l * sp.cos(be), 0],
        ]
    )
    null_space = sp.Matrix([[sp.cos(th), 0], [sp.sin(th), 0], [sp.tan(be) / l, 0], [0, 1]])
    # (2.20): dW = tau_s dbeta + tau_m/2 (dphi_l + dphi_r), r(dphi_l + dphi_r) = 2(cos dx + sin dy)
    work = tau_s * dbe + tau_m / 2 * (2 * (sp.cos(th) * dx + sp.sin(th) * dy) / r)
    return reduce_lagrangian(
        "tricycle",
        (x, y, th, be),
        velocities=(xd, yd, thd, bed),
        lagrangian=kinetic,
        constraints=constraints,
        null_space=null_space,
        speeds=(v, betadot),
        inputs=(tau_s, tau_m),
        virtual_work=work,
        variations=(dx, dy, dth, dbe),
        parameters=parameters,
        parameter_symbols=(mp, Ip, mw, Iw, Id, Js, r, b, l, d, Ri),
        description="back-driven tricycle, Sec. 2.2.1 (x=[x,y,theta,beta,v,betadot])",
    )
