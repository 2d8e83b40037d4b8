"""curvedswim reproduce: figures and the summary table, with each number's source."""

import csv

import pytest

from curvedswim.cli import main


def _rows(out):
    with open(out / "summary.csv") as stream:
        return {row["quantity"]: row for row in csv.DictReader(stream)}


def test_some_figures_and_the_table(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--only", "fig1b", "fig2c", "s6", "table",
                 "--no-progress"]) == 0
    written = capsys.readouterr().out.split()
    for name in ("fig1b_one_cycle", "fig2c_curvature_map", "s6_euler_convergence"):
        assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
        assert (tmp_path / f"{name}.pdf").read_bytes()[:4] == b"%PDF"
        assert str(tmp_path / f"{name}.png") in written
    rows = _rows(tmp_path)
    assert {row["source"] for row in rows.values()} >= {"formula", "simulation"}
    # the simulated force-free phase per cycle is the formula's omega_g T
    phase, omega_g = float(rows["force-free phase per cycle"]["value"]), float(rows["omega_g: the geometric phase rate"]["value"])
    assert phase == pytest.approx(omega_g * 10.73, rel=1e-8)
    assert float(rows["Euler convergence order"]["value"]) == pytest.approx(1.0, abs=0.05)
    assert (tmp_path / "summary.md").read_text().startswith("# The paper's claims against this reproduction")


def test_unknown_figure_exits_2(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--only", "fig9"]) == 2
    assert "unknown figure 'fig9'" in capsys.readouterr().err


@pytest.mark.slow
def test_every_figure(tmp_path):
    assert main(["reproduce", "--out", str(tmp_path), "--no-progress"]) == 0
    assert len(list(tmp_path.glob("*.png"))) == 11  # the paper's ten and the map


def _columns(path):
    import numpy as np

    with open(path) as stream:
        stream.readline()  # the line naming the figure and its settings
        rows = list(csv.DictReader(stream))
    return {name: np.array([float(row[name]) for row in rows]) for name in rows[0]}


def test_fig4b_5b_s7_from_exact_orbits(tmp_path):
    """The three figures and their rows (tests/test_figures_steady.py checks their CSVs)."""
    assert main(["reproduce", "--out", str(tmp_path), "--only", "fig4b", "fig5b", "s7", "table", "--no-progress"]) == 0
    for name in ("fig4b_plateau_vs_friction", "fig5b_ratio", "s7_momentum_vs_friction"):
        assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
        assert (tmp_path / f"{name}.csv").read_text().startswith(f"# {name}: ")
    rows = _rows(tmp_path)
    last = rows["largest tau_C with a sharp-law orbit / |alpha_ddot|"]
    assert float(last["value"]) < 1 and "stuck all period" in last["note"]
    for law in ("smoothed law", "sharp Coulomb"):
        peak = rows[f"tau_C of the largest -phi_ss / |alpha_ddot| ({law})"]
        assert 0.3 < float(peak["value"]) < 1 and float(peak["paper"]) == 1
    assert rows["-phi_ss/L_ss = 4 tau_C/(T |alpha_ddot| tau_g) at tau_C = 0.0034"]["source"] == "formula"


def test_the_map_of_the_plateau_over_friction_and_phase(tmp_path, capsys, monkeypatch):
    """On a coarser grid than the figure's 40 x 30 (which test_every_figure draws)."""
    import numpy as np

    from curvedswim.reproduce import steady_figures as reproduce_steady

    monkeypatch.setattr(reproduce_steady, "MAP_TAU_C", (1e-4, 2e-2, 12))
    monkeypatch.setattr(reproduce_steady, "MAP_PHASE_DEG", (5.0, 175.0, 8))
    assert main(["reproduce", "--out", str(tmp_path), "--only", "map", "table", "--no-progress", "--jobs", "1"]) == 0
    assert str(tmp_path / "map_plateau_tau_c_phase.png") in capsys.readouterr().out.split()
    assert (tmp_path / "map_plateau_tau_c_phase.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "map_plateau_tau_c_phase.pdf").read_bytes()[:4] == b"%PDF"
    grid = _columns(tmp_path / "map_plateau_tau_c_phase.csv")
    tau_c, phases = grid["tau_C [kg m^2/s^2]"], grid["phi_d [deg]"]
    assert len(np.unique(tau_c)) * len(np.unique(phases)) == len(tau_c) == 96
    rows = _rows(tmp_path)
    lost = np.isnan(grid["phi_ss [rad]"]) | (grid["floquet_max"] >= 1)
    row = rows["orbits that do not attract or fail on the map"]
    assert float(row["value"]) == np.sum(lost)
    assert ("no loss of stability in the range" in row["note"]) == (not np.any(lost))
    assert float(rows["largest Floquet modulus on the map"]["value"]) == pytest.approx(np.nanmax(grid["floquet_max"]))
