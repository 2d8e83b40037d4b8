"""Sweeps under hostile use: a resumed table must belong to the same model (by content, not
by name), two sweeps of one table must not lose rows, Ctrl-C must keep what finished and
say so, a damaged cell must be named before the run, and absurd sizes must be refused
before they are allocated."""

import math
import os
import subprocess
import sys
import textwrap
import tracemalloc
from importlib import resources

import pytest

import curvedswim
from curvedswim import ShapeDynamics, load_layout
from curvedswim.sweeps import sweep as sweep_module
from curvedswim.cli import main
from curvedswim.gaits import Fourier, GaitError, Sampled, Sinusoid, Strokes, load_gait, paper_gait
from curvedswim.model.numeric import NumericModel
from curvedswim.scenario import Scenario
from curvedswim.sweeps.sweep import (MAXIMUM_VALUES, SweepError, SweepInterrupted, _next_batch_size, parse_values,
                              read_header, read_table, run_sweep)

SHORT = Scenario(method="rk4", dt=0.02, t_end=40.0)
TINY = Scenario(method="rk4", dt=0.01, t_end=4.0)  # for gaits that compile a new integrator
VALUES = [1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3]
SHIPPED_TEXT = (resources.files("curvedswim") / "layouts" / "paper2022.toml").read_text(encoding="utf-8")
GAIT_CSV = "t,theta_h,theta_v\n0,0,0.3\n1,0.1,0.35\n2,0,0.4\n3,-0.1,0.35\n"


@pytest.fixture(scope="module")
def paper_numeric():
    return NumericModel(ShapeDynamics(load_layout("paper2022")))


def _model_of(tmp_path, text, name="copy.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return NumericModel(ShapeDynamics(load_layout(path)))


def _values_in(path):
    return [float(row["value"]) for row in read_table(path)[1]]


def _interrupt_at_run(monkeypatch, number):
    """Make the number-th run's steady state raise KeyboardInterrupt (as Ctrl-C would)."""
    real, calls = sweep_module.steady_state, []

    def steady_state(*arguments, **keywords):
        calls.append(1)
        if len(calls) == number:
            raise KeyboardInterrupt
        return real(*arguments, **keywords)

    monkeypatch.setattr(sweep_module, "steady_state", steady_state)


# -- 1. the header records the content, and resume names what differs ------------------


def test_the_header_records_contents_and_keeps_the_keys_scripts_read(paper_numeric, tmp_path):
    out = tmp_path / "sweep.csv"
    run_sweep(paper_numeric, SHORT, "tau_c", [1e-3], out=out, progress=False)
    header = read_header(out)
    assert header["layout"] == "paper2022" and header["parameter"] == "tau_c"
    assert header["scenario"]["t_end"] == 40.0 and "tau_c" not in header["scenario"]
    assert header["layout_hash"] == paper_numeric.layout.content_hash
    assert header["gait_hash"] == SHORT.build_gait(paper_numeric.layout).content_hash
    assert header["version"] == curvedswim.__version__


def test_resume_refuses_a_layout_whose_content_changed(paper_numeric, tmp_path):
    out = tmp_path / "sweep.csv"
    run_sweep(paper_numeric, SHORT, "tau_c", [1e-3], out=out, progress=False)
    edited = _model_of(tmp_path, SHIPPED_TEXT.replace("m_h = 0.116", "m_h = 0.2"))
    assert edited.layout.name == "paper2022"  # the same name: only the content tells them apart
    with pytest.raises(SweepError) as refused:
        run_sweep(edited, SHORT, "tau_c", [1e-3, 2e-3], out=out, resume=True, progress=False)
    message = str(refused.value)
    assert "the layout's content differs" in message
    assert paper_numeric.layout.content_hash[:12] in message and edited.layout.content_hash[:12] in message
    assert _values_in(out) == [1e-3]  # nothing was added beside the old rows


def test_resume_accepts_a_copy_of_the_same_layout(paper_numeric, tmp_path):
    out = tmp_path / "sweep.csv"
    run_sweep(paper_numeric, SHORT, "tau_c", [1e-3], out=out, progress=False)
    copy = _model_of(tmp_path, SHIPPED_TEXT)
    resumed = run_sweep(copy, SHORT, "tau_c", [1e-3, 2e-3], out=out, resume=True, progress=False)
    assert resumed.ran == 1 and _values_in(out) == [1e-3, 2e-3]


def test_resume_names_a_changed_setting(paper_numeric, tmp_path):
    out = tmp_path / "sweep.csv"
    run_sweep(paper_numeric, SHORT, "tau_c", [1e-3], out=out, progress=False)
    with pytest.raises(SweepError, match=r"scenario\.t_end: 40 in the table, 30 now"):
        run_sweep(paper_numeric, SHORT.replace(t_end=30.0), "tau_c", [1e-3], out=out, resume=True,
                  progress=False)


def test_resume_refuses_a_table_without_hashes(paper_numeric, tmp_path):
    out = tmp_path / "sweep.csv"
    run_sweep(paper_numeric, SHORT, "tau_c", [1e-3], out=out, progress=False)
    header_line, rest = out.read_text().split("\n", 1)
    old_style = sweep_module.HEADER_TAG + '{"layout": "paper2022", "parameter": "tau_c", "scenario": %s}' % (
        sweep_module.json.dumps(read_header(out)["scenario"]))
    out.write_text(old_style + "\n" + rest)
    with pytest.raises(SweepError, match="records no layout_hash"):
        run_sweep(paper_numeric, SHORT, "tau_c", [1e-3], out=out, resume=True, progress=False)


def test_resume_decides_a_gait_file_by_its_content(paper_numeric, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "g.csv").write_text(GAIT_CSV)
    scenario = TINY.replace(gait="file:g.csv")
    out = tmp_path / "sweep.csv"
    run_sweep(paper_numeric, scenario, "tau_c", [1e-3], out=out, progress=False, compile=False)

    (tmp_path / "same.csv").write_text(GAIT_CSV)  # another name, the same commands: the same study
    resumed = run_sweep(paper_numeric, TINY.replace(gait="file:same.csv"), "tau_c", [1e-3, 2e-3], out=out,
                        resume=True, progress=False, compile=False)
    assert resumed.ran == 1

    (tmp_path / "g.csv").write_text(GAIT_CSV.replace("0.1,0.35", "0.12,0.35"))  # same path, new content
    with pytest.raises(SweepError, match="the gait's content differs"):
        run_sweep(paper_numeric, scenario, "tau_c", [1e-3, 2e-3, 3e-3], out=out, resume=True, progress=False,
                  compile=False)
    assert _values_in(out) == [1e-3, 2e-3]


# -- 2. one table, one writer --------------------------------------------------------


def test_a_second_sweep_of_a_table_being_written_is_refused(paper_numeric, tmp_path, monkeypatch):
    out = tmp_path / "sweep.csv"
    real, refusals = sweep_module.steady_state, []

    def steady_state_while_another_sweep_tries(*arguments, **keywords):
        with pytest.raises(SweepError, match=rf"is being written by another sweep \(pid {os.getpid()}\)") as refused:
            run_sweep(paper_numeric, SHORT, "tau_c", [9e-3], out=out, resume=True, progress=False)
        refusals.append(str(refused.value))
        return real(*arguments, **keywords)

    monkeypatch.setattr(sweep_module, "steady_state", steady_state_while_another_sweep_tries)
    run_sweep(paper_numeric, SHORT, "tau_c", VALUES[:4], out=out, workers=2, batch=2, progress=False)
    assert len(refusals) == 4 and "choose another --out" in refusals[0]
    assert _values_in(out) == VALUES[:4]  # the first sweep's rows are all there
    assert not (tmp_path / ".sweep.csv.lock").exists()  # released and removed


def test_a_lock_held_by_another_process_is_named_and_then_free(paper_numeric, tmp_path):
    out = tmp_path / "sweep.csv"
    holder = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import fcntl, os, sys, time
        descriptor = os.open({str(tmp_path / '.sweep.csv.lock')!r}, os.O_RDWR | os.O_CREAT)
        fcntl.flock(descriptor, fcntl.LOCK_EX)
        os.write(descriptor, f"{{os.getpid()}}\\n".encode())
        print("locked", flush=True)
        time.sleep(60)
        """)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(SweepError, match=rf"being written by another sweep \(pid {holder.pid}\)"):
            run_sweep(paper_numeric, SHORT, "tau_c", [1e-3], out=out, progress=False)
        assert not out.exists()
    finally:
        holder.kill()
        holder.wait()
    run_sweep(paper_numeric, SHORT, "tau_c", [1e-3], out=out, progress=False)
    assert _values_in(out) == [1e-3]


# -- 3. Ctrl-C keeps the first batches, and the bar counts runs -------------------------


def test_default_batches_are_one_run_per_thread_so_ctrl_c_keeps_rows(paper_numeric, tmp_path, monkeypatch):
    out = tmp_path / "sweep.csv"
    _interrupt_at_run(monkeypatch, 3)
    with pytest.raises(SweepInterrupted) as interrupted:
        run_sweep(paper_numeric, SHORT, "tau_c", VALUES, out=out, workers=2, progress=False)
    assert (interrupted.value.path, interrupted.value.kept, interrupted.value.ran, interrupted.value.todo) == (
        out, 2, 2, 6)
    assert isinstance(interrupted.value, KeyboardInterrupt) and _values_in(out) == VALUES[:2]


def test_ctrl_c_before_any_run_finished_writes_nothing(paper_numeric, tmp_path, monkeypatch):
    out = tmp_path / "sweep.csv"
    _interrupt_at_run(monkeypatch, 1)
    with pytest.raises(SweepInterrupted, match="no table was written") as interrupted:
        run_sweep(paper_numeric, SHORT, "tau_c", VALUES, out=out, workers=2, progress=False)
    assert interrupted.value.path is None and not out.exists()


def test_later_batches_fill_about_the_aimed_seconds():
    assert _next_batch_size(2, 1.0, 2) == 2 * int(sweep_module.BATCH_SECONDS)  # 1 s a round
    assert _next_batch_size(2, 60.0, 2) == 2  # slow runs: still one run per thread
    assert _next_batch_size(2, 1e-4, 2) == sweep_module.MAXIMUM_BATCH
    assert _next_batch_size(4, 2.0, 8) == 4 * int(sweep_module.BATCH_SECONDS)  # two rounds of 1 s


def test_the_progress_bar_counts_runs(paper_numeric, progress_bars):
    bars = progress_bars
    run_sweep(paper_numeric, SHORT, "tau_c", VALUES[:5], workers=2, batch=2, progress=True)
    (bar,) = bars
    assert bar.settings["total"] == 5 and bar.settings["unit"] == "run"
    assert bar.updates == [2, 2, 1]  # after each batch, in runs


@pytest.mark.parametrize("interrupt_at,words,kept", [
    (3, "keeps 2 finished run(s)", 2),
    (1, "no table was written", None),
])
def test_the_cli_says_what_ctrl_c_kept(tmp_path, capsys, monkeypatch, interrupt_at, words, kept):
    out = tmp_path / "sweep.csv"
    _interrupt_at_run(monkeypatch, interrupt_at)
    arguments = ["sweep", "paper2022", "--parameter", "tau_c", "--values", "1e-3:6e-3:6", "--t-end", "40",
                 "--dt", "0.02", "--workers", "2", "--out", str(out), "--no-progress"]
    assert main(arguments) == 130
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err
    if kept is None:
        assert not out.exists() and "--resume" not in err
    else:
        assert str(out) in err and "--resume" in err and len(read_table(out)[1]) == kept


# -- 4. every cell of a resumed table is checked ----------------------------------------


@pytest.mark.parametrize("column,bad,words", [
    ("steps", "10", "10' steps, but this sweep takes 2000"),
    ("phi_end", "abc", "is not a number"),
    ("steady_converged", "maybe", "is not True or False"),
    ("t_end", "39.5", "but this sweep ends at t_end = 40.0"),
    ("value", "inf", "is not a finite number"),
    ("L_ss", "1_0", "is not a number"),
])
def test_a_bad_cell_is_named_by_file_line_and_column(paper_numeric, tmp_path, column, bad, words):
    out = tmp_path / "sweep.csv"
    run_sweep(paper_numeric, SHORT, "tau_c", [1e-3, 2e-3], out=out, progress=False)
    lines = out.read_text().splitlines()
    cells = lines[3].split(",")
    cells[sweep_module.COLUMNS.index(column)] = bad
    lines[3] = ",".join(cells)
    out.write_text("\n".join(lines) + "\n")
    with pytest.raises(SweepError) as refused:
        run_sweep(paper_numeric, SHORT, "tau_c", [1e-3, 2e-3, 3e-3], out=out, resume=True, progress=False)
    assert f"{out}: line 4, column {column}" in str(refused.value) and words in str(refused.value)


def test_what_the_writer_writes_is_accepted(paper_numeric, tmp_path):
    out = tmp_path / "sweep.csv"
    run_sweep(paper_numeric, SHORT, "tau_c", [1e-3], out=out, progress=False)
    lines = out.read_text().splitlines()
    cells = lines[2].split(",")
    for column, written in (("phi_ss", repr(math.nan)), ("L_ss", repr(-math.inf)), ("steady_converged", "False")):
        cells[sweep_module.COLUMNS.index(column)] = written
    out.write_text("\n".join([*lines[:2], ",".join(cells)]) + "\n")
    resumed = run_sweep(paper_numeric, SHORT, "tau_c", [1e-3, 2e-3], out=out, resume=True, progress=False)
    assert resumed.ran == 1 and math.isnan(float(resumed.rows[0]["phi_ss"]))


def test_a_value_given_twice_in_the_table_is_named(tmp_path):
    path = tmp_path / "sweep.csv"
    row = "0.001,1,2,3,4,True,5,6"
    path.write_text('# curvedswim sweep {"parameter": "tau_c"}\n' + ",".join(sweep_module.COLUMNS) + "\n"
                    f"{row}\n\n{row}\n")
    with pytest.raises(SweepError, match="line 5: the value 0.001 is already on line 3"):
        read_table(path)


# -- 5. sizes -----------------------------------------------------------------------------


@pytest.mark.parametrize("text,count", [
    ("0.001:0.002:300000000", 300_000_000),
    ("log:1:2:100001", 100_001),
    (",".join(["1"] * 100_001), 100_001),
])
def test_too_many_values_are_refused_before_they_are_made(text, count):
    tracemalloc.start()
    try:
        with pytest.raises(SweepError, match=rf"{count} values .*at most {MAXIMUM_VALUES}"):
            parse_values(text)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 50e6  # bytes: the 3e8 values would have been 2.4 GB
    assert len(parse_values(f"0:1:{MAXIMUM_VALUES}")) == MAXIMUM_VALUES


# -- 6. gaits: content hashes and the harmonics guard -----------------------------------


def test_the_same_gait_from_a_file_a_csv_or_code_has_one_hash(tmp_path):
    layout = load_layout("paper2022")
    toml = tmp_path / "g.toml"
    toml.write_text('kind = "sinusoid"\nperiod = 10.73\n[theta_h]\namplitude = 0.35\n'
                    '[theta_v]\namplitude = 0.35\ncentre = 0.35\nphase = 1.5707963267948966\n')
    assert load_gait(toml, layout).content_hash == paper_gait(layout).content_hash
    (tmp_path / "g.csv").write_text(GAIT_CSV)
    in_code = Sampled(("theta_h", "theta_v"), [0, 1, 2, 3], [[0, 0.1, 0, -0.1], [0.3, 0.35, 0.4, 0.35]])
    assert load_gait(f"file:{tmp_path / 'g.csv'}", layout).content_hash == in_code.content_hash
    padded = Fourier(("a",), 5.0, {"a": {"cos": [0.1, 0.0], "sin": [-0.0]}})
    assert padded.content_hash == Fourier(("a",), 5.0, {"a": {"cos": [0.1]}}).content_hash


@pytest.mark.parametrize("make,changed", [
    (lambda x: paper_gait(period=10.73 + x), "period"),
    (lambda x: Sinusoid(("a", "b"), 5.0, [0.1, 0.2 + x]), "an amplitude"),
    (lambda x: Fourier(("a",), 5.0, {"a": {"mean": 0.1, "sin": [0.0, 0.2 + x]}}), "a coefficient"),
    (lambda x: Strokes(("a",), [[0.0, 0.1 + x]], [1.0, 2.0]), "a corner"),
    (lambda x: Strokes(("a",), [[0.0, 0.1]], [1.0, 2.0 + x]), "a duration"),
    (lambda x: Sampled(("a",), [0, 1, 2, 3], [[0, 0.1, 0.2 + x, 0.1]]), "a sample"),
])
def test_any_changed_number_changes_the_hash(make, changed):
    assert make(0.0).content_hash == make(0.0).content_hash, changed
    assert make(1e-12).content_hash != make(0.0).content_hash, changed


def test_the_kind_is_part_of_the_hash():
    assert Strokes(("a",), [[0.0, 0.1]], [1.0, 2.0]).content_hash != Strokes(
        ("a",), [[0.0, 0.1]], [1.0, 2.0], profile="cosine").content_hash
    assert Sinusoid(("a",), 5.0, [0.1]).content_hash != Fourier(("a",), 5.0, {"a": {"sin": [0.1]}}).content_hash


def test_an_absurd_number_of_harmonics_is_refused():
    with pytest.raises(GaitError, match="20000 harmonics; a Fourier gait takes at most 1000"):
        Fourier(("a",), 5.0, {"a": {"cos": [0.01] * 20_000}})
    assert Fourier(("a",), 5.0, {"a": {"cos": [0.0] * 1000}}).harmonics == 1000
