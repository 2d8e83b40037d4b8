"""Hostile but fair input to the command line: impossible sizes, numbers that should not pass
quietly, outputs that would clobber, and interruptions.  Each answer is one line on stderr
and exit status 2 (130 on Ctrl-C), decided before the work starts where it can be.

The sibling files cover the rest of the trust issue: test_hostile_expressions.py (layouts
that try to run code), test_hostile_files.py (writes and the compile cache),
test_hostile_sweep.py (resume by content, the lock) and test_hostile_theory_optimal.py.
"""

from __future__ import annotations

import json
import math
import time
from importlib import resources

import numpy as np
import pytest

from curvedswim import ShapeDynamics, load_layout
from curvedswim.cli import main
from curvedswim.model.numeric import NumericModel
from curvedswim.scenario import Scenario
from curvedswim.dynamics.simulate import SimulationError, fastest_rate, simulate

QUICK = ["--method", "rk4", "--dt", "0.01", "--t-end", "30"]


def refused(capsys, arguments, *needles, seconds=20.0):
    """Run the CLI; it must exit 2 within ``seconds`` with one line naming every needle."""
    start = time.perf_counter()
    status = main(arguments)
    elapsed = time.perf_counter() - start
    captured = capsys.readouterr()
    assert status == 2, (status, captured.err)
    lines = captured.err.strip().splitlines()
    assert lines[-1].startswith("curvedswim: error: "), captured.err
    assert "Traceback" not in captured.err
    for needle in needles:
        assert needle in lines[-1], (needle, lines[-1])
    assert elapsed < seconds, f"refused only after {elapsed:.1f} s"
    return lines[-1]


def simulate_json(capsys, *arguments) -> dict:
    assert main(["simulate", "paper2022", *arguments, "--json"]) == 0
    return json.loads(capsys.readouterr().out, parse_constant=lambda name: pytest.fail(f"{name} is not JSON"))


@pytest.fixture(scope="module")
def paper_numeric():
    return NumericModel(ShapeDynamics(load_layout("paper2022")))


# -- item 9: impossible sizes are refused before the work -------------------------------------


@pytest.mark.parametrize("arguments, needle", [
    (["--dt", "1e-12"], "1e+15 steps"),
    (["--t-end", "1e12", "--method", "rk4", "--dt", "0.01"], "1e+14 steps"),
])
def test_runs_beyond_the_step_limit_are_refused_at_once(capsys, arguments, needle):
    message = refused(capsys, ["simulate", "paper2022", *arguments], needle, "CURVEDSWIM_MAX_STEPS", seconds=5)
    assert "limit of 1e+09" in message


def test_the_step_limit_can_be_lifted(monkeypatch, capsys):
    monkeypatch.setenv("CURVEDSWIM_MAX_STEPS", "100")
    refused(capsys, ["simulate", "paper2022", *QUICK], "3e+03 steps", "limit of 100")
    monkeypatch.setenv("CURVEDSWIM_MAX_STEPS", "3000")
    assert main(["simulate", "paper2022", *QUICK]) == 0


def test_an_animation_of_a_million_cycles_is_refused(tmp_path, capsys):
    refused(capsys, ["animate", "paper2022", "--cycles", "1000000", "--out", str(tmp_path / "a.gif")],
            "1e+06 cycles", "CURVEDSWIM_MAX_CYCLES", seconds=5)
    assert not (tmp_path / "a.gif").exists()


# -- item 10: tracebacks become one line ------------------------------------------------------


def test_a_layout_name_with_hyphen_space_and_accents_runs(tmp_path, capsys):
    text = resources.files("curvedswim").joinpath("layouts/paper2022.toml").read_text()
    first, rest = text.split("\n", 1)
    assert first.startswith("name = ")
    path = tmp_path / "robot.toml"
    path.write_text('name = "my-robot ünï"\n' + rest)
    assert main(["simulate", str(path), *QUICK, "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["layout"] == "my-robot ünï"
    assert math.isfinite(result["phi_end"])


def test_a_trajectory_that_overflows_is_refused(paper_numeric):
    scenario = Scenario(method="rk4", dt=0.01)
    gait, environment = scenario.build_gait(paper_numeric.layout), scenario.build_environment(paper_numeric)
    with pytest.raises(SimulationError, match="stopped being finite"):
        simulate(paper_numeric, gait, environment, 30.0, 0.01, "rk4", L0=1e308)


def test_an_output_that_is_a_folder_is_refused_before_the_run(tmp_path, capsys):
    refused(capsys, ["simulate", "paper2022", *QUICK, "--csv", str(tmp_path)], "--csv", "folder", seconds=3)


def test_a_plot_suffix_matplotlib_cannot_write_is_refused_before_the_run(tmp_path, capsys, monkeypatch):
    import curvedswim.dynamics.simulate

    def must_not_run(*arguments, **options):
        raise AssertionError("the run started before the bad --plot was noticed")

    monkeypatch.setattr(curvedswim.dynamics.simulate, "simulate", must_not_run)
    refused(capsys, ["simulate", "paper2022", *QUICK, "--plot", str(tmp_path / "a.xyz")], "--plot", ".xyz")
    refused(capsys, ["optimize", "paper2022", "--plot", str(tmp_path / "a.xyz")], "--plot", ".xyz")


def test_ctrl_c_outside_a_sweep_exits_130(capsys, monkeypatch):
    import curvedswim.dynamics.simulate

    def interrupted(*arguments, **options):
        raise KeyboardInterrupt

    monkeypatch.setattr(curvedswim.dynamics.simulate, "simulate", interrupted)
    assert main(["simulate", "paper2022", *QUICK]) == 130
    captured = capsys.readouterr()
    assert "interrupted" in captured.err and "Traceback" not in captured.err


# -- item 3: two outputs to one path ----------------------------------------------------------


def test_two_outputs_to_one_file_are_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    refused(capsys, ["simulate", "paper2022", *QUICK, "--csv", "x", "--npz", "./x"], "--csv and --npz", seconds=3)
    assert not (tmp_path / "x").exists()


# -- item 11: numbers that should not pass quietly ----------------------------------------------


@pytest.mark.parametrize("arguments, needles", [
    (["--period", "1e-9", "--t-end", "10"], ("does not resolve", "period")),
    (["--dt", "5", "--method", "rk4"], ("does not resolve", "2.15 steps per period")),
    (["--tau-c", "1e300", *QUICK], ("stability limit of rk4",)),
    (["--phi0", "1e300", *QUICK], ("phi0",)),
])
def test_numbers_that_cannot_give_a_meaningful_run_are_refused(capsys, arguments, needles):
    refused(capsys, ["simulate", "paper2022", *arguments], *needles, seconds=10)


def test_the_stability_limit_is_where_rk4_really_fails(paper_numeric, monkeypatch):
    """Against a second computation: below the limit a step of 0.01 s agrees with one of
    0.001 s; just above it the sign of phi flips.  (tau_C is raised to move the body's
    fastest rate, (2/pi) tau_C / (v_s I_min), across 2.785 / dt.)"""
    import curvedswim.dynamics.simulate as module
    from curvedswim.dynamics.schemes import scheme

    monkeypatch.setattr(module, "step_warnings", lambda *arguments: [])  # run past the guard
    results = {}
    for tau_c in (0.5, 0.8):
        scenario = Scenario(tau_c=tau_c)
        gait, environment = scenario.build_gait(paper_numeric.layout), scenario.build_environment(paper_numeric)
        rate = fastest_rate(paper_numeric, gait, environment)
        shape = np.atleast_2d(gait(np.linspace(0, gait.period, 257))[0])
        inertia = float(np.min(np.asarray(paper_numeric.inertia_zz(shape))))
        assert rate == pytest.approx(tau_c * 2 / math.pi / 0.01 / inertia, rel=1e-9)  # the atan law's slope at 0
        coarse, fine = (simulate(paper_numeric, gait, environment, 100.0, dt, "rk4").phi[-1] for dt in (0.01, 0.001))
        results[tau_c] = (rate * 0.01, coarse, fine)
    below, above = results[0.5], results[0.8]
    assert below[0] < scheme("rk4").stability_limit < above[0]
    assert below[1] == pytest.approx(below[2], rel=0.03)
    assert np.sign(above[1]) != np.sign(above[2])


def test_a_coarse_step_is_warned_about(capsys):
    result = simulate_json(capsys, "--method", "rk4", "--dt", "1", "--t-end", "200")
    assert any("10.7 steps per period" in warning for warning in result["warnings"])
    assert any("fastest rate" in warning for warning in result["warnings"])
    quiet = simulate_json(capsys, *QUICK)
    assert not any("coarse" in warning for warning in quiet["warnings"])


def test_simulate_json_is_strict_json(capsys):
    """A run shorter than a period has no steady state: null, not the invalid NaN."""
    result = simulate_json(capsys, "--method", "rk4", "--dt", "0.01", "--t-end", "5")
    assert result["phi_ss"] is None and result["L_ss"] is None


def test_negative_sweep_values_need_no_equals_sign(tmp_path, capsys):
    out = tmp_path / "sweep.csv"
    assert main(["sweep", "paper2022", "--parameter", "phi0", "--values", "-0.001,0.001", "--t-end", "22",
                 "--out", str(out), "--no-progress", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert [float(row["value"]) for row in rows] == [-0.001, 0.001]


@pytest.mark.parametrize("layout, arguments, needle", [
    ("three_arms", ["--amplitude-v", "0.2"], "--amplitude-v does not apply"),
    ("paper2022", ["--gait", "null", "--phase-offset-deg", "30"], "--phase-offset-deg does not apply"),
])
def test_gait_flags_the_gait_does_not_use_are_refused(capsys, layout, arguments, needle):
    refused(capsys, ["simulate", layout, *arguments, *QUICK], needle, seconds=10)


def test_a_recording_outside_the_layout_is_not_fitted(tmp_path, capsys):
    t = np.linspace(0, 20, 201)
    rows = ["t,theta_h,theta_v,phi"] + [f"{x},{5.0},{0.35},{0.0}" for x in t]
    path = tmp_path / "recording.csv"
    path.write_text("\n".join(rows) + "\n")
    for mode in ("--decay", "--fit", "--envelope"):
        refused(capsys, ["identify", "paper2022", mode, str(path)], "theta_h = 5", "outside the layout's range")


def test_a_sweep_refuses_an_unstable_value_and_a_bad_plot_before_running(tmp_path, capsys):
    out = tmp_path / "sweep.csv"
    refused(capsys, ["sweep", "paper2022", "--parameter", "tau_c", "--values", "0.001,1.0", "--t-end", "30",
                     "--out", str(out)], "tau_c = 1", "stability limit")
    refused(capsys, ["sweep", "paper2022", "--parameter", "tau_c", "--values", "0.001,0.002", "--t-end", "30",
                     "--out", str(out), "--plot", str(tmp_path / "a.xyz")], "--plot", ".xyz", seconds=3)
    assert not out.exists()


def test_a_run_records_the_content_it_came_from(tmp_path, capsys):
    """Item 2 for simulate: the JSON and the NPZ name the layout's and the gait's content, so a
    copied layout file with one changed mass is told apart from the shipped one."""
    text = resources.files("curvedswim").joinpath("layouts/paper2022.toml").read_text()
    assert "m_h = 0.116" in text
    copy = tmp_path / "paper2022.toml"
    copy.write_text(text.replace("m_h = 0.116", "m_h = 0.117"))
    shipped = simulate_json(capsys, *QUICK, "--npz", str(tmp_path / "run.npz"))
    assert main(["simulate", str(copy), *QUICK, "--json"]) == 0
    edited = json.loads(capsys.readouterr().out)
    assert shipped["layout"] == edited["layout"] == "paper2022"
    assert shipped["layout_hash"] == load_layout("paper2022").content_hash != edited["layout_hash"]
    assert shipped["gait_hash"] == edited["gait_hash"]
    settings = str(np.load(tmp_path / "run.npz")["settings"])
    assert shipped["layout_hash"] in settings and shipped["gait_hash"] in settings


def test_a_layout_name_cannot_write_outside_the_output_folder(tmp_path, capsys):
    """Item 3: the name is free text; the generated files' names are made plain."""
    text = resources.files("curvedswim").joinpath("layouts/paper2022.toml").read_text()
    path = tmp_path / "evil.toml"
    path.write_text('name = "../../escaped"\n' + text.split("\n", 1)[1])
    out = tmp_path / "a" / "b"
    assert main(["derive", str(path), "--write", "--out", str(out)]) == 0
    written = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file() and p != path)
    assert written and all(p.parts[:2] == ("a", "b") and len(p.parts) == 3 for p in written), written
    assert not any("escaped" in str(p) for p in tmp_path.parent.glob("*escaped*"))
