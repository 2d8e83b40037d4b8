"""The model cache (curvedswim.store.model_cache): results identical with and without it, a second
process skips the SymPy derivation, a changed layout misses, a damaged entry is refused and
rebuilt.  Every test keeps its cache in tmp_path (CURVEDSWIM_CACHE)."""

import json
import os
import shutil
import subprocess
import sys
import warnings
from importlib import resources
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from curvedswim.model.source import source_digest
from curvedswim.store import model_cache
from curvedswim import swimmer as swimmer_module
from curvedswim.model.numeric import FUNCTIONS
from curvedswim.swimmer import Swimmer

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    """A model cache of this test's own, on, and no swimmer kept from earlier tests."""
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("CURVEDSWIM_NO_MODEL_CACHE", raising=False)
    monkeypatch.setattr(swimmer_module, "_SWIMMERS", {})
    return tmp_path / "cache" / "models"


def fresh(source):
    """A swimmer built anew (not the one this process kept)."""
    swimmer_module._SWIMMERS.clear()
    return Swimmer.from_layout(source)


def results(swimmer) -> dict:
    """What the commands print, as exact text."""
    return {"summary": json.dumps(swimmer.summary()), "describe": swimmer.describe(), "latex": swimmer.latex()}


def values(numeric, seed=7) -> list:
    """Every function of a NumericModel at random shapes, rates and L."""
    rng = np.random.default_rng(seed)
    layout, n = numeric.layout, len(numeric.names)
    out = []
    for _ in range(20):
        s = rng.uniform(layout.lower, layout.upper)
        s_dot, s_ddot, L = rng.normal(size=n), rng.normal(size=n), rng.normal()
        arguments = {"inertia_zz": [s], "connection": [s], "internal_momentum": [s, s_dot],
                     "phi_dot": [s, s_dot, L], "internal_momentum_rate": [s, s_dot, s_ddot],
                     "mass_moment": [s]}
        # mass_moment is None for a layout whose bodies have a mass but no centre
        out += [np.asarray(getattr(numeric, name)(*arguments[name])) for name in FUNCTIONS
                if getattr(numeric, name) is not None]
    return out


def refuse_derivation(monkeypatch):
    from curvedswim.model.symbolic import ShapeDynamics, SO3Dynamics

    def derive(self, *args, **kwargs):
        raise AssertionError("derived with SymPy although the model cache holds the layout")

    monkeypatch.setattr(ShapeDynamics, "__init__", derive)
    monkeypatch.setattr(SO3Dynamics, "__init__", derive)


@pytest.mark.parametrize("name", ["paper2022", "paper2022_free", "three_arms"])
def test_results_from_the_cache_are_identical(name, cache, monkeypatch):
    monkeypatch.setenv("CURVEDSWIM_NO_MODEL_CACHE", "1")
    derived = fresh(name)
    expected = results(derived)
    assert not cache.exists(), "the cache was written although it is off"
    monkeypatch.delenv("CURVEDSWIM_NO_MODEL_CACHE")
    filling = fresh(name)
    assert results(filling) == expected
    assert len(list(cache.glob("*.json"))) == 1
    refuse_derivation(monkeypatch)
    loaded = fresh(name)
    assert results(loaded) == expected
    if derived.motion == "rotation_z":
        assert "symbolic" not in vars(loaded)
        for a, b, c in zip(values(derived.numeric), values(filling.numeric), values(loaded.numeric)):
            assert np.array_equal(a, b) and np.array_equal(a, c)  # 0 ulp
        assert (loaded.numeric.names, loaded.numeric.total_mass, loaded.numeric.radius) == (
            derived.numeric.names, derived.numeric.total_mass, derived.numeric.radius)


def test_numeric_model_derives_its_sympy_model_when_first_asked(monkeypatch):
    fresh("paper2022").summary()  # fills the cache
    loaded = fresh("paper2022")
    numeric = loaded.numeric
    assert "model" not in vars(numeric) and "symbolic" not in vars(loaded)
    assert numeric.model is loaded.symbolic  # one derivation, shared
    assert str(numeric.model.alpha) == "2*R**2*m_h*theta_h"


CHILD = """
import json, sys
from curvedswim.model.symbolic import ShapeDynamics, SO3Dynamics
def refuse(self, *args, **kwargs):
    raise SystemExit("SymPy derivation called: " + type(self).__name__)
ShapeDynamics.__init__ = SO3Dynamics.__init__ = refuse
from curvedswim import Scenario
from curvedswim.swimmer import Swimmer
swimmer = Swimmer.from_layout(sys.argv[1])
out = {"summary": json.dumps(swimmer.summary()), "describe": swimmer.describe(), "latex": swimmer.latex()}
if swimmer.motion == "rotation_z":
    scenario = Scenario()
    out["theory"] = swimmer.theory(scenario.build_gait(swimmer.layout), scenario).summary()
    out["I"] = float(swimmer.numeric.inertia_zz([0.1, 0.2]))
print(json.dumps(out))
"""


@pytest.mark.parametrize("name", ["paper2022", "paper2022_free"])
def test_a_second_process_does_not_derive(name, tmp_path):
    from curvedswim import Scenario

    filled = fresh(name)
    expected = results(filled)
    if filled.motion == "rotation_z":
        scenario = Scenario()
        expected["theory"] = json.loads(json.dumps(filled.theory(scenario.build_gait(filled.layout),
                                                                 scenario).summary()))
        expected["I"] = float(filled.numeric.inertia_zz([0.1, 0.2]))
    done = subprocess.run([sys.executable, "-c", CHILD, name], capture_output=True, text=True,
                          env={**os.environ}, cwd=tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert json.loads(done.stdout) == expected


def test_a_changed_layout_misses_the_cache(tmp_path, cache):
    path = tmp_path / "robot.toml"
    shutil.copy(resources.files("curvedswim") / "layouts" / "paper2022.toml", path)
    before = fresh(path)
    first = results(before), float(before.numeric.inertia_zz([0.1, 0.2]))
    text = path.read_text()
    assert "m_h = 0.116" in text
    path.write_text(text.replace("m_h = 0.116", "m_h = 0.118", 1))  # one mass changed, same path and name
    after = fresh(path)
    second = results(after), float(after.numeric.inertia_zz([0.1, 0.2]))
    assert first[0] != second[0] and first[1] != second[1]
    assert len(list(cache.glob("*.json"))) == 2


def _entry_file(cache) -> Path:
    (path,) = cache.glob("*.json")
    return path


def _rename_to_its_checksum(path: Path) -> Path:
    import hashlib

    stem = path.stem.rsplit("_", 1)[0]
    renamed = path.with_name(f"{stem}_{hashlib.sha256(path.read_bytes()).hexdigest()}.json")
    path.rename(renamed)
    return renamed


TAG = "does not carry this user's tag"


@pytest.mark.parametrize("damage, message", [
    ("number", TAG), ("truncated", TAG), ("number, renamed to its SHA-256", TAG),
    ("not json", "not valid JSON"), ("no latex", "lacks one of the keys"),
    ("no functions", "lacks one of the keys")])
def test_a_damaged_entry_is_refused_and_rebuilt(damage, message, cache):
    expected = results(fresh("paper2022"))
    path = _entry_file(cache)
    text = path.read_text()
    if damage.startswith("number"):
        assert '"radius": 0.46' in text
        path.write_text(text.replace('"radius": 0.46', '"radius": 0.47'))
        if damage.endswith("SHA-256"):
            path = _rename_to_its_checksum(path)  # the name matches the content, as main expected
    elif damage == "truncated":
        path.write_text(text[:len(text) // 2])
    else:
        if damage == "not json":
            damaged = text[:-1]
        else:
            entry = json.loads(text)
            del (entry if damage == "no latex" else entry["numeric"])[
                "latex" if damage == "no latex" else "functions"]
            damaged = json.dumps(entry)
        path.unlink()  # tagged by this process: the damage is in the content, the tag matches it
        path = model_cache.MODELS.put(path.stem.rsplit("_", 1)[0], damaged.encode())
    with pytest.warns(RuntimeWarning, match=message):
        again = fresh("paper2022")
        assert results(again) == expected
    rebuilt = _entry_file(cache)  # the damaged file is gone, one good entry in its place
    assert rebuilt.read_text() == text and model_cache.load(again.layout, "rotation_z", code=source_digest()) is not None
    if damage in ("number", "truncated"):
        assert rebuilt == path  # the damaged file had kept the good entry's name
    else:
        assert not path.exists()


def test_an_unwritable_cache_folder_is_not_an_error(tmp_path, monkeypatch):
    blocker = tmp_path / "a file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(blocker))
    monkeypatch.setenv("CURVEDSWIM_NO_MODEL_CACHE", "1")
    expected = results(fresh("paper2022"))
    monkeypatch.delenv("CURVEDSWIM_NO_MODEL_CACHE")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert results(fresh("paper2022")) == expected
    assert blocker.read_text() == "not a folder"


def test_the_key_names_content_versions_and_kind(tmp_path):
    from curvedswim.model.layout import load_layout

    layout = load_layout("paper2022")
    assert model_cache.key(layout, "rotation_z", code=source_digest()) == model_cache.key(load_layout("paper2022"), "rotation_z", code=source_digest())
    assert model_cache.key(layout, "rotation_z", code=source_digest()) != model_cache.key(layout, "so3", code=source_digest())
    path = tmp_path / "copy.toml"
    path.write_text((resources.files("curvedswim") / "layouts" / "paper2022.toml").read_text() + "\n")
    assert model_cache.key(load_layout(path), "rotation_z", code=source_digest()) != model_cache.key(layout, "rotation_z", code=source_digest())


def test_only_plain_sx_functions_are_read_back(tmp_path, monkeypatch):
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [ca.sin(x[0]) * x[1]])
    assert float(model_cache.functions(model_cache.serialized([f]))["f"]([1, 2])) == float(f([1, 2]))
    with pytest.raises(ValueError, match="plain SXFunction"):
        model_cache.functions({"f": "not a stream"})
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        pytest.skip("no C compiler to build an External function")
    monkeypatch.chdir(tmp_path)
    f.generate("f.c", {"with_header": False})
    subprocess.run([compiler, "-shared", "-fPIC", str(tmp_path / "f.c"), "-o", str(tmp_path / "f.so")], check=True)
    external = ca.external("f", str(tmp_path / "f.so"))
    with pytest.raises(TypeError):
        model_cache.serialized([external])
    with pytest.raises(ValueError, match="plain SXFunction"):  # would load f.so: refused before CasADi reads it
        model_cache.functions({"f": external.serialize()})


def test_the_keys_cover_the_deriving_code():
    """A review found that an edit of the derivation (model/symbolic, model/numeric, codegen)
    kept serving older entries in a development version, whose number does not change: the
    keys now hold the model layer's source digest, which covers those files."""
    from curvedswim.model.layout import load_layout
    from curvedswim.model.source import source_files

    layout = load_layout("paper2022")
    assert model_cache.key(layout, "rotation_z", code="a") != model_cache.key(layout, "rotation_z", code="b")
    assert model_cache.checks_key(layout.content_hash, code="a") != model_cache.checks_key(layout.content_hash, code="b")
    covered = set(source_files())
    assert {"numeric.py", "codegen.py", "symbolic/shape_dynamics.py", "layout_box.py", "surfaces.py"} <= covered
