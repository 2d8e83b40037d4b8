"""Hostile inputs to the averaged theory and the gait optimiser: a null gait, a gait whose
alpha_dot has degenerate zeros, an optimum its own re-simulation contradicts, and sizes
that cannot be solved.  Each is checked against an independent fact (a closed form, a
quadrature, a simulation or a bound), not against saved outputs."""

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

from curvedswim import ShapeDynamics, load_layout
from curvedswim.cli import main
from curvedswim.dynamics.environment import Coulomb, Environment, GravityWell, SmoothCoulomb
from curvedswim.gaits import Fourier, horizontal_null_gait, paper_gait
from curvedswim.model.numeric import NumericModel
from curvedswim.optimal import MAX_INTERVALS, GaitProblem, OptimizationError, optimize
from curvedswim.dynamics.simulate import simulate
from curvedswim.theory.averaged import Theory

PERIOD = 10.73
MOTORS = {"v_max": 0.3, "a_max": 0.3}


@pytest.fixture(scope="module")
def numeric():
    return NumericModel(ShapeDynamics(load_layout("paper2022")))


@pytest.fixture(scope="module")
def well(numeric):
    return GravityWell(1.2e-4, numeric.total_mass, numeric.radius)


# -- 1. the null gait: no geometric phase, but <I0> and the envelope period still hold ----------------


@pytest.fixture(scope="module", params=["horizontal", "in phase"])
def null_gait(request, numeric):
    """The paper's null gait (theta_h alone) and the sinusoid with phase offset 0 (a segment)."""
    if request.param == "horizontal":
        return horizontal_null_gait(layout_or_names=numeric.layout)
    return paper_gait(numeric.layout, phase_offset=0.0)


@pytest.mark.parametrize("friction", [Coulomb(3.4e-3), SmoothCoulomb(3.4e-3, 0.01)], ids=["sharp", "smooth"])
def test_null_gait_answers_what_is_defined(numeric, well, null_gait, friction):
    theory = Theory(numeric, null_gait, Environment(friction, well))
    summary = theory.summary()  # every path that divided by L_ss
    assert theory.omega_g == 0.0 and theory.L_ss == 0.0 and theory.phi_ss == 0.0
    assert math.isnan(theory.ratio) and math.isnan(theory.ratio_general)
    # <I0> by adaptive quadrature of 1/I, and the envelope period's closed form 2 pi sqrt(<I0> / tau_g)
    I0 = PERIOD / quad(lambda t: 1.0 / float(numeric.inertia_zz(null_gait(t)[0])), 0, PERIOD, limit=200)[0]
    assert summary["I0"] == pytest.approx(I0, rel=1e-10)
    assert summary["envelope_period"] == pytest.approx(2 * math.pi * math.sqrt(I0 / well.tau_g), rel=1e-10)
    notes = {note.name: note for note in theory.assumptions()}
    assert not notes["geometric phase"].holds and "0 / 0" in notes["geometric phase"].detail
    averaged = theory.averaged_trajectory(50.0, theory.averaged_start(0.0), 0.0, points=20)
    assert np.all(np.isfinite(averaged.phi_bar))
    assert abs(averaged.phi_bar[-1]) <= abs(averaged.phi_bar[0])  # nothing drives it: it settles in the well


def test_null_gait_has_no_force_free_phase_in_simulation(numeric, null_gait):
    run = simulate(numeric, null_gait, Environment(), PERIOD, PERIOD / 1000, "rk4")
    assert abs(run.phi[-1] - run.phi[0]) < 1e-12  # the loop encloses no area
    assert Theory(numeric, null_gait, Environment()).omega_g * PERIOD == 0.0


def test_null_gait_through_the_cli(capsys):
    for arguments in (["--gait", "null"], ["--phase-offset-deg", "0"]):
        assert main(["theory", "paper2022", *arguments, "--json"]) == 0
        summary = json.loads(capsys.readouterr().out)
        assert summary["omega_g"] == 0.0 and summary["ratio"] is None and summary["ratio_general"] is None
    assert main(["simulate", "paper2022", "--gait", "null", "--compare-theory", "--method", "rk4", "--dt", "0.05",
                 "--t-end", "20", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["theory"]["L_ss"] == 0.0 and math.isfinite(result["theory"]["phi_bar_end_averaged_model"])


def test_a_gait_that_holds_its_shape(numeric, well):
    gait = paper_gait(numeric.layout, horizontal_amplitude=0.0, vertical_amplitude=0.0)
    theory = Theory(numeric, gait, Environment(Coulomb(1e-3), well))
    summary = theory.summary()
    assert summary["omega_g"] == 0.0 and math.isnan(summary["phi_ss"])
    # tau_g phi0 = 4.6e-5 < tau_C: static friction holds it where it starts
    averaged = theory.averaged_trajectory(100.0, 0.1, 0.0, points=10)
    assert averaged.phi_bar[-1] == pytest.approx(0.1, abs=1e-3)


# -- 2. degenerate zeros of alpha_dot: the paper's plateau is refused, not a huge number ---------------


def _flat_gait(numeric, epsilon):
    """theta_h_dot = B w (cos^3 + epsilon cos)(w t): zeros at cos = 0 with |theta_h_ddot| = B w^2 epsilon,
    flat (nearly triple) for small epsilon; theta_h = B ((3/4 + epsilon) sin(w t) + sin(3 w t) / 12)."""
    B = 0.36
    return Fourier(numeric.layout, PERIOD, {"theta_h": {"sin": [B * (0.75 + epsilon), 0.0, B / 12]},
                                            "theta_v": {"mean": 0.35, "cos": [0.3]}})


@pytest.mark.parametrize("epsilon", [1e-6, 1e-2])
def test_flat_extremum_refuses_the_paper_plateau(numeric, well, epsilon):
    tau_c = 1e-3
    theory = Theory(numeric, _flat_gait(numeric, epsilon), Environment(Coulomb(tau_c), well))
    rates = [abs(rate) for _, rate in theory.zeros]
    assert len(rates) == 2 and rates[0] == pytest.approx(rates[1], rel=1e-6)  # alike: the old test passed them
    # the formula with these rates, by hand: it passes the bound |phi_ss| <= tau_C / tau_g that holds for
    # any averaged sign (|mean sgn| <= 1), so it cannot be a plateau
    raw = 4 * tau_c * theory.I0 * abs(theory.omega_g) / (well.tau_g * PERIOD * 2 / sum(1 / r for r in rates))
    assert raw > tau_c / well.tau_g
    assert math.isnan(theory.phi_ss) and math.isnan(theory.ratio)
    assert abs(theory.phi_ss_general) <= tau_c / well.tau_g  # the exact averaged law stays inside
    notes = {note.name: note for note in theory.assumptions()}
    assert not notes["linear law up to L_ss"].holds
    why = "no simple zeros" if epsilon < 1e-4 else "exceeds 1"
    assert why in notes["linear law up to L_ss"].detail


def test_a_rounded_extremum_keeps_the_paper_plateau(numeric, well):
    # epsilon = 0.3: simple zeros, 4 |L_ss| / (T |alpha_ddot|) = 0.06; the formula agrees with the
    # exactly averaged law (measured 2.5 %)
    theory = Theory(numeric, _flat_gait(numeric, 0.3), Environment(Coulomb(1e-3), well))
    assert theory.phi_ss == pytest.approx(theory.phi_ss_general, rel=0.05)
    assert theory.ratio == pytest.approx(-theory.phi_ss / theory.L_ss, rel=1e-12)


# -- 3. an optimum its re-simulation contradicts is refused ----------------------------------------------


@pytest.fixture(scope="module")
def small_optimum(numeric):
    return optimize(numeric, GaitProblem(intervals=40, **MOTORS))


def test_optimum_reports_both_numbers_and_their_gap(small_optimum):
    numbers = small_optimum.resimulated
    assert numbers["claimed"] == small_optimum.displacement
    assert numbers["simulated"] == numbers["displacement_per_cycle"]
    expected = abs(numbers["claimed"] - numbers["simulated"]) / abs(numbers["simulated"])
    assert numbers["relative_gap"] == pytest.approx(expected, rel=1e-3) and numbers["relative_gap"] < 1e-4


def test_a_dynamic_value_its_simulation_contradicts_is_refused(numeric, small_optimum):
    # the reported case: IPOPT's "acceptable" dynamic optimum 3.18e6 rad per cycle, re-simulated -0.0098
    from curvedswim.optimal import _check_agreement

    claimed = dataclasses.replace(small_optimum, problem=GaitProblem(objective="dynamic", **MOTORS),
                                  parts={"displacement_per_cycle": 3.18e6}, ipopt_status="Solved_To_Acceptable_Level",
                                  resimulated={"friction_displacement_per_cycle": -0.0098})
    with pytest.raises(OptimizationError, match=r"3\.18e\+06.*-0\.0098.*relative gap of 1"):
        _check_agreement(claimed)
    # the plateau is the periodic orbit's now, exact: a gap beyond 1 % is refused like the others
    plateau = dataclasses.replace(small_optimum, problem=GaitProblem(objective="plateau", **MOTORS),
                                  parts={"plateau": -0.13}, resimulated={"phi_ss": -0.10})
    with pytest.raises(OptimizationError, match=r"-0\.13.*-0\.1\b"):
        _check_agreement(plateau)
    close = dataclasses.replace(plateau, resimulated={"phi_ss": -0.1301})
    _check_agreement(close)
    assert close.resimulated["relative_gap"] == pytest.approx(0.0001 / 0.1301)


def test_a_step_like_smoothing_speed_is_refused_before_the_solve(numeric):
    # the reported command (it ran 700 iterations to "acceptable" and returned 3.18e6); the floor is
    # max |alpha_ddot| / I of the warm start times one RK4 step, 0.0052 rad/s here
    with pytest.raises(OptimizationError, match=r"v_s = 1e-09 rad/s is below 0\.00[3-7]\d* rad/s.*RK4 step"):
        optimize(numeric, GaitProblem(objective="dynamic", tau_c=1e-9, v_s=1e-9, **MOTORS))


# -- 4. sizes and bounds that cannot be solved, refused before any work ----------------------------------


@pytest.mark.parametrize("changes,words", [
    ({"intervals": 100000}, f"intervals = 100000 is above the limit of {MAX_INTERVALS}"),
    ({"intervals": 0}, "at least 8"),
    ({"intervals": -5}, "at least 8"),
    ({"intervals": 50.0}, "integer"),
    ({"max_iterations": 0}, "max_iterations must be a positive integer"),
    ({"objective": "speed", "period_bounds": (0.0, 60.0)}, "free period needs"),
    ({"objective": "speed", "period_bounds": (1.0, math.inf)}, "free period needs"),
    ({"objective": "speed", "period_bounds": (30.0, 2.0)}, "free period needs"),
    ({"objective": "speed", "period_bounds": ("a", 2.0)}, "period_bounds must be two numbers"),
    ({"objective": "reach", "period_bounds": (-1.0, 60.0)}, "free period needs"),
    ({"objective": "reach", "target": 0.0}, "non-zero target"),
    ({"objective": "dynamic", "tau_c": -1.0}, "positive, finite tau_c"),
    ({"objective": "plateau", "v_s": 0.0}, "positive, finite v_s"),
])
def test_unsolvable_sizes_are_refused(numeric, changes, words):
    with pytest.raises(OptimizationError, match=words.replace("(", r"\(")):
        optimize(numeric, GaitProblem(**{**MOTORS, **changes}))

