"""Errors raised by :mod:`nmpc` on bad input.

All subclass :class:`switchpot.models.errors.SwitchpotError` (itself a :class:`ValueError`), so a
caller
can catch one type for the whole toolkit. A *solver* outcome (IPOPT infeasible, iteration cap) is
not an error: it is reported in :class:`switchpot.nmpc.transcription.SolveResult` and handled by the
receding-horizon loop (safe stop of the previous plan).
"""

from __future__ import annotations

from switchpot.models.errors import SwitchpotError


class NmpcError(SwitchpotError):
    """Base class of the errors of :mod:`nmpc`."""


class GridError(NmpcError):
    """A sinc grid that cannot exist: fewer than 2 intervals, a non-positive or non-finite
    spacing, an integration order outside the supported range."""


class ProblemDefinitionError(NmpcError):
    """An optimal-control problem whose pieces do not fit together (wrong function signature,
    mismatched bound shapes, unknown names)."""


class InfeasibleProblemError(NmpcError):
    """A request that violates the problem's bounds by construction (for example a start pitch
    outside ``|alpha| <= alpha_m``), detected before calling the solver."""


class ScenarioError(NmpcError):
    """An unknown receding-horizon scenario name or inconsistent scenario options."""
