"""Reorientation of free swimmers (optimal/reorient.py): the free paper robot against the
rotation_z reach objective, a tilted target on three_tracks_free re-simulated (and replayed
from its CSV by the command line), the effort cost, and the targets and requests refused."""

import json
import math

import numpy as np
import pytest

from curvedswim.cli import main
from curvedswim.optimal import GaitProblem, OptimizationError, optimize
from curvedswim.optimal.objectives import force_free_displacement
from curvedswim.optimal.reorient import ReorientationError, reorient
from curvedswim.optimal.transcriptions import ShapePath
from curvedswim.paper import PAPER_PERIOD
from curvedswim.swimmer import Swimmer

MOTORS = {"v_max": 0.3, "a_max": 0.3}  # rad/s, rad/s^2: the limits of test_optimal's reach
TARGET_Z = 0.05  # rad


@pytest.fixture(scope="module")
def reach():
    """The rotation_z reach optimum on paper2022: phi = 0.05 rad from rest to rest, the
    starting shape free, N = 100."""
    numeric = Swimmer.from_layout("paper2022").numeric
    return optimize(numeric, GaitProblem(objective="reach", target=TARGET_Z, intervals=100, **MOTORS))


@pytest.fixture(scope="module")
def free_from_reach(reach):
    """paper2022_free turned by (0, 0, 0.05) rad, started from reach's optimum."""
    return reorient("paper2022_free", (0, 0, TARGET_Z), start="free", guess=reach, **MOTORS)


def test_free_paper_robot_turns_about_z_in_the_reach_minimum_time(reach, free_from_reach):
    # the two NLPs share the double integrator, the box (less the same margin), the limits and
    # N = 100; they differ only in how the turn is integrated (reach: phi by 3 Gauss points
    # of -A.s_dot / I per interval; reorient: the quaternion by 2 RKMK4 steps per interval),
    # which moves the optimum by ~1e-8 relative (measured 9.8e-9); so from reach's optimum
    # reorient stays on it: the same minimum time and the same path
    assert Swimmer.from_layout("paper2022_free").summary()["decoupled_z"]
    free = free_from_reach
    assert free.ipopt_status == "Solve_Succeeded"
    assert free.period == pytest.approx(reach.period, rel=1e-6)
    np.testing.assert_allclose(free.s, reach.s, atol=1e-5)  # measured 3e-7 rad
    # symmetric about the equator: a turn about z only, to rounding, in the re-simulation too
    assert np.abs(free.resimulated_rotation[:2]).max() < 1e-12
    assert free.resimulated_rotation[2] == pytest.approx(TARGET_Z, abs=1e-8)
    assert free.mismatch < 1e-8  # measured 2e-9 rad


def test_free_paper_robot_from_its_own_plan_is_a_reach_path(reach):
    # started from its own plan (loops through the box's centre) IPOPT finds another local
    # optimum of minimum time (measured 18.830 s, 0.54 % above reach's 18.729 s; the same
    # discretisation at N = 200 moves reach itself by 0.5 %): within a few per cent, and
    # exactly a reach path: the rotation_z model's own quadrature of its phi is the target
    free = reorient("paper2022_free", (0, 0, TARGET_Z), start="free", **MOTORS)
    assert reach.period * (1 - 1e-6) <= free.period * (1 + 1e-6) <= 1.03 * reach.period
    numeric = Swimmer.from_layout("paper2022").numeric
    path = ShapePath.of(free.s, free.s_dot, free.s_ddot, free.period / free.intervals)
    assert float(force_free_displacement(numeric, path)) == pytest.approx(TARGET_Z, abs=1e-7)
    assert np.abs(free.s_dot[:, [0, -1]]).max() < 1e-9  # from rest to rest
    np.testing.assert_allclose(free.s[:, -1], free.s[:, 0], atol=1e-9)


def test_three_tracks_reach_a_tilted_target_in_the_resimulation(tmp_path, capsys):
    target = np.array([0.02, -0.015, 0.03])
    result = reorient("three_tracks_free", target, intervals=80, **MOTORS)
    assert result.mismatch < 1e-6  # measured 5.8e-8 rad (2.8e-7 at N = 60, 2.9e-8 at 100)
    np.testing.assert_allclose(result.resimulated_rotation, target, atol=1e-6)
    layout = Swimmer.from_layout("three_tracks_free").layout
    np.testing.assert_allclose(result.s[:, [0, -1]], 0.0, atol=1e-9)  # the box's centre
    assert np.abs(result.s_dot[:, [0, -1]]).max() < 1e-9
    assert np.all(result.s >= layout.lower[:, None]) and np.all(result.s <= layout.upper[:, None])
    # IPOPT relaxes inequalities by 1e-8 of their bound (bound_relax_factor)
    assert np.abs(result.s_dot).max() <= 0.3 + 1e-8 and np.abs(result.s_ddot).max() <= 0.3 + 1e-8
    np.testing.assert_allclose(np.linalg.norm(result.quaternion, axis=1), 1.0, atol=1e-12)
    summary = json.loads(json.dumps(result.summary()))
    assert summary["objective"] == "reorient" and summary["cost"] == "time"
    assert summary["target_rotation"] == pytest.approx(target.tolist())
    assert summary["period"] == result.period and summary["ipopt_status"] == "Solve_Succeeded"
    assert len(summary["times"]) == len(summary["values"]["theta_3"]) == 81
    # the CSV replays through the command line to the same orientation
    csv = tmp_path / "reorient.csv"
    result.to_csv(csv)
    assert csv.read_text().splitlines()[0] == "t,theta_1,theta_2,theta_3"
    argv = ["simulate", "three_tracks_free", "--gait", f"file:{csv}", "--t-end", repr(result.period)]
    assert main(argv + ["--method", "rk4", "--dt", "0.01", "--json"]) == 0
    replay = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(replay["rotation_end"], target, atol=1e-6)


def test_effort_optimum_reaches_the_target_with_less_effort(free_from_reach):
    # the time optimum played at half speed takes twice as long with 1/8 of the effort
    # (int |s_ddot|^2 dt scales as 1 / time^3; the turn is geometric, the same): a path the
    # effort problem over that duration may take, so its optimum needs at most as much
    fast = free_from_reach
    slow = reorient("paper2022_free", (0, 0, TARGET_Z), cost="effort", period=2 * fast.period,
                    start="free", **MOTORS)
    assert slow.period == 2 * fast.period and slow.summary()["cost"] == "effort"
    assert slow.mismatch < 1e-6
    assert slow.effort <= fast.effort / 8 * (1 + 1e-6)  # measured 0.2327 against 0.2751
    assert np.abs(slow.s_dot).max() <= 0.3 + 1e-8 and np.abs(slow.s_ddot).max() <= 0.3 + 1e-8


def test_a_tolerance_on_the_log_map_is_used_up_and_honoured(free_from_reach):
    # |log(R_target^T R(T))| <= 1e-4 rad: minimum time spends the whole tolerance (the end
    # condition is active) and the re-simulation ends as far from the target, no further
    loose = reorient("paper2022_free", (0, 0, TARGET_Z), start="free", tolerance=1e-4,
                     guess=free_from_reach, **MOTORS)
    assert loose.summary()["nlp_mismatch"] == pytest.approx(1e-4, rel=1e-6)
    assert loose.mismatch <= 1e-4 + 1e-8
    assert loose.period < free_from_reach.period  # 1e-4 rad less to turn


def test_effort_optimum_of_a_tilted_target_over_the_default_duration():
    # no motor limits (three_tracks_free has none): over the default 3 paper periods
    result = reorient("three_tracks_free", (0.02, -0.015, 0.03), cost="effort", intervals=60)
    assert result.period == pytest.approx(3 * PAPER_PERIOD)
    np.testing.assert_allclose(result.resimulated_rotation, (0.02, -0.015, 0.03), atol=1e-6)
    assert result.summary()["v_max"] == [None, None, None]


ZERO_CURVATURE = """name = "{name}"
motion = "so3"
[surface]
kind = "sphere"
radius = 0.5
[parameters]
m = 0.1
m_ring = 0.4
{shape}
[[body]]
name = "ring"
inertia = [["m_ring * R**2 / 2", "0", "0"], ["0", "m_ring * R**2 / 2", "0"], ["0", "0", "m_ring * R**2"]]
mass = "m_ring"
"""


def write_layout(tmp_path, name, shape):
    path = tmp_path / f"{name}.toml"
    path.write_text(ZERO_CURVATURE.format(name=name, shape=shape))
    return path


def test_unreachable_targets_are_refused(tmp_path):
    # two masses sliding along the equator: I_zz and the momentum map are constant, so
    # A = (0, 0, -m R^2 / I_zz) per variable is exact (alpha = -m R^2 (s_1 + s_2) / I_zz)
    equator = "\n".join(
        f'[shape.s_{j}]\nmin = -0.5\nmax = 0.5\n[[mass]]\nname = "m_{j}"\nmass = "m"\n'
        f'longitude = "s_{j} + {2 * j}"\nlatitude = "0"' for j in (1, 2))
    with pytest.raises(ReorientationError, match="curvature is zero over the box"):
        reorient(write_layout(tmp_path, "equator_pair", equator), (0, 0, 0.01), **MOTORS)
    meridian = ('[shape.s]\nmin = -0.5\nmax = 0.5\n[[mass]]\nname = "m_1"\nmass = "m"\n'
                'longitude = "0"\nlatitude = "s"')
    with pytest.raises(ReorientationError, match="one shape variable encloses no area"):
        reorient(write_layout(tmp_path, "one_mass", meridian), (0.01, 0, 0), **MOTORS)
    # the paper robot turns about z only: any part about x or y is out of reach
    with pytest.raises(ReorientationError, match=r"can only turn about \(0, 0, [-]?1\)"):
        reorient("paper2022_free", (0.01, 0, 0.05), **MOTORS)


def test_requests_reorient_cannot_take_are_refused():
    with pytest.raises(OptimizationError, match="reorient is for free"):
        reorient("paper2022", (0, 0, 0.05), **MOTORS)
    with pytest.raises(ReorientationError, match="minimum time needs a speed or acceleration"):
        reorient("three_tracks_free", (0.02, 0, 0))  # the layout gives no motor limits
    for target in ((0, 0, 0), (0, 0, 4.0), (0, math.nan, 0.1), "z", (0.1, 0.1)):
        with pytest.raises(ReorientationError, match="target_rotation must be a rotation vector"):
            reorient("paper2022_free", target, **MOTORS)
    for options, words in (({"cost": "energy"}, "cost must be"), ({"intervals": 4}, "intervals"),
                           ({"v_max": (0.3, -1)}, "v_max must be"), ({"start": (0, 0.9)}, "start"),
                           ({"period": -1.0}, "period"), ({"tolerance": 0.1}, "tolerance")):
        with pytest.raises(ReorientationError, match=words):
            reorient("paper2022_free", (0, 0, 0.05), **{**MOTORS, **options})


def test_an_ipopt_failure_is_reported_with_its_status():
    # 4 s is far too short to turn 0.05 rad at these limits; stopped after 5 iterations
    with pytest.raises(ReorientationError, match="IPOPT did not solve .* Maximum_Iterations_Exceeded"):
        reorient("paper2022_free", (0, 0, 0.05), cost="effort", period=4.0, max_iterations=5, **MOTORS)
