"""A fresh hostile pass after the fixes of issue 23 (new probes, each failing before its fix).

Recordings for identify: a recording CSV is read only if it is a regular file under a size cap,
its header is checked before its rows are split, and no message quotes the file's text.  Periods
and steps: a period map refuses a period of more steps than the steps limit (steady and theory
ran for days), a gait's period outside what a double can turn into 2 pi / T is one line (an
OverflowError traceback).  Warnings: the command prints each as one line, and never advises
chmod on a shared folder such as /tmp."""

import os
import subprocess
import sys

import pytest

from curvedswim.identify import IdentificationError
from curvedswim.identify.recording import read_recording

MARKER = "zebra-7Qx"  # a text that must never reach a message


def test_a_recording_that_is_not_a_regular_file_is_refused_at_once(tmp_path):
    """On main, identify --envelope /dev/zero filled the memory and a FIFO blocked for good."""
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    for path, kind in (("/dev/zero", "character device"), (fifo, "named pipe")):
        run = subprocess.run(
            [sys.executable, "-m", "curvedswim", "identify", "paper2022", "--envelope", str(path)],
            capture_output=True, text=True, timeout=60,
        )
        assert run.returncode == 2, run.stderr
        assert kind in run.stderr and "Traceback" not in run.stderr
        assert len(run.stderr.strip().splitlines()) == 1


def test_a_recording_larger_than_the_cap_is_refused(tmp_path, monkeypatch):
    path = tmp_path / "big.csv"
    path.write_text("t,theta_h,theta_v,phi\n" + "0,0,0.35,0\n" * 1000)
    monkeypatch.setenv("CURVEDSWIM_MAX_CSV_BYTES", "1000")
    with pytest.raises(IdentificationError, match="larger than the 1000 bytes allowed"):
        read_recording(path)


def test_the_header_is_checked_before_the_rows_and_not_quoted(tmp_path):
    """A file that is not a recording at all (here: a passwd-like text, then a row the CSV reader
    cannot split) fails on its header, without the header's text; on main the message listed the
    header's cells, and every row was split before the header was looked at."""
    path = tmp_path / "passwd.csv"
    path.write_text(f"root:x:0:0:{MARKER}:/root:/bin/bash\n" + "0,0,0\n" * 10 + 'a,"b\0\n')
    with pytest.raises(IdentificationError) as caught:
        read_recording(path)
    message = str(caught.value)
    assert "line 1: missing column(s) 't', 'theta_h', 'theta_v', 'phi'" in message
    assert MARKER not in message


def test_a_bad_cell_is_named_by_line_and_column_not_quoted(tmp_path):
    rows = "\n".join(f"{0.1 * k:.1f},0.0,0.35,{0.01 * k}" for k in range(12))
    path = tmp_path / "cell.csv"
    path.write_text("t,theta_h,theta_v,phi\n" + rows.replace("0.3,0.0,0.35,0.03", f"0.3,0.0,0.35,{MARKER}"))
    with pytest.raises(IdentificationError, match=r"line 5 \(data row 4\), column 'phi': not a number") as caught:
        read_recording(path)
    assert MARKER not in str(caught.value)


def test_a_byte_order_mark_is_dropped(tmp_path):
    rows = "\n".join(f"{0.1 * k:.1f},0.0,0.35,{0.01 * k}" for k in range(12))
    plain, marked = tmp_path / "plain.csv", tmp_path / "bom.csv"
    plain.write_text("t,theta_h,theta_v,phi\n" + rows)
    marked.write_bytes(b"\xef\xbb\xbf" + plain.read_bytes())
    assert (read_recording(marked)["phi"] == read_recording(plain)["phi"]).all()


def curvedswim(*argv, timeout=120, **environment):
    return subprocess.run(
        [sys.executable, "-m", "curvedswim", *argv], capture_output=True, text=True,
        timeout=timeout, env={**os.environ, **environment},
    )


@pytest.mark.parametrize("argv", [
    ["steady", "paper2022", "--dt", "1e-9"],  # 1.07e10 steps a period
    ["theory", "paper2022", "--period", "1e9", "--json"],  # 1e11 steps a period
])
def test_a_period_of_more_steps_than_the_limit_is_refused_at_once(argv):
    """On main both ran past 180 s (the period map marched whatever T / dt asked)."""
    run = curvedswim(*argv, timeout=60)
    assert run.returncode == 2, run.stderr
    assert "steps (T / dt) is above the limit" in run.stderr and "CURVEDSWIM_MAX_STEPS" in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("period", ["1e300", "1e-300", "5e9"])
def test_a_gait_period_outside_its_range_is_one_line(tmp_path, period):
    """On main, period = 1e300 or 1e-300 in a sinusoid TOML was an OverflowError traceback."""
    gait = tmp_path / "g.toml"
    gait.write_text(
        f"kind = 'sinusoid'\nperiod = {period}\n"
        "[theta_h]\namplitude = 0.35\ncentre = 0.0\nphase = 0.0\n"
        "[theta_v]\namplitude = 0.35\ncentre = 0.35\nphase = 1.5707963267948966\n"
    )
    run = curvedswim("simulate", "paper2022", "--gait", f"file:{gait}", "--t-end", "20", "--json")
    assert run.returncode == 2, run.stderr
    assert "is outside 1e-12 s to 2e+09 s" in run.stderr and "Traceback" not in run.stderr


def test_a_shared_cache_folder_is_one_warning_line_without_chmod(tmp_path):
    """On main the warning came with Python's source line, and for /tmp advised chmod go-w /tmp."""
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o1777)  # as /tmp is
    run = curvedswim("theory", "paper2022", "--json", CURVEDSWIM_CACHE=str(shared))
    assert run.returncode == 0, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("curvedswim: warning: the cache folder")
    assert "chmod" not in lines[0] and "set CURVEDSWIM_CACHE to a folder of your own" in lines[0]
    assert os.listdir(shared) == []  # nothing read or written there


@pytest.mark.parametrize("output_dt", [float("nan"), float("inf"), -0.1, 0.0])
def test_an_unusable_output_step_is_a_clear_error(output_dt):
    """On main (after the grid was made one rule) simulate(..., output_dt=nan) was a bare
    ValueError from round(); a negative one was taken as every step."""
    from curvedswim import CurvedswimError, Scenario, Swimmer
    from curvedswim.dynamics.simulate import simulate

    swimmer = Swimmer.from_layout("paper2022")
    scenario = Scenario(t_end=20.0)
    with pytest.raises(CurvedswimError, match="output_dt must be"):
        simulate(swimmer.numeric, scenario.build_gait(swimmer.layout),
                 scenario.build_environment(swimmer.numeric), 20.0, 0.01, output_dt=output_dt)


def test_a_gait_files_terminal_escape_is_printed_escaped(tmp_path):
    """A review found that a gait TOML's table name reached the terminal raw (the layout parser
    escapes its messages, the gait reader did not): every line the command prints is escaped."""
    gait = tmp_path / "g.toml"
    gait.write_text('kind = "sinusoid"\nperiod = 10.0\n["x\\u001b[31mRED"]\namplitude = 0.1\n')
    run = curvedswim("simulate", "paper2022", "--gait", f"file:{gait}", "--t-end", "20")
    assert run.returncode == 2, run.stderr
    assert "\x1b" not in run.stderr and "\\x1b[31mRED" in run.stderr


def test_a_header_of_many_distinct_columns_is_refused_at_once(tmp_path):
    """header.count(column) per column made a 40 000-column header take 31 s to refuse (a
    quadratic count); 200 000 columns would have taken about 13 minutes."""
    path = tmp_path / "wide.csv"
    path.write_text(",".join(f"c{k}" for k in range(200_000)) + "\n")
    run = curvedswim("identify", "paper2022", "--envelope", str(path), timeout=60)
    assert run.returncode == 2 and "missing column(s) 't'" in run.stderr


def test_an_unknown_method_is_refused_with_or_without_a_step():
    """Scenario(method="bogus", dt=0.01) was accepted and failed deep inside a run."""
    from curvedswim import CurvedswimError, Scenario

    for settings in ({}, {"dt": 0.01}):
        with pytest.raises(CurvedswimError, match="bogus"):
            Scenario(method="bogus", **settings)
