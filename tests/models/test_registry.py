"""Models from outside the package (issue 13): a registered name, an installed package's entry
point, a dotted path ``module:callable``; overrides, the cache, ``allow_import=False`` and the
error messages."""

from __future__ import annotations

import sys

import pytest

from switchpot import codegen, models
from switchpot.errors import (
    InvalidParameterError,
    ModelDefinitionError,
    ModelImportError,
    ModelImportRefusedError,
    NotAModelError,
    SwitchpotError,
    UnknownModelError,
)
from tests.models.external import MODULE, ROVER_NAME, declare, forget_package, write_package

BUILT_INS = ("unicycle", "tricycle", "wheeled_pendulum", "helicopter")
SPEC = f"{MODULE}:make"


@pytest.fixture
def rover(tmp_path, monkeypatch):
    """The package ``rover_vehicles`` importable (its folder on sys.path), not yet imported."""
    write_package(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    forget_package()
    yield tmp_path
    forget_package()


@pytest.fixture
def installed(rover):
    """``rover_vehicles`` installed as the distribution ``rover-vehicles``, which declares the
    model ``rover`` in the entry point group ``switchpot.models``."""
    declare(rover, "rover-vehicles", {"rover": SPEC, "rover_fixed": f"{MODULE}:fixed"})
    return rover


# -- dotted paths -------------------------------------------------------------------------------
def test_a_dotted_path_builds_the_model_with_its_defaults(rover):
    model = models.resolve(SPEC)
    assert isinstance(model, models.NonholonomicModel)
    assert model.name == ROVER_NAME
    assert model.parameters.as_dict() == {"m": 12.0, "Iz": 0.3, "rw": 0.1, "bw": 0.2}


def test_overrides_reach_the_parameters_of_an_external_model(rover):
    model = models.resolve(SPEC, m=20.0, bw=0.25)
    assert model.parameters.as_dict() == {"m": 20.0, "Iz": 0.3, "rw": 0.1, "bw": 0.25}
    # the parameter set's own checks still hold for a model of another package
    with pytest.raises(InvalidParameterError, match="m"):
        models.resolve(SPEC, m=-1.0)


def test_locate_says_where_a_dotted_path_comes_from_without_importing_it(rover):
    source = models.locate(SPEC)
    assert (source.spec, source.kind, source.module, source.attribute) == (
        SPEC,
        "dotted path",
        MODULE,
        "make",
    )
    assert source.external and source.target == SPEC
    assert MODULE not in sys.modules  # located, not imported
    source.build()
    assert MODULE in sys.modules
    assert source.import_note() == f"imported module {MODULE} for model {SPEC}"


def test_get_takes_a_dotted_path_too(rover):
    assert models.get(SPEC, m=13.0).parameters.m == 13.0


def test_keywords_the_callable_cannot_take_are_refused_naming_its_signature(rover):
    with pytest.raises(InvalidParameterError) as err:
        models.resolve(f"{MODULE}:fixed", k=2.0)
    message = str(err.value)
    assert f"{MODULE}:fixed(m)" in message and "k=2.0" in message
    assert models.resolve(f"{MODULE}:fixed", m=14.0).parameters.m == 14.0


# -- entry points -------------------------------------------------------------------------------
def test_an_entry_point_is_listed_without_importing_its_module(installed):
    listed = {s.spec: s for s in models.entry_point_models()}
    assert {"rover", "rover_fixed"} <= set(listed)
    rover = listed["rover"]
    assert (rover.kind, rover.module, rover.attribute) == ("entry point", MODULE, "make")
    assert rover.distribution == "rover-vehicles 0.1"
    assert MODULE not in sys.modules


def test_an_entry_point_builds_its_model_with_overrides(installed):
    source = models.locate("rover")
    assert source.kind == "entry point" and source.distribution == "rover-vehicles 0.1"
    assert models.resolve("rover").parameters.m == 12.0
    assert models.resolve("rover", m=15.0).parameters.m == 15.0
    assert source.import_note() == (
        f"imported module {MODULE} for model rover (entry point {SPEC} of rover-vehicles 0.1)"
    )


def test_available_lists_the_built_ins_only_and_first(installed):
    # entry points are listed by entry_point_models(): available() is what regen builds by
    # default, and must not import or change with what else is installed
    assert models.available() == BUILT_INS


def test_a_built_in_name_shadows_an_entry_point_of_the_same_name(rover):
    declare(rover, "shadowing", {"unicycle": SPEC})
    assert "unicycle" in {s.spec for s in models.entry_point_models()}
    assert models.locate("unicycle").kind == "registered"
    assert models.resolve("unicycle").name == "unicycle"


def test_a_name_declared_by_two_packages_is_refused_as_ambiguous(rover):
    declare(rover, "first-vehicles", {"twin": SPEC})
    declare(rover, "second-vehicles", {"twin": f"{MODULE}:fixed"})
    with pytest.raises(ModelImportError) as err:
        models.locate("twin")
    message = str(err.value)
    assert "first-vehicles 0.1" in message and "second-vehicles 0.1" in message
    assert "dotted path" in message


def test_an_entry_point_that_names_a_module_only_is_refused(rover):
    declare(rover, "sloppy", {"sloppy": MODULE})
    with pytest.raises(ModelImportError) as err:
        models.locate("sloppy")
    assert "sloppy 0.1" in str(err.value) and "module:callable" in str(err.value)


def test_an_entry_point_whose_module_is_gone_says_to_reinstall(tmp_path, monkeypatch):
    declare(tmp_path, "stale-vehicles", {"stale": "stale_vehicles_gone.models:make"})
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ModelImportError) as err:
        models.resolve("stale")
    message = str(err.value)
    assert "No module named 'stale_vehicles_gone'" in message
    assert "stale-vehicles 0.1" in message and "reinstall" in message


# -- registered models keep their behaviour -----------------------------------------------------
def test_registered_names_build_as_get_always_did():
    source = models.locate("unicycle")
    assert (source.kind, source.module, source.external) == (
        "registered",
        "switchpot.models.unicycle",
        False,
    )
    assert source.import_note() is None
    table = models.default_parameters("unicycle")
    assert models.resolve("unicycle", m=20.0).parameters == table.replace(m=20.0)
    assert models.get("unicycle", m=20.0).fingerprint() == models.resolve(
        "unicycle", m=20.0
    ).fingerprint()
    with pytest.raises(InvalidParameterError, match="unknown parameter"):
        models.resolve("unicycle", mass=20.0)


# -- the cache ----------------------------------------------------------------------------------
def test_an_external_model_is_cached_like_a_built_in(rover, tmp_path):
    cache = tmp_path / "cache"
    first = codegen.compile(models.resolve(SPEC), cache_dir=cache)
    second = codegen.compile(models.resolve(SPEC), cache_dir=cache)
    assert not first.from_cache and second.from_cache
    assert second.key == first.key == codegen.cache_key(models.resolve(SPEC))
    # one entry, its folder named by the model's safe name (the name holds a "/")
    assert [p.name for p in cache.iterdir()] == [f"rover_v2-{first.key}"]
    # other parameters are another definition: another entry
    heavier = codegen.compile(models.resolve(SPEC, m=20.0), cache_dir=cache)
    assert not heavier.from_cache and heavier.key != first.key


def test_safe_name_keeps_the_built_in_names_and_fixes_the_others():
    assert [codegen.safe_name(n) for n in BUILT_INS] == list(BUILT_INS)
    assert codegen.safe_name("rover/v2 (ext)") == "rover_v2_ext"
    assert codegen.safe_name("../..") == "model"


# -- allow_import=False -------------------------------------------------------------------------
@pytest.mark.parametrize("spec", [SPEC, "rover"])
def test_allow_import_false_refuses_modules_outside_switchpot_before_importing(installed, spec):
    with pytest.raises(ModelImportRefusedError) as err:
        models.resolve(spec, allow_import=False)
    message = str(err.value)
    assert f"asks to import module {MODULE}" in message
    assert "not part of switchpot" in message and "allow_import=True" in message
    assert (err.value.spec, err.value.module) == (spec, MODULE)
    assert MODULE not in sys.modules


def test_the_refusal_names_who_asked_and_how_to_allow_it(installed):
    with pytest.raises(ModelImportRefusedError) as err:
        models.locate(
            "rover",
            allow_import=False,
            requested_by="scenario file maze.toml",
            remedy="pass --allow-import",
        )
    message = str(err.value)
    assert message.startswith(f"scenario file maze.toml asks to import module {MODULE}")
    assert "an entry point of rover-vehicles 0.1" in message
    assert message.endswith("pass --allow-import.")


def test_allow_import_false_allows_registered_names_and_entry_points_into_switchpot(rover):
    assert models.resolve("tricycle", allow_import=False).name == "tricycle"
    declare(rover, "inside", {"inner": "switchpot.models.unicycle:build"})
    assert models.resolve("inner", allow_import=False).name == "unicycle"


def test_allow_import_false_refuses_even_a_dotted_path_into_switchpot():
    # a file naming any function of switchpot could call it with its own keywords
    with pytest.raises(ModelImportRefusedError) as err:
        models.locate("switchpot.examples:copy_to", allow_import=False, remedy="pass --trust")
    message = str(err.value)
    assert "asks to call switchpot.examples:copy_to by its dotted path" in message
    assert "unicycle" in message and message.endswith("pass --trust.")
    assert models.locate("switchpot.models.unicycle:build").kind == "dotted path"


# -- bad specs ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "spec",
    [
        "rover.py",
        "rover_vehicles/models.py",
        "./rover_vehicles/models:make",
        "rover_vehicles\\models:make",
        "rover_vehicles.models.py:make",
    ],
)
def test_file_paths_are_refused_with_the_way_to_name_a_module(spec):
    with pytest.raises(ModelImportError) as err:
        models.resolve(spec)
    message = str(err.value)
    assert "is a file path" in message
    assert "PYTHONPATH" in message and "install" in message


@pytest.mark.parametrize(
    "spec", [f"{MODULE}:", ":make", "1rover:make", f"{MODULE}:make:again", "my-pkg:make"]
)
def test_malformed_dotted_paths_are_refused(spec):
    with pytest.raises(ModelImportError, match="is not module:callable"):
        models.locate(spec)


def test_an_unknown_name_lists_the_known_ones_and_how_to_add_one(installed):
    with pytest.raises(UnknownModelError) as err:
        models.resolve("hovercraft")
    message = str(err.value)
    assert all(name in message for name in BUILT_INS)
    assert "rover, rover_fixed (entry points)" in message
    assert "module:callable" in message and "switchpot.models" in message
    # a dotted name without a colon gets the hint it needs
    with pytest.raises(UnknownModelError, match="separates the module and the callable"):
        models.resolve(f"{MODULE}.make")


def test_a_missing_module_says_to_put_it_on_the_path():
    with pytest.raises(ModelImportError) as err:
        models.resolve("switchpot_test_no_such_vehicles:make")
    message = str(err.value)
    assert "No module named 'switchpot_test_no_such_vehicles'" in message
    assert "PYTHONPATH" in message
    assert isinstance(err.value.__cause__, ModuleNotFoundError)


def test_a_module_that_fails_to_import_carries_its_error(rover):
    with pytest.raises(ModelImportError) as err:
        models.resolve("rover_vehicles.broken:make")
    message = str(err.value)
    assert "RuntimeError: boom at import" in message
    assert "python -c 'import rover_vehicles.broken'" in message
    with pytest.raises(ModelImportError) as err:
        models.resolve("rover_vehicles.needs_dependency:make")
    assert "imports switchpot_test_missing_dependency, which is not installed" in str(err.value)


def test_a_missing_or_uncallable_attribute_is_refused(rover):
    with pytest.raises(ModelImportError) as err:
        models.resolve(f"{MODULE}:nope")
    message = str(err.value)
    assert f"{MODULE} has no attribute 'nope'" in message and "make" in message
    with pytest.raises(ModelImportError, match=r"is not callable \(it is of type int\)"):
        models.resolve(f"{MODULE}:NOT_CALLABLE")


def test_a_callable_that_returns_no_model_is_refused_naming_what_it_returned(rover):
    with pytest.raises(NotAModelError) as err:
        models.resolve(f"{MODULE}:wrong")
    message = str(err.value)
    assert "returned 42 (of type int)" in message and "VehicleModel" in message
    assert isinstance(err.value, ModelDefinitionError)


def test_every_refusal_is_a_switchpot_error():
    for error in (ModelImportError, ModelImportRefusedError, NotAModelError):
        assert issubclass(error, SwitchpotError) and issubclass(error, ValueError)
    with pytest.raises(UnknownModelError, match="non-empty string"):
        models.locate("")


def test_a_model_class_that_cannot_be_keyed_is_refused_by_the_cache(tmp_path):
    class Undefined(models.VehicleModel):  # no _definition(): nothing for the cache to hash
        pass

    base = models.get("unicycle")
    model = Undefined("odd", base.state, base.inputs, base.parameter_symbols, base.parameters)
    with pytest.raises(ModelDefinitionError, match=r"Undefined does not implement _definition"):
        codegen.compile(model, cache_dir=tmp_path)
