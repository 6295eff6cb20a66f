"""Every error class of the toolkit, and :func:`shown` for their messages: the ground floor.

Every error the toolkit raises on bad input is a :class:`SwitchpotError`, itself a
:class:`ValueError`, so callers can catch one type; each message names the problem, the numbers
behind it and the fix. The two :class:`RuntimeError` subclasses at the end are not bad input but
a bug (:class:`CertificateMissingError`) and a dead worker process (:class:`WorkerCrashed`).

This module imports nothing of the project, so that every layer (``models``, ``codegen``,
``nmpc``, the core of ``switchpot``, the vehicles, the scenario kinds) can import it: it sits
below ``models``. The classes are grouped by the layer that raises them.
"""

from __future__ import annotations

__all__ = [
    "AnalysisError",
    "ArgumentShapeError",
    "CCompilerError",
    "CacheError",
    "CacheWarning",
    "CertificateMissingError",
    "ExampleError",
    "FlipCommandError",
    "GeometryError",
    "GoalInsideObstacleError",
    "GridError",
    "HeliGainError",
    "HelicopterControlError",
    "InfeasibleGainError",
    "InfeasibleProblemError",
    "InvalidParameterError",
    "LayoutError",
    "ModelDefinitionError",
    "ModelImportError",
    "ModelImportRefusedError",
    "NavigationError",
    "NmpcError",
    "NmpcScenarioError",
    "NoPathError",
    "NotAModelError",
    "OutputFolderError",
    "PendulumControlError",
    "PitchIneffectiveError",
    "PitchLimitError",
    "PlannerError",
    "ProblemDefinitionError",
    "ScenarioError",
    "SimulationError",
    "SingularInputMatrixError",
    "StartInsideObstacleError",
    "SweepError",
    "SwitchpotError",
    "TrimError",
    "UnknownModelError",
    "UnknownScenarioError",
    "UnreachableGoalError",
    "UnsupportedExpressionError",
    "WorkerCrashed",
    "shown",
]


class SwitchpotError(ValueError):
    """Base class of every error the toolkit raises on bad input."""


def shown(value: object) -> str:
    """``repr(value)`` for an error message, with NumPy scalars and arrays as plain numbers and
    lists (``-0.25``, not ``np.float64(-0.25)``; ``[1.0, 2.0]``, not ``array([1., 2.])``)."""
    if type(value).__module__ == "numpy" and hasattr(value, "tolist"):
        value = value.tolist()
    return repr(value)


# -- symbolic models (switchpot.models) -----------------------------------------------------------
class UnknownModelError(SwitchpotError, KeyError):
    """A model name that is not registered."""

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0]) if self.args else ""


class InvalidParameterError(SwitchpotError):
    """A physical parameter outside its admissible range (e.g. a negative mass)."""


class LayoutError(SwitchpotError):
    """A vehicle whose position or heading coordinates cannot be found (or were named wrongly),
    or that cannot serve a planar navigator or planner (no robot radius, not fully actuated)."""


class ModelDefinitionError(SwitchpotError):
    """A symbolic model that is inconsistent: rank-deficient constraints, a wrong null space,
    a Lagrangian that is not quadratic in the velocities, and so on."""


class ModelImportError(SwitchpotError):
    """A model from outside the package that cannot be reached: a file path where a module name
    belongs, a module that fails to import, a missing or non-callable attribute, an entry point
    declared by two installed packages."""


class ModelImportRefusedError(SwitchpotError):
    """A model that would import a module outside switchpot where importing is not allowed
    (``allow_import=False``: a file that is not trusted to run code). ``spec`` and ``module``
    say what was asked."""

    def __init__(self, message: str, *, spec: str = "", module: str = "") -> None:
        super().__init__(message)
        self.spec = spec
        self.module = module


class NotAModelError(ModelDefinitionError):
    """A model's callable (a dotted path or an entry point) returned something that is not a
    :class:`switchpot.models.VehicleModel`."""


class SingularInputMatrixError(SwitchpotError):
    """``S^T E`` is not square or not invertible, so ``B = (S^T E)^{-1}`` does not exist."""


class AnalysisError(SwitchpotError):
    """A system that cannot be analysed: fields of the wrong shape, a non-finite value at every
    sampled state, an unsubstituted symbol left in a vector field."""


# -- compilation (switchpot.codegen) --------------------------------------------------------------
class UnsupportedExpressionError(SwitchpotError):
    """A sympy construct with no faithful CasADi counterpart."""


class CacheError(SwitchpotError):
    """The cache directory cannot be used (not writable, corrupt entry that cannot be replaced)."""


class CacheWarning(UserWarning):
    """A cache entry that was ignored (corrupt, of another shape) or could not be written: the
    value is computed instead and the run goes on. A warning, not an error: nothing is wrong
    with the input, only slower."""


class ArgumentShapeError(SwitchpotError):
    """A compiled function called with an argument of the wrong size."""


class CCompilerError(SwitchpotError):
    """No C compiler, or the generated C did not compile."""


# -- sinc-collocation NMPC (switchpot.nmpc) -------------------------------------------------------
# A *solver* outcome (IPOPT infeasible, iteration cap) is not an error: it is reported in
# switchpot.nmpc.transcription.SolveResult and handled by the receding-horizon loop (safe stop of
# the previous plan).
class NmpcError(SwitchpotError):
    """Base class of the errors of :mod:`switchpot.nmpc`."""


class GridError(NmpcError):
    """A sinc grid that cannot exist: fewer than 2 intervals, a non-positive or non-finite
    spacing, an integration order outside the supported range."""


class ProblemDefinitionError(NmpcError):
    """An optimal-control problem whose pieces do not fit together (wrong function signature,
    mismatched bound shapes, unknown names)."""


class InfeasibleProblemError(NmpcError):
    """A request that violates the problem's bounds by construction (for example a start pitch
    outside ``|alpha| <= alpha_m``), detected before calling the solver."""


class NmpcScenarioError(NmpcError):
    """An unknown receding-horizon scenario name or inconsistent scenario options (of
    :mod:`switchpot.nmpc`; a scenario *file* raises :class:`ScenarioError`)."""


# -- geometry and the bubble planner (Alg. 1.2.1) -------------------------------------------------
class GeometryError(SwitchpotError):
    """An obstacle or scene that is malformed: a negative radius, a degenerate triangle, points of
    the wrong dimension, bounds with ``lo >= hi``."""


class PlannerError(SwitchpotError):
    """Base class of the bubble planner's errors (Alg. 1.2.1)."""


class NavigationError(PlannerError):
    """A navigation request that cannot be carried out (goal too close to obstacles for the
    robot's bubble, start state infeasible in every bubble...)."""


class NoPathError(PlannerError):
    """The planner's queue emptied (no chain of free bubbles joins start and goal for this robot
    radius), or the tree reached ``max_bubbles`` before the start was enclosed."""


class StartInsideObstacleError(PlannerError):
    """The start point's clearance does not exceed the robot radius: the robot there already
    touches or overlaps an obstacle (or leaves the workspace bounds)."""


class GoalInsideObstacleError(PlannerError):
    """The goal point's clearance does not exceed the robot radius, so no root bubble can be placed
    at the goal."""


# -- gain feasibility (Sec. 2.3.2) and simulation -------------------------------------------------
class InfeasibleGainError(SwitchpotError):
    """No proportional gain ``Kp`` satisfies the containment (2.24), kinetic-energy (2.33)/(2.34)
    and torque (2.45)/(2.46) bounds together for this state in this bubble. The message names the
    binding constraint, its numbers, and the fix (usually: brake until the speeds are lower)."""


class SimulationError(SwitchpotError):
    """Bad simulation settings (non-positive step, non-finite state...)."""


# -- inverted wheeled pendulum controllers (Ch. 4) ------------------------------------------------
class PendulumControlError(SwitchpotError):
    """Base class of the wheeled pendulum controllers' bad-input errors (Secs. 4.5-4.6)."""


class PitchLimitError(PendulumControlError):
    """A pitch limit ``alpha_m`` outside ``(0, pi/2)``: at ``|alpha| = pi/2`` the body lies flat,
    ``g1[5]``'s sign argument and the barrier of (4.50) no longer hold."""


class PitchIneffectiveError(PendulumControlError):
    """The body's centre of mass is not above the axle (``cz <= 0``), so the steady-state
    acceleration ``f_ss`` is zero (``cz = 0``: pitch has no effect on the forward acceleration)
    or decreasing in the pitch (``cz < 0``), and the "pitch as a gas pedal" controllers of
    Secs. 4.5-4.6 cannot work."""


class UnknownScenarioError(SwitchpotError):
    """A scenario name that is not one of
    :data:`switchpot.vehicles.wheeled_pendulum.jobs.SCENARIOS`."""


# -- hover-mode helicopter control (Ch. 5) --------------------------------------------------------
class HelicopterControlError(SwitchpotError):
    """Base class of the helicopter controllers' errors (LLC, HLC, path switching, scenarios)."""


class FlipCommandError(HelicopterControlError):
    """The commanded attitude violates Remark 5.3's (5.19) ``kr (4 - Vr(t0)) > Vk(t0)``: the
    reference is a half turn (``phi(R_p) = pi``) away, or the vehicle spins too fast for ``kr``,
    so the attitude loop could pass through a flip."""


class HeliGainError(HelicopterControlError):
    """A gain or a start outside the helicopter's certified range: ``kt`` above the tilt bound
    (5.42) for some bubble radius, or a start where (5.25) fails (the vehicle could leave its
    first bubble)."""


class UnreachableGoalError(HelicopterControlError, NoPathError):
    """No helicopter path: the planner found no chain of bubbles (goal enclosed or inside an
    obstacle, passages too narrow for the vehicle's half length), or the shrunk bubbles are too
    small. Also a :class:`NoPathError`, so planner-level handlers catch it too."""


class TrimError(SwitchpotError):
    """The hover-trim equations could not be solved (or only by an inverted attitude)."""


# -- scenario files, examples, outputs, sweeps ----------------------------------------------------
class ScenarioError(SwitchpotError):
    """A malformed scenario file or an unknown built-in scenario."""


class ExampleError(SwitchpotError):
    """An unknown example name, or a copy that would overwrite a file of the user's."""


class OutputFolderError(SwitchpotError):
    """An output folder that cannot be created or written (an existing file, a dangling link, a
    read-only or special file system)."""


class SweepError(SwitchpotError):
    """A sweep that cannot start: an unknown spec item, a bad option, an unreachable Dask
    scheduler, an output folder in use by another sweep."""


# -- not bad input ----------------------------------------------------------------------------
class CertificateMissingError(RuntimeError):
    """A run's summary without a certificate: nothing says whether its bounds held. A bug of
    the runner, not bad input: the command line ends with exit code 1 and a traceback."""


class WorkerCrashed(RuntimeError):
    """The worker process running a job died (recorded as status ``error: WorkerCrashed``)."""
