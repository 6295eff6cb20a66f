"""switchpot: vehicle Lagrangians to certified switched-potential and sinc-NMPC controllers.

One import namespace for the whole toolkit:

- ``switchpot.models``: symbolic vehicle models (sympy) and the nonholonomic reduction;
- ``switchpot.codegen``: sympy -> CasADi compilation, the on-disk cache, C code generation;
- ``switchpot.nmpc``: sinc interpolation and quadrature, collocation NLPs, receding horizon;
- ``switchpot.planner``, ``switchpot.potentials``, ``switchpot.bounds``, ``switchpot.control``
  and the other modules of this folder: bubbles, bounded potentials, gain bounds, the general
  law, closed-loop simulation, scenario files and the command line;
- ``switchpot.vehicles``: one wing per vehicle (``switchpot.vehicles.unicycle``: its potentials,
  controllers A and B and the switching navigation of Ch. 3; the wheeled pendulum, the
  helicopter);
- ``switchpot.scenarios``: the example scenario files (package data, see ``switchpot.examples``).

Importing ``switchpot`` itself loads nothing heavy: import the part you use.
"""

from pathlib import Path as _Path

__version__ = "0.1.0"

# The repository keeps models/, codegen/, nmpc/ and scenarios/ beside this folder (the product's
# layout); the wheel installs them inside it (pyproject's package-dir). In a source checkout the
# parent folder joins the search path, so ``switchpot.models`` resolves there the same way.
_here = _Path(__file__).resolve().parent
if not (_here / "models").is_dir() and (_here.parent / "models" / "__init__.py").is_file():
    __path__.append(str(_here.parent))
del _Path, _here
