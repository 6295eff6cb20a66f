"""The command line with models from outside the package (issue 13): `switchpot models` lists
entry points without importing them, `regen SPEC...` and `codegen SPEC` take any spec and say
what they imported, bad specs exit 2 with the message."""

from __future__ import annotations

import sys

import pytest

from switchpot.cli import main
from tests.models.external import MODULE, declare, forget_package, write_package

SPEC = f"{MODULE}:make"


@pytest.fixture
def installed(tmp_path, monkeypatch):
    """The package ``rover_vehicles`` importable, and installed as ``rover-vehicles``, which
    declares the model ``rover`` (entry point group ``switchpot.models``)."""
    write_package(tmp_path)
    declare(tmp_path, "rover-vehicles", {"rover": SPEC})
    monkeypatch.syspath_prepend(str(tmp_path))
    forget_package()
    yield tmp_path
    forget_package()


def test_models_lists_the_built_ins_first_then_entry_points_unimported(installed, capsys):
    assert main(["models"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines[:4]] == [
        "unicycle",
        "tricycle",
        "wheeled_pendulum",
        "helicopter",
    ]
    rover = next(line for line in lines if line.startswith("rover "))
    assert f"entry point {SPEC} of rover-vehicles 0.1 (not imported)" in rover
    assert MODULE not in sys.modules


def test_models_says_when_a_built_in_shadows_an_entry_point(installed, capsys):
    declare(installed, "shadowing", {"unicycle": SPEC})
    assert main(["models"]) == 0
    out = capsys.readouterr().out
    assert f"shadowed by the built-in unicycle: name it {SPEC}" in out


def test_regen_takes_a_dotted_path_and_an_entry_point_and_says_what_it_imported(
    installed, tmp_path, capsys
):
    cache = ["--cache-dir", str(tmp_path / "cache")]
    assert main([*cache, "regen", "--if-changed", SPEC, "rover"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"imported module {MODULE} for model {SPEC}"
    assert lines[1].startswith(SPEC) and "derived+compiled" in lines[1]
    assert lines[2] == (
        f"imported module {MODULE} for model rover (entry point {SPEC} of rover-vehicles 0.1)"
    )
    # the same definition by another spec: the cache keys on the definition, not the spec
    assert lines[3].startswith("rover ") and " cache " in lines[3]
    assert "x=[xc, yc, theta, v, thetadot]" in lines[3]


def test_codegen_of_an_external_model_writes_files_under_its_safe_name(
    installed, tmp_path, capsys
):
    out = tmp_path / "c"
    arguments = ["--cache-dir", str(tmp_path / "cache"), "codegen", "rover", "--out", str(out)]
    assert main(arguments) == 0
    printed = capsys.readouterr().out
    # the model is named "rover/v2": a file name of its own would land in a subfolder
    assert (out / "switchpot_rover_v2.c").is_file() and (out / "libswitchpot_rover_v2.so").is_file()
    assert f"wrote {out}/switchpot_rover_v2.c and libswitchpot_rover_v2.so" in printed
    assert "|C - CasADi| = 0.0e+00" in printed
    assert printed.startswith(f"imported module {MODULE} for model rover")


@pytest.mark.parametrize(
    "spec, expected",
    [
        ("rover_vehicles/models.py", ["is a file path", "PYTHONPATH", "install"]),
        (f"{MODULE}:wrong", ["returned 42 (of type int)", "VehicleModel"]),
        (f"{MODULE}:nope", [f"{MODULE} has no attribute 'nope'"]),
        ("switchpot_test_no_such_vehicles:make", ["No module named", "PYTHONPATH"]),
        ("rover_vehicles.broken:make", ["RuntimeError: boom at import"]),
        ("hovercraft", ["unknown model 'hovercraft'", "unicycle", "rover (entry points)"]),
    ],
)
def test_a_bad_spec_is_exit_code_2_with_the_message(installed, tmp_path, capsys, spec, expected):
    assert main(["--cache-dir", str(tmp_path / "cache"), "regen", spec]) == 2
    err = capsys.readouterr().err
    assert err.startswith("switchpot regen: error: ")
    for text in expected:
        assert text in err
