"""Sweeps: each row equals an independent simulate() of that value; an interrupted
sweep keeps a readable table and resumes; bad input is named."""

import numpy as np
import pytest

from curvedswim import ShapeDynamics, load_layout
from curvedswim.sweeps import sweep as sweep_module
from curvedswim.model.numeric import NumericModel
from curvedswim.scenario import Scenario
from curvedswim.dynamics.simulate import simulate
from curvedswim.sweeps.sweep import SweepError, parse_values, read_table, run_sweep

SHORT = Scenario(method="rk4", dt=0.02, t_end=40.0)


@pytest.fixture(scope="module")
def paper_numeric():
    return NumericModel(ShapeDynamics(load_layout("paper2022")))


def _simulated_alone(numeric, scenario):
    run = simulate(numeric, scenario.build_gait(numeric.layout), scenario.build_environment(numeric),
                   scenario.t_end, scenario.dt, scenario.method, phi0=scenario.phi0, L0=scenario.L0)
    return run.phi[-1], run.L[-1]


@pytest.mark.parametrize("parameter,values", [
    ("tau_c", [1e-3, 3.4e-3, 8.9e-3]),
    ("theta_g", [0.0, 1.2e-4, 5e-4]),
    ("phase_offset_deg", [-60.0, 30.0, 120.0]),  # the gait itself is symbolic here
    ("period", [8.0, 10.73]),
    ("amplitude_h", [0.2, 0.3]),
    ("L0", [-1e-3, 2e-3]),
])
def test_every_row_equals_its_own_simulation(paper_numeric, parameter, values):
    result = run_sweep(paper_numeric, SHORT, parameter, values, workers=2, progress=False)
    assert [float(row["value"]) for row in result.rows] == values
    for row, value in zip(result.rows, values):
        phi_end, L_end = _simulated_alone(paper_numeric, SHORT.replace(**{parameter: value}))
        assert float(row["phi_end"]) == pytest.approx(phi_end, rel=1e-12, abs=1e-15)
        assert float(row["L_end"]) == pytest.approx(L_end, rel=1e-12, abs=1e-17)


def test_threads_do_not_change_the_numbers(paper_numeric):
    values = [1e-3, 2e-3, 3e-3, 4e-3, 5e-3]
    one = run_sweep(paper_numeric, SHORT, "tau_c", values, workers=1, progress=False)
    two = run_sweep(paper_numeric, SHORT, "tau_c", values, workers=2, batch=5, progress=False)
    assert one.rows == two.rows


def test_interrupted_sweep_keeps_finished_batches_and_resumes(paper_numeric, tmp_path, monkeypatch):
    values = [1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3]
    out = tmp_path / "sweep.csv"
    real_steady_state, calls = sweep_module.steady_state, []

    def interrupt_in_the_third_batch(*arguments, **keywords):
        calls.append(1)
        if len(calls) == 5:  # batches of 2: the first run of the third batch
            raise KeyboardInterrupt
        return real_steady_state(*arguments, **keywords)

    monkeypatch.setattr(sweep_module, "steady_state", interrupt_in_the_third_batch)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(paper_numeric, SHORT, "tau_c", values, out=out, batch=2, progress=False)
    header, rows = read_table(out)
    assert header["parameter"] == "tau_c" and [float(row["value"]) for row in rows] == values[:4]

    monkeypatch.setattr(sweep_module, "steady_state", real_steady_state)
    resumed = run_sweep(paper_numeric, SHORT, "tau_c", values, out=out, resume=True, batch=2, progress=False)
    assert resumed.ran == 2
    fresh = run_sweep(paper_numeric, SHORT, "tau_c", values, progress=False)
    assert resumed.rows == fresh.rows
    assert [float(row["value"]) for row in read_table(out)[1]] == values


def test_resume_refuses_another_sweeps_table(paper_numeric, tmp_path):
    out = tmp_path / "sweep.csv"
    run_sweep(paper_numeric, SHORT, "tau_c", [1e-3], out=out, progress=False)
    with pytest.raises(SweepError, match="exists"):
        run_sweep(paper_numeric, SHORT, "tau_c", [1e-3], out=out, progress=False)
    with pytest.raises(SweepError, match="another sweep"):
        run_sweep(paper_numeric, SHORT.replace(dt=0.01), "tau_c", [1e-3], out=out, resume=True, progress=False)


def test_a_damaged_table_is_named_by_line(tmp_path):
    path = tmp_path / "sweep.csv"
    path.write_text("value,phi_end\n")
    with pytest.raises(SweepError, match="line 1"):
        read_table(path)
    path.write_text('# curvedswim sweep {"parameter": "tau_c"}\n'
                    "value,phi_end,L_end,phi_ss,L_ss,steady_converged,t_end,steps\n"
                    "0.001,1,2,3,4,True,5,6\n0.002,1,2\n")
    with pytest.raises(SweepError, match="line 4"):
        read_table(path)


def test_bad_sweeps_are_refused_before_running(paper_numeric):
    with pytest.raises(SweepError, match="cannot sweep 'm_v'"):
        run_sweep(paper_numeric, SHORT, "m_v", [1.0], progress=False)
    with pytest.raises(SweepError, match="repeat"):
        run_sweep(paper_numeric, SHORT, "tau_c", [1e-3, 1e-3], progress=False)
    with pytest.raises(ValueError, match="amplitude_h = 0.9: .*theta_h"):  # leaves the track's limits
        run_sweep(paper_numeric, SHORT, "amplitude_h", [0.3, 0.9], progress=False)
    with pytest.raises(ValueError, match="tau_c = -1: tau_c must be non-negative"):
        run_sweep(paper_numeric, SHORT, "tau_c", [-1.0], progress=False)
    with pytest.raises(SweepError, match="only the sinusoid"):
        run_sweep(paper_numeric, SHORT.replace(gait="strokes"), "period", [10.0], progress=False)


def test_value_lists_and_ranges():
    assert parse_values("1,2.5") == [1.0, 2.5]
    assert parse_values("0:1:3") == [0.0, 0.5, 1.0]
    np.testing.assert_allclose(parse_values("log:1e-3:1e-1:3"), [1e-3, 1e-2, 1e-1])
    for text in ("", "a,b", "1:2", "log:0:1:3", "0:1:0"):
        with pytest.raises(SweepError):
            parse_values(text)


def test_range_messages_are_specific():
    with pytest.raises(SweepError, match="at least one value"):
        parse_values("1e-3:2e-3:0")
    with pytest.raises(SweepError, match="positive ends"):
        parse_values("log:0:1:3")


@pytest.mark.parametrize("method,dt", [("rk4", 0.02), ("rk4", 0.01), ("euler", 0.005)])
def test_tabulated_rows_equal_simulate_with_the_same_samples(paper_numeric, method, dt):
    """A sweep of an environment number runs its values four to a step with the gait's terms
    tabulated once per period (sweep_march); phi_end, L_end and phi_ss, L_ss (from samples
    every period / 16, as the sweep takes them) equal simulate's to round-off."""
    from curvedswim.sweeps.march import LANES, sweep_march

    scenario = Scenario(method=method, dt=dt, t_end=60.0)
    values = [1e-3, 2.5e-3, 4e-3, 7e-3, 1.1e-2]  # not a whole number of lanes: one is padded
    gait = scenario.build_gait(paper_numeric.layout)
    march = sweep_march(paper_numeric, scenario, "tau_c", {v: gait for v in values},
                        gait.period / sweep_module.SAMPLES_PER_PERIOD, True)
    assert march.lanes == LANES and march.table is not None
    result = run_sweep(paper_numeric, scenario, "tau_c", values, workers=2, progress=False)
    for row, value in zip(result.rows, values):
        run = scenario.replace(tau_c=value)
        alone = simulate(paper_numeric, gait, run.build_environment(paper_numeric), run.t_end,
                         run.dt, run.method, output_dt=gait.period / sweep_module.SAMPLES_PER_PERIOD)
        steady = alone.steady_state()
        for column, expected, scale in (("phi_end", alone.phi[-1], 1e-15), ("L_end", alone.L[-1], 1e-17),
                                        ("phi_ss", steady.phi_ss, 1e-15), ("L_ss", steady.L_ss, 1e-17)):
            assert float(row[column]) == pytest.approx(expected, rel=1e-12, abs=scale), column
        assert row["steady_converged"] == str(steady.converged)


def test_a_period_off_the_grid_or_a_gait_parameter_runs_the_direct_march(paper_numeric):
    from curvedswim.sweeps.march import sweep_march

    gait = SHORT.replace(period=10.7301).build_gait(paper_numeric.layout)
    off_grid = sweep_march(paper_numeric, SHORT.replace(period=10.7301), "tau_c", {1e-3: gait}, 1.0, True)
    swept_gait = sweep_march(paper_numeric, SHORT, "amplitude_h", {0.2: gait}, 1.0, True)
    assert off_grid.table is None and swept_gait.table is None and off_grid.lanes == 1
