"""Sharp Coulomb friction with located stick-slip events, against closed forms:
a slide to rest, the Coulomb-damped oscillator, holds that stick where the
motors' push exceeds tau_C, and the scheme's order kept across events."""

import math

import numpy as np
import pytest

from conftest import generated_module
from curvedswim import ShapeDynamics, load_layout
from curvedswim.dynamics.environment import Coulomb, Environment, GravityWell, Viscous
from curvedswim.gaits import Sinusoid, paper_gait, square_strokes
from curvedswim.model.numeric import NumericModel
from curvedswim.dynamics.simulate import simulate

STICK = 0
SHAPE = [0.0, 0.35]  # a shape held still (theta_h, theta_v)


@pytest.fixture(scope="module")
def paper_numeric():
    return NumericModel(ShapeDynamics(load_layout("paper2022")))


@pytest.fixture(scope="module")
def still(paper_numeric):
    return Sinusoid(paper_numeric.layout, 10.0, 0.0, centre=SHAPE)


@pytest.fixture(scope="module")
def held_inertia():
    return float(generated_module("paper2022").inertia_zz(*SHAPE))


# Euler's phi has an O(h) error (its L, linear in t here, and the event time are exact)
@pytest.mark.parametrize("method,phi_tolerance", [("rk4", 1e-12), ("euler", 5e-3)])
def test_a_spinning_body_slides_to_rest_and_sticks(paper_numeric, still, held_inertia, method, phi_tolerance):
    # I phi_ddot = -tau_C: phi_dot falls linearly from L0 / I to 0 at t = L0 / tau_C, then sticks
    tau_c, L0 = 2e-3, 5e-3
    run = simulate(paper_numeric, still, Environment(Coulomb(tau_c)), 5.0, 0.01, method, L0=L0, output_dt=0.05)
    [(t_stop, before, after)] = run.events
    assert (before, after) == (1, STICK)
    assert t_stop == pytest.approx(L0 / tau_c, rel=1e-12)
    slide = L0 ** 2 / (2 * held_inertia * tau_c)
    assert run.phi[-1] == pytest.approx(slide, rel=phi_tolerance)
    stuck = run.t > t_stop
    assert np.all(run.modes[stuck] == STICK) and np.all(run.L[stuck] == 0.0)
    assert np.all(run.phi[stuck] == run.phi[-1])
    assert run.stick_time == pytest.approx(5.0 - L0 / tau_c, rel=1e-12)


def test_the_coulomb_damped_oscillator(paper_numeric, still, held_inertia):
    # I phi_ddot = -tau_g phi - tau_C sgn(phi_dot) from rest at phi0: every half period
    # pi sqrt(I / tau_g) the turning point moves 2 tau_C / tau_g towards 0 and changes sign;
    # the body sticks at the first turning point with |phi| <= tau_C / tau_g.
    well = GravityWell(1e-2, paper_numeric.total_mass, paper_numeric.radius)
    ratio = 0.15  # tau_C / tau_g, rad
    run = simulate(paper_numeric, still, Environment(Coulomb(ratio * well.tau_g), well), 30.0, 0.01, "rk4",
                   phi0=1.0, output_dt=0.1)
    half_period = math.pi * math.sqrt(held_inertia / well.tau_g)
    turning, expected_events = 1.0, []
    while abs(turning) > ratio:
        turning = -(turning - math.copysign(2 * ratio, turning))
        expected_events.append(-1 if turning < 0 else 1)  # the direction of the swing that arrives there
    assert turning == pytest.approx(-0.1)
    assert [event[1] for event in run.events] == expected_events
    assert [event[2] for event in run.events][-1] == STICK
    times = np.array([event[0] for event in run.events])
    np.testing.assert_allclose(times, half_period * np.arange(1, len(times) + 1), rtol=1e-10)
    assert run.phi[-1] == pytest.approx(turning, abs=1e-10)
    assert np.all(run.phi[run.t > times[-1]] == run.phi[-1])


def test_holds_stick_until_the_motors_push_harder_than_tau_c(paper_numeric):
    tau_c = 3.4e-3
    gait = square_strokes(hold=1.0)
    run = simulate(paper_numeric, gait, Environment(Coulomb(tau_c)), 2 * gait.period, 0.01, "rk4", output_dt=0.01)
    sticks = [(t, after) for t, before, after in run.events if STICK in (before, after)]
    starts = [t for t, after in sticks if after == STICK]
    ends = [t for t, after in sticks if after != STICK]
    assert len(starts) >= 3 and len(ends) >= 3
    for start in starts:  # phi does not move at all while stuck
        end = min([t for t in ends if t > start], default=run.t[-1])
        inside = (run.t > start) & (run.t < end)
        assert inside.sum() > 10
        assert np.all(run.phi[inside] == run.phi[inside][0]) and np.all(run.phi_dot[inside] == 0.0)
    # a stick ends where the motors' push a_dot = A_h theta_h_ddot (A is constant here) reaches tau_C
    module = generated_module("paper2022")
    for end in ends:
        s, s_dot, s_ddot = gait(end)
        push = float(module.connection(*s) @ s_ddot)
        assert abs(push) == pytest.approx(tau_c, rel=1e-9)


def test_rk4_keeps_its_order_across_events(paper_numeric):
    environment = Environment(Coulomb(3.4e-3), GravityWell(1.2e-4, paper_numeric.total_mass, paper_numeric.radius))
    gait = paper_gait(paper_numeric.layout)
    t_end = 5 * gait.period

    def final_phi(steps_per_period, method):
        return simulate(paper_numeric, gait, environment, t_end, gait.period / steps_per_period, method).phi[-1]

    reference = final_phi(4000, "rk4")
    run = simulate(paper_numeric, gait, environment, t_end, gait.period / 100, "rk4")
    assert len(run.events) >= 8 and any(after == STICK for _, _, after in run.events)
    rk4 = [abs(final_phi(n, "rk4") - reference) for n in (50, 100, 200)]
    euler = [abs(final_phi(n, "euler") - reference) for n in (1000, 2000)]
    assert math.log2(rk4[1] / rk4[2]) == pytest.approx(4, abs=0.3)
    assert math.log2(rk4[0] / rk4[1]) == pytest.approx(4, abs=0.3)
    assert math.log2(euler[0] / euler[1]) == pytest.approx(1, abs=0.1)


def test_coulomb_with_viscous_friction_slides_as_the_closed_form(paper_numeric, still, held_inertia):
    # I phi_ddot = -tau_C - eta phi_dot: phi_dot = (w0 + c) exp(-t eta / I) - c with c = tau_C / eta
    tau_c, eta, L0 = 2e-3, 1e-2, 5e-3
    run = simulate(paper_numeric, still, Environment(Coulomb(tau_c) + Viscous(eta)), 5.0, 0.01, "rk4", L0=L0)
    [(t_stop, _, after)] = run.events
    c, w0 = tau_c / eta, L0 / held_inertia
    assert after == STICK
    assert t_stop == pytest.approx(held_inertia / eta * math.log((w0 + c) / c), rel=1e-10)
    distance = held_inertia / eta * (w0 + c) * (1 - math.exp(-t_stop * eta / held_inertia)) - c * t_stop
    assert run.phi[-1] == pytest.approx(distance, rel=1e-9)
