"""A new explicit Runge-Kutta scheme is one class: registered here in the test module (Kutta's
third-order method), it runs through simulate (API and ``--method``), steady (API and CLI), a
sweep and the fit, converges at its order against RK6 at a small step, and its stability limit,
computed here from its stability polynomial, is the one the step check applies.  An unknown
scheme is an error everywhere, never a silent RK4."""

import contextlib
import json

import numpy as np
import pytest

from curvedswim import ShapeDynamics, load_layout
from curvedswim.cli import main
from curvedswim.dynamics.schemes import (
    DEFAULT_DT,
    SCHEMES,
    Scheme,
    SchemeError,
    exact_tableau,
    fixed_step,
    register,
    scheme,
)
from curvedswim.dynamics.simulate import SimulationError, fastest_rate, simulate, step_warnings
from curvedswim.identify.fit import RecordingModel
from curvedswim.identify.recording import IdentificationError, as_recording
from curvedswim.model.numeric import NumericModel
from curvedswim.orbits.steady import periodic_orbit
from curvedswim.scenario import Scenario
from curvedswim.sweeps.sweep import SweepError, run_sweep

# Kutta's third-order method (W. Kutta, 1901): R(z) = 1 + z + z^2/2 + z^3/6, |R| = 1 first at
# z = -2.5127 on the negative real axis (the root of z^3/6 + z^2/2 + z + 2 = 0).
KUTTA3_LIMIT = 2.5127


class Kutta3(Scheme):
    name, order, stability_limit = "kutta3", 3, KUTTA3_LIMIT
    tableau = exact_tableau(("0", "1/2", "1"), ((), ("1/2",), ("-1", "2")), ("1/6", "2/3", "1/6"))
    description = "Kutta's third-order Runge-Kutta (a test's scheme)"


@contextlib.contextmanager
def registered(cls):
    """``cls`` registered while the block runs, and removed after it."""
    register(cls)
    try:
        yield SCHEMES[cls.name]
    finally:
        SCHEMES.pop(cls.name, None)


@pytest.fixture
def kutta3():
    with registered(Kutta3) as instance:
        yield instance
    assert "kutta3" not in SCHEMES  # no other test sees it


@pytest.fixture(scope="module")
def paper_numeric():
    return NumericModel(ShapeDynamics(load_layout("paper2022")))


@pytest.fixture(scope="module")
def paper_run(paper_numeric):
    """The default scenario's gait and environment (the paper's) and its period T (s)."""
    scenario = Scenario()
    gait = scenario.build_gait(paper_numeric.layout)
    return gait, scenario.build_environment(paper_numeric), gait.period


def _first_unstable(c, a, b, upto=4.0):
    """|z| of the first z < 0 where |R(z)| > 1, R(z) = 1 + z b (I - z A)^-1 1 of (c, A, b),
    evaluated on a fine grid by linear solves (not from the polynomial's coefficients)."""
    stages = len(c)
    matrix = np.array([[*row, *[0.0] * (stages - len(row))] for row in a])
    for z in -np.linspace(0.0, upto, 250001)[1:]:
        value = 1 + z * np.array(b) @ np.linalg.solve(np.eye(stages) - z * matrix, np.ones(stages))
        if abs(value) > 1 + 1e-12:
            return -z
    return np.inf


def test_the_registered_stability_limits_are_their_polynomials(kutta3):
    real_roots = [root.real for root in np.roots([1 / 6, 1 / 2, 1, 2]) if abs(root.imag) < 1e-9]
    assert real_roots == [pytest.approx(-KUTTA3_LIMIT, abs=1e-4)]
    for name, known in SCHEMES.items():
        if known.adaptive:
            continue
        c, a, b = known.tableau
        assert sum(b) == pytest.approx(1.0, abs=1e-15), name
        assert all(sum(row) == pytest.approx(f, abs=1e-15) for row, f in zip(a, c)), name
        # the declared limit is at or just below the true one (never beyond it)
        assert 0 <= _first_unstable(c, a, b) - known.stability_limit < 1e-3, name


def test_euler_and_rk4_written_out_are_their_tableaus():
    """The written-out steps (a bit-for-bit contract) are the schemes their tableaus say."""
    rhs = lambda x, f: np.array([-2.0 * x[0] + np.sin(3.0 * f), x[0] * x[1]])  # noqa: E731
    x = np.array([0.7, -1.3])
    for name in ("euler", "rk4"):
        from curvedswim.dynamics.schemes import tableau_step

        np.testing.assert_allclose(
            fixed_step(rhs, x, 0.1, name), tableau_step(rhs, x, 0.1, scheme(name).tableau),
            rtol=1e-14,
        )


def test_simulate_takes_the_new_scheme_at_its_order(kutta3, paper_numeric, paper_run, capsys):
    gait, environment, T = paper_run

    def end(method, n):
        return simulate(paper_numeric, gait, environment, 3 * T, T / n, method, samples="end").phi[-1]

    reference = end("rk6", 3200)
    errors = [abs(end("kutta3", n) - reference) for n in (800, 1600)]
    assert errors[0] / errors[1] == pytest.approx(2**kutta3.order, rel=0.05)  # measured 7.84
    rk4 = abs(end("rk4", 800) - reference)
    assert rk4 < errors[0] / 10  # not RK4 under another name
    # the command line takes it too, and runs the same scheme
    assert main(["simulate", "paper2022", "--method", "kutta3", "--dt", repr(T / 800),
                 "--t-end", repr(3 * T), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["method"] == "kutta3"
    assert result["phi_end"] == pytest.approx(end("kutta3", 800), abs=1e-13)


def test_steady_takes_the_new_scheme_at_its_order(kutta3, paper_numeric, paper_run, capsys):
    gait, environment, T = paper_run
    reference = periodic_orbit(paper_numeric, gait, environment, method="rk6", dt=T / 800).phi_ss
    orbits = [periodic_orbit(paper_numeric, gait, environment, method="kutta3", dt=T / n)
              for n in (400, 800)]
    errors = [abs(orbit.phi_ss - reference) for orbit in orbits]
    assert errors[0] / errors[1] == pytest.approx(2**kutta3.order, rel=0.05)  # measured 7.78
    assert main(["steady", "paper2022", "--method", "kutta3", "--dt", repr(T / 400), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["method"] == "kutta3"
    assert result["phi_ss"] == pytest.approx(orbits[0].phi_ss, abs=1e-12)


def test_a_sweep_takes_the_new_scheme_at_its_order(kutta3, paper_numeric, paper_run):
    """Its stage times (0, 1/2, 1) put the sweep on the tabulated lanes, as RK4's do."""
    from curvedswim.sweeps.march import LANES, sweep_march

    gait, _, T = paper_run
    values = [2e-3, 3.4e-3, 6e-3]

    def phi_end(method, n):
        scenario = Scenario(method=method, dt=T / n, t_end=3 * T)
        result = run_sweep(paper_numeric, scenario, "tau_c", values, progress=False, compile=False)
        return result.column("phi_end"), scenario

    reference, _ = phi_end("rk6", 3200)
    ends = {n: phi_end("kutta3", n) for n in (800, 1600)}
    march = sweep_march(paper_numeric, ends[800][1], "tau_c", {v: gait for v in values}, T, False)
    assert march.lanes == LANES and march.table is not None
    ratios = np.abs(ends[800][0] - reference) / np.abs(ends[1600][0] - reference)
    np.testing.assert_allclose(ratios, 2**kutta3.order, rtol=0.06)
    for value, swept in zip(values, ends[800][0]):  # each row is simulate's run of that value
        scenario = ends[800][1].replace(tau_c=value)
        alone = simulate(paper_numeric, gait, scenario.build_environment(paper_numeric), 3 * T,
                         T / 800, "kutta3", samples="end").phi[-1]
        assert swept == pytest.approx(alone, abs=1e-12)


def test_the_fit_integrates_with_the_new_scheme_at_its_order(kutta3, paper_numeric, paper_run):
    gait, environment, T = paper_run
    run = simulate(paper_numeric, gait, environment, 3 * T, 0.01, "rk4", output_dt=T / 32)
    recorded = as_recording(paper_numeric, run)  # its shape is the fit's input
    spacing = np.diff(recorded.t).max()

    def phi(method, substeps):
        model = RecordingModel(paper_numeric, recorded, spacing / substeps, method=method)
        assert model.substeps == substeps
        return model.phi()

    reference = phi("rk6", 100)
    errors = [np.abs(phi("kutta3", m) - reference).max() for m in (25, 50)]
    assert errors[0] / errors[1] == pytest.approx(2**kutta3.order, rel=0.06)
    with pytest.raises(IdentificationError, match="unknown integration method 'rk5'"):
        RecordingModel(paper_numeric, recorded, T / 32, method="rk5")


def test_the_step_check_applies_the_registered_limit(kutta3, paper_numeric, monkeypatch):
    scenario = Scenario(tau_c=0.5)  # a steep friction law: a fast rate (1/s)
    gait, environment = scenario.build_gait(paper_numeric.layout), scenario.build_environment(paper_numeric)
    rate = fastest_rate(paper_numeric, gait, environment)
    edge = _first_unstable(*kutta3.tableau) / rate  # s: the step at which Kutta3 turns unstable
    step_warnings(paper_numeric, gait, environment, 0.999 * edge, "kutta3", rate)  # accepted
    with pytest.raises(SimulationError, match=r"stability limit of kutta3 .* > 2\.5127"):
        step_warnings(paper_numeric, gait, environment, 1.001 * edge, "kutta3", rate)
    with pytest.raises(SimulationError, match="stability limit of kutta3"):
        simulate(paper_numeric, gait, environment, 30.0, 1.001 * edge, "kutta3")
    monkeypatch.setattr(kutta3, "stability_limit", 1.0)  # the check reads the registry
    with pytest.raises(SimulationError, match=r"> 1\.0;"):
        step_warnings(paper_numeric, gait, environment, 0.5 * edge, "kutta3", rate)


def test_an_unknown_scheme_is_an_error_everywhere(paper_numeric, paper_run, capsys):
    gait, environment, T = paper_run
    known = "the method must be one of euler, rk4, rk6, adaptive"
    with pytest.raises(SchemeError, match=f"^unknown integration method 'rk5': {known}$"):
        fixed_step(lambda x, f: x, 1.0, 0.1, "rk5")
    with pytest.raises(SchemeError, match="adaptive takes no fixed steps"):
        fixed_step(lambda x, f: x, 1.0, 0.1, "adaptive")
    with pytest.raises(SimulationError, match=known):
        simulate(paper_numeric, gait, environment, 10.0, 0.01, "rk5")
    with pytest.raises(SchemeError, match=known):
        Scenario(method="rk5")  # no silent default step either
    with pytest.raises(SchemeError, match=known):
        periodic_orbit(paper_numeric, gait, environment, method="rk5", dt=DEFAULT_DT)
    with pytest.raises(SweepError, match="fixed-step method"):
        run_sweep(paper_numeric, Scenario(method="adaptive"), "tau_c", [1e-3], progress=False)
    for verb in ("simulate", "steady"):
        assert main([verb, "paper2022", "--method", "rk5"]) == 2
        assert "invalid choice: 'rk5'" in capsys.readouterr().err
    with registered(Kutta3):
        assert scheme("kutta3").order == 3
    with pytest.raises(SchemeError, match="unknown integration method 'kutta3'"):
        scheme("kutta3")  # gone once unregistered


def test_a_scheme_that_does_not_describe_itself_is_refused():
    class Twice(Kutta3):
        pass

    class Lopsided(Scheme):
        name, order, stability_limit, description = "lopsided", 2, 2.0, "a bad tableau"
        tableau = exact_tableau(("0", "1"), (("1",), ()), ("1/2", "1/2"))

    class Silent(Scheme):
        name, order, stability_limit = "silent", 2, 2.0

    class Stepless(Scheme):
        name, order, stability_limit, description = "stepless", 2, 2.0, "no tableau, no step"

    with registered(Kutta3):
        with pytest.raises(SchemeError, match="'kutta3' is already registered"):
            register(Twice)
    for cls, message in ((Lopsided, "row i of length i"), (Silent, "description must be one line"),
                         (Stepless, "give a tableau or write out step")):
        with pytest.raises(SchemeError, match=message):
            register(cls)
        assert cls.name not in SCHEMES


def test_the_default_step_is_written_once():
    """DEFAULT_DT is RK4's default and the Scenario's, and the verbs' defaults name it."""
    import inspect

    from curvedswim.orbits.period_map import period_map
    from curvedswim.viz.animate import animate, prepare

    assert scheme("rk4").default_dt == DEFAULT_DT == Scenario().dt == 0.01
    assert Scenario(method="euler").dt == 3.1e-4 and Scenario(method="rk6").dt == 0.1
    for function in (period_map, periodic_orbit, prepare, animate):
        assert inspect.signature(function).parameters["dt"].default is DEFAULT_DT


def test_an_orbit_asked_of_an_adaptive_scheme_marches_the_registrys_default():
    """The stand-in for an adaptive scheme in a period map is the registry's default, in one
    place (it was a literal 'rk4', written twice); an unknown name is refused there too."""
    from curvedswim.dynamics.schemes import DEFAULT_SCHEME, SchemeError, fixed_step_method

    assert fixed_step_method("adaptive") == DEFAULT_SCHEME
    assert fixed_step_method("rk6") == "rk6"
    with pytest.raises(SchemeError, match="bogus"):
        fixed_step_method("bogus")


def test_optimize_refuses_an_adaptive_or_unknown_scheme_before_any_work():
    """A review found GaitProblem.scheme unchecked: 'adaptive' failed deep inside the NLP."""
    from curvedswim import load_layout
    from curvedswim.optimal import GaitProblem, OptimizationError

    for name, words in (("adaptive", "march fixed steps"), ("bogus", "bogus")):
        with pytest.raises(OptimizationError, match=words):
            GaitProblem(scheme=name).validate(load_layout("paper2022"))
