"""Continuation of the periodic orbit along a parameter (curvedswim.orbits.continuation), against
orbits solved alone and against simulation."""

import math

import numpy as np
import pytest

from curvedswim import Scenario, Swimmer
from curvedswim.orbits.continuation import ContinuationError, steady_curve, steady_map
from curvedswim.orbits.steady import periodic_orbit


@pytest.fixture(scope="module")
def swimmer():
    return Swimmer.from_layout("paper2022")


def alone(swimmer, scenario):
    """The orbit of one scenario, solved from the averaged theory's start."""
    return periodic_orbit(
        swimmer, scenario.build_gait(swimmer.layout), swimmer.environment(scenario)
    )


def test_a_curve_is_the_orbits_solved_one_by_one(swimmer):
    scenario = Scenario()
    values = [5e-4, 1.5e-3, 3.4e-3, 6e-3]
    curve = steady_curve(swimmer, scenario, "tau_c", values, compile=False)
    for value, phi_ss, L_ss in zip(values, curve.phi_ss, curve.L_ss):
        orbit = alone(swimmer, scenario.replace(tau_c=value))
        assert phi_ss == pytest.approx(orbit.phi_ss, abs=1e-11)
        assert L_ss == pytest.approx(orbit.L_ss, abs=1e-13)
    assert curve.notes == [] and curve.stable.all()


def test_a_swept_period_shares_one_map_yet_gives_each_period_its_orbit(swimmer):
    """The period is the map's input, a period of T / m with m from the longest T: the orbit
    of each T equals its own (on its own grid: the RK4 error, ~1e-10 rad, is the gap)."""
    scenario = Scenario()
    values = [8.0, 10.73, 14.0]
    curve = steady_curve(swimmer, scenario, "period", values, compile=False)
    for value, phi_ss in zip(values, curve.phi_ss):
        assert phi_ss == pytest.approx(
            alone(swimmer, scenario.replace(period=value)).phi_ss, abs=1e-8
        )
    assert curve.orbits[-1].dt == pytest.approx(0.01, rel=1e-12)  # the longest period's step
    assert curve.orbits[0].dt < 0.01


def test_segments_followed_side_by_side_give_the_curve_of_one_thread(swimmer):
    scenario = Scenario()
    values = np.linspace(1e-3, 8e-3, 40)
    one = steady_curve(swimmer, scenario, "tau_c", values, compile=False, threads=1)
    two = steady_curve(swimmer, scenario, "tau_c", values, compile=False, threads=2)
    np.testing.assert_allclose(two.phi_ss, one.phi_ss, rtol=0, atol=1e-11)
    np.testing.assert_allclose(two.floquet_max, one.floquet_max, rtol=1e-8)


def test_the_full_well_s_fold_is_found_where_a_simulation_stops_plateauing(swimmer):
    """With the well's full law -tau_g sin(phi) the plateau needs tau_g >= the friction torque
    the orbit averages; below that the stable orbit meets the unstable one (near the hilltop)
    and both vanish.  The curve ends with a fold note, its last multiplier real and near +1;
    a simulation just above the fold settles on the orbit, one just below leaves the well."""
    scenario = Scenario(gravity_law="full")
    values = np.linspace(2e-5, 0.95e-5, 22)
    curve = steady_curve(swimmer, scenario, "theta_g", values, compile=False)
    folds = curve.notes_of("fold")
    assert len(folds) == 1
    ends = int(np.flatnonzero(np.isnan(curve.phi_ss))[0])
    assert folds[0] == values[ends] and np.isfinite(curve.phi_ss[:ends]).all()
    assert np.all(np.diff(curve.floquet_max[:ends]) > 0) and curve.floquet_max[ends - 1] > 0.99
    last = curve.orbits[ends - 1]
    T = scenario.period
    above = scenario.replace(theta_g=values[ends - 1], t_end=200 * T, phi0=last.phi0, L0=last.L0)
    run = above.run(swimmer)
    assert run.phi_bar[-1] == pytest.approx(last.phi_ss, abs=1e-6)  # it stays on the orbit
    # just below it the body passes -pi/2, where the well's torque is largest, and keeps going
    # (slowly: the vanished orbits leave a bottleneck)
    run = above.replace(theta_g=values[ends], t_end=600 * T).run(swimmer)
    phi_bar = run.phi_bar[np.isfinite(run.phi_bar)]
    assert phi_bar[-1] < -math.pi / 2 - 0.1 and phi_bar[-1] < phi_bar[len(phi_bar) * 3 // 4]


def test_sharp_coulomb_beyond_the_cutoff_is_a_failure_with_its_reason(swimmer):
    scenario = Scenario(friction="coulomb")
    curve = steady_curve(swimmer, scenario, "tau_c", [3e-3, 5e-3, 7e-3], compile=False)
    assert np.isfinite(curve.phi_ss[:2]).all() and math.isnan(curve.phi_ss[2])
    (failure,) = [sentence for value, kind, sentence in curve.notes if kind == "failed"]
    assert "not isolated" in failure and "stuck" in failure


def test_a_map_is_its_curves(swimmer):
    scenario = Scenario()
    grid = steady_map(
        swimmer, scenario, "tau_c", [1e-3, 3e-3], "phase_offset_deg", [60.0, 120.0], compile=False
    )
    assert grid.grid("phi_ss").shape == (2, 2)
    for row, degrees in zip(grid.grid("phi_ss"), [60.0, 120.0]):
        curve = steady_curve(
            swimmer,
            scenario.replace(phase_offset_deg=degrees),
            "tau_c",
            [1e-3, 3e-3],
            compile=False,
        )
        np.testing.assert_allclose(row, curve.phi_ss, rtol=0, atol=1e-11)


@pytest.mark.parametrize(
    "parameter, scenario, words",
    [
        ("phi0", Scenario(), "cannot follow an orbit along 'phi0'"),
        ("period", Scenario(gait="strokes"), "only the sinusoid's parameters"),
    ],
)
def test_what_cannot_be_followed_is_refused(swimmer, parameter, scenario, words):
    with pytest.raises(ContinuationError, match=words):
        steady_curve(swimmer, scenario, parameter, [1.0, 2.0], compile=False)
