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
    assert (tmp_path / "summary.md").read_text().startswith("# Theory against simulation")


def test_unknown_figure_exits_2(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--only", "fig9"]) == 2
    assert "unknown figure 'fig9'" in capsys.readouterr().err


@pytest.mark.slow
def test_every_figure(tmp_path):
    assert main(["reproduce", "--out", str(tmp_path), "--no-progress"]) == 0
    assert len(list(tmp_path.glob("*.png"))) == 10
