"""The warm path of ``curvedswim theory`` (issue 15): a layout text checked before is read from
its record in the model cache without SymPy, and is the same layout as a fresh full check gives;
a text never checked (new, changed by a byte, failing a check) is checked in full, every time;
the theory's gait terms and friction table are the same numbers by the faster routes.
Every test keeps its cache in tmp_path (CURVEDSWIM_CACHE)."""

import json
import subprocess
import sys
import warnings
from importlib import resources

import casadi as ca
import numpy as np
import pytest

from curvedswim.store import model_cache
from curvedswim import swimmer as swimmer_module
from curvedswim.dynamics.environment import Coulomb, SmoothCoulomb, Viscous
from curvedswim.model.layout import load_layout
from curvedswim.model.layout_schema import LayoutError
from curvedswim.model.layout_parser import Parser
from curvedswim.model.layout_box import check_on_surface
from curvedswim.model.source import source_digest

PAPER = resources.files("curvedswim") / "layouts" / "paper2022.toml"


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    """A model cache of this test's own, on, and no swimmer kept from earlier tests."""
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("CURVEDSWIM_NO_MODEL_CACHE", raising=False)
    monkeypatch.setattr(swimmer_module, "_SWIMMERS", {})
    return tmp_path / "cache" / "checks"  # the content store of checks records


def full_check(path_or_name):
    """The layout as a full parse and check gives it, and what check_on_surface found."""
    import tomllib

    text = PAPER.read_text() if path_or_name == "paper2022" else open(path_or_name).read()
    layout = Parser(tomllib.loads(text), "x").parsed()
    return layout, check_on_surface(layout)


def paper_copy(tmp_path, change=None):
    text = PAPER.read_text(encoding="utf-8")
    if change:
        text = text.replace(*change)
    path = tmp_path / "copy.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_the_cached_checks_equal_a_fresh_check(cache):
    first = load_layout("paper2022")
    assert not first.deferred  # never seen: checked in full
    stored = model_cache.checks(first.content_hash, code=source_digest())
    _, fresh = full_check("paper2022")
    assert stored == json.loads(json.dumps(fresh)) and stored  # a coordinate per mass at least
    assert any(key.endswith(".latitude") for key in stored)
    assert len(list(cache.glob("*.json"))) == 1


def test_a_checked_layout_is_read_from_its_record_and_is_the_same_layout():
    fresh = load_layout("paper2022")
    again = load_layout("paper2022")
    assert again.deferred
    # what the theory's warm path uses is there before anything is parsed
    assert [v.name for v in again.shape] == ["theta_h", "theta_v"]
    assert list(again.lower) == list(fresh.lower) and list(again.upper) == list(fresh.upper)
    assert again.surface == fresh.surface and again.motion == fresh.motion
    assert again.content_hash == fresh.content_hash and again.source == fresh.source
    assert again.deferred
    # the public API: parsed when first used, and equal to the full check's layout
    assert again.values[again.radius] == 0.46
    assert not again.deferred
    assert again == fresh
    assert again.shape_symbols == fresh.shape_symbols
    assert [m.coordinates for m in again.masses] == [m.coordinates for m in fresh.masses]


def test_a_changed_layout_is_checked_again(tmp_path, cache):
    good = load_layout(paper_copy(tmp_path))
    assert not good.deferred and load_layout(paper_copy(tmp_path)).deferred
    # one byte changed: another text, never checked, so checked in full
    moved = load_layout(paper_copy(tmp_path, ("0.46", "0.47")))
    assert not moved.deferred and moved.surface.radius == 0.47
    assert len(list(cache.glob("*.json"))) == 2
    # a change that breaks a check fails every time, and leaves no record
    bad = paper_copy(tmp_path, ("[[mass]]", "[[mass]]\nbogus = 1", ))
    for _ in range(2):
        with pytest.raises(LayoutError, match="unknown key"):
            load_layout(bad)
    assert len(list(cache.glob("*.json"))) == 2


def test_a_layout_off_the_surface_fails_every_time_and_leaves_no_record(tmp_path, cache):
    path = tmp_path / "off.toml"
    path.write_text(
        'name = "off"\n[surface]\nkind = "sphere"\nradius = 1.0\n[shape.s]\nmin = 0\nmax = 2\n'
        '[[mass]]\nname = "m"\nmass = 0.1\nlongitude = "0"\nlatitude = "s"\n'
    )
    for _ in range(2):
        with pytest.raises(LayoutError, match="off the surface"):
            load_layout(path)
    assert not cache.exists() or not list(cache.glob("*.json"))


def test_a_damaged_record_is_refused_and_the_layout_checked_in_full(cache):
    load_layout("paper2022")
    (record,) = cache.glob("*.json")
    record.write_text(record.read_text().replace('"checks"', '"chex"'))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        layout = load_layout("paper2022")
    assert not layout.deferred
    assert any("does not carry this user's tag" in str(w.message) for w in caught)
    assert load_layout("paper2022").deferred  # recorded afresh


def test_with_the_cache_off_every_load_is_checked_in_full(monkeypatch, cache):
    monkeypatch.setenv("CURVEDSWIM_NO_MODEL_CACHE", "1")
    assert not load_layout("paper2022").deferred and not load_layout("paper2022").deferred
    assert not cache.exists()


def test_the_warm_theory_command_imports_no_sympy(tmp_path):
    code = (
        "import sys, contextlib, io\nfrom curvedswim.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(['theory', 'paper2022', '--json']) == 0\n"
        "print(sorted(m for m in ('sympy', 'curvedswim.model.symbolic', 'curvedswim.model.codegen')"
        " if m in sys.modules))"
    )
    env = {**__import__("os").environ, "CURVEDSWIM_CACHE": str(tmp_path / "cache")}
    runs = [
        subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=600)
        for _ in range(2)
    ]
    assert all(run.returncode == 0 for run in runs), runs[-1].stderr
    assert runs[0].stdout.strip() != "[]"  # the first derived the model with SymPy
    assert runs[1].stdout.strip() == "[]"


def test_the_theory_gait_terms_are_the_models_functions():
    from curvedswim import Scenario, Swimmer
    from curvedswim.theory.averaged import _gait_terms

    swimmer, scenario = Swimmer.from_layout("paper2022"), Scenario()
    numeric, gait = swimmer.numeric, scenario.build_gait(swimmer.layout)
    t = np.linspace(0, gait.period, 257)
    s, s_dot, s_ddot = gait(t)
    inertia, momentum, rate = _gait_terms(numeric, gait, t)
    assert np.array_equal(inertia, np.asarray(numeric.inertia_zz(s)).ravel())
    assert np.array_equal(momentum, np.asarray(numeric.internal_momentum(s, s_dot)).ravel())
    np.testing.assert_allclose(
        rate, np.asarray(numeric.internal_momentum_rate(s, s_dot, s_ddot)).ravel(),
        rtol=1e-13, atol=1e-13 * np.abs(rate).max(),
    )


@pytest.mark.parametrize(
    "law", [SmoothCoulomb(0.0034, 0.01), Coulomb(0.002), Viscous(0.3),
            SmoothCoulomb(0.001, 0.02) + Viscous(0.1)],
    ids=repr,
)
def test_the_numpy_friction_laws_are_the_casadi_ones(law):
    phi_dot = np.random.default_rng(3).normal(scale=0.05, size=(7, 33))
    phi_dot[0, :3] = (0.0, 1e-300, -1e-300)
    casadi_numbers = ca.DM(law.torque(ca.DM(phi_dot.ravel()))).full().reshape(phi_dot.shape)
    np.testing.assert_allclose(law.numpy(phi_dot), casadi_numbers, rtol=1e-15, atol=1e-300)


def test_copies_of_a_deferred_layout_each_parse_it():
    import copy

    load_layout("paper2022")
    layout = load_layout("paper2022")
    twin, deep = copy.copy(layout), copy.deepcopy(layout)
    assert layout.deferred and twin.deferred and deep.deferred
    assert layout.masses == twin.masses == deep.masses and layout == twin == deep
