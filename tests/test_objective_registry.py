"""An objective is one class: a new one defined and registered here runs through ``optimize``
(the API, both transcriptions, and the CLI's ``--objective NAME``), reaches ``--help``, brings its
own re-simulation and report, and is unregistered afterwards.

The objective is the mean squared shape speed, (1/T) int |s_dot|^2 dt (rad^2/s^2), under the
motor limit |s_ddot_j| <= a_max and a fixed period T.  Its optimum is known in closed form,
independently of the optimiser: each s_dot_j is periodic with zero mean (s_j is periodic) and
slope at most a_max, so it changes sign at least twice a period and |s_dot_j(t)| <= a_max times
the time to its nearest zero; with zero mean the two arcs between two zeros are equal, and the
largest mean of s_dot_j^2 is the triangle wave's, of peak a_max T / 4: (a_max T / 4)^2 / 3 per
motor, s_ddot_j = +-a_max throughout (bang-bang).  With N even that wave switches at nodes, so
the NLP's discrete path holds it exactly: its optimum is the closed form, not an approximation.
(A sinusoid of the same a_max reaches only 6 / pi^2 = 0.61 of it.)

Also here: an unknown objective is one line and exit 2 naming the registered ones (the API
raises UnknownObjectiveError); a class that does not describe itself is refused at
registration; ``--transcription`` picks the transcription and ``--method``, its old name, still
does with a one-line warning.
"""

import json
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

from curvedswim.cli import main
from curvedswim.optimal import GaitProblem, optimize
from curvedswim.optimal.objectives import (
    OBJECTIVES,
    Objective,
    Terms,
    UnknownObjectiveError,
    register_objective,
)
from curvedswim.optimal.transcriptions import METHODS
from curvedswim.swimmer import Swimmer

A_MAX = 0.03  # rad/s^2: the triangle wave's s_j spans a_max T^2 / 16 = 0.22 rad of the 0.7 rad box
INTERVALS = 40  # even: the bang-bang optimum switches at nodes


class MeanSquaredShapeSpeed(Objective):
    """(1/T) int |s_dot|^2 dt (rad^2/s^2) over the period (T fixed)."""

    name = "mean_squared_shape_speed"
    summary = "the mean of |s_dot|^2 over the period, rad^2/s^2 (a test's objective)"

    def terms(self, opti, path, T, displacement, direction):
        return Terms(path.integral(lambda s, v: ca.sum1(v**2)) / T)

    def report(self, result):
        return {"peak_acceleration": float(np.max(np.abs(result.s_ddot)))}

    def resimulate(self, result):
        """The force-free run, and the mean squared speed of the saved spline (what a
        simulation of the CSV would be driven by) at 20 000 points of one period."""
        resimulated = super().resimulate(result)
        gait = result.gait()
        times = np.linspace(0, gait.period, 20000, endpoint=False)
        _, speed, _ = gait(times)
        resimulated["mean_squared_shape_speed"] = float(np.mean(np.sum(speed**2, axis=0)))
        return resimulated

    @classmethod
    def claim(cls, result):
        simulated = result.resimulated["mean_squared_shape_speed"]
        return result.value, simulated, "the mean squared shape speed"


@pytest.fixture
def registered():
    register_objective(MeanSquaredShapeSpeed)
    try:
        yield MeanSquaredShapeSpeed
    finally:
        OBJECTIVES.unregister(MeanSquaredShapeSpeed.name)


@pytest.fixture(scope="module")
def numeric():
    return Swimmer.from_layout("paper2022").turning_model("optimize")


def closed_form(period: float, a_max: float = A_MAX, motors: int = 2) -> float:
    """The largest mean of |s_dot|^2 under |s_ddot_j| <= a_max (module docstring), rad^2/s^2."""
    return motors * (a_max * period / 4) ** 2 / 3


def mean_squared_speed(result) -> float:
    """(1/T) int |s_dot|^2 dt of the optimum's exact piecewise-linear s_dot, by NumPy: the
    integral of a square of a line over each interval, (a^2 + a b + b^2) h / 3."""
    start, end = result.s_dot[:, :-1], result.s_dot[:, 1:]
    return float(np.sum(start**2 + start * end + end**2) / 3 / result.s_ddot.shape[1])


@pytest.mark.parametrize("method", METHODS)
def test_a_registered_objective_reaches_its_closed_form_optimum(numeric, registered, method):
    problem = GaitProblem(objective=registered.name, a_max=A_MAX, intervals=INTERVALS, method=method)
    result = optimize(numeric, problem)
    assert result.problem.objective == registered.name and result.ipopt_status == "Solve_Succeeded"
    expected = closed_form(result.period)
    assert result.value == pytest.approx(expected, rel=1e-6)
    assert mean_squared_speed(result) == pytest.approx(expected, rel=1e-6)
    # bang-bang: every motor at its limit on every interval
    assert np.all(np.abs(result.s_ddot) > A_MAX * (1 - 1e-5))
    # its own report and its own re-simulation, checked by the agreement
    assert result.parts["peak_acceleration"] == pytest.approx(A_MAX, rel=1e-5)
    numbers = result.resimulated
    assert numbers["simulated"] == numbers["mean_squared_shape_speed"]
    assert numbers["mean_squared_shape_speed"] == pytest.approx(expected, rel=1e-2)
    assert numbers["relative_gap"] < 1e-2
    assert "displacement_per_cycle" in numbers  # the inherited force-free run


def test_a_registered_objective_runs_through_the_cli(registered, capsys):
    arguments = ["optimize", "paper2022", "--objective", registered.name, "--a-max", str(A_MAX),
                 "--intervals", str(INTERVALS), "--transcription", "collocation", "--json"]
    assert main(arguments) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["objective"] == registered.name
    assert summary["value"] == pytest.approx(closed_form(summary["period"]), rel=1e-6)
    assert summary["method"] == summary["transcription"] == "collocation"
    assert summary["environment"] is None  # force-free: no environment_settings
    assert summary["resimulated"]["relative_gap"] < 1e-2


def test_the_help_lists_the_registered_objectives(registered, capsys):
    with pytest.raises(SystemExit):
        main(["optimize", "--help"])
    text = "".join(capsys.readouterr().out.split())  # argparse wraps lines, and at hyphens too
    for name, kind in OBJECTIVES.items():
        assert "".join(f"{name}: {kind.summary}".split()) in text, name
    assert "mean_squared_shape_speed:themeanof|s_dot|^2" in text
    assert "reorient:" in text


def test_an_unknown_objective_is_one_line_naming_the_known(numeric, capsys):
    assert MeanSquaredShapeSpeed.name not in OBJECTIVES  # the fixture unregistered it
    assert main(["optimize", "paper2022", "--objective", MeanSquaredShapeSpeed.name]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("curvedswim: error: --objective: invalid choice 'mean_squared_shape_speed': the objective must be one of")
    assert "displacement, speed, plateau, dynamic, reach, reorient" in err
    with pytest.raises(UnknownObjectiveError, match="one of displacement, speed, plateau, dynamic, reach, not 'swim'"):
        optimize(numeric, GaitProblem(objective="swim"))


def test_an_objective_that_does_not_describe_itself_is_refused():
    class Nameless(MeanSquaredShapeSpeed):
        name = ""

    class NoSummary(MeanSquaredShapeSpeed):
        name = "no_summary"
        summary = ""

    class NoTerms(Objective):
        name = "no_terms"
        summary = "nothing"

    class OddWorld(MeanSquaredShapeSpeed):
        name = "odd_world"
        environment_settings = ("magnetism",)

    for kind, words in ((Nameless, "name"), (NoSummary, "summary"), (NoTerms, "terms"),
                        (OddWorld, "magnetism")):
        with pytest.raises(TypeError, match=words):
            register_objective(kind)
    with pytest.raises(TypeError, match="registered already"):
        register_objective(type("Again", (MeanSquaredShapeSpeed,), {"name": "displacement"}))
    assert tuple(OBJECTIVES) == ("displacement", "speed", "plateau", "dynamic", "reach")


def test_the_cli_names_the_transcriptions_the_optimiser_has():
    from curvedswim.cli.optimize import TRANSCRIPTIONS

    assert TRANSCRIPTIONS == METHODS


def test_the_old_method_flag_still_works_with_a_warning(registered, capsys):
    arguments = ["optimize", "paper2022", "--objective", registered.name, "--a-max", str(A_MAX),
                 "--intervals", str(INTERVALS), "--method", "collocation", "--json"]
    with pytest.warns(FutureWarning, match=r"--method collocation is deprecated.*--transcription collocation"):
        assert main(arguments) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["transcription"] == "collocation"
    assert summary["value"] == pytest.approx(closed_form(summary["period"]), rel=1e-6)
    with pytest.warns(FutureWarning):
        assert main(["optimize", "paper2022", "--transcription", "shooting", "--method", "collocation"]) == 2
    assert "disagree" in capsys.readouterr().err


def test_the_deprecation_is_one_line_on_stderr():
    # a run that stops at the validation (intervals < 8), after the warning: no solve needed
    done = subprocess.run([sys.executable, "-m", "curvedswim", "optimize", "paper2022", "--method", "collocation",
                           "--intervals", "3"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    lines = done.stderr.splitlines()
    assert lines[0] == ("curvedswim: warning: --method collocation is deprecated in optimize: it is "
                        "--transcription collocation (--method is the integrator elsewhere)")
    assert lines[1].startswith("curvedswim: error: intervals must be") and len(lines) == 2
