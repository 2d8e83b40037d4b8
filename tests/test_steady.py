"""The steady state as a periodic orbit of the period map (curvedswim.orbits.steady), against
independent computations: long transient simulations on the same time grid, the decay of a
simulated transient near the plateau, the viscous law's exact balance, the averaged theory
at small tau_C, and the same orbit at four times finer steps.  SI units throughout: rad,
kg m^2/s for L, s for times, kg m^2/s^2 for torques."""

import json
import math

import numpy as np
import pytest

from curvedswim import Scenario, Swimmer
from curvedswim.dynamics.simulate import simulate
from curvedswim.orbits.steady import SteadyStateError
from curvedswim.swimmer import SwimmerError

PHI_AGREEMENT = 1e-6  # rad: the orbit's phi_ss against a converged long simulation
L_AGREEMENT = 1e-8  # kg m^2/s: the same for L_ss


@pytest.fixture(scope="module")
def swimmer():
    return Swimmer.from_layout("paper2022")


def case(swimmer, **fields):
    """(scenario, gait, environment) of the paper's scenario with ``fields`` changed."""
    scenario = Scenario(**fields)
    return scenario, scenario.build_gait(swimmer.layout), swimmer.environment(scenario)


def inertia_at_start(swimmer, gait) -> float:
    """I(s(0)), kg m^2."""
    return float(swimmer.numeric.inertia_zz(np.atleast_1d(gait(0.0)[0])))


def steps_per_period(orbit) -> int:
    """m, the orbit's fixed steps per period (its dt is T / m)."""
    m = round(orbit.period / orbit.dt)
    assert orbit.period / m == pytest.approx(orbit.dt, rel=1e-14)
    return m


def run_on_orbit_grid(swimmer, gait, environment, orbit, cycles, phi0=0.0, L0=0.0):
    """A simulation of ``cycles`` whole periods on the orbit's grid (dt = T / m), sampled
    once a period (output_dt = T, so every t = k T is a sample)."""
    period, m = orbit.period, steps_per_period(orbit)
    run = simulate(
        swimmer.numeric,
        gait,
        environment,
        cycles * period,
        period / m,
        orbit.method,
        phi0=phi0,
        L0=L0,
        output_dt=period,
    )
    # the same grid as the period map's: m steps a period, a sample at every t = k T
    assert (run.steps, run.output_steps) == (cycles * m, m)
    assert run.t == pytest.approx(period * np.arange(cycles + 1), rel=1e-13, abs=1e-12)
    return run


def period_averages(run, period):
    """The exact averages of phi (rad) and L (kg m^2/s) over each period of a run sampled at
    every t = k T, from differences of the running integrals."""
    return np.diff(run.phi_integral) / period, np.diff(run.L_integral) / period


# -- 1. the orbit is where a long simulation ends up ----------------------------------------

# (friction, tau_C, whole periods).  280 periods = 3004 s.  The sharp law at tau_C = 5e-3
# contracts by only 0.978 a cycle (and starts 0.025 rad away), so it needs 640 periods to
# come to ~1e-8 rad; it and the second sharp case (~5 s each) run with -m slow.
AGREEMENT = [
    ("smooth", 1e-3, 280),
    ("smooth", 3.4e-3, 280),
    ("smooth", 5e-3, 280),
    ("coulomb", 3.4e-3, 280),
    pytest.param("coulomb", 1e-3, 280, marks=pytest.mark.slow),
    pytest.param("coulomb", 5e-3, 640, marks=pytest.mark.slow),
]


@pytest.mark.parametrize("friction,tau_c,cycles", AGREEMENT)
def test_the_orbit_is_where_a_long_simulation_ends(swimmer, friction, tau_c, cycles):
    """phi_ss and L_ss of the orbit equal the exact average over the last period of a
    simulation from rest of >= 3000 s on the same grid, and the simulation's state at the end
    equals the orbit's state at t = 0."""
    scenario, gait, environment = case(swimmer, friction=friction, tau_c=tau_c)
    orbit = swimmer.steady(gait, scenario)
    run = run_on_orbit_grid(swimmer, gait, environment, orbit, cycles)
    assert run.t[-1] >= 3000.0
    phi_bar, L_bar = period_averages(run, orbit.period)
    # the simulation has converged on its own terms: its last-period average moved by less
    # than 1e-8 rad over the last 10 periods (the transient decays geometrically)
    assert abs(phi_bar[-1] - phi_bar[-11]) < 1e-8
    assert abs(phi_bar[-1] - orbit.phi_ss) < PHI_AGREEMENT
    assert abs(L_bar[-1] - orbit.L_ss) < L_AGREEMENT
    assert abs(run.phi[-1] - orbit.phi0) < PHI_AGREEMENT
    assert abs(run.L[-1] - orbit.L0) < L_AGREEMENT
    assert orbit.drift_per_cycle is None  # a well: phi closes


# -- 2. the largest Floquet modulus is the transient's decay per cycle ----------------------


def deviations(swimmer, friction, tau_c, cycles):
    """(orbit, e): e[k] = (phi(kT) - phi0, (L(kT) - L0) T / I(s(0))) in rad, for a
    simulation started 1e-3 rad off the orbit."""
    scenario, gait, environment = case(swimmer, friction=friction, tau_c=tau_c)
    orbit = swimmer.steady(gait, scenario)
    run = run_on_orbit_grid(
        swimmer, gait, environment, orbit, cycles, phi0=orbit.phi0 + 1e-3, L0=orbit.L0
    )
    inertia = inertia_at_start(swimmer, gait)
    e = np.column_stack([run.phi - orbit.phi0, (run.L - orbit.L0) * orbit.period / inertia])
    return orbit, e


# Both tolerances below are relative.  Measured: 7e-9 and 2e-8 (real), 4e-8 and 8e-8
# (complex).  What limits the measurement is the map's nonlinearity (the ratio of successive
# distances is off by a relative O(d) at a distance d ~ 1e-4 rad from the orbit) and, at the
# window's far end (d ~ 1e-8 rad), the orbit's own accuracy (~1e-12 rad, 1e-4 of d there,
# spread over the window's cycles); 1e-5 leaves room for both, with a margin of 100 above
# the worst measured.
DECAY_TOLERANCE = 1e-5


@pytest.mark.parametrize("friction", ["smooth", "coulomb"])
def test_floquet_max_is_the_decay_per_cycle_real(swimmer, friction):
    """tau_C = 3.4e-3: the slowest multiplier is real (0.89 smooth, 0.93 sharp; the other is
    0.06, or ~1e-10 where sticking forgets L), so after 20 cycles the distance to the orbit
    shrinks by floquet_max per cycle: (d_100 / d_20)^(1/80)."""
    orbit, e = deviations(swimmer, friction, 3.4e-3, 100)
    assert np.all(np.isreal(orbit.multipliers))
    first, last = 20, 100
    # a real, positive slowest mode: the deviation keeps its direction (phi does not swing
    # through the orbit), as it does not for a complex pair (the next test)
    assert np.all(np.sign(e[first:, 0]) == np.sign(e[first, 0]))
    d = np.linalg.norm(e, axis=1)
    assert 1e-9 < d[last] < 1e-6 < d[first]  # far above the orbit's accuracy, well inside
    rate = (d[last] / d[first]) ** (1 / (last - first))
    assert rate == pytest.approx(orbit.floquet_max, rel=DECAY_TOLERANCE)


@pytest.mark.parametrize("friction", ["smooth", "coulomb"])
def test_floquet_max_is_the_decay_per_cycle_complex(swimmer, friction):
    """tau_C = 1e-3: the multipliers are a complex pair (modulus 0.71), so the deviation
    turns about the orbit as it shrinks and its length oscillates about the geometric decay.
    The area |e_k x e_{k+1}| does not: for the linearised map it is multiplied by
    |det dP| = floquet_max^2 every cycle, exactly, whatever the norm."""
    orbit, e = deviations(swimmer, friction, 1e-3, 30)
    assert np.all(np.iscomplex(orbit.multipliers))
    first, last = 5, 25
    # the deviation turns: phi passes through the orbit's value several times
    assert np.count_nonzero(np.diff(np.sign(e[first:last, 0]))) >= 2
    area = np.abs(e[:-1, 0] * e[1:, 1] - e[:-1, 1] * e[1:, 0])
    assert np.linalg.norm(e[last]) > 1e-9  # far above the orbit's accuracy
    rate = (area[last] / area[first]) ** (1 / (2 * (last - first)))
    assert rate == pytest.approx(orbit.floquet_max, rel=DECAY_TOLERANCE)


# -- 3. viscous friction: no plateau, no drift ------------------------------------------------


@pytest.mark.parametrize("eta", [1e-3, 1e-2])
def test_viscous_friction_has_no_plateau_and_no_drift(swimmer, eta):
    """With viscous friction -eta phi_dot and the small-angle well -tau_g phi,

        integral over a period of dL/dt = -eta (phi(T) - phi(0)) - tau_g T phi_bar,

    and on an orbit L(T) = L(0), so the left side is 0.  In a well the orbit closes in phi
    (phi(T) = phi(0)), hence phi_bar = phi_ss = 0, whatever the gait swims.  Without a well
    (tau_g = 0) the same balance gives phi(T) - phi(0) = 0: no drift.  L + eta phi + tau_g Phi
    (Phi = int phi dt) is a linear first integral, which every Runge-Kutta step keeps
    exactly, so this holds on the discrete period map to rounding, not to O(dt^4)."""
    scenario, gait, _ = case(swimmer, friction="viscous", eta=eta)
    orbit = swimmer.steady(gait, scenario)
    assert orbit.drift_per_cycle is None
    assert abs(orbit.phi_ss) < 1e-12
    assert orbit.L_ss > 1e-4  # the gait does swim (L_ss ~ -I omega_g): phi_ss = 0 is not idle
    free_scenario, free_gait, _ = case(swimmer, friction="viscous", eta=eta, theta_g=0.0)
    free = swimmer.steady(free_gait, free_scenario)
    assert math.isnan(free.phi_ss)
    assert abs(free.drift_per_cycle) < 1e-12
    assert free.L_ss > 1e-4
    # the contrast: a Coulomb law with the same gait and well does hold a plateau
    smooth_scenario, smooth_gait, _ = case(swimmer, friction="smooth")
    assert swimmer.steady(smooth_gait, smooth_scenario).phi_ss < -0.05


# -- 4. small tau_C: the averaged theory ------------------------------------------------------


@pytest.mark.parametrize(
    "friction,prediction", [("coulomb", "phi_ss"), ("smooth", "phi_ss_general")]
)
def test_small_tau_c_tends_to_the_averaged_theory(swimmer, friction, prediction):
    """The orbit's plateau against the paper's formula (sharp law) and the averaged law's
    plateau (smoothed law; the paper's formula assumes sgn, which atan with v_s = 0.01 rad/s
    is not at these speeds: that gap stays near 30%).

    Measured relative gaps at the paper's tilt, tau_C = 1e-3, 3e-4, 1e-4: sharp 2.1e-2,
    6.3e-5, 1.9e-3; smoothed 1.05e-2, 3.5e-3, 4.7e-3.  The gap falls from tau_C = 1e-3 and then
    settles on a floor, which is the averaging's first-order neglect of the well: L wobbles
    over a period by ~tau_g phi T, which no smaller tau_C removes.  Dividing tau_g (and tau_C,
    so the plateau stays put) by 10 lowers the floor about tenfold (measured: 5.4x sharp, 9.7x
    smoothed), so the orbit does tend to the theory as both become small."""

    def gap(tau_c, theta_g=Scenario().theta_g):
        scenario, gait, _ = case(swimmer, friction=friction, tau_c=tau_c, theta_g=theta_g)
        orbit = swimmer.steady(gait, scenario)
        theory = getattr(swimmer.theory(gait, scenario), prediction)
        return abs(orbit.phi_ss / theory - 1)

    large, middle, small = gap(1e-3), gap(3e-4), gap(1e-4)
    assert small < 1e-2
    assert large > 2 * max(middle, small)
    assert gap(1e-5, Scenario().theta_g / 10) < small / 3


# -- 5. no attracting orbit, and a body that does not turn about z --------------------------


def test_a_well_without_dissipation_has_no_steady_state(swimmer):
    scenario, gait, _ = case(swimmer, friction="none")
    with pytest.raises(SteadyStateError, match="without dissipation.*no attracting orbit"):
        swimmer.steady(gait, scenario)


def test_neither_friction_nor_a_well_has_no_steady_state(swimmer):
    scenario, gait, _ = case(swimmer, friction="none", theta_g=0.0)
    with pytest.raises(SteadyStateError, match="neither friction nor a well.*conserved"):
        swimmer.steady(gait, scenario)


def test_a_body_stuck_all_period_has_no_single_plateau(swimmer):
    """Sharp Coulomb above the cutoff (tau_C = 6e-3 > 5.9e-3 kg m^2/s^2): the motors never
    break the body loose, so every phi in a band repeats and there is no single plateau.
    Shown independently first: simulations started with phi_dot = 0 (L0 = a(0), the masses'
    momentum) at phi0 = 0 and 0.1 rad do not move at all over 5 periods, so neither attracts
    the other."""
    scenario, gait, environment = case(swimmer, friction="coulomb", tau_c=6e-3)
    s, s_dot, _ = gait(0.0)
    held = float(swimmer.numeric.internal_momentum(s, s_dot))  # L = a(0): phi_dot(0) = 0
    for phi0 in (0.0, 0.1):
        run = simulate(
            swimmer.numeric,
            gait,
            environment,
            5 * gait.period,
            0.01,
            "rk4",
            phi0=phi0,
            L0=held,
            output_dt=gait.period,
        )
        assert np.all(run.phi == phi0)
    # the sharp law's Jacobian by central differences gives this modulus as 0.9999997, not 1:
    # a refusal only within 1e-9 of 1 once let this family through as an attracting orbit
    with pytest.raises(SteadyStateError, match="family"):
        swimmer.steady(gait, scenario)


def test_a_free_layout_has_no_steady_state():
    free = Swimmer.from_layout("paper2022_free")  # the shipped so3 twin of paper2022
    assert free.layout.motion == "so3"
    scenario = Scenario()
    with pytest.raises(SwimmerError, match="rotation_z"):
        free.steady(scenario.build_gait(free.layout), scenario)


# -- 6. RK4 at dt = 0.01 s --------------------------------------------------------------------


@pytest.mark.parametrize("friction", ["smooth", "coulomb"])
def test_rk4_at_a_hundredth_of_a_second_is_accurate_to_1e_8(swimmer, friction):
    """phi_ss at dt = 0.01 s against dt = 0.0025 s (whose own error is 4^4 = 256 times
    smaller): within 1e-8 rad (measured 2e-11 smooth, 1.6e-13 sharp).  That the error is
    RK4's h^4, so that the finer step is the better answer, is checked on the coarser steps
    0.04, 0.02, 0.01 s: the ratio of successive differences is (h1^4 - h2^4) / (h2^4 - h3^4)
    for the steps actually taken (T / m), to 10% (measured 2.7% smooth, 0.5% sharp: the
    next order of the error at h = 0.04 s)."""
    scenario, gait, _ = case(swimmer, friction=friction)
    orbits = [swimmer.steady(gait, scenario.replace(dt=dt)) for dt in (0.04, 0.02, 0.01, 0.0025)]
    coarse, middle, fine, finest = (orbit.phi_ss for orbit in orbits)
    assert orbits[2].dt == pytest.approx(0.01, rel=1e-12)
    assert abs(fine - finest) < 1e-8
    h1, h2, h3 = (orbit.dt**4 for orbit in orbits[:3])
    assert (coarse - middle) / (middle - fine) == pytest.approx((h1 - h2) / (h2 - h3), rel=0.1)


# -- 7. Newton from a poor start, and the summary ----------------------------------------------

SUMMARY_KEYS = {
    "phi_ss",
    "L_ss",
    "drift_per_cycle",
    "floquet_moduli",
    "residual",
    "iterations",
    "how",
    "solve_s",
}


@pytest.mark.parametrize("friction", ["smooth", "coulomb"])
def test_newton_from_rest_finds_the_same_orbit(swimmer, friction):
    """Newton started at (phi, L) = (0, 0), > 0.08 rad from the orbit, converges to the orbit
    found from the averaged theory's start (the orbit is known to about its residual over
    1 - floquet_max, ~1e-12 rad); its residual is at most 1e-12 rad."""
    scenario, gait, _ = case(swimmer, friction=friction)
    orbit = swimmer.steady(gait, scenario)
    from_rest = swimmer.steady(gait, scenario, start=(0.0, 0.0))
    assert abs(orbit.phi0) > 0.08
    # rad per kg m^2/s: a mismatch of L as the turn it makes over a period
    scale = orbit.period / inertia_at_start(swimmer, gait)
    assert abs(from_rest.phi0 - orbit.phi0) < 1e-10
    assert abs(from_rest.L0 - orbit.L0) * scale < 1e-10
    assert abs(from_rest.phi_ss - orbit.phi_ss) < 1e-10
    assert abs(from_rest.L_ss - orbit.L_ss) * scale < 1e-10
    assert from_rest.residual <= 1e-12 and orbit.residual <= 1e-12
    summary = from_rest.summary()
    assert SUMMARY_KEYS <= set(summary)
    assert summary["floquet_moduli"] == sorted(summary["floquet_moduli"])
    assert summary["floquet_moduli"][-1] == from_rest.floquet_max < 1
    assert summary["phi_ss"] == from_rest.phi_ss and summary["drift_per_cycle"] is None
    assert summary["residual"] == from_rest.residual <= 1e-12
    assert summary["iterations"] == from_rest.iterations
    assert isinstance(summary["how"], str) and "start given" in summary["how"]
    assert summary["solve_s"] > 0
    assert json.loads(json.dumps(summary))["L_ss"] == from_rest.L_ss  # plain JSON, exact
