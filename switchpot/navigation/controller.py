"""Controllers A (3.15) and B (3.19) for any planar vehicle, with their certified bounds
(SPEC sections 2 and 3): :class:`BubbleController`, :func:`bubble_controller`, :func:`bubble_chi_m`.

Each is the general law of :mod:`switchpot.control` (:func:`~switchpot.control.potential_law`)
with a potential of :mod:`switchpot.navigation.potentials` and the damping schedule of
:class:`~switchpot.navigation.parameters.BubbleControlParameters`, compiled for the vehicle's
model. The bounds the switching needs are the generic ones of :mod:`switchpot.bounds` computed
for that model: ``mu`` (2.38) and ``|B|_m`` over the bubble's configurations, ``chi_m`` (2.45)
maximised over the bubble, and from them the ``Kp`` interval of (2.24), (2.34), (2.46).

The bubble's configurations are parametrised by ``z = [eps, phi, theta, e_1 ...]``: the
reference point at ``R eps (cos phi, sin phi)``, the steered heading ``theta`` and each other
coordinate at ``rest_j + spread_j e_j``. The bounds hold in every bubble (they are invariant
under the planar motion that maps one bubble onto another), so each is computed once per bubble
radius.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import TYPE_CHECKING, Literal

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from switchpot.bounds import B_norm_m, GainInterval, Maximum, chi_m, gain_interval, mu
from switchpot.control import BubbleFrame, _world_to_bubble_sx, lyapunov_function, potential_law
from switchpot.errors import SwitchpotError
from switchpot.navigation.parameters import BubbleControlParameters, check_kind
from switchpot.navigation.potentials import bubble_potential, centred_potential, steered_pose
from switchpot.navigation.vehicle import PlanarVehicle

if TYPE_CHECKING:
    from switchpot.codegen.compiled import CompiledModel

__all__ = [
    "BubbleController",
    "bubble_chi_m",
    "bubble_controller",
    "bubble_damping",
    "configuration_samples",
]

#: Grid of ``chi_m``'s maximisation per extra coordinate (beyond Fig. 3.2's (45, 49, 49)).
EXTRA_GRID = 9

#: How close to its barrier an extra coordinate is searched, ``|e| <= EXTRA_EDGE``. Not 0.99 as
#: for the radius: a rest barrier ``w e^2 / (1 - e^2)`` has ``chi1 -> 2 lam / (w spread)`` at
#: its edge, which exceeds the interior maximum for a small weight ``w``, so the supremum must
#: be searched up to the edge itself (the grid's end points sit there).
EXTRA_EDGE = 1.0 - 1e-6


def bubble_damping(
    kind: Literal["A", "B"], vehicle: PlanarVehicle, parameters: BubbleControlParameters
) -> ca.Function:
    """Table 3.1's damping schedule ``alpha_hat`` as a function of the configuration.

    Parameters
    ----------
    kind : {"A", "B"}
    vehicle : PlanarVehicle
    parameters : BubbleControlParameters

    Returns
    -------
    casadi.Function
        ``(q[n], bubble[4]) -> alpha_hat`` in ``(0, alpha_hat_m]``.
    """
    q, b = ca.SX.sym("q", vehicle.n), ca.SX.sym("bubble", 4)
    alpha = parameters.alpha_hat(kind, _world_to_bubble_sx(steered_pose(vehicle, q), b), b[3])
    return ca.Function(f"alpha_hat_{kind}", [q, b], [alpha], ["q", "bubble"], ["alpha_hat"])


def configuration_samples(vehicle: PlanarVehicle, headings: ArrayLike = (0.0,)) -> np.ndarray:
    """Configurations at the bubble centre over ``headings`` and the range of every other
    coordinate (``rest +- spread``, :data:`EXTRA_GRID` values each): where ``mu`` and ``|B|_m``
    are evaluated (they depend on neither the position nor, by symmetry, the heading; they may
    depend on a steering angle).

    Parameters
    ----------
    vehicle : PlanarVehicle
    headings : array_like, optional
        Steered headings [rad].

    Returns
    -------
    numpy.ndarray
        Shape ``(N, n)``.
    """
    lay = vehicle.layout
    axes = [np.asarray(headings, dtype=float).ravel()]
    for rest, spread in zip(vehicle.rest, vehicle.spread, strict=True):
        axes.append(rest + spread * np.linspace(-0.99, 0.99, EXTRA_GRID))
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))
    Q = np.zeros((grid.shape[0], lay.n))
    Q[:, list(lay.others)] = grid[:, 1:]
    Q[:, lay.heading] = grid[:, 0] - Q[:, list(vehicle.steering)].sum(axis=1)
    return Q


def _parametrisation(vehicle: PlanarVehicle, R: float) -> ca.Function:
    """``z = [eps, phi, theta, e...] -> q`` over the bubble of free radius ``R`` (for the unicycle
    Fig. 3.2's map ``[R eps cos phi, R eps sin phi, theta]``, term for term)."""
    lay = vehicle.layout
    z = ca.SX.sym("z", 3 + len(lay.others))
    q = [ca.SX(0)] * lay.n
    q[lay.position[0]] = R * z[0] * ca.cos(z[1])
    q[lay.position[1]] = R * z[0] * ca.sin(z[1])
    for k, (j, rest, spread) in enumerate(
        zip(lay.others, vehicle.rest, vehicle.spread, strict=True)
    ):
        q[j] = rest + spread * z[3 + k]
    heading = z[2]
    for j in vehicle.steering:
        heading = heading - q[j]  # z[2] is the steered heading
    q[lay.heading] = heading
    if vehicle.offset:  # z places the reference point: the position sits offset behind it
        q[lay.position[0]] = q[lay.position[0]] - vehicle.offset * ca.cos(heading)
        q[lay.position[1]] = q[lay.position[1]] - vehicle.offset * ca.sin(heading)
    return ca.Function("polar", [z], [ca.vertcat(*q)])


@functools.cache
def bubble_chi_m(
    kind: Literal["A", "B"],
    vehicle: PlanarVehicle,
    parameters: BubbleControlParameters,
    R: float,
    *,
    eps_max: float = 0.99,
    grid: tuple[int, ...] | None = None,
) -> Maximum:
    """``chi_m`` (2.45) of controller ``kind`` for ``vehicle`` in a bubble of free radius ``R``,
    maximised over ``eps in [0, eps_max]``, ``phi, theta in [-pi, pi]`` and every other
    coordinate up to its barrier (:data:`EXTRA_EDGE`), with ``mu`` of the same configurations.

    Cached: each (kind, vehicle, parameters, R) is maximised once per process, and once per
    cache folder across processes (:func:`switchpot.bounds.maximise` keeps the result on disk,
    keyed by the objective, which holds the model, the parameters and ``R``; the record's label
    names the compiled model's cache key, the kind, ``R`` and the search settings). A run loads
    the 13 maxima of the maze's adaptive bubbles in milliseconds instead of 2-4 s.

    Parameters
    ----------
    kind : {"A", "B"}
    vehicle : PlanarVehicle
    parameters : BubbleControlParameters
    R : float
        Free radius [m].
    eps_max : float, optional
        Upper end of ``eps``.
    grid : tuple of int, optional
        Grid points in ``(eps, phi, theta)``; default Fig. 3.2's (45, 49, 49) for a unicycle-like
        vehicle and (25, 25, 25) otherwise (the L-BFGS-B refinement finds the tricycle's maxima
        to 1e-12 from either, in a tenth of the time); each other coordinate adds
        :data:`EXTRA_GRID`.

    Returns
    -------
    Maximum
        ``value = chi_m``; ``argmax = [eps, phi, theta, e...]``.
    """
    check_kind(kind)
    R = float(R)
    if not (R > 0 and 0 < eps_max < 1):
        raise SwitchpotError(f"need R > 0 and 0 < eps_max < 1; got R = {R}, eps_max = {eps_max}.")
    extras = len(vehicle.layout.others)
    if grid is None:
        grid = (45, 49, 49) if vehicle.is_unicycle_like else (25, 25, 25)
    grid = tuple(int(g) for g in grid) + (EXTRA_GRID,) * extras
    mu_value = _chi_mu(vehicle)
    alpha_hat_m = parameters.alpha_hat_m(kind)
    return chi_m(
        vehicle.model,
        centred_potential(kind, vehicle, parameters.gamma),
        lam=parameters.lam,
        alpha_hat_m=alpha_hat_m,
        mu=mu_value,
        parametrisation=_parametrisation(vehicle, R),
        lower=(0.0, -np.pi, -np.pi) + (-EXTRA_EDGE,) * extras,
        upper=(eps_max, np.pi, np.pi) + (EXTRA_EDGE,) * extras,
        potential_parameters=[R],
        grid=grid,
        # for a person reading the cache (the objective alone already keys it)
        label={
            "bound": "chi_m (2.45)",
            "model": vehicle.model.name,
            "model_key": vehicle.model.key,
            "kind": kind,
            "R": R,
            "eps_max": eps_max,
            "grid": list(grid),
            "lam": parameters.lam,
            "gamma": parameters.gamma,
            "alpha_hat_m": alpha_hat_m,
            "mu": mu_value,
        },
    )


@functools.cache
def _chi_mu(vehicle: PlanarVehicle) -> float:
    """``mu`` over the configurations ``chi_m`` is maximised on: the same for every radius and
    controller, so computed once per vehicle."""
    return mu(vehicle.model, configuration_samples(vehicle, np.linspace(-np.pi, np.pi, 9)))


@dataclasses.dataclass(frozen=True, eq=False)
class BubbleController:
    """Controller A or B: the general law with a bubble potential, for one vehicle.

    Attributes
    ----------
    kind : str
        ``"A"`` (3.15) or ``"B"`` (3.19).
    parameters : BubbleControlParameters
    vehicle : PlanarVehicle
    potential : casadi.Function
        ``(q, bubble[4]) -> U_inf``.
    damping : casadi.Function
        ``(q, bubble[4]) -> alpha_hat``.
    law : casadi.Function
        ``(x[nx], params[5]) -> tau[m]``, ``params = [Kp, x0, y0, angle, R]``.
    lyapunov : casadi.Function
        ``(x, params) -> (V, U_Sigma, U_KE)``.
    """

    kind: str
    parameters: BubbleControlParameters
    vehicle: PlanarVehicle
    potential: ca.Function
    damping: ca.Function
    law: ca.Function
    lyapunov: ca.Function

    @property
    def model(self) -> CompiledModel:
        """The vehicle's compiled model."""
        return self.vehicle.model

    def params(self, Kp: float, bubble: BubbleFrame) -> np.ndarray:
        """The law's parameter vector ``[Kp, x0, y0, angle, R]``.

        Parameters
        ----------
        Kp : float
            Proportional gain [J], inside :meth:`gain_interval`.
        bubble : BubbleFrame

        Returns
        -------
        numpy.ndarray
            Shape ``(5,)``.
        """
        # np.concatenate([[float(Kp)], bubble.vector()]) in one array: the same doubles
        return np.array((float(Kp), bubble.x, bubble.y, bubble.angle, bubble.R), dtype=float)

    @functools.cached_property
    def B_norm(self) -> float:
        """``|B|_m`` over the vehicle's configurations (:func:`configuration_samples`)."""
        return B_norm_m(self.model, configuration_samples(self.vehicle))

    @functools.cached_property
    def mu(self) -> float:
        """Half the smallest eigenvalue of ``S^T M S`` over the vehicle's configurations."""
        return mu(self.model, configuration_samples(self.vehicle))

    def chi_m(self, R: float) -> float:
        """``chi_m`` (2.45) of this controller in a bubble of free radius ``R`` [m] (cached)."""
        return bubble_chi_m(self.kind, self.vehicle, self.parameters, float(R)).value

    def gain_interval(self, x: ArrayLike, bubble: BubbleFrame) -> GainInterval:
        """The ``Kp`` interval for state ``x`` in ``bubble`` ((2.24), (2.33), (2.45)).

        Parameters
        ----------
        x : array_like
            The state ``[q; nu]`` in the world, shape ``(nx,)``.
        bubble : BubbleFrame

        Returns
        -------
        GainInterval
            Call ``.pick()`` for a gain, ``.require()`` to raise
            :class:`switchpot.errors.InfeasibleGainError` when it is empty.
        """
        x = np.asarray(x, dtype=float).ravel()
        _, U_sigma, U_KE = self.lyapunov(x, self.params(0.0, bubble))
        return gain_interval(
            float(U_sigma),
            float(U_KE),
            U_KE_max=self.parameters.U_KE_max,
            tau_max=self.parameters.tau_max,
            B_norm=self.B_norm,
            chi_m=self.chi_m(bubble.R),
        )


def bubble_controller(
    kind: Literal["A", "B"], vehicle: PlanarVehicle, parameters: BubbleControlParameters
) -> BubbleController:
    """Build controller A or B of Ch. 3 for ``vehicle`` on the general law.

    Parameters
    ----------
    kind : {"A", "B"}
    vehicle : PlanarVehicle
    parameters : BubbleControlParameters

    Returns
    -------
    BubbleController
    """
    check_kind(kind)
    potential = bubble_potential(kind, vehicle, parameters.gamma)
    damping = bubble_damping(kind, vehicle, parameters)
    model = vehicle.model
    return BubbleController(
        kind=kind,
        parameters=parameters,
        vehicle=vehicle,
        potential=potential,
        damping=damping,
        law=potential_law(
            model, potential, lam=parameters.lam, alpha_hat=damping, name=f"controller_{kind}"
        ),
        lyapunov=lyapunov_function(model, potential, lam=parameters.lam),
    )
