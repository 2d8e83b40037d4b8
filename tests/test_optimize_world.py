"""optimize solves the world simulate and steady do: the plateau under the full and layout
wells is confirmed by steady's periodic orbit under the same law, the re-simulation uses the
problem's law, sharp Coulomb friction is optimised smoothed and re-evaluated sharp, and the
flags and the JSON name the law."""

import json
import math

import numpy as np
import pytest

from curvedswim import Scenario, ShapeDynamics, load_layout
from curvedswim.cli import main
from curvedswim.dynamics.environment import Coulomb, GravityWell, SmoothCoulomb
from curvedswim.gaits import paper_gait
from curvedswim.model.numeric import NumericModel
from curvedswim.optimal import GaitProblem, OptimizationError, optimize
from curvedswim.optimal import objectives as objectives_module
from curvedswim.orbits.steady import SteadyStateError, periodic_orbit

INTERVALS = 40  # small: each solve takes a second or two


@pytest.fixture(scope="module")
def numeric():
    return NumericModel(ShapeDynamics(load_layout("paper2022")))


@pytest.fixture(scope="module")
def limits(numeric):
    """The paper gait's own motor limits (rad/s, rad/s^2)."""
    gait = paper_gait(numeric.layout)
    _, s_dot, s_ddot = gait(np.linspace(0, gait.period, 4001))
    return {"v_max": float(np.abs(s_dot).max()), "a_max": float(np.abs(s_ddot).max())}


@pytest.fixture(scope="module")
def optima(numeric, limits):
    """gravity law -> the plateau optimum under the paper gait's limits, solved when first asked."""
    solved = {}

    def solve(law):
        if law not in solved:
            problem = GaitProblem(objective="plateau", gravity_law=law, intervals=INTERVALS, **limits)
            solved[law] = optimize(numeric, problem)
        return solved[law]

    return solve


def steady_of(numeric, gait, law, friction="smooth"):
    """steady's orbit: the Scenario's environment under ``law``, as the verb builds it."""
    scenario = Scenario(gravity_law=law, friction=friction)
    return periodic_orbit(numeric, gait, scenario.build_environment(numeric), method="rk4", dt=scenario.dt)


@pytest.mark.parametrize("law", ["full", "layout"])
def test_the_plateau_under_a_nonlinear_well_is_steadys_orbit(numeric, optima, law):
    result = optima(law)
    orbit = steady_of(numeric, result.gait(), law)
    assert result.parts["plateau"] == pytest.approx(orbit.phi_ss, rel=0.01)
    assert orbit.floquet_max < 1
    # beyond the small-angle range (measured -1.06 rad at N = 40), and within the well's branch
    assert -math.pi / 2 < result.parts["plateau"] < -0.5
    assert result.resimulated["gravity_law"] == law
    assert result.summary()["environment"]["gravity_law"] == law
    assert result.warnings == []


def test_the_small_angle_optimum_has_no_orbit_under_the_full_well_and_is_warned(numeric, optima):
    result = optima("small_angle")
    # the linear well's optimum: steady confirms it under its own law
    assert result.parts["plateau"] == pytest.approx(steady_of(numeric, result.gait(), "small_angle").phi_ss,
                                                    rel=0.01)
    # past the fold of the full well: no orbit there (the finding), and the result says so
    with pytest.raises(SteadyStateError):
        steady_of(numeric, result.gait(), "full")
    reach = np.max(np.abs(result.states["phi"]))
    assert 1 - math.sin(reach) / reach > 0.01
    assert len(result.warnings) == 1 and "small-angle law's range" in result.warnings[0]
    # and the full law's optimum differs from it: the NLP solves the law it is given
    assert abs(optima("full").parts["plateau"] - result.parts["plateau"]) > 0.02


def test_a_small_plateau_is_not_warned(numeric):
    # a steep well keeps the orbit near 0, inside the small-angle range
    result = optimize(numeric, GaitProblem(objective="plateau", theta_g=0.01, intervals=INTERVALS,
                                           v_max=0.2, a_max=0.12))
    assert np.max(np.abs(result.states["phi"])) < 0.2
    assert result.warnings == []


def test_the_resimulation_uses_the_problems_law(numeric, limits, monkeypatch):
    seen = []
    real = periodic_orbit

    def spy(swimmer, gait, environment, **options):
        seen.append(environment)
        return real(swimmer, gait, environment, **options)

    monkeypatch.setattr("curvedswim.orbits.steady.periodic_orbit", spy)
    problem = GaitProblem(objective="plateau", gravity_law="layout", intervals=INTERVALS, **limits)
    optimize(numeric, problem)
    wells = [environment.potential for environment in seen if environment.potential is not None]
    assert wells and all(isinstance(well, GravityWell) and well.law == "layout" for well in wells)
    assert all(isinstance(environment.friction, SmoothCoulomb) for environment in seen)


def test_the_nlp_refuses_an_orbit_its_resimulation_contradicts(numeric, limits, monkeypatch):
    # the re-simulation under another law than the NLP's would disagree: the check is live
    problem = GaitProblem(objective="plateau", gravity_law="full", intervals=INTERVALS, **limits)
    wrong = GaitProblem(objective="plateau", gravity_law="small_angle", intervals=INTERVALS, **limits)
    monkeypatch.setattr(GaitProblem, "nlp_environment",
                        lambda self, numeric, well=True: GaitProblem.environment(wrong, numeric, well))
    with pytest.raises(OptimizationError, match="the plateau optimum is refused"):
        optimize(numeric, problem)


def test_sharp_coulomb_is_optimised_smoothed_and_re_evaluated_sharp(numeric, limits, optima):
    problem = GaitProblem(objective="plateau", friction="coulomb", intervals=INTERVALS, **limits)
    result = optimize(numeric, problem)
    # the NLP solved the smoothed law: the same optimum as friction smooth
    assert result.parts["plateau"] == pytest.approx(optima("small_angle").parts["plateau"], rel=1e-6)
    # re-evaluated on the sharp law's own orbit (stick-slip), independently here
    sharp = steady_of(numeric, result.gait(), "small_angle", friction="coulomb")
    assert result.resimulated["phi_ss_sharp"] == pytest.approx(sharp.phi_ss, rel=1e-6)
    assert result.resimulated["relative_gap_sharp"] == pytest.approx(
        abs(sharp.phi_ss - result.parts["plateau"]) / max(abs(sharp.phi_ss), abs(result.parts["plateau"])))
    environment = result.summary()["environment"]
    assert environment["friction"] == "coulomb" and environment["solved_with"] == "smooth"
    assert isinstance(problem.environment(numeric).friction, Coulomb)
    assert isinstance(problem.nlp_environment(numeric).friction, SmoothCoulomb)


def test_a_friction_that_does_not_dissipate_is_refused(numeric):
    with pytest.raises(OptimizationError, match="friction that dissipates"):
        optimize(numeric, GaitProblem(objective="plateau", friction="none", intervals=INTERVALS))
    with pytest.raises(OptimizationError, match="positive, finite eta"):
        optimize(numeric, GaitProblem(objective="dynamic", friction="viscous", intervals=INTERVALS))


def test_the_flags_are_in_the_help(capsys):
    with pytest.raises(SystemExit):
        main(["optimize", "--help"])
    text = capsys.readouterr().out
    for flag in ("--friction", "--gravity-law", "--tau-c", "--v-s", "--theta-g", "--eta"):
        assert flag in text


def test_the_json_names_the_law(capsys, limits):
    code = main(["optimize", "paper2022", "--objective", "plateau", "--gravity-law", "full",
                 "--intervals", str(INTERVALS), "--v-max", str(limits["v_max"]),
                 "--a-max", str(limits["a_max"]), "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0
    assert summary["environment"]["gravity_law"] == "full"
    assert summary["environment"]["friction"] == "smooth"
    assert summary["resimulated"]["gravity_law"] == "full"
    assert summary["resimulated"]["relative_gap"] <= 0.01
    for key in ("objective", "value", "parts", "resimulated", "method", "intervals"):  # kept
        assert key in summary


def test_a_law_the_objective_does_not_use_is_refused(capsys):
    assert main(["optimize", "paper2022", "--gravity-law", "full"]) == 2
    assert "--gravity-law full does not apply to the displacement objective" in capsys.readouterr().err
    assert main(["optimize", "paper2022", "--objective", "dynamic", "--gravity-law", "layout"]) == 2
    assert main(["optimize", "paper2022", "--objective", "speed", "--friction", "coulomb"]) == 2
    assert "--friction coulomb does not apply to the speed objective" in capsys.readouterr().err


def test_the_scheme_reaches_the_nlp(numeric, limits):
    # the problem's scheme is what the orbit is stepped by: euler's orbit differs from rk4's
    rk4 = optimize(numeric, GaitProblem(objective="plateau", intervals=INTERVALS, **limits), resimulate=False)
    euler = GaitProblem(objective="plateau", intervals=INTERVALS, scheme="euler", **limits)
    other = optimize(numeric, euler, resimulate=False)
    assert other.parts["plateau"] != pytest.approx(rk4.parts["plateau"], rel=1e-6)
    assert objectives_module.SMALL_ANGLE_ERROR == 0.01
