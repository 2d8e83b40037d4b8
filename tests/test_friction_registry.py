"""A friction law is one class: a Stribeck-like law defined in this module, registered, runs
through simulate (against scipy's solve_ivp of the formula written again here), steady (its
orbit against a long simulation) and sweep (its new parameter sweepable), reaches the flags,
the figures' words and the unit tables, and is unregistered afterwards.

optimize solves it too (its frictions come from the registry, its tau_s from the flags and
GaitProblem.law_parameters), confirmed by steady; a sharp law is solved through the smoothed
form it names, and refused in one line if it names none.
"""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from curvedswim.cli import main
from curvedswim.cli.common import add_scenario_flags, scenario_from
from curvedswim.dynamics.environment import (
    FRICTION_LAWS,
    STANDARD_GRAVITY,
    TAU_C,
    V_S,
    EnvironmentSettingError,
    FrictionLaw,
    Parameter,
    environment_parameters,
    register_friction_law,
)
from curvedswim.scenario import FRICTIONS, SWEEPABLE, Scenario
from curvedswim.swimmer import Swimmer

TAU_S = Parameter(
    "tau_s", "kg m^2/s^2", 0.0, "static (breakaway) torque", r"$\tau_S$", non_negative=True
)
V_ST = Parameter(
    "v_st", "rad/s", 0.02, "Stribeck speed", r"$v_{St}$", sweepable=False, positive=True
)


@dataclass(frozen=True)
class Stribeck(FrictionLaw):
    """A smoothed Stribeck law: the torque falls from tau_s near rest to tau_c in motion."""

    tau_c: float
    tau_s: float
    v_s: float
    v_st: float

    name = "stribeck"
    parameters = (TAU_C, TAU_S, V_S, V_ST)  # tau_c and v_s shared with smooth: one unit each
    formula_text = "-(tau_C + (tau_S - tau_C) exp(-(phi_dot/v_st)^2)) (2/pi) atan(phi_dot/v_s)"
    words = "Stribeck friction {tau_c}, {tau_s}"

    def formula(self, phi_dot, ops):
        level = self.tau_c + (self.tau_s - self.tau_c) * ops.exp(-((phi_dot / self.v_st) ** 2))
        return -level * (2 / ops.pi) * ops.atan(phi_dot / self.v_s)


def stribeck_torque(phi_dot, tau_c, tau_s, v_s, v_st):
    """The same law written again for the independent integration (kg m^2/s^2)."""
    level = tau_c + (tau_s - tau_c) * math.exp(-((phi_dot / v_st) ** 2))
    return -level * (2 / math.pi) * math.atan(phi_dot / v_s)


TAU_S_VALUE = 6e-3  # kg m^2/s^2: breakaway 1.8 x the paper's tau_C


@pytest.fixture
def stribeck():
    register_friction_law(Stribeck)
    try:
        yield Stribeck
    finally:
        FRICTION_LAWS.unregister("stribeck")


@pytest.fixture(scope="module")
def paper():
    return Swimmer.from_layout("paper2022")


def test_the_law_is_a_choice_its_parameters_are_settings_and_it_leaves_no_trace(stribeck):
    assert "stribeck" in FRICTIONS and "tau_s" in SWEEPABLE
    assert "v_st" not in SWEEPABLE  # declared not sweepable
    scenario = Scenario(friction="stribeck", tau_s=TAU_S_VALUE)
    assert (scenario.tau_s, scenario.v_st, scenario.tau_c) == (TAU_S_VALUE, 0.02, 3.4e-3)
    assert scenario.replace(tau_s=1e-3).tau_s == 1e-3
    assert Scenario(**scenario.as_dict()) == scenario  # as a cluster worker rebuilds it
    assert scenario != Scenario(friction="stribeck")
    with pytest.raises(TypeError):
        Scenario(tau_z=1.0)  # not a parameter of any law
    FRICTION_LAWS.unregister("stribeck")
    try:
        assert "stribeck" not in FRICTIONS and "tau_s" not in SWEEPABLE
        with pytest.raises(EnvironmentSettingError, match="smooth, coulomb, viscous, none"):
            Scenario(friction="stribeck")
    finally:
        register_friction_law(Stribeck)


def test_the_flags_are_made_from_the_registry(stribeck, capsys):
    from curvedswim.cli.common import Parser

    parser = Parser()
    add_scenario_flags(parser, ("environment",))
    options = parser.parse_args(["--friction", "stribeck", "--tau-s", "0.006", "--v-st", "0.05"])
    assert scenario_from(options) == Scenario(friction="stribeck", tau_s=0.006, v_st=0.05)
    text = " ".join(parser.format_help().split())  # as one line, not wrapped
    assert "stribeck: -(tau_C + (tau_S - tau_C)" in text
    assert "static (breakaway) torque, kg m^2/s^2 (of stribeck)" in text
    assert "Coulomb torque, kg m^2/s^2 (of smooth, coulomb, stribeck)" in text
    assert main(["simulate", "paper2022", "--friction", "bogus"]) == 2
    assert "invalid choice: 'bogus'" in capsys.readouterr().err


def independent_run(numeric, gait, scenario, t_end):
    """phi(t), L(t) of the paper's model in the Stribeck law and the small-angle well, by
    solve_ivp: phi_dot = (L - A(s).s_dot) / I(s), L_dot = tau_f(phi_dot) - tau_g phi."""
    tau_g = numeric.total_mass * STANDARD_GRAVITY * numeric.radius * math.sin(scenario.theta_g)
    law = (scenario.tau_c, scenario.tau_s, scenario.v_s, scenario.v_st)

    def rates(t, x):
        s, s_dot, _ = gait(t)
        inertia = float(numeric.inertia_zz(s))
        phi_dot = (x[1] - float(numeric.internal_momentum(s, s_dot))) / inertia
        return [phi_dot, stribeck_torque(phi_dot, *law) - tau_g * x[0]]

    return solve_ivp(rates, (0.0, t_end), [0.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-14,
                     dense_output=True)


def test_simulate_runs_the_law_as_an_independent_integration_of_its_formula(stribeck, paper):
    scenario = Scenario(friction="stribeck", tau_s=TAU_S_VALUE, t_end=40.0)
    run = scenario.run(paper)
    gait = scenario.build_gait(paper.layout)
    reference = independent_run(paper.numeric, gait, scenario, 40.0).sol(run.t)
    assert np.max(np.abs(run.phi - reference[0])) < 1e-7  # RK4 at dt = 0.01 s
    assert np.max(np.abs(run.L - reference[1])) < 1e-9
    smooth = scenario.replace(friction="smooth").run(paper)  # the law matters at this tolerance
    assert np.max(np.abs(smooth.phi - run.phi)) > 1e-3


def test_steady_finds_the_orbit_a_long_simulation_settles_on(stribeck, paper):
    scenario = Scenario(friction="stribeck", tau_s=TAU_S_VALUE, t_end=1500.0)
    orbit = paper.steady(scenario.build_gait(paper.layout), scenario)
    settled = scenario.run(paper).steady_state()
    assert settled.converged and orbit.floquet_max < 1
    assert orbit.phi_ss == pytest.approx(settled.phi_ss, rel=1e-5)
    smooth = paper.steady(scenario.build_gait(paper.layout), scenario.replace(friction="smooth"))
    assert abs(smooth.phi_ss - orbit.phi_ss) > 0.01  # the breakaway torque moves the plateau


def test_its_new_parameter_sweeps_as_single_runs_give_it(stribeck, paper, tmp_path):
    from curvedswim.sweeps.sweep import plot_sweep, run_sweep

    scenario = Scenario(friction="stribeck", t_end=30.0)
    values = [3e-3, 6e-3]
    result = run_sweep(paper.numeric, scenario, "tau_s", values, workers=1, compile=False)
    for row, value in zip(result.rows, values):
        single = scenario.replace(tau_s=value).run(paper)
        assert float(row["phi_end"]) == pytest.approx(single.phi[-1], abs=1e-10)
    assert float(result.rows[0]["phi_end"]) != pytest.approx(float(result.rows[1]["phi_end"]))
    figure = tmp_path / "sweep.png"
    plot_sweep(result, figure, scenario)
    assert figure.stat().st_size > 0


def test_the_words_and_the_unit_tables_come_from_the_registry(stribeck, paper):
    from curvedswim.identify.fit import UNITS as FIT_UNITS
    from curvedswim.sweeps import grid
    from curvedswim.sweeps.sweep import parameter_unit
    from curvedswim.viz.scene_words import describe_environment

    environment = Scenario(friction="stribeck", tau_s=TAU_S_VALUE).build_environment(
        paper.numeric
    )
    words = describe_environment(environment)
    assert r"Stribeck friction $\tau_C$ = 3.4$\times$10$^{-3}$ kg m$^2$/s$^2$" in words
    assert r"$\tau_S$ = 6$\times$10$^{-3}$ kg m$^2$/s$^2$" in words
    expected = {"tau_c": "kg m^2/s^2", "v_s": "rad/s", "eta": "kg m^2/s", "theta_g": "rad",
                "tau_s": "kg m^2/s^2", "v_st": "rad/s"}  # as the physics says, written here
    for name, unit in expected.items():
        parameter = environment_parameters()[name]
        assert parameter.unit == unit
        assert grid.parameter_unit(name) == parameter_unit(name) == parameter.unit_mathtext
    for name in ("tau_c", "v_s", "theta_g"):
        assert FIT_UNITS[name] == expected[name]
    assert parameter_unit("tau_s") == "kg m$^2$/s$^2$"  # not the tables' fallback, rad


def test_a_law_that_does_not_describe_itself_is_refused():
    @dataclass(frozen=True)
    class Unnamed(FrictionLaw):
        k: float

        def formula(self, phi_dot, ops):
            return -self.k * phi_dot

    with pytest.raises(TypeError, match="name"):
        register_friction_law(Unnamed)

    @dataclass(frozen=True)
    class OtherTauC(Unnamed):
        name = "other"
        parameters = (Parameter("tau_c", "N m", 1.0, "a torque", "$T$"),)
        formula_text, words = "-tau_c", "other {tau_c}"
        tau_c: float = 1.0

    with pytest.raises(TypeError):  # fields (k, tau_c) are not its parameters
        register_friction_law(OtherTauC)

    @dataclass(frozen=True)
    class Conflicting(FrictionLaw):
        tau_c: float
        name = "conflicting"
        parameters = (Parameter("tau_c", "N m", 1.0, "a torque", "$T$"),)
        formula_text, words = "-tau_c", "conflicting {tau_c}"

        def formula(self, phi_dot, ops):
            return -self.tau_c * ops.sign(phi_dot)

    with pytest.raises(TypeError, match="differs from the registered laws' tau_c"):
        register_friction_law(Conflicting)
    with pytest.raises(TypeError, match="registered already"):
        register_friction_law(FRICTION_LAWS["smooth"])
    assert "conflicting" not in FRICTION_LAWS and "other" not in FRICTION_LAWS
    assert [f.name for f in dataclasses.fields(Scenario)][6:11] == [
        "friction", "tau_c", "v_s", "eta", "theta_g"
    ]



def _paper_limits(paper) -> dict:
    """The paper gait's own motor limits (rad/s, rad/s^2)."""
    from curvedswim.gaits import paper_gait

    gait = paper_gait(paper.layout)
    _, s_dot, s_ddot = gait(np.linspace(0, gait.period, 4001))
    return {"v_max": float(np.abs(s_dot).max()), "a_max": float(np.abs(s_ddot).max())}


def test_optimize_solves_the_registered_law_and_steady_confirms_its_plateau(stribeck, paper):
    """The plateau objective under the Stribeck law with its own tau_s is Stribeck's, confirmed
    by steady's orbit under the same law and tau_s, and not the optimum at tau_s = 0 (measured:
    -1.98773 rad against steady's -1.98776 rad, Floquet 0.952; at tau_s = 0, -0.46596 rad)."""
    from curvedswim.optimal import GaitProblem, optimize

    problem = GaitProblem(objective="plateau", friction="stribeck", intervals=40,
                          law_parameters={"tau_s": TAU_S_VALUE}, **_paper_limits(paper))
    result = optimize(paper.numeric, problem)
    orbit = paper.steady(result.gait(), Scenario(friction="stribeck", tau_s=TAU_S_VALUE))
    assert orbit.floquet_max < 1
    assert result.parts["plateau"] == pytest.approx(orbit.phi_ss, rel=0.01)
    environment = result.summary()["environment"]
    assert environment["friction"] == environment["solved_with"] == "stribeck"
    assert environment["tau_s"] == TAU_S_VALUE
    no_breakaway = optimize(paper.numeric, dataclasses.replace(problem, law_parameters={}))
    assert abs(result.parts["plateau"] - no_breakaway.parts["plateau"]) > 0.5


def test_optimize_takes_the_laws_flags(stribeck, paper, capsys):
    import json

    limits = _paper_limits(paper)
    code = main(["optimize", "paper2022", "--objective", "plateau", "--friction", "stribeck",
                 "--tau-s", str(TAU_S_VALUE), "--intervals", "40", "--v-max", str(limits["v_max"]),
                 "--a-max", str(limits["a_max"]), "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0 and summary["environment"]["tau_s"] == TAU_S_VALUE
    assert summary["resimulated"]["phi_ss"] == pytest.approx(summary["parts"]["plateau"], rel=0.01)
    assert summary["parts"]["plateau"] < -1.5  # tau_s = 0 gives -0.466 rad


@dataclass(frozen=True)
class SharpStribeck(FrictionLaw):
    """The Stribeck law with a sharp sign: stick-slip, no differentiable torque."""

    tau_c: float
    tau_s: float
    v_st: float

    name = "sharp_stribeck"
    parameters = (TAU_C, TAU_S, V_ST)
    formula_text = "-(tau_C + (tau_S - tau_C) exp(-(phi_dot/v_st)^2)) sgn(phi_dot)"
    words = "sharp Stribeck friction {tau_c}, {tau_s}"
    sharp = True

    def formula(self, phi_dot, ops):
        level = self.tau_c + (self.tau_s - self.tau_c) * ops.exp(-((phi_dot / self.v_st) ** 2))
        return -level * ops.sign(phi_dot)


def test_a_sharp_law_without_a_smoothed_form_is_refused_in_one_line(stribeck, capsys):
    from curvedswim.optimal import GaitProblem, OptimizationError
    from curvedswim.optimal.objectives import OBJECTIVES, nlp_frictions

    register_friction_law(SharpStribeck)
    try:
        assert "sharp_stribeck" not in nlp_frictions() and "stribeck" in nlp_frictions()
        code = main(["optimize", "paper2022", "--objective", "plateau", "--friction",
                     "sharp_stribeck", "--intervals", "16"])
        err = capsys.readouterr().err
        assert code == 2 and "'sharp_stribeck'" in err and "smoothed form" in err
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    finally:
        FRICTION_LAWS.unregister("sharp_stribeck")

    @dataclass(frozen=True)
    class SmoothedSharpStribeck(SharpStribeck):
        name = "smoothed_sharp_stribeck"
        smoothed_form = "stribeck"  # solved as the atan law of the same numbers and v_s

    register_friction_law(SmoothedSharpStribeck)
    try:
        problem = GaitProblem(objective="plateau", friction="smoothed_sharp_stribeck",
                              v_s=0.02, law_parameters={"tau_s": TAU_S_VALUE})
        OBJECTIVES["plateau"].validate(problem)
        assert problem.sharp and problem.solved_with == "stribeck"
        assert problem.nlp_friction() == Stribeck(tau_c=3.4e-3, tau_s=TAU_S_VALUE, v_s=0.02,
                                                  v_st=0.02)
        with pytest.raises(OptimizationError, match="positive, finite tau_c"):
            OBJECTIVES["plateau"].validate(dataclasses.replace(problem, tau_c=-1.0))
    finally:
        FRICTION_LAWS.unregister("smoothed_sharp_stribeck")
