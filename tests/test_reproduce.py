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
    phase, omega_g = float(rows["force-free phase per cycle"]["value"]), float(rows["omega_g, phi_d = 90 deg"]["value"])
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
        rows = list(csv.DictReader(stream))
    return {name: np.array([float(row[name]) for row in rows]) for name in rows[0]}


def test_fig4b_5b_s7_from_exact_orbits(tmp_path):
    import numpy as np

    from curvedswim import Scenario, Swimmer
    from curvedswim.reproduce.steady_figures import MASK_FRACTION, masked_ratio
    from curvedswim.scenario import PAPER_TAU_C
    from curvedswim.steady import periodic_orbit

    assert main(["reproduce", "--out", str(tmp_path), "--only", "fig4b", "fig5b", "s7", "--no-progress"]) == 0
    for name in ("fig4b_plateau_vs_friction", "fig5b_ratio", "s7_momentum_vs_friction"):
        assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
    smooth = _columns(tmp_path / "steady_vs_friction_smooth.csv")
    sharp = _columns(tmp_path / "steady_vs_friction_coulomb.csv")
    rows = _rows(tmp_path)
    # the smoothed law: a dense curve of orbits, every one found
    assert np.sum(smooth["orbit"] == 1) >= 100 and np.all(np.isfinite(smooth["phi_ss"]))
    assert float(rows["orbits on the smoothed law tau_C curve"]["value"]) == len(smooth["tau_c"])
    # the figure's number at one tau_C is an independent solve's
    swimmer, index = Swimmer.from_layout("paper2022"), 57
    scenario = Scenario(tau_c=float(smooth["tau_c"][index]))
    orbit = periodic_orbit(swimmer, scenario.build_gait(swimmer.layout), swimmer.environment(scenario))
    assert smooth["phi_ss"][index] == pytest.approx(orbit.phi_ss, abs=1e-9)
    assert smooth["L_ss"][index] == pytest.approx(orbit.L_ss, rel=1e-7)
    paper = float(rows["phi_ss at tau_C = 0.0034, exact orbit (smoothed law)"]["value"])
    assert paper == pytest.approx(smooth["phi_ss"][smooth["tau_c"] == PAPER_TAU_C][0], abs=1e-15)
    # the sharp law: fewer values, stopping where the body sticks (no isolated orbit)
    kept = sharp["orbit"] == 1
    assert 30 <= len(sharp["tau_c"]) <= 40 and 0 < np.sum(~kept) and np.all(kept[: np.sum(kept)])
    last = rows["largest tau_C with a sharp-law orbit / |alpha_ddot|"]
    assert float(last["value"]) < 1 and "stuck all period" in last["note"]
    # -phi_ss/L_ss is masked where L_ss -> 0, not plotted as 1e6..1e12
    for curve in (smooth, sharp):
        L_ss = curve["L_ss"][curve["orbit"] == 1]
        ratio, masked = curve["ratio"][curve["orbit"] == 1], curve["ratio_masked"][curve["orbit"] == 1] == 1
        tiny = np.abs(L_ss) < MASK_FRACTION * np.max(np.abs(L_ss))
        assert np.array_equal(masked, tiny) and np.all(np.isnan(ratio[tiny]))
        assert np.all(np.isfinite(ratio[~tiny])) and np.max(ratio[~tiny]) < 1e5
    assert np.any(sharp["ratio_masked"] == 1)
    ratio, masked = masked_ratio([-0.1, -0.1, np.nan], [1e-3, 1e-9, 1e-3])
    assert ratio[0] == pytest.approx(100) and np.isnan(ratio[2]) and list(masked) == [False, True, False]


def test_the_map_of_the_plateau_over_friction_and_phase(tmp_path, capsys, monkeypatch):
    """On a coarser grid than the figure's 40 x 30 (which test_every_figure draws)."""
    import numpy as np

    from curvedswim.reproduce import steady_figures as reproduce_steady

    monkeypatch.setattr(reproduce_steady, "MAP_TAU_C", (1e-4, 2e-2, 12))
    monkeypatch.setattr(reproduce_steady, "MAP_PHASE_DEG", (5.0, 175.0, 8))
    assert main(["reproduce", "--out", str(tmp_path), "--only", "map", "--no-progress"]) == 0
    assert str(tmp_path / "map_plateau_tau_c_phase.png") in capsys.readouterr().out.split()
    assert (tmp_path / "map_plateau_tau_c_phase.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "map_plateau_tau_c_phase.pdf").read_bytes()[:4] == b"%PDF"
    grid = _columns(tmp_path / "map_plateau_tau_c_phase.csv")
    assert len(np.unique(grid["tau_c"])) * len(np.unique(grid["phase_offset_deg"])) == len(grid["tau_c"]) == 96
    rows = _rows(tmp_path)
    lost = np.isnan(grid["phi_ss"]) | (grid["floquet_max"] >= 1)
    row = rows["orbits that do not attract or fail on the map"]
    assert float(row["value"]) == np.sum(lost)
    assert ("no loss of stability in the range" in row["note"]) == (not np.any(lost))
    assert float(rows["largest Floquet modulus on the map"]["value"]) == pytest.approx(np.nanmax(grid["floquet_max"]))
