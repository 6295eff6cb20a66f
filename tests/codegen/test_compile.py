"""Compiled models: numbers equal the symbolic model, the cache skips derivation, the C library
returns the same numbers, parameter sweeps need no regeneration."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from switchpot import codegen, models
from switchpot.models.core import NonholonomicModel
from tests.conftest import compiled_model, symbolic_model

PLANAR = ["unicycle", "tricycle"]


@pytest.mark.parametrize("name", PLANAR)
def test_compiled_dynamics_equal_symbolic_rhs(name, rng):
    model, compiled = symbolic_model(name), compiled_model(name)
    assert compiled.state_names == model.state_names
    assert compiled.input_names == model.input_names
    rhs = sp.lambdify([model.state, model.inputs], model.rhs.subs(model.parameter_values))
    for _ in range(10):
        x = rng.uniform(-1, 1, compiled.nx)
        u = rng.uniform(-1, 1, compiled.nu)
        expected = np.asarray(rhs(x, u), dtype=float).ravel()
        np.testing.assert_allclose(np.array(compiled.dynamics(x, u)).ravel(), expected, rtol=1e-10)


def test_unicycle_B_function(rng):
    compiled = compiled_model("unicycle")
    p = models.unicycle.UNICYCLE_TABLE_3_1
    expected = p.rw / 2 * np.array([[1, 1 / p.bw], [1, -1 / p.bw]])
    q = rng.uniform(-3, 3, 3)
    np.testing.assert_allclose(np.array(compiled.B(q)), expected, rtol=1e-14)
    assert compiled.B.function is compiled.functions["B"]  # checked, the same function


def test_parametric_functions_sweep_without_regenerating(rng, tmp_path):
    base = compiled_model("tricycle")
    heavier = codegen.compile(models.get("tricycle", mp=12.0, d=0.1), cache_dir=tmp_path)
    x, u = rng.uniform(-1, 1, base.nx), rng.uniform(-1, 1, base.nu)
    p = base.parameter_vector(mp=12.0, d=0.1)
    np.testing.assert_allclose(
        np.array(base.parametric["dynamics"](x, u, p)), np.array(heavier.dynamics(x, u)), rtol=1e-12
    )
    assert not np.allclose(np.array(base.dynamics(x, u)), np.array(heavier.dynamics(x, u)))
    with pytest.raises(models.InvalidParameterError, match="unknown parameter"):
        base.parameter_vector(mass=3)


def test_cache_hit_skips_derivation_and_returns_identical_functions(tmp_path, monkeypatch, rng):
    model = models.get("unicycle")
    first = codegen.compile(model, cache_dir=tmp_path)
    assert not first.from_cache

    def derivation_must_not_run(self):
        raise AssertionError("derivation ran on a cache hit")

    monkeypatch.setattr(NonholonomicModel, "implicit_form", derivation_must_not_run)
    monkeypatch.setattr(NonholonomicModel, "functions", derivation_must_not_run)
    second = codegen.compile(models.get("unicycle"), cache_dir=tmp_path)
    assert second.from_cache and second.key == first.key
    assert sorted(second.functions) == sorted(first.functions)
    x, u = rng.uniform(-1, 1, 5), rng.uniform(-1, 1, 2)
    for name, f in first.functions.items():
        args = [
            x if f.name_in(i) == "x" else u if f.name_in(i) == "u" else x[: f.size1_in(i)]
            for i in range(f.n_in())
        ]
        for a, b in zip(f.call(args), second.functions[name].call(args), strict=True):
            np.testing.assert_array_equal(np.array(a), np.array(b))


def test_cache_key_is_the_same_in_other_processes():
    """The key must not depend on the process (hash seeds, set order, symbol creation): two
    interpreters with different ``PYTHONHASHSEED`` compute the key this one does."""
    import os
    import subprocess
    import sys

    script = (
        "from switchpot import codegen, models; "
        "print(codegen.cache_key(models.get('tricycle')))"
    )
    here = codegen.cache_key(models.get("tricycle"))
    for seed in ("1", "12345"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        out = subprocess.run(
            [sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True,
            cwd=os.path.dirname(os.path.abspath(__file__)),
        )
        assert out.stdout.strip() == here


_FLIP_SCRIPT = """
import json, sys
import numpy as np
from switchpot import codegen, models
import switchpot.models.core as core
compiled = codegen.compile(models.get("tricycle"))
x = np.linspace(0.1, 0.7, len(compiled.state_names))
u = np.linspace(-0.2, 0.3, len(compiled.input_names))
print(json.dumps({"key": compiled.key, "from_cache": compiled.from_cache, "core": core.__file__,
                  "xdot": np.array(compiled.dynamics(x, u)).ravel().tolist()}))
"""


def _package_copy(target: Path) -> Path:
    """A copy of the imported switchpot in the wheel's layout (models/, codegen/ ... inside)."""
    import importlib.util
    import shutil

    import switchpot

    root = target / "site"
    shutil.copytree(Path(switchpot.__file__).parent, root / "switchpot",
                    ignore=shutil.ignore_patterns("__pycache__"))
    for sub in ("models", "codegen", "nmpc", "scenarios"):
        if not (root / "switchpot" / sub).is_dir():
            (location,) = importlib.util.find_spec(f"switchpot.{sub}").submodule_search_locations
            shutil.copytree(location, root / "switchpot" / sub,
                            ignore=shutil.ignore_patterns("__pycache__"))
    return root


def _run_copy(site: Path, cache: Path, cwd: Path) -> dict:
    import json
    import os
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": str(site), "SWITCHPOT_CACHE_DIR": str(cache)}
    out = subprocess.run([sys.executable, "-c", _FLIP_SCRIPT], capture_output=True, text=True,
                         env=env, check=True, cwd=cwd)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_a_change_of_the_deriving_code_is_not_served_from_a_warm_cache(tmp_path):
    """Issue 18's blind spot: with a warm cache, flipping the sign of ``S^T M Sdot nu`` in the
    reduction passed every model test (the old dynamics were served). Another process running
    an unchanged copy of the package hits the entry this process wrote; a copy with the sign
    flipped misses it, derives its own (different) dynamics and keys them apart."""
    cache = tmp_path / "cache"
    here = codegen.compile(models.get("tricycle"), cache_dir=cache)
    same = _run_copy(_package_copy(tmp_path / "same"), cache, tmp_path)
    assert same["core"].startswith(str(tmp_path / "same"))  # the copy ran, not the original
    assert same["key"] == here.key and same["from_cache"]

    flipped_site = _package_copy(tmp_path / "flipped")
    core = flipped_site / "switchpot" / "models" / "core.py"
    text = core.read_text()
    term = "expr = self.S.T * self.M * self.Sdot * self.nu + self.S.T * V"
    assert text.count(term) == 1
    core.write_text(text.replace(term, term.replace("= self.S.T", "= -self.S.T")))
    flipped = _run_copy(flipped_site, cache, tmp_path)
    assert flipped["key"] != here.key and not flipped["from_cache"]
    x = np.linspace(0.1, 0.7, len(here.state_names))
    u = np.linspace(-0.2, 0.3, len(here.input_names))
    original = np.array(here.dynamics(x, u)).ravel()
    # the flipped derivation really differs here, so serving the old entry would have been wrong
    assert np.max(np.abs(np.array(flipped["xdot"]) - original)) > 1e-3


def test_the_tests_use_their_own_model_cache():
    """tests/conftest.py points the model cache at pytest's own folder, not the user's."""
    import os

    assert codegen.default_cache_dir() == Path(os.environ["SWITCHPOT_CACHE_DIR"])
    assert "switchpot-model-cache" in codegen.default_cache_dir().parts
    assert codegen.default_cache_dir() != Path.home() / ".cache" / "switchpot"


def test_cache_key_has_the_package_version_and_the_casadi_version(monkeypatch):
    import casadi as ca

    import switchpot
    from switchpot.codegen import compiled

    model = models.get("unicycle")
    before = codegen.cache_key(model)
    monkeypatch.setattr(switchpot, "__version__", switchpot.__version__ + ".post1")
    compiled.derivation_code_hash.cache_clear()
    try:
        assert codegen.cache_key(model) != before
    finally:
        monkeypatch.undo()
        compiled.derivation_code_hash.cache_clear()
    assert codegen.cache_key(model) == before
    monkeypatch.setattr(ca, "__version__", ca.__version__ + ".post1")
    assert codegen.cache_key(model) != before


def test_cache_key_changes_with_the_symbols_and_parameters():
    assert codegen.cache_key(models.get("unicycle")) == codegen.cache_key(models.get("unicycle"))
    assert codegen.cache_key(models.get("unicycle")) != codegen.cache_key(
        models.get("unicycle", m=20)
    )
    assert codegen.cache_key(models.get("unicycle")) != codegen.cache_key(models.get("tricycle"))


def test_corrupt_cache_entry_is_rebuilt(tmp_path):
    model = models.get("unicycle")
    first = codegen.compile(model, cache_dir=tmp_path)
    entry = next(tmp_path.iterdir())
    next(entry.glob("baked.dynamics.casadi")).write_text("garbage")
    again = codegen.compile(model, cache_dir=tmp_path)
    assert not again.from_cache
    np.testing.assert_array_equal(
        np.array(again.dynamics([0, 0, 0.3, 0.1, 0.2], [0.1, -0.2])),
        np.array(first.dynamics([0, 0, 0.3, 0.1, 0.2], [0.1, -0.2])),
    )
    assert codegen.compile(model, cache_dir=tmp_path).from_cache
    assert codegen.clear_cache(tmp_path) == 1


def test_c_library_returns_the_same_numbers(tmp_path, rng):
    compiled = compiled_model("tricycle")
    library = codegen.export_c(compiled, tmp_path, functions=["dynamics", "B", "STMS"])
    assert (tmp_path / "libswitchpot_tricycle.so").exists()
    for _ in range(5):
        x, u = rng.uniform(-1, 1, compiled.nx), rng.uniform(-1, 1, compiled.nu)
        q = x[:4]
        np.testing.assert_allclose(
            np.array(library["dynamics"](x, u)), np.array(compiled.dynamics(x, u)), rtol=1e-13
        )
        np.testing.assert_allclose(np.array(library["B"](q)), np.array(compiled.B(q)), rtol=1e-13)
        np.testing.assert_allclose(
            np.array(library["STMS"](q)), np.array(compiled.STMS(q)), rtol=1e-13
        )


def test_c_export_of_unknown_function_is_refused(tmp_path):
    with pytest.raises(codegen.CCompilerError, match="no function"):
        codegen.export_c(compiled_model("unicycle"), tmp_path, functions=["nope"])


def test_missing_function_attribute_names_the_available_ones():
    with pytest.raises(AttributeError, match="STMS"):
        _ = compiled_model("unicycle").not_a_function


@pytest.mark.parametrize("wrong", ["unicycle", None, 3.0])
def test_compile_of_something_else_than_a_model_says_what_to_pass(wrong):
    with pytest.raises(models.ModelDefinitionError, match="not a") as error:
        codegen.compile(wrong)
    if wrong == "unicycle":
        assert "switchpot.models.get('unicycle')" in str(error.value)


def _swap_dynamics(source, target, tmp_path, *, rehash: bool) -> None:
    """Put ``source``'s compiled dynamics file into ``target``'s cache entry."""
    import hashlib
    import json
    import shutil

    entry_from = tmp_path / f"{source.name}-{source.key}"
    entry_to = tmp_path / f"{target.name}-{target.key}"
    shutil.copy(entry_from / "baked.dynamics.casadi", entry_to / "baked.dynamics.casadi")
    if rehash:  # a consistent-looking entry: the hash now matches the wrong file
        meta = json.loads((entry_to / "meta.json").read_text())
        data = (entry_to / "baked.dynamics.casadi").read_bytes()
        meta["sha256"]["baked.dynamics.casadi"] = hashlib.sha256(data).hexdigest()
        (entry_to / "meta.json").write_text(json.dumps(meta))


@pytest.mark.parametrize(
    "other, rehash",
    [
        (("unicycle", {"m": 20.0}), False),  # same signature, another robot: only the hash sees
        (("tricycle", {}), False),
        (("tricycle", {}), True),  # hash made to match: the shapes do not fit the unicycle
    ],
    ids=["heavier-unicycle", "tricycle", "tricycle-rehashed"],
)
def test_a_wrong_cache_file_is_detected_and_rebuilt(other, rehash, tmp_path):
    unicycle = codegen.compile(models.get("unicycle"), cache_dir=tmp_path)
    wrong = codegen.compile(models.get(other[0], **other[1]), cache_dir=tmp_path)
    _swap_dynamics(wrong, unicycle, tmp_path, rehash=rehash)
    x, u = [0.1, 0.2, 0.3, 0.4, 0.5], [0.7, -0.2]
    again = codegen.compile(models.get("unicycle"), cache_dir=tmp_path)
    assert not again.from_cache  # not trusted: derived again
    assert np.array_equal(np.array(again.dynamics(x, u)), np.array(unicycle.dynamics(x, u)))
    fixed = codegen.compile(models.get("unicycle"), cache_dir=tmp_path)
    assert fixed.from_cache  # the entry was rewritten whole
    assert np.array_equal(np.array(fixed.dynamics(x, u)), np.array(unicycle.dynamics(x, u)))


def test_compiled_functions_refuse_numeric_arguments_of_the_wrong_size():
    cm = compiled_model("unicycle")
    x = [0.0, 0.0, 0.3, 0.1, 0.0]
    with pytest.raises(codegen.ArgumentShapeError, match=r"u has 1 entry, expected 2 \(tau_r, "):
        cm.dynamics(x, [0.2])  # CasADi alone would drive both wheels with 0.2 N m
    with pytest.raises(codegen.ArgumentShapeError, match="x has 4 entries, expected 5"):
        cm.dynamics(x[:4], [0.2, 0.1])
    with pytest.raises(codegen.ArgumentShapeError, match="not numbers"):
        cm.dynamics(x, ["a", "b"])
    with pytest.raises(codegen.ArgumentShapeError, match="no argument 'w'"):
        cm.dynamics(x=x, w=[0.2, 0.1])
    # right sizes, keywords, and symbolic arguments behave as CasADi's own function
    expected = np.array(cm.functions["dynamics"](x, [0.2, 0.1]))
    assert np.array_equal(np.array(cm.dynamics(x, [0.2, 0.1])), expected)
    assert np.array_equal(np.array(cm.dynamics(x=x, u=[0.2, 0.1])["xdot"]), expected)
    import casadi as ca

    xs, us = ca.SX.sym("x", 5), ca.SX.sym("u", 2)
    graph = ca.Function("g", [xs, us], [cm.dynamics(xs, us)])
    assert np.array_equal(np.array(graph(x, [0.2, 0.1])), expected)
    assert cm.dynamics.n_in() == 2 and cm.B.function is cm.functions["B"]


def test_parameter_vector_applies_the_parameter_sets_checks():
    cm = compiled_model("unicycle")
    with pytest.raises(models.InvalidParameterError, match="m = -1.0 must be > 0"):
        cm.parameter_vector(m=-1.0)
    assert cm.parameter_vector(m=20.0)[cm.parameter_names.index("m")] == 20.0


def test_an_unwritable_cache_is_refused_before_the_model_is_derived(tmp_path, monkeypatch):
    """A cache miss derives the model (seconds to minutes): an unwritable cache folder is said
    first, naming the folder and the ways to give another, not after the derivation."""
    from switchpot.codegen import compiled as compiled_module

    def derivation(*args, **kwargs):
        raise AssertionError("the model was derived before the cache folder was checked")

    monkeypatch.setattr(compiled_module, "_build", derivation)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    with pytest.raises(codegen.CacheError, match=r"a_file/cache .*--cache-dir DIR.*cache=False"):
        codegen.compile(models.get("unicycle"), cache_dir=blocker / "cache", rebuild=True)
