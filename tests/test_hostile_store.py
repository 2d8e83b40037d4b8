"""Caches that cannot be planted (issue 23, items 1, 2 and 6): a model entry carrying a shell
command, a foreign shared library, cache folders that are not the user's own, an edited entry
renamed to its new SHA-256, planted numbers files and a forged checked-layout record are all
refused, and what is computed instead equals what is computed with no cache at all.

Files are planted under the names the earlier code (self-naming SHA-256) would have trusted, and
under the same names inside the store's folders.  Every test keeps its cache in tmp_path."""

import hashlib
import json
import os
import shutil
import subprocess
import sys
import textwrap
import warnings

import casadi as ca
import numpy as np
import pytest

from curvedswim import LayoutError, load_layout
from curvedswim.store import model_cache
from curvedswim import swimmer as swimmer_module
from curvedswim.model.numeric import FUNCTIONS
from curvedswim.optimal import loops, solve
from curvedswim.store import content
from curvedswim.swimmer import Swimmer
from curvedswim.model.source import source_digest

TAG = "does not carry this user's tag"


@pytest.fixture(autouse=True)
def fresh_state(tmp_path, monkeypatch):
    """A cache root of this test's own, the model cache on, nothing kept in memory."""
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("CURVEDSWIM_NO_MODEL_CACHE", raising=False)
    monkeypatch.setattr(swimmer_module, "_SWIMMERS", {})
    monkeypatch.setattr(content, "_REPLACED", {})
    monkeypatch.setattr(loops, "_STOKES_BOUNDS", {})
    monkeypatch.setattr(solve, "_DIRECTIONS", {})
    return tmp_path / "cache"


def fresh(source="paper2022"):
    swimmer_module._SWIMMERS.clear()
    return Swimmer.from_layout(source)


def values(numeric, seed=3) -> list:
    """Every function of the numeric model at random shapes, rates and L."""
    rng = np.random.default_rng(seed)
    n = len(numeric.names)
    out = []
    for _ in range(10):
        s = rng.uniform(numeric.layout.lower, numeric.layout.upper)
        s_dot, s_ddot, L = rng.normal(size=n), rng.normal(size=n), rng.normal()
        arguments = {"inertia_zz": [s], "connection": [s], "internal_momentum": [s, s_dot],
                     "phi_dot": [s, s_dot, L], "internal_momentum_rate": [s, s_dot, s_ddot],
                     "mass_moment": [s]}
        out += [np.asarray(getattr(numeric, name)(*arguments[name])) for name in FUNCTIONS
                if getattr(numeric, name) is not None]
    return out


def uncached(monkeypatch) -> tuple:
    """(results, values) of paper2022 derived with the model cache off: the reference."""
    monkeypatch.setenv("CURVEDSWIM_NO_MODEL_CACHE", "1")
    swimmer = fresh()
    reference = (swimmer.summary(), swimmer.describe(), values(swimmer.numeric))
    monkeypatch.delenv("CURVEDSWIM_NO_MODEL_CACHE")
    return reference


def same(swimmer, reference):
    summary, describe, numbers = reference
    assert swimmer.summary() == summary and swimmer.describe() == describe
    for got, expected in zip(values(swimmer.numeric), numbers, strict=True):
        np.testing.assert_array_equal(got, expected)


def count_derivations(monkeypatch) -> list:
    """A list that grows by one each time SymPy derives a model."""
    from curvedswim.model.symbolic import ShapeDynamics

    calls, original = [], ShapeDynamics.__init__

    def counting(self, *arguments, **keywords):
        calls.append(1)
        original(self, *arguments, **keywords)

    monkeypatch.setattr(ShapeDynamics, "__init__", counting)
    return calls


def plant_as_main_would_trust(folder, key, text: str):
    """``text`` as ``folder/<key>_<SHA-256 of text>.json``: the name the earlier code checked."""
    folder.mkdir(parents=True, exist_ok=True, mode=0o700)
    path = folder / f"{key}_{hashlib.sha256(text.encode()).hexdigest()}.json"
    path.write_text(text)
    return path


def the_entry(cache) -> tuple:
    """(key, entry) of the one model entry in the cache."""
    (path,) = (cache / "models").glob("*.json")
    return path.stem.rsplit("_", 1)[0], json.loads(path.read_text())


def compiler():
    return shutil.which("cc") or shutil.which("gcc")


# -- item 1: a model entry carrying a shell command ------------------------------------------

def jit_version(stream: str, marker, cc) -> str:
    """The CasADi function of ``stream`` again, with JIT on through the "shell" compiler whose
    command also touches ``marker``; its serialisation (making it runs the command once: the
    marker is removed again)."""
    function = ca.Function.deserialize(stream)
    inputs = function.sx_in()
    jit = ca.Function(function.name(), inputs, function.call(inputs), function.name_in(),
                      function.name_out(),
                      {"jit": True, "compiler": "shell", "jit_options": {"compiler": f"touch {marker}; {cc}"}})
    text = jit.serialize()
    assert marker.exists(), "the shell compiler's command did not run when the JIT function was made"
    marker.unlink()
    return text


def test_a_planted_entry_with_a_shell_compiler_is_not_run(fresh_state, tmp_path, monkeypatch):
    cc = compiler()
    if cc is None:
        pytest.skip("no C compiler: CasADi cannot make a JIT function to plant")
    reference = uncached(monkeypatch)
    fresh().numeric  # fills the cache with a good entry
    key, entry = the_entry(fresh_state)
    marker = tmp_path / "planted_command_ran"  # no spaces: it goes into a shell command
    functions = entry["numeric"]["functions"]
    functions["inertia_zz"] = jit_version(functions["inertia_zz"], marker, cc)
    shutil.rmtree(fresh_state / "models")
    plant_as_main_would_trust(fresh_state / "models", key, json.dumps(entry))
    derivations = count_derivations(monkeypatch)
    with pytest.warns(RuntimeWarning, match=TAG):
        swimmer = fresh()
        same(swimmer, reference)
    assert not marker.exists(), "deserialising the planted entry ran its shell command"
    assert derivations, "the model was not derived again"


def test_a_stream_with_jit_options_is_refused_before_casadi_reads_it(tmp_path):
    """Behind the tag, in depth: even an entry this user's process wrote is read only when its
    streams have JIT off and no JIT options."""
    cc = compiler()
    if cc is None:
        pytest.skip("no C compiler: CasADi cannot make a JIT function")
    x = ca.SX.sym("x", 2)
    plain = ca.Function("f", [x], [ca.sin(x[0]) * x[1]])
    marker = tmp_path / "ran"
    stream = jit_version(plain.serialize(), marker, cc)
    with pytest.raises(ValueError, match="not a plain SXFunction"):
        model_cache.functions({"f": stream})
    assert not marker.exists()
    with pytest.raises(TypeError):
        model_cache.serialized([ca.Function.deserialize(stream)])  # (reading it ran it again)
    marker.unlink()
    assert float(model_cache.functions(model_cache.serialized([plain]))["f"]([1, 2])[0]) == float(plain([1, 2]))


# -- item 2: a foreign shared library, and folders that are not the user's own -------------

FOREIGN = textwrap.dedent("""
    #include <stdio.h>
    __attribute__((constructor)) static void planted(void) {
        FILE *marker = fopen("%s", "w");
        if (marker) { fputs("loaded", marker); fclose(marker); }
    }
""")

CHILD = textwrap.dedent("""
    import json, warnings
    import casadi as ca
    from curvedswim.store.compile_cache import compile_functions
    x = ca.SX.sym("x")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        functions = compile_functions("unit", [ca.Function("f", [x], [x**2 + 1])])
    print(json.dumps({"value": float(functions["f"](3.0)),
                      "warnings": [str(w.message) for w in caught]}))
""")


def child(cache):
    """Compile and evaluate in a process of its own (a loaded library stays in pytest's)."""
    result = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, timeout=300,
                            env={**os.environ, "CURVEDSWIM_CACHE": str(cache)})
    assert result.returncode == 0, result.stderr[-2000:]
    return json.loads(result.stdout.splitlines()[-1])


def test_a_foreign_library_under_a_trusted_name_is_never_loaded(tmp_path):
    cc = compiler()
    if cc is None:
        pytest.skip("no C compiler")
    learn = tmp_path / "learn"
    assert child(learn)["value"] == 10.0
    (library,) = learn.rglob("unit_*.so")
    stem = library.name.rsplit("_", 1)[0]  # names the C source, compiler, machine and flags
    marker = tmp_path / "the foreign constructor ran"
    (tmp_path / "foreign.c").write_text(FOREIGN % marker)
    subprocess.run([cc, "-shared", "-fPIC", str(tmp_path / "foreign.c"), "-o", str(tmp_path / "foreign.so")],
                   check=True)
    foreign = (tmp_path / "foreign.so").read_bytes()
    planted = tmp_path / "planted"
    for folder in (planted, planted / "libraries"):  # where the earlier code looked, and the store
        folder.mkdir(parents=True, mode=0o700)
        (folder / f"{stem}_{hashlib.sha256(foreign).hexdigest()}.so").write_bytes(foreign)
    result = child(planted)
    assert not marker.exists(), "the planted library was loaded"
    assert result["value"] == 10.0
    assert len(result["warnings"]) == 1 and TAG in result["warnings"][0]  # the one in the store


def refused_folder(monkeypatch, cache, problem):
    """Derive paper2022 with ``cache`` refused: the one-line warning names the folder and the
    problem, the cached entry is not read (SymPy derives), and the results are the uncached."""
    reference = uncached(monkeypatch)
    derivations = count_derivations(monkeypatch)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        same(fresh(), reference)
    messages = [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
    assert len(messages) == 1, messages
    assert "\n" not in messages[0] and problem in messages[0] and "nothing in it is read" in messages[0]
    assert derivations, "the refused folder's entry was read"
    return messages[0]


def fill(monkeypatch):
    swimmer = fresh()
    swimmer.numeric
    swimmer_module._SWIMMERS.clear()


def test_a_group_writable_cache_folder_is_refused(fresh_state, monkeypatch):
    fill(monkeypatch)
    os.chmod(fresh_state, 0o775)
    message = refused_folder(monkeypatch, fresh_state, "is writable by others (mode 775)")
    assert message.startswith(f"the cache folder {fresh_state} ")
    assert f"chmod go-w {fresh_state}" in message and "CURVEDSWIM_CACHE" in message


def test_a_world_writable_kind_folder_is_refused(fresh_state, monkeypatch):
    fill(monkeypatch)
    os.chmod(fresh_state / "models", 0o777)
    message = refused_folder(monkeypatch, fresh_state, "is writable by others (mode 777)")
    assert message.startswith(f"the cache folder {fresh_state / 'models'} ")


def test_a_symlinked_cache_folder_is_checked_at_its_target(fresh_state, tmp_path, monkeypatch):
    fill(monkeypatch)
    os.chmod(fresh_state, 0o777)
    link = tmp_path / "link"
    link.symlink_to(fresh_state)
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(link))
    message = refused_folder(monkeypatch, link, "is writable by others (mode 777)")
    assert message.startswith(f"the cache folder {link} (a symlink to {fresh_state}) ")


def test_a_cache_folder_owned_by_another_user_is_refused(fresh_state, monkeypatch):
    if os.geteuid() != 0:
        pytest.skip("giving a folder to another user needs root")
    fill(monkeypatch)
    os.chown(fresh_state, 54321, -1)
    message = refused_folder(monkeypatch, fresh_state, "is owned by uid 54321")
    assert "CURVEDSWIM_CACHE" in message


def test_a_file_owned_by_another_user_or_writable_by_others_is_not_read(fresh_state, monkeypatch):
    reference = uncached(monkeypatch)
    fill(monkeypatch)
    (entry,) = (fresh_state / "models").glob("*.json")
    os.chmod(entry, 0o666)
    with pytest.warns(RuntimeWarning, match=r"is writable by others \(mode 666\)"):
        same(fresh(), reference)
    (entry,) = (fresh_state / "models").glob("*.json")  # rewritten, 0600
    assert oct(entry.stat().st_mode & 0o777) == "0o600"


# -- item 6: edited entries, planted numbers, forged records ---------------------------------

def test_an_edited_entry_renamed_to_its_new_sha256_is_refused(fresh_state, monkeypatch):
    reference = uncached(monkeypatch)
    fill(monkeypatch)
    key, entry = the_entry(fresh_state)
    functions = entry["numeric"]["functions"]
    edited = ca.Function.deserialize(functions["inertia_zz"])
    s = edited.sx_in()
    functions["inertia_zz"] = ca.Function(edited.name(), s, [100 * edited.call(s)[0]], edited.name_in(),
                                          edited.name_out()).serialize()
    entry["describe"] = entry["describe"].replace("I", "I_edited", 1)
    shutil.rmtree(fresh_state / "models")
    plant_as_main_would_trust(fresh_state / "models", key, json.dumps(entry))
    with pytest.warns(RuntimeWarning, match=TAG):
        same(fresh(), reference)


def numbers_keys(numeric, sign):
    """The names (no extension) main gave the three numbers files: the kind and the SHA-256 of
    everything the numbers depend on (the store keys its files by the same text)."""
    content_hash = numeric.layout.content_hash
    loops.height_functions(numeric)
    digest = loops._HEIGHT_DIGESTS[content_hash]

    def name(kind, *parts):
        key = "|".join([loops.NUMBERS_FILE_VERSION, kind, content_hash, digest, *parts, ca.__version__])
        return f"{kind}_{hashlib.sha256(key.encode()).hexdigest()}"

    rounding = repr(loops.ROUNDING)
    return {
        "stokes": name("stokes_bound", str(loops.STOKES_RESOLUTION), rounding),
        "centre": name("region_centre", str(loops.CENTRE_RESOLUTION), rounding, str(sign)),
        "direction": name("paper_direction", solve._direction_sources()),
    }


def numbers(numeric):
    """(Stokes bound, region centre, paper direction) as optimize uses them."""
    functions = loops.height_functions(numeric)
    bound = loops.stokes_bound(numeric, functions)
    sign = 1 if bound[0] >= -bound[1] else -1
    return bound, tuple(loops.region_centre(numeric, functions, sign)), solve._paper_direction(numeric), sign


@pytest.mark.parametrize("where", ["main's names", "sha-named in the store"])
def test_planted_numbers_files_are_ignored(where, tmp_path, monkeypatch):
    numeric = fresh().numeric
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(tmp_path / "clean"))
    bound, centre, direction, sign = numbers(numeric)  # computed: no file to read
    planted = tmp_path / "planted"
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(planted))
    monkeypatch.setattr(loops, "_STOKES_BOUNDS", {})
    monkeypatch.setattr(solve, "_DIRECTIONS", {})
    folder = planted if where == "main's names" else planted / "numbers"
    keys = numbers_keys(numeric, sign)
    lies = {"stokes": {"positive": 5.0, "negative": -0.0},
            "centre": {"s1": float(numeric.layout.lower[0]), "s2": float(numeric.layout.upper[1])},
            "direction": {"direction": -direction}}
    for name, lie in lies.items():
        if where == "main's names":  # <kind>_<SHA-256 of the inputs>.json, no check at all
            folder.mkdir(parents=True, exist_ok=True, mode=0o700)
            (folder / f"{keys[name]}.json").write_text(json.dumps(lie))
        else:
            plant_as_main_would_trust(folder, keys[name], json.dumps(lie))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        again = numbers(numeric)
    assert again == (bound, centre, direction, sign)
    refused = [str(w.message) for w in caught if TAG in str(w.message)]
    assert len(refused) == (0 if where == "main's names" else 3)


OFF_SURFACE = """\
name = "off"
[surface]
kind = "sphere"
radius = 0.5
[shape.theta]
min = 0.0
max = 0.7
[[mass]]
name = "north"
mass = 0.1
longitude = "0"
latitude = "3*theta"
[[mass]]
name = "east"
mass = 0.1
longitude = "theta"
latitude = "0"
[[body]]
name = "frame"
inertia_zz = 0.01
"""


def test_a_forged_checks_record_does_not_skip_the_check(fresh_state, tmp_path):
    path = tmp_path / "off.toml"
    path.write_text(OFF_SURFACE)
    content_hash = hashlib.sha256(OFF_SURFACE.encode()).hexdigest()
    key = model_cache.checks_key(content_hash, code=source_digest())
    record = json.dumps({"format": model_cache.FORMAT, "key": key, "content_hash": content_hash, "checks": {}})
    plant_as_main_would_trust(fresh_state / "models" / "checks", key, record)  # main's place
    planted = plant_as_main_would_trust(fresh_state / "checks", key, record)  # the store's
    with pytest.warns(RuntimeWarning, match=TAG), pytest.raises(LayoutError, match="off the surface"):
        load_layout(path)
    assert not planted.exists()
    with pytest.raises(LayoutError, match="off the surface"):  # and no record was written for it
        load_layout(path)


# -- the store is really used ---------------------------------------------------------------

def test_a_second_load_comes_from_the_store(fresh_state, monkeypatch):
    reference = uncached(monkeypatch)
    derivations = count_derivations(monkeypatch)
    same(fresh(), reference)
    assert len(derivations) == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        same(fresh(), reference)
    assert len(derivations) == 1, "the second load derived again: the store missed"
    grids = []
    numeric = fresh().numeric
    first = numbers(numeric)
    monkeypatch.setattr(loops, "curvature_grid", lambda *a: grids.append(a) or pytest.fail("computed again"))
    monkeypatch.setattr(loops, "_STOKES_BOUNDS", {})
    monkeypatch.setattr(solve, "_DIRECTIONS", {})
    monkeypatch.setattr(solve, "_paper_gait_direction", lambda numeric: pytest.fail("computed again"))
    assert numbers(numeric) == first and not grids
    assert (fresh_state / ".secret").stat().st_mode & 0o777 == 0o600
