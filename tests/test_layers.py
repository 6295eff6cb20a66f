"""The floors of the house: every module of the package has one, and no import runs from a lower
floor to a higher one (module-level or lazy alike).

    0 ground    errors, fields, interrupts, outputs, certificates, results, summary, examples,
                the face
    1 models    symbolic vehicle definitions
    2 codegen   sympy -> CasADi, the model cache
    3 core      bounds, potentials, control, planner, geometry, maps, simulate, two_time_scale,
                scenario_fields, plots: no vehicle; and nmpc beside it (floors 0-2 only)
    4 vehicles  one wing per vehicle
    5 kinds     one plug-in per scenario kind
    6 apps      the TOML reader, the runner, the sweep, the reproduction report and table, the
                notebooks' interactive explorers
    7 cli       the command line

A new module must be given its floor here: the test fails for a module it cannot place.
"""

from __future__ import annotations

from tests.test_architecture import _graph

#: module (or package prefix) -> floor; the longest matching prefix wins.
FLOORS: dict[str, int] = {
    "switchpot": 0,
    "switchpot.errors": 0,
    "switchpot.fields": 0,
    "switchpot.interrupts": 0,
    "switchpot.outputs": 0,
    "switchpot.certificates": 0,
    "switchpot.results": 0,
    "switchpot.summary": 0,
    "switchpot.examples": 0,
    "switchpot.scenarios": 0,
    "switchpot.models": 1,
    "switchpot.codegen": 2,
    "switchpot.bounds": 3,
    "switchpot.potentials": 3,
    "switchpot.control": 3,
    "switchpot.planner": 3,
    "switchpot.geometry": 3,
    "switchpot.maps": 3,
    "switchpot.navigation": 3,
    "switchpot.simulate": 3,
    "switchpot.two_time_scale": 3,
    "switchpot.scenario_fields": 3,
    "switchpot.plots": 3,
    "switchpot.plan_plots": 3,
    "switchpot.nmpc": 3,
    "switchpot.vehicles": 4,
    "switchpot.kinds": 5,
    "switchpot.scenario": 6,
    "switchpot.scenario_reference": 6,
    "switchpot.scenario_schema": 6,
    "switchpot.runner": 6,
    "switchpot.figures": 6,
    "switchpot.reproduction": 6,
    "switchpot.sweep": 6,
    "switchpot.explore": 6,
    "switchpot.cli": 7,
    "switchpot.__main__": 7,
}


def floor_of(module: str) -> int | None:
    """The floor of ``module`` by its longest prefix in :data:`FLOORS` (``None``: unplaced)."""
    parts = module.split(".")
    for n in range(len(parts), 0, -1):
        prefix = ".".join(parts[:n])
        if prefix in FLOORS:
            # the package face alone is ground: its subpackages must be placed themselves
            if prefix == "switchpot" and n < len(parts):
                return None
            return FLOORS[prefix]
    return None


def test_every_module_has_a_floor():
    unplaced = sorted(m for m in _graph() if floor_of(m) is None)
    assert not unplaced, f"give these modules a floor in tests/test_layers.py: {unplaced}"


def test_no_import_runs_up_a_floor():
    graph = _graph()
    upward = sorted(
        f"{name} (floor {floor_of(name)}) imports {target} (floor {floor_of(target)})"
        for name, targets in graph.items()
        for target in targets
        if floor_of(name) is not None
        and floor_of(target) is not None
        and floor_of(target) > floor_of(name)
    )
    assert not upward, "\n".join(upward)


def test_the_floors_are_the_ones_the_docstring_names():
    assert floor_of("switchpot.vehicles.helicopter.control") == 4
    assert floor_of("switchpot.kinds.navigation") == 5
    assert floor_of("switchpot.sweep.run") == 6
    assert floor_of("switchpot.nmpc.transcription") == 3
    assert floor_of("switchpot.models.core") == 1
    assert floor_of("switchpot.new_module") is None  # must be placed by hand
