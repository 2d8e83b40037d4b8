"""Full SO(3) shape dynamics of free swimmers: the locked inertia tensor and the momentum
map against finite differences of the masses' angular momentum, the z part against the
rotation_z model, the integrator against conservation of angular momentum, the paper
robot's phi(t), small-loop holonomy (with and without the bracket term), zero-area loops,
its order of convergence and its orthogonality over long runs."""

import math
import time

import numpy as np
import pytest
import sympy as sp
from scipy.linalg import expm

from conftest import RandomLayout
from curvedswim import LayoutError, ShapeDynamics, load_layout, shipped_layouts
from curvedswim.dynamics.environment import Environment
from curvedswim.gaits import Fourier, Sinusoid, Strokes, paper_gait
from curvedswim.model.numeric import NumericModel
from curvedswim.dynamics.simulate import SimulationError, simulate
from curvedswim.dynamics.so3 import (SO3Model, matrix_to_quaternion, quaternion_to_matrix, rotation_matrix,
                            rotation_vector, simulate_so3, so3_grid)
from curvedswim.model.symbolic import SO3Dynamics

ROTATION_Z = [name for name in shipped_layouts() if load_layout(name).motion == "rotation_z"]
SO3_LAYOUTS = [name for name in shipped_layouts() if load_layout(name).motion == "so3"]
NOT_EQUATOR_SYMMETRIC = ("cone2022",)  # its vertical tracks go up and down a cone: I_xz != 0


def hat(u):
    return np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])


def random_rotation(rng):
    return expm(hat(rng.normal(size=3)))


class RandomSO3Layout(RandomLayout):
    """RandomLayout as an so3 layout: the body gets a random full 3x3 inertia."""

    def __init__(self, seed, kind="sphere", n_shape=2):
        super().__init__(seed, kind, n_shape)
        rng = np.random.default_rng(seed + 1000)
        Q = random_rotation(rng)
        self.inertia = Q @ np.diag(rng.uniform(0.04, 0.06, 3)) @ Q.T
        self.inertia = (self.inertia + self.inertia.T) / 2
        rows = ", ".join("[" + ", ".join(repr(float(self.inertia[min(a, b), max(a, b)])) for b in range(3)) + "]"
                         for a in range(3))
        head, rest = self.text.split("\n", 1)
        rest = rest.replace(f"inertia_zz = {self.body_inertia!r}", f"inertia = [{rows}]")
        self.text = f'{head}\nmotion = "so3"\n{rest}'

    def body_angular_momentum(self, s, s_dot, omega, R0, step=1e-6):
        """R0^T sum m r x dr/dt + I_b Omega for the lab positions R(t) p(s + s_dot t),
        R(t) = R0 expm(t hat(Omega)), at t = 0, dr/dt by central differences."""

        def lab(t):
            R = R0 @ expm(t * hat(omega))
            return [R @ position(s + s_dot * t) for _, position in self.masses]

        ahead, behind, now = lab(step), lab(-step), lab(0.0)
        total = R0 @ self.inertia @ omega
        for (mass, _), r, r_plus, r_minus in zip(self.masses, now, ahead, behind):
            total = total + mass * np.cross(r, (r_plus - r_minus) / (2 * step))
        return R0.T @ total


@pytest.fixture(scope="module")
def tracks():
    return SO3Model(SO3Dynamics(load_layout("three_tracks_free")))


@pytest.fixture(scope="module")
def paper_free():
    return SO3Model(SO3Dynamics(load_layout("paper2022_free")))


def tumbling_gait(layout, period=4.0):
    return Sinusoid(layout, period, [0.4, 0.5, 0.4], 0.0, [0.0, 1.3, 2.9])


# -- layouts ---------------------------------------------------------------------------------


def test_so3_layouts_ship_and_load():
    assert {"paper2022_free", "three_tracks_free"} <= set(SO3_LAYOUTS)
    for name in SO3_LAYOUTS:
        layout = load_layout(name)
        assert all(body.inertia is not None for body in layout.bodies), name


@pytest.mark.parametrize("name", ["paper2022_free", "three_tracks_free"])
def test_shape_dynamics_still_refuses_so3_layouts(name):
    with pytest.raises(LayoutError, match="'so3': ShapeDynamics models motion = \"rotation_z\" only; "
                                          "so3 layouts have SO3Dynamics"):
        ShapeDynamics(load_layout(name))


def test_free_paper_robot_ring_has_the_papers_track_inertia():
    model = SO3Dynamics(load_layout("paper2022_free"))
    R, m_track = sp.symbols("R m_track")
    assert model.body_inertias["track"] == sp.diag(m_track * R**2 / 2, m_track * R**2 / 2, m_track * R**2)
    assert model.locked_inertia[2, 2] == ShapeDynamics(load_layout("paper2022")).inertia_zz


def test_a_body_with_only_inertia_zz_is_a_ring_or_refused():
    model = SO3Dynamics(load_layout("paper2022"))  # a rotation_z layout, to compare
    R, m_track = sp.symbols("R m_track")
    assert model.body_inertias["track"] == sp.diag(m_track * R**2 / 2, m_track * R**2 / 2, m_track * R**2)
    with pytest.raises(LayoutError) as raised:
        SO3Dynamics(load_layout("paper2022"), axial_bodies="error")
    assert raised.value.key == "body[0] (track).inertia"
    assert "full 3x3 inertia" in str(raised.value)


FREE = """\
name = "free"
motion = "so3"
[surface]
kind = "sphere"
radius = 0.5
[shape.a]
min = -0.5
max = 0.5
[[mass]]
name = "p"
mass = 0.1
longitude = "a"
latitude = "0.3"
[[body]]
name = "shell"
inertia = [[0.02, 0, 0], [0, 0.02, 0], [0, 0, 0.02]]
"""


@pytest.mark.parametrize("old,new,key,words", [
    ("inertia = [[0.02, 0, 0], [0, 0.02, 0], [0, 0, 0.02]]", "inertia_zz = 0.02", "body[0] (shell).inertia",
     "needs its full 3x3 inertia"),
    ("[0, 0, 0.02]]", "[0, 0, 0.02]]\ninertia_zz = 0.03", "body[0] (shell).inertia_zz", "inertia[2][2] is 0.02"),
    ("[0, 0.02, 0]", "[0.01, 0.02, 0]", "body[0] (shell).inertia", "symmetric"),
])
def test_bad_so3_bodies_get_one_clear_error(tmp_path, old, new, key, words):
    path = tmp_path / "free.toml"
    path.write_text(FREE)
    SO3Dynamics(load_layout(path))  # the base is good
    path.write_text(FREE.replace(old, new, 1))
    with pytest.raises(LayoutError) as raised:
        SO3Dynamics(load_layout(path))
    assert raised.value.key == key and words in str(raised.value), str(raised.value)
    path.write_text(FREE.replace("[0, 0, 0.02]]", "[0, 0, 0.02]]\ninertia_zz = 0.02", 1))  # agreeing: fine
    SO3Dynamics(load_layout(path))


def test_singular_locked_inertia_is_refused(tmp_path):
    # two masses that meet at the north pole (a = pi/2), no body: I is singular there only
    path = tmp_path / "line.toml"
    path.write_text('name = "line"\nmotion = "so3"\n[surface]\nkind = "sphere"\nradius = 0.5\n'
                    '[shape.a]\nmin = 0.0\nmax = 1.5707963267948966\n'
                    '[[mass]]\nname = "p"\nmass = 0.1\nlongitude = "0"\nlatitude = "a"\n'
                    '[[mass]]\nname = "q"\nmass = 0.1\nlongitude = "pi/2"\nlatitude = "a"\n')
    with pytest.raises(LayoutError, match="locked inertia tensor is singular .* at a=1.571"):
        SO3Dynamics(load_layout(path))


# -- I and J against finite differences of the masses' angular momentum -----------------------


@pytest.mark.parametrize("seed,kind,n_shape", [(0, "sphere", 2), (1, "sphere", 3), (5, "sphere", 3),
                                               (2, "cylinder", 2)])
def test_inertia_and_momentum_map_match_finite_differences(seed, kind, n_shape, tmp_path):
    random_layout = RandomSO3Layout(seed, kind, n_shape)
    model = SO3Dynamics(load_layout(random_layout.write(tmp_path)))
    numeric = SO3Model(model)
    inertia = sp.lambdify(model.shape, model.evaluate(model.locked_inertia), "numpy")
    momentum_map = sp.lambdify(model.shape, model.evaluate(model.momentum_map), "numpy")
    rng = np.random.default_rng(seed + 7)
    for _ in range(4):
        s = rng.uniform(random_layout.lower, random_layout.upper)
        R0 = random_rotation(rng)
        zero, I, J = np.zeros(n_shape), np.array(inertia(*s), float), np.array(momentum_map(*s), float)
        # L_body is linear in (Omega, s_dot): column a of I is L at Omega = e_a, column j of J at s_dot = e_j
        for a in range(3):
            expected = random_layout.body_angular_momentum(s, zero, np.eye(3)[a], R0)
            np.testing.assert_allclose(I[:, a], expected, rtol=1e-8, atol=1e-10)
        for j in range(n_shape):
            expected = random_layout.body_angular_momentum(s, np.eye(n_shape)[j], np.zeros(3), R0)
            np.testing.assert_allclose(J[:, j], expected, rtol=1e-7, atol=1e-10)
        # and the CasADi functions are the same numbers
        np.testing.assert_allclose(numeric.numbers("inertia", s), I, rtol=1e-13, atol=1e-16)
        np.testing.assert_allclose(numeric.numbers("momentum_map", s), J, rtol=1e-13, atol=1e-16)
        omega, s_dot = rng.normal(size=3), rng.normal(size=n_shape)
        L_body = I @ omega + J @ s_dot
        np.testing.assert_allclose(np.asarray(numeric.body_velocity(s, s_dot, L_body)).ravel(), omega, rtol=1e-11)
        np.testing.assert_allclose(numeric.numbers("connection", s), -np.linalg.solve(I, J), rtol=1e-11, atol=1e-14)


def _symbolic_curvature(model):
    """The SymPy curvature (all pairs, 3 x n(n-1)/2) as a NumPy function of s."""
    F = sp.Matrix.hstack(*[model.curvature[pair] for pair in sorted(model.curvature)])
    function = sp.lambdify(model.shape, model.evaluate(F), "numpy", cse=True)
    return lambda s: np.array(function(*s), dtype=float)


@pytest.mark.parametrize("source", ["random", "three_tracks_free"])
def test_curvature_is_the_exterior_derivative_plus_the_bracket(source, tmp_path):
    """CasADi's F (Jacobian of A) against central differences of A and against the
    SymPy F (which differentiates I and J symbolically)."""
    if source == "random":
        random_layout = RandomSO3Layout(3, "sphere", 2)
        layout = load_layout(random_layout.write(tmp_path))
        lower, upper = random_layout.lower, random_layout.upper
    else:
        layout = load_layout(source)
        lower, upper = layout.lower, layout.upper
    model = SO3Dynamics(layout)
    numeric = SO3Model(model)
    symbolic = _symbolic_curvature(model)
    A = lambda s: numeric.numbers("connection", s)
    n, rng = len(model.shape), np.random.default_rng(4)
    for _ in range(3):
        s = rng.uniform(lower, upper)
        F, abelian = numeric.numbers("curvature", s), numeric.numbers("abelian_curvature", s)
        np.testing.assert_allclose(symbolic(s), F, rtol=1e-10, atol=1e-13)
        h, derivative = 1e-5, []
        for k in range(n):
            step = np.eye(n)[k] * h
            derivative.append((A(s + step) - A(s - step)) / (2 * h))  # d A / d s_k
        for column, (i, j) in enumerate(numeric.pairs):
            exterior = derivative[i][:, j] - derivative[j][:, i]
            bracket = np.cross(A(s)[:, i], A(s)[:, j])
            np.testing.assert_allclose(abelian[:, column], exterior, rtol=1e-7, atol=1e-10)
            np.testing.assert_allclose(F[:, column], exterior + bracket, rtol=1e-7, atol=1e-10)
            assert np.linalg.norm(bracket) > 1e-2 * np.linalg.norm(F[:, column])  # the bracket matters here


# -- the z part is the rotation_z model ----------------------------------------------------------


@pytest.mark.parametrize("name", [name for name in ROTATION_Z if name not in NOT_EQUATOR_SYMMETRIC])
def test_equator_symmetric_layouts_reduce_to_the_rotation_z_model(name):
    layout = load_layout(name)
    flat, full = ShapeDynamics(layout), SO3Dynamics(layout)
    n = len(flat.shape)
    assert full.decoupled_z
    assert full.locked_inertia[2, 2] == flat.inertia_zz
    assert full.locked_inertia[0, 2] == 0 and full.locked_inertia[1, 2] == 0
    for j in range(n):
        assert full.momentum_map[:, j] == sp.Matrix([0, 0, flat.connection[j]])
        assert full.local_connection[:, j] == sp.Matrix([0, 0, flat.local_connection[j]])
    for (i, j), F in full.curvature.items():
        assert F[0] == 0 and F[1] == 0
        assert sp.simplify(F[2] - flat.curvature[i, j]) == 0, (i, j)


@pytest.mark.parametrize("name", NOT_EQUATOR_SYMMETRIC)
def test_a_layout_without_the_equators_symmetry_does_not_decouple_z(name):
    """The rotation_z model of the cone is a constrained one: free, its z axis would couple."""
    full = SO3Dynamics(load_layout(name))
    assert not full.decoupled_z
    assert full.locked_inertia[0, 2] != 0 or full.locked_inertia[1, 2] != 0


def test_free_paper_robot_has_the_paper_robots_connection_and_curvature(paper_free):
    flat, full = ShapeDynamics(load_layout("paper2022")), SO3Dynamics(load_layout("paper2022_free"))
    assert full.decoupled_z
    assert full.local_connection == sp.Matrix([[0, 0], [0, 0], list(flat.local_connection)])
    assert sp.simplify(full.curvature[(0, 1)][2] - flat.height_function) == 0
    height = sp.lambdify(flat.shape, flat.evaluate(flat.height_function))
    s = np.array([0.1, 0.4])
    np.testing.assert_allclose(paper_free.numbers("curvature", s)[:, 0], [0, 0, height(*s)], rtol=1e-13, atol=0)


# -- reconstruction -----------------------------------------------------------------------------------


def test_rotation_helpers_invert_each_other():
    rng = np.random.default_rng(0)
    vectors = [rng.normal(size=3) for _ in range(5)] + [np.array([1e-9, -2e-9, 3e-10]), np.zeros(3),
                                                        np.array([0, 0, math.pi - 1e-9]),
                                                        np.array([1.0, 2.0, -0.5]) / 2.29128784747792 * 3.1]
    for v in vectors:
        R = rotation_matrix(v)
        np.testing.assert_allclose(R, expm(hat(v)), atol=2e-15)
        np.testing.assert_allclose(rotation_vector(R), v, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(quaternion_to_matrix(matrix_to_quaternion(R)), R, atol=2e-15)
    batch = np.array([rotation_matrix(v) for v in vectors[:5]])
    np.testing.assert_allclose(rotation_vector(batch), np.array(vectors[:5]), rtol=1e-12)


def _body_velocity_from_samples(R, spacing):
    """Omega from the sampled R by fourth-order central differences (interior samples 2..N-3)."""
    R_dot = (-R[4:] + 8 * R[3:-1] - 8 * R[1:-3] + R[:-4]) / (12 * spacing)
    W = np.einsum("nji,njk->nik", R[2:-2], R_dot)
    return np.column_stack([W[:, 2, 1] - W[:, 1, 2], W[:, 0, 2] - W[:, 2, 0], W[:, 1, 0] - W[:, 0, 1]]) / 2


def _spatial_momentum_from_motion(model, run, spacing):
    """R (I Omega + J s_dot) with Omega from finite differences of R(t) (not from the
    integrator) and I, J from the lambdified SymPy model (not from CasADi)."""
    symbolic = model.model
    inertia = sp.lambdify(symbolic.shape, symbolic.evaluate(symbolic.locked_inertia), "numpy")
    momentum_map = sp.lambdify(symbolic.shape, symbolic.evaluate(symbolic.momentum_map), "numpy")
    omega = _body_velocity_from_samples(run.R, spacing)
    L = []
    for k, w in enumerate(omega, start=2):
        s, s_dot = run.shape[:, k], run.shape_rate[:, k]
        body = np.array(inertia(*s), float) @ w + np.array(momentum_map(*s), float) @ s_dot
        L.append(run.R[k] @ body)
    return np.array(L)


def test_spatial_angular_momentum_is_conserved_along_a_tumbling_run(tracks):
    rng = np.random.default_rng(11)
    L_s, R0 = np.array([0.02, -0.015, 0.01]), random_rotation(rng)
    gait = tumbling_gait(tracks.layout)
    h = 2e-3
    run = simulate_so3(tracks, gait, gait.period, h, L_s=L_s, R0=R0, output_dt=h, compile=False)
    assert run.dt == pytest.approx(h)
    assert np.ptp(np.linalg.norm(run.Omega, axis=1)) > 0.05  # it really tumbles
    L = _spatial_momentum_from_motion(tracks, run, run.dt)
    assert np.max(np.linalg.norm(L - L_s, axis=1)) < 1e-10 * np.linalg.norm(L_s)
    # the control: the body-frame momentum changes a lot along the same run
    assert np.ptp(run.L_body, axis=0).max() > 0.1 * np.linalg.norm(L_s)


def test_an_external_torque_changes_the_spatial_momentum_by_its_impulse(tracks):
    offset, force = np.array([0.05, -0.02, 0.03]), np.array([0.0, 0.0, -0.3])  # m, N: a weight off the centre

    def torque(t, R):  # lab frame: (R offset) x force, with a time-dependent part
        import casadi as ca
        arm = ca.mtimes(R, ca.DM(offset))
        return ca.vertcat(arm[1] * force[2] - arm[2] * force[1], arm[2] * force[0] - arm[0] * force[2],
                          arm[0] * force[1] - arm[1] * force[0]) + ca.vertcat(0.0, 0.0, 0.01 * ca.sin(t))

    gait = tumbling_gait(tracks.layout)
    h = 2e-3
    run = simulate_so3(tracks, gait, gait.period, h, L_s=(0.01, 0.0, 0.0), torque=torque, output_dt=h,
                       compile=False)
    L = _spatial_momentum_from_motion(tracks, run, run.dt)
    np.testing.assert_allclose(L, run.L_spatial[2:-2], rtol=0, atol=1e-10 * np.abs(run.L_spatial).max())
    rate = (-run.L_spatial[4:] + 8 * run.L_spatial[3:-1] - 8 * run.L_spatial[1:-3] + run.L_spatial[:-4]) / (12 * h)
    expected = np.cross(np.einsum("nij,j->ni", run.R[2:-2], offset), force)
    expected[:, 2] += 0.01 * np.sin(run.t[2:-2])
    np.testing.assert_allclose(rate, expected, rtol=0, atol=1e-9)
    assert np.ptp(run.L_spatial, axis=0).max() > 0.03  # the torque did change it


def test_free_paper_robot_reproduces_the_rotation_z_phi(paper_free):
    gait = paper_gait(paper_free.layout)
    t_end, dt = 3 * gait.period, gait.period / 256
    flat = simulate(NumericModel(ShapeDynamics(load_layout("paper2022"))), gait, Environment(), t_end, dt,
                    method="rk4", L0=0.0, compile=False)
    free = simulate_so3(paper_free, gait, t_end, dt, compile=False)
    np.testing.assert_allclose(free.t, flat.t, rtol=1e-14, atol=1e-12)
    assert np.max(np.abs(flat.phi)) > 0.05
    phi = flat.phi
    expected = np.zeros_like(free.R)
    expected[:, 0, 0], expected[:, 0, 1], expected[:, 1, 0], expected[:, 1, 1] = (
        np.cos(phi), -np.sin(phi), np.sin(phi), np.cos(phi))
    expected[:, 2, 2] = 1
    assert np.max(np.abs(free.R - expected)) < 1e-10
    np.testing.assert_allclose(rotation_vector(free.R)[:, 2], phi, rtol=0, atol=1e-10)
    assert np.max(np.abs(rotation_vector(free.R)[:, :2])) < 1e-10
    np.testing.assert_allclose(free.Omega[:, 2], flat.phi_dot, rtol=0, atol=1e-10)
    per_cycle = free.rotation_per_cycle
    assert np.max(np.abs(per_cycle[:2])) < 1e-10
    assert per_cycle[2] == pytest.approx(flat.phi[-1] / 3, rel=1e-10)


def test_an_asymmetric_swimmer_turns_about_a_tilted_axis(tracks):
    gait = tumbling_gait(tracks.layout)
    run = simulate_so3(tracks, gait, 3 * gait.period, 0.01, compile=False)
    rotations = run.cycle_rotations
    assert rotations.shape == (3, 3)
    np.testing.assert_allclose(rotations, rotations[:1].repeat(3, 0), atol=1e-12)  # L_s = 0: the same every cycle
    per_cycle = run.rotation_per_cycle
    assert min(abs(per_cycle[0]), abs(per_cycle[1])) > 1e-2, per_cycle
    # the lab-frame rotation per cycle is the body-frame one seen from the lab
    R0 = random_rotation(np.random.default_rng(3))
    turned = simulate_so3(tracks, gait, 3 * gait.period, 0.01, R0=R0, compile=False)
    np.testing.assert_allclose(turned.rotation_per_cycle, per_cycle, atol=1e-12)
    np.testing.assert_allclose(turned.spatial_rotation_per_cycle, R0 @ per_cycle, atol=1e-12)


def _square(layout, centre, i, j, side):
    """A counter-clockwise square of the given side in the (s_i, s_j) plane, centred at centre."""
    corners = np.tile(np.asarray(centre, float)[:, None], (1, 4))
    for column, (a, b) in enumerate([(-1, -1), (1, -1), (1, 1), (-1, 1)]):
        corners[i, column] += a * side / 2
        corners[j, column] += b * side / 2
    return Strokes(layout, corners, 1.0)


@pytest.mark.parametrize("pair", [(0, 1), (1, 2)])
def test_small_loop_holonomy_is_area_times_curvature_with_the_bracket(tracks, pair):
    """log R(T) = eps^2 F(s0) + O(eps^3) with F = dA + A x A; without the bracket the error
    is O(eps^2): the bracket term (and its sign) is needed."""
    centre = np.array([0.1, 0.2, -0.1])
    k = tracks.pairs.index(pair)
    F, abelian = tracks.numbers("curvature", centre)[:, k], tracks.numbers("abelian_curvature", centre)[:, k]
    assert np.linalg.norm(F - abelian) > 0.2 * np.linalg.norm(F)
    errors, abelian_errors = [], []
    for side in (0.08, 0.04, 0.02, 0.01):
        gait = _square(tracks.layout, centre, *pair, side)
        run = simulate_so3(tracks, gait, gait.period, 0.01, compile=False)
        holonomy = run.rotation_per_cycle
        errors.append(np.linalg.norm(holonomy - side**2 * F))
        abelian_errors.append(np.linalg.norm(holonomy - side**2 * abelian))
    slopes, abelian_slopes = np.log2(np.divide(errors[:-1], errors[1:])), np.log2(
        np.divide(abelian_errors[:-1], abelian_errors[1:]))
    assert np.all(np.abs(slopes - 3) < 0.15), slopes
    assert np.all(np.abs(abelian_slopes - 2) < 0.05), abelian_slopes
    assert errors[-1] < 2e-3 * abelian_errors[-1]


@pytest.mark.parametrize("kind", ["segment", "parabola"])
def test_a_loop_enclosing_no_area_gives_no_net_rotation(tracks, kind):
    if kind == "segment":  # straight there and back
        gait = Strokes(tracks.layout, np.array([[-0.3, 0.4], [0.5, -0.2], [0.1, 0.35]]), 1.5)
    else:  # along the curve s_2 = 0.4 (s_1/0.4)^2, s_3 = -0.3 s_1 and back
        gait = Fourier(tracks.layout, 3.0, {"theta_1": {"sin": [0.4]},
                                            "theta_2": {"mean": 0.2, "cos": [0.0, -0.2]},
                                            "theta_3": {"sin": [-0.12]}})
    run = simulate_so3(tracks, gait, gait.period, 2e-3, compile=False)
    assert np.max(np.linalg.norm(rotation_vector(run.R), axis=1)) > 0.05  # it turns on the way
    assert np.linalg.norm(run.rotation_per_cycle) < 1e-12


def _final_rotation(tracks, gait, dt, method, torque):
    rng = np.random.default_rng(5)
    run = simulate_so3(tracks, gait, gait.period, dt, L_s=(0.03, -0.01, 0.02), R0=random_rotation(rng),
                       torque=torque, method=method, output_dt=gait.period, compile=False)
    assert run.dt == pytest.approx(dt)
    return run.R[-1], run.L_spatial[-1]


@pytest.mark.parametrize("method,order,steps", [("rk4", 4, (25, 50, 100)), ("euler", 1, (400, 800, 1600))])
def test_integrator_order(tracks, method, order, steps):
    import casadi as ca

    def torque(t, R):  # a spring pulling the body's x axis towards the lab's z axis
        return 0.05 * ca.vertcat(-R[1, 0], R[0, 0], 0.0) + ca.vertcat(0.0, 0.002 * ca.cos(t), 0.0)

    gait = tumbling_gait(tracks.layout, period=2.0)
    reference_R, reference_L = _final_rotation(tracks, gait, gait.period / 3200, "rk4", torque)
    errors = []
    for count in steps:
        R, L = _final_rotation(tracks, gait, gait.period / count, method, torque)
        errors.append(np.linalg.norm(rotation_vector(reference_R.T @ R)) + np.linalg.norm(L - reference_L))
    observed = np.log2(np.divide(errors[:-1], errors[1:]))
    assert np.all(np.abs(observed - order) < 0.25 * order), (observed, errors)


def test_orthogonality_and_momentum_over_a_long_compiled_run(tracks):
    gait = tumbling_gait(tracks.layout, period=2.0)
    L_s = np.array([0.02, 0.01, -0.01])
    run = simulate_so3(tracks, gait, 500 * gait.period, gait.period / 128, L_s=L_s, output_dt=gait.period / 4)
    assert run.steps == 500 * 128
    assert run.orthogonality_error < 1e-13
    assert np.max(np.abs(np.linalg.det(run.R) - 1)) < 1e-13
    np.testing.assert_array_equal(run.L_spatial, np.tile(L_s, (len(run.t), 1)))  # no torque: exactly constant
    assert len(run.cycle_indices) == 501


@pytest.mark.slow
def test_orthogonality_over_ten_thousand_cycles(tracks):
    gait = tumbling_gait(tracks.layout, period=2.0)
    start = time.perf_counter()
    run = simulate_so3(tracks, gait, 10_000 * gait.period, gait.period / 256, L_s=(0.02, 0.01, -0.01),
                       output_dt=gait.period)
    elapsed = time.perf_counter() - start
    print(f"\n10^4 cycles, {run.steps} steps in {elapsed:.2f} s ({1e9 * elapsed / run.steps:.0f} ns/step); "
          f"max |R^T R - 1| = {run.orthogonality_error:.2e}")
    assert run.orthogonality_error < 1e-12


# -- grid and errors ---------------------------------------------------------------------------------------


def test_grid_puts_samples_on_cycle_boundaries():
    steps, h, output_steps = so3_grid(3 * 10.73, 0.05, 10.73, None)
    assert (steps, output_steps) == (3 * 256, 4) and h == pytest.approx(10.73 / 256)
    steps, h, output_steps = so3_grid(10.0, 0.03, 10.73, None)  # not whole periods: end at t_end
    assert steps * h == pytest.approx(10.0) and h <= 0.03


def test_bad_settings_are_refused(tracks):
    gait = tumbling_gait(tracks.layout)
    with pytest.raises(SimulationError, match="shape variables"):
        simulate_so3(tracks, paper_gait(), 1.0, 0.1, compile=False)
    with pytest.raises(SimulationError, match="R0 must be a 3x3 rotation"):
        simulate_so3(tracks, gait, 1.0, 0.1, R0=np.diag([1.0, 1.0, -1.0]), compile=False)
    with pytest.raises(SimulationError, match="method must be one of"):
        simulate_so3(tracks, gait, 1.0, 0.1, method="rk45", compile=False)
    run = simulate_so3(tracks, gait, 0.5 * gait.period, 0.1, compile=False)
    with pytest.raises(SimulationError, match="samples no whole cycle"):
        run.rotation_per_cycle


def test_rotation_per_cycle_is_not_taken_across_a_gap_of_several_periods():
    # 7.5 periods: the grid samples t = kT only at k = 0, 3, 6; those gaps are not cycles
    model = SO3Model(SO3Dynamics(load_layout("three_tracks_free")))
    gait = Sinusoid(model.layout, 10.73, [0.3, 0.3, 0.3], 0.0, [0.0, 2 * math.pi / 3, 4 * math.pi / 3])
    uneven = simulate_so3(model, gait, 7.5 * gait.period, gait.period / 400)
    assert len(uneven.cycle_indices) >= 2
    with pytest.raises(SimulationError, match="samples no whole cycle"):
        uneven.rotation_per_cycle
