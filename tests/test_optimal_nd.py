"""Gait design for every layout: loops of more than two shape variables and per-motor limits.

Each optimum is checked against a computation that shares nothing with the optimiser: the
two-variable optimum of an equivalent layout, the simulation engine, a closed-form curvature
integrated by scipy, winding numbers counted here by summing angles, and the saved gait
sampled densely (what a robot would play)."""

import json
import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import quad

from curvedswim import ShapeDynamics, load_layout
from curvedswim.cli import main
from curvedswim.gaits import load_gait
from curvedswim.model.numeric import NumericModel
from curvedswim.optimal import GaitProblem, OptimizationError, optimize

PAPER_MOTORS = {"v_max": 0.3, "a_max": 0.3}
LAYOUTS = Path(__file__).resolve().parents[1] / "src" / "curvedswim" / "layouts"
PER_MOTOR = {"v_max": {"theta_h": 0.3, "theta_v": 0.2}, "a_max": {"theta_h": 0.3, "theta_v": 0.15}}


def paper_text(**replacements) -> str:
    text = (LAYOUTS / "paper2022.toml").read_text()
    for old, new in replacements.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


def numeric_of(path) -> NumericModel:
    return NumericModel(ShapeDynamics(load_layout(path)))


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("layouts")


@pytest.fixture(scope="module")
def paper_numeric():
    return numeric_of("paper2022")


@pytest.fixture(scope="module")
def extra_numeric(folder):
    """paper2022 with a third shape variable that no mass uses: A_extra = 0, F_i,extra = 0."""
    path = folder / "paper2022_extra.toml"
    path.write_text(paper_text(**{
        'name = "paper2022"': 'name = "paper2022_extra"',
        "[[mass]]\nname = \"vertical_north\"": "[shape.extra]\nmin = -0.3\nmax = 0.3\n\n"
                                               "[[mass]]\nname = \"vertical_north\"",
    }))
    return numeric_of(path)


def winding_about(p, point) -> float:
    """The winding number of the closed curve p (2, M) about ``point``, by summing its angle."""
    angles = np.unwrap(np.arctan2(p[1] - point[1], p[0] - point[0]))
    angles = np.append(angles, angles[-1] + np.angle(np.exp(1j * (angles[0] - angles[-1]))))
    return (angles[-1] - angles[0]) / (2 * math.pi)


def most_turns(p, resolution=41) -> int:
    """The largest |winding number| of the closed curve p about the points of a grid over it,
    the points closer to the curve than its largest step left out."""
    low, high = p.min(axis=1), p.max(axis=1)
    if np.any(high - low < 1e-9):
        return 0
    step = np.max(np.hypot(*np.diff(np.hstack([p, p[:, :1]]), axis=1)))
    best = 0
    for x in np.linspace(low[0], high[0], resolution)[1:-1]:
        for y in np.linspace(low[1], high[1], resolution)[1:-1]:
            if np.min(np.hypot(p[0] - x, p[1] - y)) > step:
                best = max(best, round(abs(winding_about(p, (x, y)))))
    return best


# -- a third, uncoupled variable -------------------------------------------------------------------


def test_the_uncoupled_variable_couples_nothing(extra_numeric):
    # independently of the SymPy model: A from the CasADi connection, F by CasADi's derivatives
    s = ca.SX.sym("s", 3)
    omega = -extra_numeric.connection(s) / extra_numeric.inertia_zz(s)
    J = ca.Function("J", [s], [ca.jacobian(omega, s)])
    for point in np.random.default_rng(1).uniform([-0.35, 0.0, -0.3], [0.35, 0.7, 0.3], (20, 3)):
        assert float(extra_numeric.connection(point)[2]) == 0.0
        F = np.array(J(point)).T - np.array(J(point))
        assert np.all(F[:, 2] == 0) and F[0, 1] != 0


def test_a_third_uncoupled_variable_changes_nothing(paper_numeric, extra_numeric):
    two = optimize(paper_numeric, GaitProblem(direction=-1, **PAPER_MOTORS), resimulate=False)
    three = optimize(extra_numeric, GaitProblem(direction=-1, **PAPER_MOTORS), resimulate=False)
    assert three.ipopt_status == "Solve_Succeeded"
    assert three.displacement == pytest.approx(two.displacement, rel=1e-4, abs=1e-4)
    gait = three.gait()
    shape = gait(np.linspace(0, gait.period, 20000, endpoint=False))[0]
    assert np.max(np.abs(shape[2] - shape[2, 0])) < 1e-6  # the third motor stays still
    planes = three.projection_bounds["planes"]
    assert planes["theta_h,theta_v"]["positive"] == pytest.approx(two.stokes_bound, rel=1e-3)
    for key in ("theta_h,extra", "theta_v,extra"):
        assert (planes[key]["positive"], planes[key]["negative"], planes[key]["loop"]) == (0.0, 0.0, 0.0)
    assert three.winding["coordinate_planes"] == {"theta_h,theta_v": 1, "theta_h,extra": 0, "theta_v,extra": 0}


# -- three_arms: four shape variables ---------------------------------------------------------------


@pytest.fixture(scope="module")
def arms_numeric():
    return numeric_of("three_arms")


@pytest.fixture(scope="module")
def arms(arms_numeric):
    return optimize(arms_numeric, GaitProblem(**PAPER_MOTORS))


def test_three_arms_resimulates_to_its_prediction(arms):
    # the simulation engine on the saved gait (3 cycles, RK4 at T / 2000) against the NLP's
    # quadrature, relative (measured ~5e-9)
    assert arms.ipopt_status == "Solve_Succeeded"
    assert arms.resimulated["displacement_per_cycle"] == pytest.approx(arms.displacement, rel=1e-6)


def test_three_arms_equals_the_paper_robot_with_the_arms_lumped(folder, arms):
    # under one limit for all, the arms move as one (measured), so the loop is the paper robot's
    # with each vertical motor carrying the three arms' mass: an independent two-variable problem
    path = folder / "paper2022_lumped.toml"
    path.write_text(paper_text(**{"m_v = 0.116": "m_v = 0.174"}))
    lumped = optimize(numeric_of(path), GaitProblem(direction=int(np.sign(arms.displacement)), **PAPER_MOTORS),
                      resimulate=False)
    assert arms.displacement == pytest.approx(lumped.displacement, rel=1e-4)
    np.testing.assert_allclose(arms.s[1:] - arms.s[1], 0, atol=1e-6)


def test_three_arms_loop_turns_once(arms):
    _, shape = arms.samples(16)
    names = arms.names
    centre = np.array([arms.winding["centre"][name] for name in names])
    # the planes with curvature are (theta_h, theta_k); in each the loop goes once round the
    # constraint's centre, and no coordinate plane sees it go round any point twice
    assert set(arms.winding["constrained"]) == {f"theta_h,theta_{k}" for k in (1, 2, 3)}
    for k in (1, 2, 3):
        assert abs(winding_about(shape[[0, k]], centre[[0, k]])) == pytest.approx(1, abs=1e-9)
    for i in range(4):
        for j in range(i + 1, 4):
            counted = most_turns(shape[[i, j]])
            assert counted <= 1, (names[i], names[j], counted)
            assert arms.winding["coordinate_planes"][f"{names[i]},{names[j]}"] == counted


def test_without_the_winding_the_three_arms_go_round_three_times(arms_numeric):
    # loose motors, both from the same one-turn start: without the constraint the loop goes
    # round three times in each (theta_h, theta_k) plane (measured 0.0882 rad per cycle, 2.7 times
    # the planes' bound); with it, once, within the bound (measured 0.0294 rad)
    loose = {"v_max": 1.0, "a_max": 2.0, "period": 15.0}
    free = optimize(arms_numeric, GaitProblem(winding=False, **loose), resimulate=False)
    held = optimize(arms_numeric, GaitProblem(**loose), resimulate=False)
    bound = held.projection_bounds["bound"]
    assert abs(free.displacement) > 2 * bound
    assert most_turns(free.samples(8)[1][[0, 1]]) >= 2
    assert held.projection_bounds["holds"] and abs(held.displacement) <= bound
    assert all(most_turns(held.samples(8)[1][[0, k]]) == 1 for k in (1, 2, 3))
    with pytest.raises(OptimizationError, match="initial_turns = 2 with the winding constraint"):
        optimize(arms_numeric, GaitProblem(initial_turns=2, **loose))


def test_three_arms_planes_split_and_bound_the_displacement(arms, arms_numeric):
    report = arms.projection_bounds
    assert report["loop_sum"] == pytest.approx(arms.displacement, rel=1e-6)
    # F_h,k = 8 m_h m_v sin t_k cos t_k / (I / R^2)^2 is largest where the other arms sit at
    # 0.7 (I smallest): the plane's bound is 0.7 int_0^0.7 of it, by scipy
    m_h, m_v, m_track = 0.116, 0.058, 0.388
    rest = 2 * m_v * 2 * math.cos(0.7) ** 2

    def F(t):
        return 8 * m_h * m_v * math.sin(t) * math.cos(t) / (2 * m_h + m_track + 2 * m_v * math.cos(t) ** 2 + rest) ** 2

    expected = 0.7 * quad(F, 0.0, 0.7, epsabs=1e-14)[0]
    for k in (1, 2, 3):
        plane = report["planes"][f"theta_h,theta_{k}"]
        assert plane["positive"] == pytest.approx(expected, rel=1e-4) and plane["negative"] == 0.0
        assert plane["star_shaped"]
    assert report["holds"] and abs(arms.displacement) <= report["bound"]


# -- per-motor limits --------------------------------------------------------------------------------


def dense(gait, points=20000):
    _, s_dot, s_ddot = gait(np.linspace(0, gait.period, points, endpoint=False))
    return np.max(np.abs(s_dot), axis=1), np.max(np.abs(s_ddot), axis=1)


def test_per_motor_limits_bind_and_hold_along_the_saved_path(paper_numeric, tmp_path):
    result = optimize(paper_numeric, GaitProblem(saved_limits=True, **PER_MOTOR), resimulate=False)
    v_max = np.array(list(PER_MOTOR["v_max"].values()))
    a_max = np.array(list(PER_MOTOR["a_max"].values()))
    result.to_csv(tmp_path / "gait.csv")
    for gait in (result.gait(), load_gait(f"file:{tmp_path / 'gait.csv'}", paper_numeric.layout)):
        speed, acceleration = dense(gait)
        assert np.all(speed <= v_max * (1 + 1e-6)) and np.all(acceleration <= a_max * (1 + 1e-6))
        assert np.all(np.abs(speed - v_max) <= 1e-3), speed  # every limit is touched
        assert np.all(np.abs(acceleration - a_max) <= 1e-3), acceleration
    summary = result.summary()
    assert summary["v_max_per_motor"] == PER_MOTOR["v_max"] and summary["v_max"] == 0.3
    # the slower motor costs displacement against one limit of 0.3 for both
    assert abs(result.displacement) < abs(optimize(paper_numeric, GaitProblem(saved_limits=True, **PAPER_MOTORS),
                                                   resimulate=False).displacement)
    # without saved_limits only the nodes keep to them: the spline rings past a_max where s_ddot jumps
    nodes = optimize(paper_numeric, GaitProblem(**PER_MOTOR), resimulate=False)
    assert np.all(np.abs(nodes.s_dot).max(axis=1) <= v_max * (1 + 1e-7))
    assert np.any(dense(nodes.gait())[1] > a_max * 1.05)


def test_limits_name_the_layouts_variables(paper_numeric):
    for limits, words in (({"v_max": {"nosuch": 0.3}}, "nosuch, not a shape variable of paper2022"),
                          ({"a_max": (0.3, 0.3, 0.3)}, "2 numbers"),
                          ({"v_max": {"theta_h": -1.0}}, "v_max of theta_h must be positive")):
        with pytest.raises(OptimizationError, match=words):
            optimize(paper_numeric, GaitProblem(**limits))
    v_max, a_max = GaitProblem(v_max=[0.3, 0.2]).motor_limits(paper_numeric.layout)
    assert v_max.tolist() == [0.3, 0.2] and np.all(np.isinf(a_max))


def run_json(capsys, *arguments):
    assert main(["optimize", *map(str, arguments), "--intervals", "40", "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_the_layouts_motor_keys_are_the_defaults_and_flags_override_them(folder, capsys):
    path = folder / "paper2022_motors.toml"
    path.write_text(paper_text(**{
        "min = -0.35\nmax = 0.35": "min = -0.35\nmax = 0.35\nv_max = 0.3\na_max = 0.3",
        "min = 0.0\nmax = 0.7": "min = 0.0\nmax = 0.7\nv_max = 0.2\na_max = 0.15",
    }))
    layout = load_layout(path)
    assert GaitProblem(v_max=None, a_max=None).motor_limits(layout)[0].tolist() == [0.3, 0.2]
    own = run_json(capsys, path)
    assert own["v_max_per_motor"] == PER_MOTOR["v_max"] and own["a_max_per_motor"] == PER_MOTOR["a_max"]
    flagged = run_json(capsys, path, "--v-max", "0.25", "--a-max", "theta_v=0.1", "--saved-limits")
    assert flagged["v_max_per_motor"] == {"theta_h": 0.25, "theta_v": 0.25}
    assert flagged["a_max_per_motor"] == {"theta_h": 0.3, "theta_v": 0.1}  # the other keeps the layout's
    assert flagged["saved_limits"]["a_saved"]["theta_v"] <= 0.1 * (1 + 1e-6)


def test_the_cli_takes_limits_per_motor(capsys):
    result = run_json(capsys, "paper2022", "--v-max", "theta_h=0.3,theta_v=0.2", "--a-max", "0.3")
    assert result["v_max_per_motor"] == {"theta_h": 0.3, "theta_v": 0.2} and result["a_max"] == 0.3
    assert result["ipopt_status"] == "Solve_Succeeded" and result["resimulated"]["relative_gap"] < 1e-6
    # without --saved-limits the nodes keep to them and the spline rings a little past v_max
    assert 0.2 * (1 - 1e-3) <= result["saved_limits"]["v_saved"]["theta_v"] <= 0.2 * (1 + 1e-2)
    for arguments, words in ((["--v-max", "nosuch=0.3"], "'nosuch' is not a shape variable of paper2022"),
                             (["--a-max", "theta_h=0"], "--a-max theta_h must be positive"),
                             (["--v-max", "theta_h"], "--v-max must be a number or NAME=VALUE")):
        assert main(["optimize", "paper2022", *arguments]) == 2
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err, err
