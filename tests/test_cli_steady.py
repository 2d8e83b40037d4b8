"""The `curvedswim steady` command (the periodic orbit of the period map) and the exact plateau
that `curvedswim theory` reports beside the averaged ones."""

import contextlib
import io
import json
import subprocess
import sys

import pytest

from curvedswim import Scenario
from curvedswim.cli import main
from curvedswim.paper import PAPER_PERIOD

CONTRACT = {
    "phi_ss": (float, type(None)),
    "L_ss": float,
    "drift_per_cycle": (float, type(None)),
    "floquet_moduli": list,
    "residual": float,
    "iterations": int,
    "how": str,
    "solve_s": float,
    "layout": str,
}


def run_json(capsys, *arguments):
    assert main([*arguments, "--json"]) == 0, capsys.readouterr().err
    return json.loads(capsys.readouterr().out)


@pytest.fixture(scope="module")
def paper_orbit():
    """steady paper2022 --json with the defaults (RK4, dt = 0.01 s), run once."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["steady", "paper2022", "--json"]) == 0
    return json.loads(out.getvalue())


def test_json_keys_and_types(paper_orbit):
    for key, kind in CONTRACT.items():
        assert isinstance(paper_orbit[key], kind), (key, paper_orbit[key])
    assert paper_orbit["layout"] == "paper2022"
    assert (paper_orbit["method"], paper_orbit["dt"]) == ("rk4", 0.01)  # the Scenario's default
    # against a transient run on the same grid, 300 periods long (0.89^300 ~ 1e-15 of the
    # start is left): its average over the last period (phi_bar, from the running integral)
    run = Scenario(t_end=300 * PAPER_PERIOD).run("paper2022")
    assert paper_orbit["phi_ss"] == pytest.approx(run.phi_bar[-1], abs=1e-8)
    assert paper_orbit["L_ss"] > 0 > paper_orbit["phi_ss"]  # negative momentum (Fig. 5a)
    assert paper_orbit["residual"] < 1e-10 and paper_orbit["iterations"] >= 1
    assert all(isinstance(value, float) for value in paper_orbit["floquet_moduli"])


def test_floquet_moduli_ascending_and_attracting(paper_orbit):
    moduli = paper_orbit["floquet_moduli"]
    assert len(moduli) == 2 and moduli == sorted(moduli)
    assert 0 < moduli[0] <= moduli[-1] < 1


def test_drift_is_null_in_a_well_and_a_number_without_one(paper_orbit, capsys):
    assert paper_orbit["drift_per_cycle"] is None
    free = run_json(capsys, "steady", "paper2022", "--theta-g", "0")
    assert free["phi_ss"] is None  # no plateau: phi drifts
    assert isinstance(free["drift_per_cycle"], float) and free["drift_per_cycle"] < 0
    assert isinstance(free["L_ss"], float) and len(free["floquet_moduli"]) == 1  # L alone


def test_plain_output_describes_the_orbit(capsys):
    assert main(["steady", "paper2022"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("paper2022: periodic orbit of period 10.73 s (rk4")
    orbit = (
        json.loads(capsys.readouterr().out) if main(["steady", "paper2022", "--json"]) == 0 else {}
    )
    assert f"phi_ss = {orbit['phi_ss']:.10g} rad" in out
    assert "Floquet moduli" in out and "attracting" in out


def test_euler_works_and_agrees_with_rk4(paper_orbit, capsys):
    euler = run_json(capsys, "steady", "paper2022", "--method", "euler", "--dt", "0.002")
    assert euler["method"] == "euler" and euler["dt"] == pytest.approx(0.002, rel=1e-3)
    assert euler["phi_ss"] == pytest.approx(paper_orbit["phi_ss"], abs=1e-4)  # order 1 in dt


def test_no_friction_exits_2_naming_the_reason():
    done = subprocess.run(
        [sys.executable, "-m", "curvedswim", "steady", "paper2022", "--friction", "none"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.startswith("curvedswim: error:") and "Traceback" not in done.stderr
    assert "without dissipation" in done.stderr and "friction" in done.stderr


def test_no_friction_and_no_well_exits_2(capsys):
    assert main(["steady", "paper2022", "--friction", "none", "--theta-g", "0"]) == 2
    assert "L is conserved" in capsys.readouterr().err


def test_adaptive_is_refused(capsys):
    assert main(["steady", "paper2022", "--method", "adaptive"]) == 2
    error = capsys.readouterr().err
    assert "--method adaptive" in error and "fixed-step" in error and "Traceback" not in error


def test_a_free_layout_exits_2(capsys):
    assert main(["steady", "paper2022_free"]) == 2
    assert "rotation_z" in capsys.readouterr().err


def test_help_imports_none_of_the_science():
    code = (
        "import sys, contextlib, io\nfrom curvedswim.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n        main(['steady', '--help'])\n    except SystemExit:\n        pass\n"
        "print(sorted(m for m in ('sympy', 'casadi', 'numpy', 'scipy') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stdout.strip() == "[]", done.stderr


def test_theory_reports_the_exact_plateau_of_the_same_orbit(paper_orbit, capsys):
    theory = run_json(capsys, "theory", "paper2022")
    assert theory["phi_ss_exact"] == pytest.approx(paper_orbit["phi_ss"], rel=1e-12)
    assert theory["L_ss_exact"] == pytest.approx(paper_orbit["L_ss"], rel=1e-12)
    assert "exact_note" not in theory
    # the point: at the paper's tau_C the averaged law misses the orbit's plateau by ~20 %
    general, exact = theory["phi_ss_general"], theory["phi_ss_exact"]
    assert abs(general - exact) > 0.1 * abs(exact)


def test_theory_exact_plateau_is_null_where_there_is_none(capsys):
    free = run_json(capsys, "theory", "paper2022", "--theta-g", "0")
    assert free["phi_ss_exact"] is None and isinstance(free["L_ss_exact"], float)
    assert "drifts" in free["exact_note"]
    undamped = run_json(capsys, "theory", "paper2022", "--friction", "none")
    assert undamped["phi_ss_exact"] is None and undamped["L_ss_exact"] is None
    assert "without dissipation" in undamped["exact_note"]


def test_theory_table_has_the_exact_rows(capsys):
    assert main(["theory", "paper2022", "--tau-c", "2e-3"]) == 0
    out = capsys.readouterr().out
    assert "phi_ss_exact" in out and "L_ss_exact" in out and "periodic orbit" in out


def test_rk6_at_its_default_step_agrees_with_rk4(paper_orbit, capsys):
    """RK6 at its default step (about 0.1 s, ten times RK4's) gives the same plateau to 1e-8."""
    rk6 = run_json(capsys, "steady", "paper2022", "--method", "rk6")
    assert rk6["method"] == "rk6" and rk6["dt"] > 0.05
    assert rk6["phi_ss"] == pytest.approx(paper_orbit["phi_ss"], abs=1e-8)
