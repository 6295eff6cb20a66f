"""Control gains and sample times of the hover-mode helicopter, and the closed-form bounds on
them (Table 5.1, (5.42), (5.45)).

Apart from the controller because the scenario reader (``switchpot.scenario``) builds them and
a bound can be checked without building any CasADi function.
"""

from __future__ import annotations

import dataclasses
import math

from switchpot.errors import InvalidParameterError, shown


@dataclasses.dataclass(frozen=True)
class HeliControlParameters:
    """Control gains and sample times; Table 5.1's control rows are the defaults.

    Attributes
    ----------
    kr : float
        Attitude stiffness of (5.12) [N m]; ``tau = -kr s_delta - ...``.
    k_w : float
        Normalised angular damping [1/s]: ``Kw = k_w Im`` [N m s]. Table 5.1's ``k_w = 28.087``
        equals ``4 / Ixx`` to 5 digits; read as ``k_w I3`` it would give a roll pole of about
        -197 1/s, which a zero-order hold at ``dTl = 0.03 s`` cannot follow (``k_w dTl / Ixx = 5.9
        > 2``: the sampled loop diverges). As ``k_w Im`` every axis gets a damping rate of
        28 1/s, ``k_w dTl = 0.84``, and the sampled loop of Fig. 5.7 is stable.
    delta_sq : float
        ``delta^2`` of Lemma B.1 / (B.10): the run starts only if ``Wf(t0) < 4 kr (1 - delta^2)``,
        which keeps the attitude error below ``acos(2 delta^2 - 1)`` (90 deg) for all time.
    lambda_f, eps_f : float
        Exponential rate and cross-term weight of the LLC proof (App. B.1) [1/s, -]; the
        attitude-test asserts the measured rate of ``Vr`` is at least ``lambda_f``.
    Rb : float
        Bubble radius of the single-bubble run (Fig. 5.4) [m]; also the cap on the shrunk radii
        of a path (``radius_cap = half_length + Rb``).
    kv : float
        Translational damping [N/(m/s)].
    kt : float
        Potential gain [J]; constant across bubbles (Sec. 5.4.2), bounded by (5.42).
    beta_h : float
        Relative horizontal force of (5.39) [-]; tilt ``gamma_i = asin(beta_h)`` (5.45).
    lambda_u : float
        Shape of ``Un`` (5.20), in ``(0, 1]``.
    lambda_s, eps_s : float
        Exponential rate and cross-term weight of the HLC proof (App. B.2) [1/s, -].
    dTl, dTh : float
        LLC and HLC sample periods of the sampled run [s]; ``dTh`` is also the period at which
        the switching logic runs in both modes.
    k_phi : float
        Yaw-compensator gain of (5.36) [rad/s]; not given in the text ("low enough to achieve
        gradual change"): 0.3 gives a heading time constant of about 6.7 s, slow against the
        LLC (0.1 s) and fast against a bubble transit (10-30 s).
    dt : float
        Fixed RK4 step of the plant [s]; divides ``dTl`` and ``dTh``.
    hlc_iterations, llc_iterations : int
        Unrolled Newton (HLC, 2 unknowns) and Levenberg-Marquardt (LLC, 4 unknowns) iterations.
        The text reports about 6 each.
    llc_thrust_weight : float
        Weight [N m / N] of ``Tm - Tm_hlc`` in the LLC's least squares. Small, so the torque
        equations win whenever they cannot be met at the HLC's ``Tm`` ("raise ``Tm`` only when
        it must", Remark 5.5); where they can, the minimiser keeps ``Tm = Tm_hlc`` exactly.
    llc_damping : float
        Levenberg-Marquardt damping ``mu`` added to ``J^T J`` [(N m)^2].
    """

    kr: float = 25.0
    k_w: float = 28.087
    delta_sq: float = 0.5
    lambda_f: float = 0.704
    eps_f: float = 0.1913
    Rb: float = 2.0
    kv: float = 0.891
    kt: float = 0.131
    beta_h: float = 0.1
    lambda_u: float = 0.8
    lambda_s: float = 0.0808
    eps_s: float = 0.1757
    dTl: float = 0.03
    dTh: float = 0.3
    k_phi: float = 0.3
    dt: float = 0.01
    hlc_iterations: int = 8
    llc_iterations: int = 10
    llc_thrust_weight: float = 1e-3
    llc_damping: float = 1e-9

    def __post_init__(self) -> None:
        positive = ("kr", "k_w", "Rb", "kv", "kt", "dTl", "dTh", "dt", "k_phi")
        for name in positive:
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0.0):
                raise InvalidParameterError(f"{name} must be finite and > 0, got {shown(value)}.")
        if not 0.0 < self.lambda_u <= 1.0:
            raise InvalidParameterError(f"lambda_u must lie in (0, 1], got {shown(self.lambda_u)}.")
        if not 0.0 < self.beta_h < 1.0:
            raise InvalidParameterError(f"beta_h must lie in (0, 1), got {shown(self.beta_h)}.")
        if not 0.0 < self.delta_sq <= 1.0:
            raise InvalidParameterError(f"delta_sq must lie in (0, 1], got {shown(self.delta_sq)}.")
        for name in ("hlc_iterations", "llc_iterations"):
            if int(getattr(self, name)) < 1:
                raise InvalidParameterError(f"{name} must be >= 1.")
        for name, period in (("dTl", self.dTl), ("dTh", self.dTh)):
            ratio = period / self.dt
            if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
                raise InvalidParameterError(
                    f"{name} = {period} s must be a whole multiple of dt = {self.dt} s."
                )
        ratio = self.dTh / self.dTl
        if abs(ratio - round(ratio)) > 1e-9:
            raise InvalidParameterError(
                f"dTh = {self.dTh} s must be a whole multiple of dTl = {self.dTl} s."
            )

    @property
    def gamma_i(self) -> float:
        """Largest tilt of the commanded force from the vertical, (5.45) [rad]."""
        return tilt_limit(self.beta_h)

    @property
    def steps_per_llc(self) -> int:
        """RK4 steps per LLC sample."""
        return int(round(self.dTl / self.dt))

    @property
    def llc_per_hlc(self) -> int:
        """LLC samples per HLC sample."""
        return int(round(self.dTh / self.dTl))

    @property
    def steps_per_hlc(self) -> int:
        """RK4 steps per HLC sample (and per switching decision)."""
        return self.steps_per_llc * self.llc_per_hlc


def kt_upper_bound(m: float, g: float, Rb: float, beta_h: float, lambda_u: float) -> float:
    """Largest ``kt`` for which the HLC's horizontal force stays below ``beta_h m g``, (5.42).

    ``kt <= beta_h m g Rb lambda_u / (2 (1 + lambda_u + lambda_u^2))``.

    Parameters
    ----------
    m, g : float
        Mass [kg] and gravity [m/s^2].
    Rb : float
        Bubble radius [m].
    beta_h, lambda_u : float
        See :class:`HeliControlParameters`.

    Returns
    -------
    float
        Bound on ``kt`` [J].
    """
    return beta_h * m * g * Rb * lambda_u / (2.0 * (1.0 + lambda_u + lambda_u**2))


def tilt_limit(beta_h: float) -> float:
    """``gamma_i`` of (5.45): ``cos gamma_i = sqrt(1 - beta_h^2)``, i.e. ``asin(beta_h)`` [rad]."""
    return math.asin(beta_h)
