"""Steady sweeps (``run_sweep(steady=True)``, ``curvedswim sweep --steady``): each row is the
periodic orbit an independent solve finds, sharp Coulomb included; the table format is a
contract (transient tables unchanged, steady ones with floquet_max and drift_per_cycle and a
header that says so); interrupted steady sweeps resume, and a steady table and a transient one
never continue each other."""

import json
import math

import numpy as np
import pytest

from curvedswim import ShapeDynamics, load_layout
from curvedswim.sweeps import steady as sweep_steady
from curvedswim.cli import main
from curvedswim.model.numeric import NumericModel
from curvedswim.scenario import Scenario
from curvedswim.orbits.steady import SteadyStateError, periodic_orbit
from curvedswim.sweeps.sweep import (
    COLUMNS,
    STEADY_COLUMNS,
    SweepError,
    SweepInterrupted,
    read_header,
    read_table,
    run_sweep,
)

SMOOTH = Scenario(method="rk4", dt=0.02, t_end=40.0)
COULOMB = SMOOTH.replace(friction="coulomb")
STEPS = 537  # ceil(10.73 s / 0.02 s): the steps of one period


@pytest.fixture(scope="module")
def paper_numeric():
    return NumericModel(ShapeDynamics(load_layout("paper2022")))


def steady(numeric, scenario, parameter, values, **options):
    return run_sweep(
        numeric, scenario, parameter, values, progress=False, compile=False, steady=True, **options
    )


def orbit_alone(numeric, scenario):
    """The orbit one periodic_orbit call finds, from its own start (None where there is none)."""
    try:
        return periodic_orbit(
            numeric,
            scenario.build_gait(numeric.layout),
            scenario.build_environment(numeric),
            method=scenario.method,
            dt=scenario.dt,
        )
    except SteadyStateError:
        return None


def numbers(row, *columns):
    return [float(row[column]) for column in columns]


# -- every row is the orbit an independent solve finds ------------------------------------


@pytest.mark.parametrize(
    "parameter,values",
    [
        ("tau_c", [1e-3, 3.4e-3, 8.9e-3]),
        ("phase_offset_deg", [30.0, 90.0, 150.0]),  # the gait itself is an input of the map
        ("theta_g", [6e-5, 1.2e-4, 5e-4]),
    ],
)
def test_every_steady_row_is_the_orbit_of_an_independent_solve(paper_numeric, parameter, values):
    result = steady(paper_numeric, SMOOTH, parameter, values, batch=2)
    assert result.steady and [float(row["value"]) for row in result.rows] == values
    for row, value in zip(result.rows, values):
        orbit = orbit_alone(paper_numeric, SMOOTH.replace(**{parameter: value}))
        assert row["steady_converged"] == "True"
        np.testing.assert_allclose(
            numbers(row, "phi_ss", "L_ss", "phi_end", "L_end"),
            [orbit.phi_ss, orbit.L_ss, orbit.phi0, orbit.L0],
            rtol=1e-8,
            atol=1e-12,
        )
        assert float(row["floquet_max"]) == pytest.approx(orbit.floquet_max, abs=1e-7)
        assert 0 < float(row["floquet_max"]) < 1 and math.isnan(float(row["drift_per_cycle"]))
        # t_end is the period, steps those of one period
        assert (float(row["t_end"]), int(row["steps"])) == (10.73, STEPS)


def test_without_a_well_the_drift_is_the_result(paper_numeric):
    result = steady(paper_numeric, SMOOTH.replace(theta_g=0.0), "tau_c", [2e-3, 5e-3])
    for row, value in zip(result.rows, [2e-3, 5e-3]):
        orbit = orbit_alone(paper_numeric, SMOOTH.replace(theta_g=0.0, tau_c=value))
        assert row["steady_converged"] == "True" and math.isnan(float(row["phi_ss"]))
        assert float(row["drift_per_cycle"]) == pytest.approx(orbit.drift_per_cycle, rel=1e-8)
        assert float(row["L_ss"]) == pytest.approx(orbit.L_ss, rel=1e-8)


def test_a_theta_g_sweep_from_no_well_into_one_finds_every_orbit(paper_numeric):
    """continuation.steady_curve alone fails at 1e-4 here (it starts Newton in the well from
    the no-well orbit's Jacobian, whose phi direction is neutral); the sweep cuts the batch."""
    values = [0.0, 1e-4, 2e-4]
    result = steady(paper_numeric, SMOOTH, "theta_g", values)
    assert [row["steady_converged"] for row in result.rows] == ["True"] * 3 and result.notes == []
    for row, value in zip(result.rows[1:], values[1:]):
        orbit = orbit_alone(paper_numeric, SMOOTH.replace(theta_g=value))
        assert float(row["phi_ss"]) == pytest.approx(orbit.phi_ss, rel=1e-8)


# -- sharp Coulomb ---------------------------------------------------------------------------


def test_a_sharp_coulomb_steady_sweep_stops_at_the_cutoff(paper_numeric):
    # the plateau ends near tau_c = 5.9e-3: beyond it the body stays stuck
    values = [3e-3, 5e-3, 8e-3]
    result = steady(paper_numeric, COULOMB, "tau_c", values)
    found, stuck = result.rows[:2], result.rows[2]
    for row, value in zip(found, values):
        orbit = orbit_alone(paper_numeric, COULOMB.replace(tau_c=value))
        assert row["steady_converged"] == "True" and float(row["floquet_max"]) < 1
        np.testing.assert_allclose(
            numbers(row, "phi_ss", "L_ss"), [orbit.phi_ss, orbit.L_ss], rtol=1e-7
        )
    # the plateau shrinks towards the cutoff
    assert float(found[0]["phi_ss"]) < float(found[1]["phi_ss"]) < 0
    assert stuck["steady_converged"] == "False"
    assert all(math.isnan(x) for x in numbers(stuck, "phi_ss", "L_ss", "phi_end", "floquet_max"))
    assert sweep_steady.reasons(result.notes) == [(1, "the steady state is not isolated")]


def test_the_edge_of_a_stuck_band_is_no_plateau(paper_numeric):
    """In a steep well, Newton can stop on the edge of the band of phi where the body stays
    stuck, where the finite differences straddle it (a modulus ~0.99998, not 1); the state
    next to it repeats too, so periodic_orbit refuses it and the sweep's row has no plateau."""
    scenario = COULOMB.replace(theta_g=1e-2, tau_c=1e-2, dt=0.02)
    gait = scenario.build_gait(paper_numeric.layout)
    with pytest.raises(SteadyStateError, match="repeats too"):
        periodic_orbit(
            paper_numeric,
            gait,
            scenario.build_environment(paper_numeric),
            dt=0.02,
            start=(0.5, 0.0101),
        )
    result = steady(paper_numeric, scenario.replace(dt=0.01), "tau_c", [1e-2])
    (row,) = result.rows
    assert row["steady_converged"] == "False" and math.isnan(float(row["phi_ss"]))
    assert [kind for _, kind, _ in result.notes] == ["failed"]
    assert sweep_steady.reasons(result.notes) == [(1, "the steady state is not isolated")]


# -- the table is a contract -----------------------------------------------------------------


def test_the_steady_table_says_what_it_is_and_the_transient_one_is_unchanged(
    paper_numeric, tmp_path
):
    steady_out, transient_out = tmp_path / "steady.csv", tmp_path / "transient.csv"
    steady(paper_numeric, SMOOTH, "tau_c", [1e-3, 2e-3], out=steady_out)
    run_sweep(paper_numeric, SMOOTH, "tau_c", [1e-3], out=transient_out, progress=False)
    assert steady_out.read_text().splitlines()[1] == ",".join(STEADY_COLUMNS)
    assert STEADY_COLUMNS == COLUMNS + ("floquet_max", "drift_per_cycle")
    assert transient_out.read_text().splitlines()[1] == ",".join(COLUMNS)
    header, rows = read_table(steady_out)
    settings = {"method": "rk4", "dt": 0.02, "tolerance": 1e-12}
    assert header["steady"] is True and header["steady_settings"] == settings
    assert (
        not {"t_end", "phi0", "L0", "tau_c"} & set(header["scenario"])
        and header["parameter"] == "tau_c"
    )
    assert all(float(row["floquet_max"]) < 1 for row in rows)
    assert (
        "steady" not in read_header(transient_out)
        and "t_end" in read_header(transient_out)["scenario"]
    )


@pytest.mark.parametrize(
    "column,bad,words",
    [
        ("floquet_max", "1.5", "is not below 1, but steady_converged says the orbit attracts"),
        ("drift_per_cycle", "x", "is not a number"),
        ("t_end", "10.0", "but this sweep's period is 10.73 s"),
        ("steps", "1073", "this sweep takes 537 (period / dt)"),
    ],
)
def test_a_bad_steady_cell_is_named(paper_numeric, tmp_path, column, bad, words):
    out = tmp_path / "steady.csv"
    steady(paper_numeric, SMOOTH, "tau_c", [1e-3, 2e-3], out=out)
    lines = out.read_text().splitlines()
    cells = lines[3].split(",")
    cells[STEADY_COLUMNS.index(column)] = bad
    out.write_text("\n".join([*lines[:3], ",".join(cells)]) + "\n")
    with pytest.raises(SweepError) as refused:
        steady(paper_numeric, SMOOTH, "tau_c", [1e-3, 2e-3, 3e-3], out=out, resume=True)
    assert f"line 4, column {column}" in str(refused.value) and words in str(refused.value)


def test_a_number_where_no_orbit_attracts_is_refused(paper_numeric, tmp_path):
    out = tmp_path / "steady.csv"
    steady(paper_numeric, SMOOTH, "tau_c", [1e-3], out=out)
    lines = out.read_text().splitlines()
    cells = lines[2].split(",")
    cells[STEADY_COLUMNS.index("steady_converged")] = "False"
    out.write_text("\n".join([*lines[:2], ",".join(cells)]) + "\n")
    with pytest.raises(
        SweepError, match="column phi_ss: .* is a number, but steady_converged says no orbit"
    ):
        read_table(out)


# -- resume, Ctrl-C, the bar ------------------------------------------------------------------


def test_an_interrupted_steady_sweep_keeps_its_batches_and_resumes(
    paper_numeric, tmp_path, monkeypatch
):
    values = [1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3]
    out = tmp_path / "steady.csv"
    real, calls = sweep_steady.steady_curve, []

    def interrupted_in_the_third_batch(*arguments, **keywords):
        calls.append(arguments[3])
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*arguments, **keywords)

    monkeypatch.setattr(sweep_steady, "steady_curve", interrupted_in_the_third_batch)
    with pytest.raises(SweepInterrupted) as interrupted:
        steady(paper_numeric, SMOOTH, "tau_c", values, out=out, batch=2)
    assert (interrupted.value.kept, interrupted.value.ran) == (4, 4)
    assert [float(row["value"]) for row in read_table(out)[1]] == values[:4]
    assert calls[1] == [1e-3, 2e-3, 3e-3, 4e-3]  # led in by the batch before, to follow the branch

    monkeypatch.setattr(sweep_steady, "steady_curve", real)
    resumed = steady(
        paper_numeric, SMOOTH.replace(t_end=999.0), "tau_c", values, out=out, resume=True
    )
    assert resumed.ran == 2  # t_end is not used by a steady sweep: another one resumes it
    fresh = steady(paper_numeric, SMOOTH, "tau_c", values)
    for row, again in zip(resumed.rows, fresh.rows):
        np.testing.assert_allclose(
            numbers(row, "phi_ss", "L_ss"), numbers(again, "phi_ss", "L_ss"), rtol=1e-9
        )
    assert [float(row["value"]) for row in read_table(out)[1]] == values


def test_steady_and_transient_tables_never_continue_each_other(paper_numeric, tmp_path):
    transient_out, steady_out = tmp_path / "transient.csv", tmp_path / "steady.csv"
    run_sweep(paper_numeric, SMOOTH, "tau_c", [1e-3], out=transient_out, progress=False)
    steady(paper_numeric, SMOOTH, "tau_c", [1e-3], out=steady_out)
    with pytest.raises(
        SweepError,
        match=r"holds another sweep: the table is a transient sweep .*, this one is "
        r"a steady sweep \(periodic orbits, --steady\)",
    ):
        steady(paper_numeric, SMOOTH, "tau_c", [1e-3, 2e-3], out=transient_out, resume=True)
    with pytest.raises(
        SweepError, match="the table is a steady sweep .*, this one is a transient sweep"
    ):
        run_sweep(
            paper_numeric,
            SMOOTH,
            "tau_c",
            [1e-3, 2e-3],
            out=steady_out,
            resume=True,
            progress=False,
        )
    with pytest.raises(SweepError, match=r"steady_settings\.dt: 0\.02 in the table, 0\.01 now"):
        steady(
            paper_numeric,
            SMOOTH.replace(dt=0.01),
            "tau_c",
            [1e-3, 2e-3],
            out=steady_out,
            resume=True,
        )
    assert len(read_table(transient_out)[1]) == len(read_table(steady_out)[1]) == 1


def test_the_progress_bar_counts_orbits(paper_numeric, progress_bars):
    bars = progress_bars
    run_sweep(
        paper_numeric,
        SMOOTH,
        "tau_c",
        [1e-3, 2e-3, 3e-3, 4e-3, 5e-3],
        batch=2,
        compile=False,
        steady=True,
    )
    (bar,) = bars
    assert (bar.settings["total"], bar.settings["unit"], bar.updates) == (5, "orbit", [2, 2, 1])


def test_the_start_cannot_be_swept_for_a_steady_state(paper_numeric, tmp_path):
    for parameter in ("phi0", "L0"):
        with pytest.raises(
            SweepError,
            match=f"{parameter} cannot be swept with --steady: the periodic orbit "
            "does not depend on the start",
        ):
            steady(paper_numeric, SMOOTH, parameter, [0.0, 1e-3], out=tmp_path / "s.csv")
    assert not (tmp_path / "s.csv").exists()
    with pytest.raises(SweepError, match="for sharp Coulomb give --steady"):
        run_sweep(paper_numeric, COULOMB, "tau_c", [1e-3], progress=False)


# -- the command line --------------------------------------------------------------------------


def test_the_cli_sweeps_steady_states_and_says_why_some_have_none(tmp_path, capsys):
    out = tmp_path / "steady.csv"
    arguments = [
        "sweep",
        "paper2022",
        "--parameter",
        "tau_c",
        "--values",
        "5e-3,8e-3",
        "--friction",
        "coulomb",
        "--dt",
        "0.02",
        "--steady",
        "--out",
        str(out),
        "--no-progress",
    ]
    assert main(arguments) == 0
    printed = capsys.readouterr().out
    assert "tau_c = 0.008: no attracting orbit" in printed and "floquet_max = 0.97" in printed
    assert (
        "1 value(s) without an attracting orbit" in printed
        and "1 x the steady state is not isolated" in printed
    )
    assert main([*arguments, "--resume", "--json", "--values", "5e-3,8e-3,4e-3"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["steady"] is True and summary["ran"] == 1 and summary["notes"] == []
    assert [row["steady_converged"] for row in summary["rows"]] == ["True", "False", "True"]
    assert set(summary["rows"][0]) == set(STEADY_COLUMNS)


@pytest.mark.parametrize(
    "extra,words",
    [
        (["--parameter", "phi0", "--values", "0,0.1"], "phi0 cannot be swept with --steady"),
        (["--resume"], "the table is a transient sweep"),
    ],
)
def test_the_cli_refuses_what_a_steady_sweep_cannot_do(tmp_path, capsys, extra, words):
    out = tmp_path / "sweep.csv"
    base = [
        "sweep",
        "paper2022",
        "--parameter",
        "tau_c",
        "--values",
        "2e-3",
        "--t-end",
        "30",
        "--dt",
        "0.02",
        "--out",
        str(out),
        "--no-progress",
    ]
    assert main(base) == 0  # a transient table
    capsys.readouterr()
    assert main([*base, "--steady", *extra]) == 2
    err = capsys.readouterr().err
    assert words in err and err.startswith("curvedswim: error:") and "Traceback" not in err
    assert len(read_table(out)[1]) == 1
