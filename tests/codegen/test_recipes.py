"""compile_named (issue 17): a registered model loaded from the cache through its recipe, without
building its symbols (no sympy), the same functions compile returns; anything the recipe does not
vouch for (other parameters, an edited model file, a damaged recipe, a missing entry) goes
through compile."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from switchpot import codegen, models
from switchpot.codegen import compiled as compiled_module
from switchpot.codegen import records
from switchpot.errors import CacheWarning


@pytest.fixture
def builds(monkeypatch):
    """The symbolic models built (by name) while the test runs."""
    built = []
    get = models.get

    def counted(name, **overrides):
        built.append(name)
        return get(name, **overrides)

    monkeypatch.setattr(models, "get", counted)
    monkeypatch.delenv("SWITCHPOT_NO_RECIPE_CACHE", raising=False)
    return built


def _recipes(cache: Path) -> list[Path]:
    return sorted((cache / "recipes").glob("*.json"))


def test_the_second_call_loads_what_compile_built(tmp_path, builds):
    first = codegen.compile_named("unicycle", cache_dir=tmp_path)
    assert builds == ["unicycle"] and len(_recipes(tmp_path)) == 1
    again = codegen.compile_named("unicycle", cache_dir=tmp_path)
    assert builds == ["unicycle"]  # no symbols built the second time
    assert again.from_cache and again.key == first.key
    assert again.parameters == models.default_parameters("unicycle")
    reference = codegen.compile(models.get("unicycle"), cache_dir=tmp_path)
    x, u = [0.1, -0.2, 0.3, 0.4, -0.5], [0.2, -0.1]
    assert np.array(again.dynamics(x, u)).tobytes() == np.array(reference.dynamics(x, u)).tobytes()
    assert set(again.functions) == set(reference.functions)


def test_other_parameters_have_their_own_recipe(tmp_path, builds):
    light = codegen.compile_named("unicycle", cache_dir=tmp_path)
    heavy = codegen.compile_named("unicycle", cache_dir=tmp_path, m=20.0)
    assert builds == ["unicycle", "unicycle"] and heavy.key != light.key
    assert heavy.parameters.m == 20.0 and len(_recipes(tmp_path)) == 2
    assert codegen.compile_named("unicycle", cache_dir=tmp_path, m=20.0).key == heavy.key
    assert len(builds) == 2


def test_an_edited_model_or_codegen_file_changes_the_recipe(tmp_path):
    """The recipe hashes the code the model cache's key hashes (``derivation_code_hash``): in
    other processes, an unchanged copy of the package gives this process's recipe, a copy with
    one comment added to ``models/unicycle.py`` or to ``codegen/translate.py`` another one."""
    import os
    import subprocess
    import sys

    from tests.codegen.test_compile import _package_copy

    script = (
        "from switchpot import models; from switchpot.codegen import compiled; "
        "print(compiled._recipe('unicycle', models.default_parameters('unicycle')))"
    )
    here = compiled_module._recipe("unicycle", models.default_parameters("unicycle"))

    def recipe(name: str, edit: str | None) -> str:
        site = _package_copy(tmp_path / name)
        if edit is not None:
            target = site / "switchpot" / edit
            target.write_text(target.read_text() + "\n# edited\n")
        env = {**os.environ, "PYTHONPATH": str(site)}
        out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                             env=env, check=True, cwd=tmp_path)
        return out.stdout.strip()

    assert recipe("same", None) == here
    assert recipe("model", "models/unicycle.py") != here
    assert recipe("codegen", "codegen/translate.py") != here


@pytest.mark.parametrize(
    "damage",
    [
        lambda data: "{not json",
        lambda data: json.dumps({**data, "key": "../../etc"}),
        lambda data: json.dumps({**data, "entry": "../elsewhere-" + data["key"]}),
        lambda data: json.dumps({**data, "name": "tricycle"}),
        lambda data: json.dumps({k: v for k, v in data.items() if k != "entry"}),
    ],
    ids=["not-json", "key", "entry", "name", "missing"],
)
def test_a_damaged_recipe_is_ignored_with_a_warning(tmp_path, builds, damage):
    first = codegen.compile_named("unicycle", cache_dir=tmp_path)
    (recipe,) = _recipes(tmp_path)
    recipe.write_text(damage(json.loads(recipe.read_text())))
    with pytest.warns(CacheWarning, match="ignoring the cache record"):
        again = codegen.compile_named("unicycle", cache_dir=tmp_path)
    assert again.key == first.key and builds == ["unicycle", "unicycle"]
    codegen.compile_named("unicycle", cache_dir=tmp_path)  # the recipe was rewritten
    assert len(builds) == 2


def test_a_recipe_whose_entry_is_gone_rebuilds_it(tmp_path, builds):
    first = codegen.compile_named("unicycle", cache_dir=tmp_path)
    assert codegen.clear_cache(tmp_path) == 1 and not (tmp_path / "recipes").exists()
    codegen.compile_named("unicycle", cache_dir=tmp_path)
    shutil.rmtree(next(p for p in tmp_path.iterdir() if (p / "meta.json").exists()))
    again = codegen.compile_named("unicycle", cache_dir=tmp_path)  # recipe kept, entry gone
    assert again.key == first.key and not again.from_cache and len(builds) == 3


def test_the_switch_and_other_specs_go_through_compile(tmp_path, builds, monkeypatch):
    monkeypatch.setenv("SWITCHPOT_NO_RECIPE_CACHE", "1")
    codegen.compile_named("unicycle", cache_dir=tmp_path)
    codegen.compile_named("unicycle", cache_dir=tmp_path)
    assert builds == ["unicycle", "unicycle"] and not (tmp_path / "recipes").exists()
    monkeypatch.delenv("SWITCHPOT_NO_RECIPE_CACHE")
    with pytest.raises(models.UnknownModelError):
        codegen.compile_named("hovercraft", cache_dir=tmp_path)
    assert records.enabled("recipes")


def test_a_warm_maze_setup_imports_neither_sympy_nor_scipy_optimize(tmp_path):
    """`switchpot run maze` on a warm cache: the model from its recipe, the 13 chi_m from their
    records; sympy (0.3-0.6 s) and scipy.optimize (0.3 s) are never imported."""
    import switchpot

    probe = (
        "import sys\n"
        "from switchpot.kinds import navigation\n"
        "navigation.navigator_for(navigation.default_scenario()).prepare()\n"
        "print(sorted(m for m in ('sympy', 'scipy.optimize') if m in sys.modules))"
    )
    environment = {
        **os.environ,
        "SWITCHPOT_CACHE_DIR": str(tmp_path / "cache"),
        "PYTHONPATH": str(Path(switchpot.__file__).resolve().parents[1]),
    }
    for name in ("SWITCHPOT_NO_GAIN_CACHE", "SWITCHPOT_NO_RECIPE_CACHE"):
        environment.pop(name, None)
    runs = [
        subprocess.run(
            [sys.executable, "-c", probe],
            cwd=tmp_path,
            env=environment,
            capture_output=True,
            text=True,
            timeout=600,
        )
        for _ in range(2)  # the first fills the cache
    ]
    assert all(run.returncode == 0 for run in runs), runs[-1].stderr
    assert runs[0].stdout.split("\n")[-2] == "['scipy.optimize', 'sympy']"  # cold: derived
    assert runs[1].stdout.split("\n")[-2] == "[]"
