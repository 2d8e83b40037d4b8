"""Hostile recordings for identify (a fresh pass after issue 23): a recording CSV is read only
if it is a regular file under a size cap, its header is checked before its rows are split, and
no message quotes the file's text."""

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
