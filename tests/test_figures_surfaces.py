"""The ``surfaces`` figure (beyond the paper): omega_g T of the paper's robot on seven surfaces of
revolution, read back from its CSV and checked against independent computations: the
cylinder's zero and the cone's nonzero phase, a force-free RK4 cycle of each robot at a step of
its own, the Gaussian curvature against the closed forms of each surface, chi against finite
differences of the model's I(theta_v), and the quadratic-order phase exact where rho^2 is a
quadratic in the arc length."""

import csv
import math

import numpy as np
import pytest

from curvedswim import Swimmer
from curvedswim.dynamics.environment import Environment
from curvedswim.reproduce import reproduce
from curvedswim.scenario import Scenario
from curvedswim.dynamics.simulate import simulate

R, a, c, beta = 0.46, 0.46, 0.92, math.pi / 6  # m, m, m, rad: the layouts' parameters
# K at the robot's circle: sphere 1/R^2, torus 1/(a (c +- a)) on its outer (inner) equator,
# catenoid -R^2/rho^4 at its waist rho = R; the cone, cylinder and disc are flat
CLOSED_FORM_K = {
    "paper2022": 1 / R**2,
    "cylinder2022": 0.0,
    "cone2022": 0.0,
    "torus2022": 1 / (a * (c + a)),
    "torus2022_inner": -1 / (a * (c - a)),
    "catenoid2022": -1 / R**2,
    "disc2022": 0.0,
}


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    out = tmp_path_factory.mktemp("surfaces")
    r = reproduce(out, ["surfaces"], progress=False)
    with open(out / "surfaces.csv", newline="") as handle:
        header = handle.readline()
        rows = list(csv.DictReader(handle))
    return r, header, {row["layout"]: row for row in rows}


def test_no_clipped_text_and_every_surface(made):
    r, header, rows = made
    assert r.clipped["surfaces"] == []
    assert header.startswith("# surfaces: ") and "phi_d [deg]=90" in header
    assert set(rows) == set(CLOSED_FORM_K)


def test_the_cylinder_does_not_swim_and_the_flat_cone_does(made):
    _, _, rows = made
    assert abs(float(rows["cylinder2022"]["omega_g T [rad]"])) <= 1e-12
    cone = float(rows["cone2022"]["omega_g T [rad]"])
    assert float(rows["cone2022"]["K [1/m^2]"]) == pytest.approx(0.0, abs=1e-12)
    assert abs(cone) > 0.1 * abs(float(rows["paper2022"]["omega_g T [rad]"]))


@pytest.mark.parametrize("name", sorted(CLOSED_FORM_K))
def test_phase_against_a_force_free_cycle(made, name):
    """One cycle from rest, RK4 at 3000 steps (the figure takes 4096): phi(T) = omega_g T."""
    _, _, rows = made
    swimmer = Swimmer.from_layout(name)
    gait = Scenario(tau_c=0.0, theta_g=0.0).build_gait(swimmer.layout)
    T = gait.period
    run = simulate(swimmer.numeric, gait, Environment(), T, T / 3000, "rk4", samples="end")
    phase = float(rows[name]["omega_g T [rad]"])
    assert phase == pytest.approx(float(run.phi[-1]), rel=1e-8, abs=1e-12)


@pytest.mark.parametrize("name", sorted(CLOSED_FORM_K))
def test_gaussian_curvature_against_the_closed_form(made, name):
    _, _, rows = made
    K = float(rows[name]["K [1/m^2]"])
    assert K == pytest.approx(CLOSED_FORM_K[name], rel=1e-12, abs=1e-12)
    assert float(rows[name]["K R^2"]) == pytest.approx(K * R**2, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("name", sorted(CLOSED_FORM_K))
def test_chi_against_the_models_inertia(made, name):
    """I(theta_v) = rho0^2 (M + 2 m_v chi R^2 theta_v^2 + ...) with rho0^2 = A_h / (2 m_h):
    chi from a central difference of the model's I at theta_v = 0 (I is even in theta_v)."""
    _, _, rows = made
    numeric = Swimmer.from_layout(name).numeric
    m_v = m_h = 0.116  # kg
    h = 1e-3
    inertia = [float(numeric.inertia_zz(np.array([0.0, v]))) for v in (-h, 0.0, h)]
    second = (inertia[0] - 2 * inertia[1] + inertia[2]) / h**2
    rho0_squared = float(np.asarray(numeric.connection(np.array([0.0, 0.0]))).ravel()[0]) / (
        2 * m_h
    )
    chi = second / (4 * m_v * R**2 * rho0_squared)
    assert float(rows[name]["chi [1/m^2]"]) == pytest.approx(chi, rel=1e-5, abs=1e-6)


def test_the_quadratic_order_is_exact_where_rho_squared_is_quadratic(made):
    """rho^2 is exactly quadratic in the arc length on the cone, the catenoid (R^2 + s^2) and
    the disc ((R + s)^2), so the truncated I is the model's; the catenoid (K = -1/R^2) and the
    disc (K = 0) have the same rho^2 / rho0^2 and swim the same."""
    _, _, rows = made
    for name in ("cone2022", "catenoid2022", "disc2022"):
        row = rows[name]
        assert float(row["omega_g T to order theta_v^2 [rad]"]) == pytest.approx(
            float(row["omega_g T [rad]"]), rel=1e-9
        )
    catenoid, disc = rows["catenoid2022"], rows["disc2022"]
    assert float(catenoid["omega_g T [rad]"]) == pytest.approx(
        float(disc["omega_g T [rad]"]), rel=1e-12
    )
    assert float(catenoid["K [1/m^2]"]) != pytest.approx(float(disc["K [1/m^2]"]), abs=1.0)


def test_sign_follows_chi_not_K(made):
    _, _, rows = made
    for row in rows.values():
        chi, phase = float(row["chi [1/m^2]"]), float(row["omega_g T [rad]"])
        if abs(chi) > 1e-9:
            assert np.sign(phase) == np.sign(chi), row["layout"]


def test_summary_rows_are_the_csvs(made):
    r, _, rows = made
    by_claim = {row.claim: row for row in r.rows}
    cone = float(rows["cone2022"]["omega_g T [rad]"])
    assert by_claim["omega_g T on the cone (K = 0)"].ours == pytest.approx(cone, rel=1e-15)
    simulated = by_claim["omega_g T on the cone, one force-free cycle"]
    assert simulated.source == "simulation"
    assert simulated.ours == pytest.approx(float(rows["cone2022"]["phi(T) force-free [rad]"]))
