"""Agreement between backends: CasADi (VM and compiled C) against the generated
NumPy module and SymPy; the compile cache; the friction laws' closed forms."""

import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from conftest import generated_module
from curvedswim import ShapeDynamics, load_layout, shipped_layouts
from curvedswim.model.codegen import compile_functions, to_casadi
from curvedswim.dynamics.environment import (Coulomb, EnvironmentSettingError, Environment, GravityWell, SmoothCoulomb,
                                    Tabulated, Viscous)
from curvedswim.model.numeric import NumericModel





@pytest.mark.parametrize("name", [name for name in shipped_layouts() if load_layout(name).motion == "rotation_z"])
def test_casadi_model_agrees_with_generated_numpy(name):
    numeric = NumericModel(ShapeDynamics(load_layout(name)))
    module = generated_module(name)
    rng = np.random.default_rng(2)
    for _ in range(10):
        s = rng.uniform(numeric.layout.lower, numeric.layout.upper)
        s_dot, L = rng.normal(size=len(s)), rng.normal()
        assert float(numeric.inertia_zz(s)) == pytest.approx(float(module.inertia_zz(*s)), rel=1e-14)
        np.testing.assert_allclose(np.asarray(numeric.connection(s)).ravel(), module.connection(*s), rtol=1e-14)
        expected = (L - module.connection(*s) @ s_dot) / module.inertia_zz(*s)
        assert float(numeric.phi_dot(s, s_dot, L)) == pytest.approx(expected, rel=1e-13)


def test_internal_momentum_rate_is_the_time_derivative_of_A_s_dot():
    numeric = NumericModel(ShapeDynamics(load_layout("tilted_tracks")))
    path = lambda t: np.array([0.2 * math.sin(t), 0.35 + 0.3 * math.cos(1.3 * t)])
    rate = lambda t: np.array([0.2 * math.cos(t), -0.39 * math.sin(1.3 * t)])
    acceleration = lambda t: np.array([-0.2 * math.sin(t), -0.507 * math.cos(1.3 * t)])
    coupling = lambda t: float(np.asarray(numeric.connection(path(t))).ravel() @ rate(t))
    t, h = 0.7, 1e-5
    finite_difference = (coupling(t + h) - coupling(t - h)) / (2 * h)
    assert float(numeric.internal_momentum_rate(path(t), rate(t), acceleration(t))) == pytest.approx(
        finite_difference, rel=1e-8)


def test_to_casadi_translates_functions_and_piecewise():
    x = sp.Symbol("x")
    expr = sp.Piecewise((sp.sin(x) ** 2 + sp.sqrt(x), x < 1), (sp.atan2(x, 2) * sp.exp(-x), True)) + sp.Abs(x - 3)
    cx = ca.SX.sym("x")
    function = ca.Function("f", [cx], [to_casadi(expr, {x: cx})])
    for value in (0.3, 0.99, 1.0, 2.5, 4.0):
        assert float(function(value)) == pytest.approx(float(expr.subs(x, value)), rel=1e-14)
    with pytest.raises(ValueError, match="no CasADi value given for the symbol y"):
        to_casadi(x + sp.Symbol("y"), {x: cx})


def _square():
    x = ca.SX.sym("x")
    return ca.Function("square_plus_one", [x], [x**2 + 1])


def test_compiled_functions_match_and_are_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(tmp_path))
    compiled = compile_functions("unit", [_square()])
    assert float(compiled["square_plus_one"](3.0)) == 10.0
    libraries = list(tmp_path.glob("libraries/unit_*.so"))
    assert len(libraries) == 1
    stamp = libraries[0].stat().st_mtime_ns
    compile_functions("unit", [_square()])
    assert libraries[0].stat().st_mtime_ns == stamp  # loaded from the cache, not rebuilt


def test_corrupt_cache_entry_is_rebuilt(tmp_path, monkeypatch):
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(tmp_path))
    compile_functions("unit", [_square()])
    library = next(tmp_path.glob("libraries/unit_*.so"))
    library.write_bytes(b"not a shared library")
    compiled = compile_functions("unit", [_square()])
    assert float(compiled["square_plus_one"](2.0)) == 5.0
    assert library.read_bytes()[:4] == b"\x7fELF"


def test_no_compiler_warns_and_uses_the_virtual_machine(tmp_path, monkeypatch):
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    with pytest.warns(RuntimeWarning):
        functions = compile_functions("unit", [_square()])
    assert float(functions["square_plus_one"](2.0)) == 5.0


def test_friction_laws_closed_forms():
    v = np.array([-0.5, -0.01, 0.0, 0.003, 0.2])
    np.testing.assert_allclose(Coulomb(2e-3).numpy(v), -2e-3 * np.sign(v))
    np.testing.assert_allclose(SmoothCoulomb(2e-3, 0.01).numpy(v), -2e-3 * 2 / np.pi * np.arctan(v / 0.01))
    np.testing.assert_allclose(Viscous(0.3).numpy(v), -0.3 * v)
    np.testing.assert_allclose((Viscous(0.3) + Coulomb(1e-3)).numpy(v), -0.3 * v - 1e-3 * np.sign(v))
    table = Tabulated((-1.0, 0.0, 1.0), (2e-3, 0.0, -3e-3))
    np.testing.assert_allclose(table.numpy(np.array([-2.0, -0.5, 0.5, 4.0])), [2e-3, 1e-3, -1.5e-3, -3e-3])
    assert Coulomb(1e-3).sharp and not SmoothCoulomb(1e-3).sharp and (Viscous(1) + Coulomb(1)).sharp


def test_gravity_well():
    well = GravityWell(1.2e-4, total_mass=0.852, radius=0.46)
    assert well.tau_g == pytest.approx(0.852 * 9.81 * 0.46 * math.sin(1.2e-4), rel=1e-15)
    assert float(Environment(potential=well).torque(0.2, 0.0)) == pytest.approx(-well.tau_g * 0.2)
    full = GravityWell(1.2e-4, 0.852, 0.46, law="full")
    assert float(full.torque(2.0)) == pytest.approx(-full.tau_g * math.sin(2.0))


@pytest.mark.parametrize("make,words", [
    (lambda: Coulomb(-1.0), "tau_c must be non-negative"),
    (lambda: SmoothCoulomb(1e-3, v_s=0.0), "v_s must be positive"),
    (lambda: Viscous(float("nan")), "eta must be a finite number"),
    (lambda: Tabulated((0.0, 0.0, 1.0), (1.0, 2.0, 3.0)), "increase strictly (row 1)"),
    (lambda: GravityWell(1e-4, 1.0, 1.0, law="cubic"), "one of small_angle, full, layout"),
])
def test_bad_environment_parameters(make, words):
    with pytest.raises(EnvironmentSettingError, match=words.replace("(", r"\(").replace(")", r"\)")):
        make()
