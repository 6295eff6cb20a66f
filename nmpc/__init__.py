"""Sinc-collocation NMPC (dissertation Ch. 6, SPEC section 7).

- :mod:`switchpot.nmpc.sinc`: band-limited interpolation, exact integration/derivative weights.
- :mod:`switchpot.nmpc.ocp`: an optimal-control problem as data (signals, dynamics, cost,
  constraints, bounds).
- :mod:`switchpot.nmpc.collocation`: its sinc collocation into the NLP of (6.7).
- :mod:`switchpot.nmpc.transcription`: that NLP solved with IPOPT (solves, warm starts, samples).
- :mod:`switchpot.nmpc.problems`: the wheeled-pendulum plan of Sec. 6.3 and a kinematic unicycle
  plan as data (parameters, bound back-off, model maps).
- :mod:`switchpot.nmpc.planners`: the planners posing those problems on the transcription.
- :mod:`switchpot.nmpc.plan`: a solved wheeled-pendulum plan, evaluated between the nodes.
- :mod:`switchpot.nmpc.vehicle`: a plan for any compiled planar vehicle (``x = [q; nu]``, its
  own dynamics, input and state bounds, an optional corridor of bubbles);
  :mod:`switchpot.nmpc.vehicle_plan`: such a plan between the nodes, its whole-plan checks,
  verdict and figures.
- :mod:`switchpot.nmpc.dense`: the whole-plan maximum of a signal (refined peaks).
- :mod:`switchpot.nmpc.tracking`: the lower-level controller following a plan (Remark 6.1).
- :mod:`switchpot.nmpc.receding`: receding horizon with computation delay (Sec. 6.4).
- :mod:`switchpot.nmpc.plots`: Figs. 6.2-6.8.

Imports ``models``, ``codegen`` and the errors (:mod:`switchpot.errors`, the ground floor) only,
never the rest of ``switchpot``.
"""

from __future__ import annotations

from switchpot.errors import (
    GridError,
    InfeasibleProblemError,
    NmpcError,
    NmpcScenarioError,
    ProblemDefinitionError,
)
from switchpot.nmpc.jobs import nmpc_iwp, run_nmpc_scenario

__all__ = [
    "GridError",
    "InfeasibleProblemError",
    "NmpcError",
    "NmpcScenarioError",
    "ProblemDefinitionError",
    "nmpc_iwp",
    "run_nmpc_scenario",
]
