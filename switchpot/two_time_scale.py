"""The canonical two-time-scale form of Sec. 2.4, (2.47)-(2.51), for any underactuated vehicle.

The configuration splits into a fast part ``y_f`` and a slow part ``y_s`` (2.47)-(2.48) with the
triangular dynamics

* (2.49) ``y_i^(r_i) = g_i(y_f, u)``, ``i = 1..N_f``: the **fast subsystem**, fully actuated,
  either as it stands or after a feedback linearisation; an exponential tracking controller
  ``u = gamma_f(y_f - y_f_hat)`` takes it to a reference ``y_f_hat`` at the rate ``lambda_f``;
* (2.50) ``y_s' = g_s(y_s, y_f, u)``: the **slow subsystem**, which the inputs reach only through
  ``y_f``; a bounded potential ``U_Sigma(y_s)`` gives the feedback ``y_f_hat = gamma_s(y_s)``
  (Fig. 2.4), under which it converges at the rate ``lambda_s``;
* (2.51) ``N_f + N_s > m >= N_f >= N_s``: underactuated overall.

Theorem 1.5 (singular perturbations) makes the composition exponentially stable when the two
rates are far enough apart: the slow level sees the fast one at its equilibrium ``y_f = y_f_hat``.
The separation is ``eps = lambda_s / lambda_f`` (the text's ``eps``, "the reciprocal of the high
proportional gain required for the fast subsystem controller", made a ratio of rates). The text
proves that some ``eps* > 0`` suffices and gives no value of it (Remark 5.9: "high-enough
time-constant separation"); the one separation it designs with is Table 5.1's helicopter,
``lambda_s / lambda_f = 0.0808 / 0.704 = 0.1148`` (App. B's rates), which it flies in Figs.
5.4-5.7. :data:`SEPARATION_LIMIT` is that number: a design is reported as separated when its
``eps`` is no larger. It is a yardstick, not ``eps*``: for the simplest instance, a
double integrator under a critically damped potential law whose fast level is a first-order lag,
the composition converges exactly when ``eps < 2`` (Routh-Hurwitz, checked in
``tests/switchpot/test_two_time_scale.py``).

The rates here are those of the closed loops' linearisations about their equilibria, from the
eigenvalues of each channel (:class:`FirstOrderLoop`, :class:`SecondOrderLoop`): the fast
subsystem's rate is its slowest channel's (the reference is tracked no faster), the slow
subsystem's is its fastest channel's (the mode that comes nearest the fast level).

Vehicles: the wheeled pendulum (Ch. 4, ``y_f = [alpha, theta]`` feedback-linearised, the pitch
reference from the potential (4.62)) and the helicopter (Ch. 5, ``y_f`` the attitude on SO(3)
under the LLC (5.12), the reference attitude from the potential (5.20)-(5.24)) each state their
subsystems with these classes and compose their levels with :class:`TwoLevelController`.
"""

from __future__ import annotations

import cmath
import dataclasses
import math
from collections.abc import Callable
from typing import Any, Generic, Literal, Protocol, TypeVar

from switchpot.certificates import Check
from switchpot.errors import InvalidParameterError, shown

__all__ = [
    "SEPARATION_LIMIT",
    "FastSubsystem",
    "FirstOrderLoop",
    "Loop",
    "SecondOrderLoop",
    "SlowSubsystem",
    "TwoLevelController",
    "TwoTimeScale",
]

#: The separation the dissertation designs with: Table 5.1's ``lambda_s / lambda_f`` (App. B's
#: exponential rates of the helicopter's HLC and LLC), 0.1148.
SEPARATION_LIMIT = 0.0808 / 0.704


def _positive(owner: str, name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise InvalidParameterError(f"{owner}.{name} = {shown(value)} must be finite and > 0.")
    return v


class Loop(Protocol):
    """One channel of a subsystem, linear or linearised: its poles and decay rates."""

    name: str

    @property
    def poles(self) -> tuple[complex, ...]: ...

    @property
    def rate(self) -> float:
        """Decay rate of the slowest mode, ``-max Re(pole)`` [1/s]."""
        ...

    @property
    def fastest(self) -> float:
        """Decay rate of the fastest mode, ``-min Re(pole)`` [1/s]."""
        ...


@dataclasses.dataclass(frozen=True)
class FirstOrderLoop:
    """``y' = rate (y_ref - y)``: a first-order lag (one pole at ``-rate``).

    Attributes
    ----------
    rate : float
        [1/s], > 0.
    name : str
    """

    rate: float
    name: str = ""

    def __post_init__(self) -> None:
        _positive("FirstOrderLoop", "rate", self.rate)

    @property
    def poles(self) -> tuple[complex, ...]:
        return (complex(-self.rate, 0.0),)

    @property
    def fastest(self) -> float:
        return self.rate

    def law(self, error: Any) -> Any:
        """``y' = -rate (y - y_ref)`` for ``error = y - y_ref`` (floats, arrays or CasADi)."""
        return -self.rate * error


@dataclasses.dataclass(frozen=True)
class SecondOrderLoop:
    """``inertia y'' = -stiffness (y - y_ref) - damping y'``: a tracking loop, or a nonlinear
    loop's linearisation about its equilibrium (poles: roots of ``inertia s^2 + damping s +
    stiffness``).

    Attributes
    ----------
    stiffness : float
        > 0.
    damping : float
        >= 0 (> 0: both poles in the left half plane; 0: on the imaginary axis, rate 0).
    inertia : float
        > 0; 1 for a loop on an acceleration input (a feedback-linearised channel).
    name : str
    """

    stiffness: float
    damping: float
    inertia: float = 1.0
    name: str = ""

    def __post_init__(self) -> None:
        for field in ("stiffness", "inertia"):
            _positive("SecondOrderLoop", field, getattr(self, field))
        d = float(self.damping)
        if not (math.isfinite(d) and d >= 0.0):
            raise InvalidParameterError(
                f"SecondOrderLoop.damping = {shown(self.damping)} must be finite and >= 0."
            )

    @property
    def poles(self) -> tuple[complex, ...]:
        a, b, c = self.inertia, self.damping, self.stiffness
        disc = b * b - 4.0 * a * c
        # a double root (critical damping) within rounding: the square root would turn the
        # rounding error of disc into a split of sqrt(1e-16) relative
        root = 0.0 if abs(disc) <= 1e-12 * b * b else cmath.sqrt(disc)
        return ((-b + root) / (2.0 * a), (-b - root) / (2.0 * a))

    @property
    def rate(self) -> float:
        return -max(p.real for p in self.poles)

    @property
    def fastest(self) -> float:
        return -min(p.real for p in self.poles)

    @property
    def natural_frequency(self) -> float:
        """``sqrt(stiffness / inertia)`` [rad/s]."""
        return math.sqrt(self.stiffness / self.inertia)

    @property
    def damping_ratio(self) -> float:
        """``damping / (2 sqrt(stiffness inertia))``."""
        return self.damping / (2.0 * math.sqrt(self.stiffness * self.inertia))

    def law(self, error: Any, rate: Any) -> Any:
        """``-damping y' - stiffness (y - y_ref)`` for ``error = y - y_ref``, ``rate = y'``
        (floats, arrays or CasADi expressions): the loop's input, a force on ``inertia``."""
        return -self.damping * rate - self.stiffness * error


def _channels(loops: tuple[Loop, ...], owner: str) -> tuple[Loop, ...]:
    loops = tuple(loops)
    if not loops:
        raise InvalidParameterError(f"{owner} needs at least one loop (its channels).")
    return loops


@dataclasses.dataclass(frozen=True)
class FastSubsystem:
    """(2.49): ``y_f``, fully actuated, tracking the slow level's reference ``y_f_hat``.

    Attributes
    ----------
    states : tuple of str
        The components of ``y_f``.
    method : {"feedback-linearised", "attitude-controlled"}
        How it was made fully actuated: a feedback linearisation (the pendulum's (4.23),
        (4.32)-(4.44)) or an attitude controller on a fully actuated rotation (the helicopter's
        LLC (5.12)).
    loops : tuple of Loop
        Its channels between the slow level's reference and ``y_f`` (in series or side by side).
    """

    states: tuple[str, ...]
    method: Literal["feedback-linearised", "attitude-controlled"]
    loops: tuple[Loop, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "loops", _channels(self.loops, "FastSubsystem"))
        if self.method not in ("feedback-linearised", "attitude-controlled"):
            raise InvalidParameterError(
                f"FastSubsystem.method = {shown(self.method)} must be 'feedback-linearised' or "
                "'attitude-controlled'."
            )

    @property
    def rate(self) -> float:
        """``lambda_f`` [1/s]: the slowest channel's rate, how fast the reference is tracked."""
        return min(loop.rate for loop in self.loops)


@dataclasses.dataclass(frozen=True)
class SlowSubsystem:
    """(2.50): ``y_s``, driven by a bounded potential through the fast subsystem.

    Attributes
    ----------
    states : tuple of str
        The components of ``y_s``.
    potential : str
        The potential ``U_Sigma(y_s)`` that makes ``y_f_hat = gamma_s(y_s)`` (its equation).
    loops : tuple of Loop
        Its linearised channels, with the fast subsystem at its equilibrium ``y_f = y_f_hat``.
    """

    states: tuple[str, ...]
    potential: str
    loops: tuple[Loop, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "loops", _channels(self.loops, "SlowSubsystem"))

    @property
    def rate(self) -> float:
        """``lambda_s`` [1/s]: the fastest channel's fastest mode, the one nearest the fast
        level."""
        return max(loop.fastest for loop in self.loops)


@dataclasses.dataclass(frozen=True)
class TwoTimeScale:
    """A vehicle's two subsystems and their separation ``eps = lambda_s / lambda_f``.

    Attributes
    ----------
    fast : FastSubsystem
    slow : SlowSubsystem
    limit : float
        Largest ``eps`` reported as separated (default :data:`SEPARATION_LIMIT`).
    """

    fast: FastSubsystem
    slow: SlowSubsystem
    limit: float = SEPARATION_LIMIT

    def __post_init__(self) -> None:
        _positive("TwoTimeScale", "limit", self.limit)

    @property
    def eps(self) -> float:
        """``lambda_s / lambda_f``."""
        return self.slow.rate / self.fast.rate

    @property
    def holds(self) -> bool:
        """``eps <= limit``."""
        return self.eps <= self.limit

    def check(self) -> Check:
        """The separation as a named check (``time_scales``: value ``eps``, limit ``limit``)."""
        return Check(
            "time_scales", self.eps, self.limit, self.holds, "",
            f"eps = lambda_s / lambda_f <= {self.limit:.4g}: the slow level "
            f"({', '.join(self.slow.states)}) is at least {1.0 / self.limit:.3g}x slower than "
            f"the {self.fast.method} fast level ({', '.join(self.fast.states)}), Sec. 2.4",
        )  # fmt: skip

    def report(self) -> dict[str, Any]:
        """JSON-able: the :meth:`check`'s fields and the subsystems' rates and channels."""

        def channels(loops: tuple[Loop, ...]) -> list[dict[str, Any]]:
            return [
                {"name": loop.name, "rate": loop.rate, "fastest": loop.fastest} for loop in loops
            ]

        return {
            **self.check().as_dict(),
            "lambda_f_per_s": self.fast.rate,
            "lambda_s_per_s": self.slow.rate,
            "eps": self.eps,
            "fast_states": list(self.fast.states),
            "fast_method": self.fast.method,
            "fast_loops": channels(self.fast.loops),
            "slow_states": list(self.slow.states),
            "potential": self.slow.potential,
            "slow_loops": channels(self.slow.loops),
        }


State = TypeVar("State")
Reference = TypeVar("Reference")
Input = TypeVar("Input")


@dataclasses.dataclass(frozen=True)
class TwoLevelController(Generic[State, Reference, Input]):
    """The control flow of Fig. 2.4: the slow level makes the fast level's reference from the
    potential, ``y_f_hat = gamma_s(y_s)``; the fast level tracks it, ``u = gamma_f(y_f -
    y_f_hat)``.

    Works on whatever the two levels accept (floats, arrays, CasADi expressions): a vehicle
    composes its compiled laws with it.

    Attributes
    ----------
    slow : callable
        ``state -> reference``.
    fast : callable
        ``(state, reference) -> input``.
    """

    slow: Callable[[State], Reference]
    fast: Callable[[State, Reference], Input]

    def __call__(self, state: State) -> tuple[Reference, Input]:
        """One step of the two-level controller: ``(reference, input)`` at ``state``."""
        reference = self.slow(state)
        return reference, self.fast(state, reference)
