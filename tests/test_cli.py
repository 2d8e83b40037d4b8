"""The `curvedswim derive` command: its JSON contract, LaTeX and --write."""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
import sympy as sp

from curvedswim import ShapeDynamics, load_layout
from curvedswim.cli import main
from conftest import RandomLayout


def derive_json(capsys, *arguments):
    assert main(["derive", *arguments, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_has_the_contract_keys(capsys):
    summary = derive_json(capsys, "paper2022")
    for key in ("layout", "shape", "inertia", "connection", "curvature", "parameters"):
        assert key in summary, key
    assert summary["layout"] == "paper2022"
    assert summary["shape"] == ["theta_h", "theta_v"]
    assert summary["parameters"] == {"R": 0.46, "m_v": 0.116, "m_h": 0.116, "m_track": 0.388}


def test_json_strings_parse_back_to_the_substituted_model(capsys):
    summary = derive_json(capsys, "paper2022")
    model = ShapeDynamics(load_layout("paper2022"))
    theta_v = sp.Symbol("theta_v")
    inertia = sp.sympify(summary["inertia"])
    assert inertia.free_symbols == {theta_v}
    for value in (0.0, 0.3, 0.7):
        assert float(inertia.subs(theta_v, value)) == float(model.evaluate(model.inertia_zz).subs(theta_v, value))
    assert float(sp.sympify(summary["connection"]["theta_h"])) == 2 * 0.116 * 0.46**2
    assert sp.sympify(summary["connection"]["theta_v"]) == 0
    curvature = sp.sympify(summary["curvature"])
    assert abs(float(curvature.subs(theta_v, 0.35))
               - float(model.evaluate(model.height_function).subs(theta_v, 0.35))) < 1e-15
    assert sp.sympify(summary["symbolic"]["inertia"]) == model.inertia_zz


def test_json_for_a_layout_the_project_has_never_seen(tmp_path, capsys):
    path = RandomLayout(7, "sphere", 3).write(tmp_path)
    summary = derive_json(capsys, path)
    assert summary["shape"] == ["s1", "s2", "s3"]
    assert summary["curvature"] is None  # three shape variables: see curvature_form
    assert set(summary["curvature_form"]) == {"s1,s2", "s1,s3", "s2,s3"}
    assert sp.sympify(summary["inertia"]).free_symbols <= {sp.Symbol(s) for s in summary["shape"]}


def test_latex_prints_the_papers_inertia_and_alpha(capsys):
    assert main(["derive", "paper2022", "--latex"]) == 0
    out = capsys.readouterr().out
    assert r"2 R^{2} m_{v} \cos^{2}{\left(\theta_{v} \right)}" in out
    assert r"\alpha &= 2 R^{2} m_{h} \theta_{h}" in out


def test_write_out_writes_what_the_derivation_makes(tmp_path, capsys):
    assert main(["derive", "cylinder2022", "--write", "--out", str(tmp_path)]) == 0
    written = sorted(path.name for path in tmp_path.iterdir())
    assert written == ["cylinder2022.tex", "cylinder2022_model.py"]
    committed = Path(__file__).resolve().parent.parent / "generated" / "cylinder2022.tex"
    assert (tmp_path / "cylinder2022.tex").read_text() == committed.read_text()


def test_console_script_runs_as_a_module():
    result = subprocess.run([sys.executable, "-m", "curvedswim", "derive", "cylinder2022"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "A_theta_h = 2*R**2*m_h" in result.stdout
    bad = subprocess.run([sys.executable, "-m", "curvedswim", "derive", "nosuch"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "no such layout" in bad.stderr and "Traceback" not in bad.stderr


def test_simulate_json_contract(capsys):
    arguments = ["simulate", "paper2022", "--t-end", "120", "--method", "rk4", "--dt", "0.01", "--json"]
    assert main(arguments) == 0
    result = json.loads(capsys.readouterr().out)
    for key in ("t_end", "phi_end", "L_end", "phi_ss", "L_ss", "steps", "method"):
        assert key in result, key
    assert result["t_end"] == 120.0 and result["steps"] == 12000 and result["method"] == "rk4"
    assert result["phi_end"] < 0  # phi_d = +90 deg swims towards negative phi


def test_simulate_writes_csv_and_plot(tmp_path, capsys):
    csv, plot = tmp_path / "run.csv", tmp_path / "phi.png"
    assert main(["simulate", "paper2022", "--t-end", "30", "--method", "rk4", "--dt", "0.01",
                 "--csv", str(csv), "--plot", str(plot)]) == 0
    assert csv.read_text().startswith("t,phi,phi_bar,L,phi_dot,theta_h,theta_v\n")
    assert plot.read_bytes()[:4] == b"\x89PNG"


def test_simulate_bad_input_exits_2(capsys):
    for arguments, words in [
        (["--dt", "nan"], "must be finite"),
        (["--method", "leapfrog"], "invalid choice"),
        (["--method", "adaptive", "--rtol", "2"], "0 < rtol < 1"),
        (["--tau-c", "-1"], "tau_c must be non-negative"),
        (["--phase-offset-deg", "x"], "not a number"),
        (["--gait", "wobble"], "gait must be sinusoid, null, strokes or file:PATH"),
    ]:
        assert main(["simulate", "paper2022", "--t-end", "1", *arguments]) == 2, arguments
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err, (arguments, err)


def test_simulate_gait_outside_the_limits_exits_2(tmp_path, capsys):
    gait = tmp_path / "wide.toml"
    gait.write_text('kind = "sinusoid"\nperiod = 10.0\n[theta_h]\namplitude = 0.5\n'
                    '[theta_v]\namplitude = 0.3\ncentre = 0.35\n')
    assert main(["simulate", "paper2022", "--t-end", "1", "--gait", f"file:{gait}"]) == 2
    err = capsys.readouterr().err
    assert "theta_h" in err and "Traceback" not in err


def test_sweep_writes_its_table_and_reports_bad_input(tmp_path, capsys):
    out = tmp_path / "sweep.csv"
    arguments = ["sweep", "paper2022", "--parameter", "tau_c", "--values", "2e-3,4e-3", "--t-end", "30",
                 "--out", str(out), "--no-progress"]
    assert main([*arguments, "--json", "--plot", str(tmp_path / "sweep.png")]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["parameter"] == "tau_c" and [float(row["value"]) for row in printed["rows"]] == [2e-3, 4e-3]
    assert out.read_text().splitlines()[1].startswith("value,phi_end,L_end,phi_ss,L_ss")
    assert (tmp_path / "sweep.png").read_bytes()[:4] == b"\x89PNG"
    for extra, words in [
        ([], "exists: give --resume"),
        (["--resume", "--theta-g", "0"], "holds another sweep"),
        (["--parameter", "radius"], "cannot sweep 'radius'"),
        (["--values", "1:2"], "values must be"),
        (["--values", "1e-3,nan"], "must be finite"),
        (["--method", "adaptive"], "fixed-step method"),
        (["--workers", "0"], "--workers must be at least 1"),
    ]:
        assert main([*arguments, *extra]) == 2, extra
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err, (extra, err)


def test_simulate_sharp_coulomb_reports_its_events(capsys):
    assert main(["simulate", "paper2022", "--t-end", "40", "--friction", "coulomb", "--method", "rk4",
                 "--dt", "0.01", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["events"] >= 4 and 0 < result["stick_time"] < 40
    assert {"t_end", "phi_end", "L_end", "phi_ss", "L_ss", "steps", "method"} <= set(result)


def test_theory_json_contract_and_bad_input(capsys):
    assert main(["theory", "paper2022", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    keys = {"omega_g", "I0", "alpha_ddot", "phi_ss", "phi_ss_general", "L_ss", "tau_c_cutoff", "envelope_period"}
    assert keys <= set(result) and all(isinstance(result[key], float) for key in keys)
    assert result["assumptions"][0]["name"] == "linear friction regime" and not result["assumptions"][0]["holds"]
    assert main(["theory", "paper2022", "--theta-g", "0", "--json"]) == 0  # no well: no plateau, JSON null
    assert json.loads(capsys.readouterr().out)["phi_ss"] is None
    assert main(["theory", "paper2022", "--tau-c", "nan"]) == 2
    assert "must be finite" in capsys.readouterr().err


def test_simulate_compare_theory_adds_the_predictions(tmp_path, capsys):
    plot = tmp_path / "cmp.png"
    assert main(["simulate", "paper2022", "--t-end", "60", "--method", "rk4", "--dt", "0.02", "--compare-theory",
                 "--json", "--plot", str(plot)]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["theory"]["omega_g"] < 0 and "phi_bar_end_averaged_model" in result["theory"]
    assert plot.read_bytes()[:4] == b"\x89PNG"


def test_optimize_json_save_and_simulate_the_saved_gait(tmp_path, capsys):
    saved, plot = tmp_path / "gait.csv", tmp_path / "opt.png"
    assert main(["optimize", "paper2022", "--objective", "displacement", "--v-max", "0.3", "--a-max", "0.3",
                 "--intervals", "60", "--json", "--save", str(saved), "--plot", str(plot)]) == 0
    result = json.loads(capsys.readouterr().out)
    assert {"objective", "value", "stokes_bound", "resimulated", "ipopt_status", "solve_s"} <= set(result)
    assert result["ipopt_status"] == "Solve_Succeeded" and 0 < result["value"] <= result["stokes_bound"]
    assert plot.read_bytes()[:4] == b"\x89PNG"
    assert main(["simulate", "paper2022", "--gait", f"file:{saved}", "--t-end", "21.46", "--method", "rk4",
                 "--dt", "0.01", "--friction", "none", "--theta-g", "0", "--json"]) == 0
    simulated = json.loads(capsys.readouterr().out)
    assert simulated["phi_end"] == pytest.approx(-2 * result["value"], rel=1e-4)  # two cycles, the paper's way


def test_optimize_bad_input_exits_2(capsys):
    for arguments, words in [
        (["--v-max", "0"], "--v-max must be positive"),
        (["--v-max", "1e-6", "--a-max", "1e-6"], "allow only loops"),
        (["--objective", "fastest"], "invalid choice"),
        (["--intervals", "3"], "intervals must be an integer of at least 8"),
    ]:
        assert main(["optimize", "paper2022", *arguments]) == 2, arguments
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err, (arguments, err)


def test_so3_layouts_derive_and_simulate(capsys):
    assert main(["derive", "three_tracks_free", "--json"]) == 0
    derived = json.loads(capsys.readouterr().out)
    assert derived["motion"] == "so3" and len(derived["inertia"]) == 3 and not derived["decoupled_z"]
    assert {"layout", "shape", "inertia", "connection", "curvature", "parameters"} <= set(derived)
    assert main(["simulate", "three_tracks_free", "--t-end", "21.46", "--method", "rk4", "--dt", "0.01",
                 "--json"]) == 0
    free = json.loads(capsys.readouterr().out)
    x, y, z = free["rotation_per_cycle"]
    # the default t_end (1000 s, not a whole number of periods) runs whole cycles and agrees
    assert main(["simulate", "three_tracks_free", "--method", "rk4", "--dt", "0.05", "--json"]) == 0
    long_run = json.loads(capsys.readouterr().out)
    assert long_run["rotation_per_cycle"] == pytest.approx(free["rotation_per_cycle"], abs=1e-6)
    assert any("whole cycles" in warning for warning in long_run["warnings"])
    assert math.hypot(x, y) > 0.5 * abs(z)  # turns about a tilted axis
    assert free["orthogonality_error"] < 1e-12
    assert main(["simulate", "paper2022_free", "--t-end", "21.46", "--method", "rk4", "--dt", "0.01",
                 "--json"]) == 0
    paper = json.loads(capsys.readouterr().out)
    assert abs(paper["rotation_per_cycle"][0]) < 1e-10 and abs(paper["rotation_per_cycle"][1]) < 1e-10
    assert main(["simulate", "paper2022_free", "--method", "adaptive"]) == 2
    assert "Lie-group" in capsys.readouterr().err


def test_identify_fits_a_recorded_run_and_names_bad_files(tmp_path, capsys):
    from curvedswim import ShapeDynamics, load_layout
    from curvedswim.dynamics.environment import Environment, GravityWell, SmoothCoulomb
    from curvedswim.gaits import paper_gait
    from curvedswim.model.numeric import NumericModel
    from curvedswim.dynamics.simulate import simulate

    numeric = NumericModel(ShapeDynamics(load_layout("paper2022")))
    truth = Environment(SmoothCoulomb(2.5e-3, 0.01), GravityWell(2e-4, numeric.total_mass, numeric.radius))
    run = simulate(numeric, paper_gait(numeric.layout), truth, 150.0, 0.01, "rk4", output_dt=0.05)
    recording = tmp_path / "run.csv"
    run.to_csv(recording)
    assert main(["identify", "paper2022", "--fit", str(recording), "--json"]) == 0
    fitted = json.loads(capsys.readouterr().out)
    assert fitted["values"]["tau_c"] == pytest.approx(2.5e-3, rel=1e-3)
    assert fitted["values"]["theta_g"] == pytest.approx(2e-4, rel=1e-3)
    bad = tmp_path / "bad.csv"
    bad.write_text("t,theta_h,phi\n0,0,0\n")
    assert main(["identify", "paper2022", "--fit", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "theta_v" in err and "Traceback" not in err


def test_animate_writes_a_gif_and_refuses_other_formats(tmp_path, capsys):
    out = tmp_path / "swim.gif"
    assert main(["animate", "paper2022", "--out", str(out), "--cycles", "0.3", "--fps", "5"]) == 0
    assert out.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    assert main(["animate", "paper2022", "--out", str(tmp_path / "swim.avi")]) == 2
    err = capsys.readouterr().err
    assert ".gif" in err and "Traceback" not in err
