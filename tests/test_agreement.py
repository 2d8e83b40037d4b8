"""Agreement between backends: the SymPy derivation against an independent
finite-difference computation, and the generated NumPy modules against SymPy;
and the drift check of generated/."""

import runpy
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from curvedswim import ShapeDynamics, load_layout, shipped_layouts
from conftest import GENERATED, RandomLayout, generated_module

ROOT = Path(__file__).resolve().parent.parent
# ShapeDynamics and generated/NAME_model.py are for motion = "rotation_z"; the so3 layouts
# have generated/NAME_so3.tex from derivations/so3_dynamics.py instead
ROTATION_Z = [name for name in shipped_layouts() if load_layout(name).motion == "rotation_z"]
SO3 = [name for name in shipped_layouts() if load_layout(name).motion == "so3"]


@pytest.mark.parametrize("seed,kind,n_shape", [
    (0, "sphere", 2), (1, "sphere", 3), (2, "sphere", 2), (5, "sphere", 3),
    (0, "cylinder", 2), (4, "cylinder", 3),
])
def test_inertia_and_coupling_match_finite_differences_of_positions(seed, kind, n_shape, tmp_path):
    random_layout = RandomLayout(seed, kind, n_shape)
    model = ShapeDynamics(load_layout(random_layout.write(tmp_path)))
    inertia = sp.lambdify(model.shape, model.evaluate(model.inertia_zz), "numpy")
    connection = sp.lambdify(model.shape, [model.evaluate(A_j) for A_j in model.connection], "numpy")
    rng = np.random.default_rng(seed + 100)
    for _ in range(5):
        s = rng.uniform(random_layout.lower, random_layout.upper)
        zero = np.zeros(n_shape)
        # L is linear in (phi_dot, s_dot): I is L at phi_dot = 1, A_j at s_dot = e_j
        assert random_layout.angular_momentum_z(s, zero, 1.0) == pytest.approx(inertia(*s), rel=1e-8)
        for j in range(n_shape):
            expected = random_layout.angular_momentum_z(s, np.eye(n_shape)[j], 0.0)
            assert connection(*s)[j] == pytest.approx(expected, rel=1e-7, abs=1e-10)




@pytest.mark.parametrize("name", ROTATION_Z)
def test_generated_module_agrees_with_sympy(name):
    model = ShapeDynamics(load_layout(name))
    module = generated_module(name)
    assert module.SHAPE == tuple(s.name for s in model.shape)
    n = len(model.shape)
    rng = np.random.default_rng(1)
    s = rng.uniform(model.layout.lower[:, None], model.layout.upper[:, None], (n, 7))

    def sympy_values(expr):
        return np.broadcast_to(sp.lambdify(model.shape, model.evaluate(expr), "numpy")(*s), (7,))

    np.testing.assert_allclose(module.inertia_zz(*s), sympy_values(model.inertia_zz), rtol=1e-13)
    for j in range(n):
        np.testing.assert_allclose(module.connection(*s)[j], sympy_values(model.connection[j]), rtol=1e-13)
        np.testing.assert_allclose(module.local_connection(*s)[j], sympy_values(model.local_connection[j]),
                                   rtol=1e-13)
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    for k, (i, j) in enumerate(pairs):
        np.testing.assert_allclose(module.curvature(*s)[k], sympy_values(model.curvature[i, j]),
                                   rtol=1e-12, atol=1e-15)
    if model.alpha is not None:
        np.testing.assert_allclose(module.alpha(*s), sympy_values(model.alpha), rtol=1e-13, atol=1e-16)
    positions = module.positions(*s)
    for mass_name, position in model.positions.items():
        for axis in range(3):
            np.testing.assert_allclose(positions[mass_name][axis], sympy_values(position[axis]), atol=1e-15)


def test_generated_functions_broadcast_scalars_and_arrays():
    module = generated_module("paper2022")
    assert module.connection(0.1, 0.2).shape == (2,)
    assert module.connection(np.zeros(4), 0.3).shape == (2, 4)
    assert module.inertia_zz(0.0, np.zeros((2, 3))).shape == (2, 3)


def test_generated_files_match_a_fresh_derivation():
    derivation = runpy.run_path(str(ROOT / "derivations" / "shape_dynamics.py"), run_name="drift_check")
    expected = {}
    for name in ROTATION_Z:
        expected.update(derivation["derive"](name))
    so3 = runpy.run_path(str(ROOT / "derivations" / "so3_dynamics.py"), run_name="drift_check")
    assert so3["so3_layouts"]() == SO3
    for name in SO3:
        expected.update(so3["derive"](name))
    rotating_wave = runpy.run_path(str(ROOT / "derivations" / "rotating_wave.py"), run_name="drift_check")
    expected.update(rotating_wave["derive"]())
    for file_name, text in expected.items():
        path = GENERATED / file_name
        assert path.is_file(), (f"generated/{file_name} is missing: run `curvedswim derive NAME --write`, "
                                "`python derivations/so3_dynamics.py` or `python derivations/rotating_wave.py`")
        assert path.read_text(encoding="utf-8") == text, (
            f"generated/{file_name} differs from its script in derivations/: regenerate, never edit by hand")
    produced = {path.name for path in GENERATED.iterdir() if path.suffix in (".py", ".tex")}
    assert produced == set(expected), f"generated/ holds files no derivation makes: {produced - set(expected)}"


def test_generated_header_names_its_derivation():
    for path in GENERATED.glob("*_model.py"):
        assert "Generated by derivations/shape_dynamics.py" in path.read_text().splitlines()[1]
