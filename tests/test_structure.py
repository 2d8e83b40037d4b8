"""Structure: symbolic identities of the derived shape dynamics."""

import pytest
import sympy as sp
from scipy.integrate import dblquad, quad

from curvedswim import ShapeDynamics, load_layout
from conftest import RandomLayout

R, m_v, m_h, m_track, theta_h, theta_v = sp.symbols("R m_v m_h m_track theta_h theta_v")


def test_paper_inertia_is_exactly_the_papers(paper):
    expected = 2 * m_v * R**2 * sp.cos(theta_v) ** 2 + 2 * m_h * R**2 + m_track * R**2
    assert paper.inertia_zz == expected  # structurally, not only after simplify


def test_paper_coupling_and_alpha_are_exactly_the_papers(paper):
    assert paper.connection == (2 * m_h * R**2, 0)
    assert paper.alpha == 2 * m_h * R**2 * theta_h
    assert paper.angular_momentum(sp.Symbol("phi_dot"), sp.symbols("theta_h_dot theta_v_dot")) == (
        paper.inertia_zz * sp.Symbol("phi_dot") + 2 * m_h * R**2 * sp.Symbol("theta_h_dot"))


def test_paper_parameters_keep_their_values(paper):
    assert paper.parameters == {R: 0.46, m_v: 0.116, m_h: 0.116, m_track: 0.388}
    assert float(paper.evaluate(paper.inertia_zz).subs(theta_v, 0)) == pytest.approx(
        2 * 0.116 * 0.46**2 + 2 * 0.116 * 0.46**2 + 0.388 * 0.46**2, rel=1e-15)
    assert float(paper.evaluate(paper.total_mass)) == pytest.approx(4 * 0.116 + 0.388)


def test_height_function_is_the_exterior_derivative(paper):
    expected = sp.diff(-paper.connection[1] / paper.inertia_zz, theta_h) - sp.diff(
        -paper.connection[0] / paper.inertia_zz, theta_v)
    assert sp.simplify(paper.height_function - expected) == 0
    assert paper.curvature == -paper.curvature.T


def test_alpha_is_a_potential_of_the_coupling_wherever_it_exists():
    for name in ("paper2022", "cylinder2022", "tilted_tracks", "three_arms"):
        model = ShapeDynamics(load_layout(name))
        assert model.alpha is not None, name
        for s_j, A_j in zip(model.shape, model.connection):
            assert sp.simplify(sp.diff(model.alpha, s_j) - A_j) == 0, (name, s_j)


def test_a_coupling_that_is_not_exact_has_no_alpha(tmp_path):
    model = ShapeDynamics(load_layout(RandomLayout(3, "sphere", 2).write(tmp_path)))
    A = model.connection
    assert sp.simplify(sp.diff(A[1], model.shape[0]) - sp.diff(A[0], model.shape[1])) != 0
    assert model.alpha is None


def test_cylinder_curvature_vanishes_identically(cylinder):
    assert cylinder.curvature == sp.zeros(2, 2)
    assert cylinder.height_function == 0


@pytest.mark.parametrize("seed", range(4))
def test_any_cylinder_layout_has_zero_curvature(seed, tmp_path):
    model = ShapeDynamics(load_layout(RandomLayout(seed, "cylinder", 2 + seed % 2).write(tmp_path)))
    assert sp.simplify(model.curvature) == sp.zeros(len(model.shape), len(model.shape))


def test_sphere_curvature_does_not_vanish(paper):
    # the control for the cylinder test above: the same question gets "no" on the sphere
    assert paper.evaluate(paper.height_function).subs(theta_v, 0.35) > 0


t = sp.Symbol("t")


@pytest.mark.parametrize("centre_h", [0.0, 0.1])
def test_a_loop_symmetric_about_the_equator_has_zero_phase(paper, centre_h):
    loop = (centre_h + 0.3 * sp.cos(t), 0.5 * sp.sin(t) + 0.2 * sp.sin(3 * t))  # mirror: t -> -t
    phase = paper.evaluate(paper.geometric_phase(loop, t, 0, 2 * sp.pi)).evalf()
    assert abs(phase) < 1e-12
    shifted = (centre_h + 0.3 * sp.cos(t), 0.35 + 0.35 * sp.sin(t))  # not symmetric
    assert abs(paper.evaluate(paper.geometric_phase(shifted, t, 0, 2 * sp.pi)).evalf()) > 1e-3


def _line_integral_of_rectangle(model, i, j, box, base):
    """Counter-clockwise -oint A.ds/I around the rectangle box = (a, b, c, d) in
    the (s_i, s_j) plane, the other shape variables held at ``base``."""
    omega = sp.lambdify(model.shape, list(model.evaluate(sp.Matrix(model.local_connection))), "numpy")
    a, b, c, d = box

    def at(x, y):
        s = list(base)
        s[i], s[j] = x, y
        return omega(*s)

    bottom = quad(lambda x: at(x, c)[i], a, b, epsabs=1e-14)[0]
    right = quad(lambda y: at(b, y)[j], c, d, epsabs=1e-14)[0]
    top = -quad(lambda x: at(x, d)[i], a, b, epsabs=1e-14)[0]
    left = -quad(lambda y: at(a, y)[j], c, d, epsabs=1e-14)[0]
    return bottom + right + top + left


def _area_integral(model, i, j, box, base):
    F = sp.lambdify(model.shape, model.evaluate(model.curvature[i, j]), "numpy")
    a, b, c, d = box

    def at(y, x):
        s = list(base)
        s[i], s[j] = x, y
        return F(*s)

    return dblquad(at, a, b, c, d, epsabs=1e-14)[0]


@pytest.mark.parametrize("name", ["paper2022", "tilted_tracks"])
def test_stokes_rectangle_phase_equals_area_integral_of_height_function(name):
    model = ShapeDynamics(load_layout(name))
    box = (-0.3, 0.25, 0.05, 0.6)
    line = _line_integral_of_rectangle(model, 0, 1, box, [0, 0])
    area = _area_integral(model, 0, 1, box, [0, 0])
    assert abs(line) > 1e-3
    assert line == pytest.approx(area, rel=1e-9)


def test_stokes_on_a_non_exact_random_layout(tmp_path):
    model = ShapeDynamics(load_layout(RandomLayout(3, "sphere", 2).write(tmp_path)))
    box = (-0.15, 0.2, -0.1, 0.15)
    line = _line_integral_of_rectangle(model, 0, 1, box, [0, 0])
    assert line == pytest.approx(_area_integral(model, 0, 1, box, [0, 0]), rel=1e-8)


def test_stokes_on_each_face_of_the_four_variable_two_form():
    model = ShapeDynamics(load_layout("three_arms"))
    base = [0.05, 0.3, 0.2, 0.4]
    for i, j in [(0, 1), (0, 3), (1, 2)]:
        box = (base[i] - 0.1, base[i] + 0.2, base[j] - 0.15, base[j] + 0.1)
        line = _line_integral_of_rectangle(model, i, j, box, base)
        assert line == pytest.approx(_area_integral(model, i, j, box, base), rel=1e-9, abs=1e-15), (i, j)
    # arms at fixed longitude: only the horizontal pair couples, so F_ij = 0 between two arms
    assert model.curvature[1, 2] == 0
    with pytest.raises(ValueError, match="two shape variables"):
        model.height_function
