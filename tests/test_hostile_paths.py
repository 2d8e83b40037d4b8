"""Hostile paths around a sweep's files (issue 23, items 5, 7, 15-17 in part): one lock per real
table (also through a symbolic link), chunk manifests confined to their folder, chunk files
read only when regular, damaged chunks rerun, stale temporary and lock files cleaned, and
``--csv -`` as standard output."""

import csv
import hashlib
import io
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from curvedswim.sweeps import chunks as chunks_module
from curvedswim.sweeps.chunks import CHUNK_NAME, ChunkWarning
from curvedswim.cli import main
from curvedswim.sweeps.cluster import run_grid
from curvedswim.files import read_regular, NotRegularFile, write_atomic
from curvedswim.sweeps.grid import Grid
from curvedswim.scenario import Scenario
from curvedswim.sweeps.sweep import SweepError, table_lock
from curvedswim.swimmer import Swimmer

SHORT = Scenario(method="rk4", dt=0.02, t_end=40.0)
SHORT_FLAGS = ["--method", "rk4", "--dt", "0.02", "--t-end", "40"]
GRID = Grid(("tau_c", "phase_offset_deg"), ((1e-3, 3e-3, 5e-3), (-60.0, 30.0)))
GRID_FLAGS = ["--parameter", "tau_c", "--values", "1e-3,3e-3,5e-3",
              "--parameter", "phase_offset_deg", "--values", "-60,30"]  # fmt: skip
MARKER = "0.123456789012345"  # a phi_ss no run of this grid gives


@pytest.fixture(scope="module")
def numeric():
    return Swimmer.from_layout("paper2022").turning_model("test")


@pytest.fixture
def csv_chunks(monkeypatch):
    monkeypatch.setattr(chunks_module, "parquet_available", lambda: False)  # text to plant


def _grid(numeric, folder, **options):
    folder = Path(folder)
    return run_grid(numeric, "paper2022", GRID, SHORT, table=folder / "table.csv",
                    folder=folder / "chunks", progress=False, chunk_points=2, **options)  # fmt: skip


def _manifest(folder) -> dict:
    return json.loads((Path(folder) / "manifest.json").read_text())


def _save_manifest(folder, manifest):
    (Path(folder) / "manifest.json").write_text(json.dumps(manifest))


def _relist(folder, name, path):
    """The manifest lists ``name`` with the digest of the file at ``path`` (a planted file
    looks exactly like one the sweep wrote)."""
    manifest = _manifest(folder)
    manifest["files"][name] = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    _save_manifest(folder, manifest)


# -- 5. one lock per real file --------------------------------------------------------------


def test_a_table_named_through_a_link_takes_the_same_lock(tmp_path):
    table = tmp_path / "a.csv"
    (tmp_path / "link.csv").symlink_to(table)
    with table_lock(table):
        with pytest.raises(SweepError, match=rf"is being written by another sweep \(pid {os.getpid()}\)"):
            with table_lock(tmp_path / "link.csv"):
                pass
    with table_lock(tmp_path / "link.csv"):  # and the other way round
        with pytest.raises(SweepError, match="is being written by another sweep"):
            with table_lock(table):
                pass
    assert sorted(os.listdir(tmp_path)) == ["link.csv"]  # no lock file left


def test_a_grid_folder_named_through_a_link_takes_the_same_lock(tmp_path):
    (tmp_path / "sweep").mkdir()
    (tmp_path / "elsewhere").symlink_to(tmp_path / "sweep")
    with table_lock(tmp_path / "sweep" / "table.csv"):
        with pytest.raises(SweepError, match="is being written by another sweep"):
            with table_lock(tmp_path / "elsewhere" / "table.csv"):
                pass


def test_the_cli_refuses_a_second_sweep_through_a_link(tmp_path, capsys):
    table = tmp_path / "a.csv"
    (tmp_path / "link.csv").symlink_to(table)
    with table_lock(table):  # a first sweep writing a.csv
        code = main(["sweep", "paper2022", "--parameter", "tau_c", "--values", "1e-3",
                     *SHORT_FLAGS, "--out", str(tmp_path / "link.csv"), "--no-progress"])  # fmt: skip
    error = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and "is being written by another sweep" in error[-1]
    assert "Traceback" not in "\n".join(error) and not table.exists()


def test_a_lock_file_that_is_a_link_is_refused_not_followed(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    (tmp_path / ".a.csv.lock").symlink_to(victim)
    with pytest.raises(SweepError, match=r"lock file .*symbolic link"):
        with table_lock(tmp_path / "a.csv"):
            pass
    assert victim.read_text() == "precious\n"  # not truncated for a pid


# -- 7. manifests confined to DIR/chunks ------------------------------------------------


def test_a_manifest_naming_files_outside_its_folder_reads_none_of_them(numeric, tmp_path, csv_chunks):
    out = tmp_path / "run"
    first = _grid(numeric, out)
    folder = out / "chunks"
    victims = sorted(folder.glob("chunk-*.csv"))
    lines = victims[0].read_text().splitlines()
    columns = lines[0].split(",")
    planted_rows = []
    for line in lines[1:]:  # the victim's own rows, point hashes valid, phi_ss the marker
        cells = line.split(",")
        cells[columns.index("phi_ss")] = MARKER
        planted_rows.append(",".join(cells))
    planted = "\n".join([lines[0], *planted_rows]) + "\n"
    (folder / "sub").mkdir()
    outside = {
        "../x.csv": out / "x.csv",
        "../../y.csv": tmp_path / "y.csv",
        str(tmp_path / "abs.csv"): tmp_path / "abs.csv",
        f"sub/{victims[0].name}": folder / "sub" / victims[0].name,
        "..": out,
    }
    manifest = _manifest(folder)
    del manifest["files"][victims[0].name]
    for name, path in outside.items():
        if path.is_dir():
            manifest["files"][name] = "0" * 64
            continue
        path.write_text(planted)
        manifest["files"][name] = hashlib.sha256(planted.encode()).hexdigest()
    _save_manifest(folder, manifest)
    victims[0].unlink()
    with pytest.warns(ChunkWarning) as caught:
        resumed = _grid(numeric, out, resume=True)
    said = [str(warning.message) for warning in caught]
    assert len(said) == len(outside)  # one line a refused name
    assert all("not a chunk file" in text and "\n" not in text for text in said)
    assert resumed["ran"] == len(planted_rows)
    assert resumed["rows"] == first["rows"]
    assert MARKER not in (out / "table.csv").read_text()
    rewritten = _manifest(folder)
    assert all(CHUNK_NAME.fullmatch(name) for name in rewritten["files"])
    assert all(CHUNK_NAME.fullmatch(name) for name in rewritten["points"].values())
    assert set(rewritten["files"]) == {p.name for p in folder.glob("chunk-*")}


def test_a_link_named_like_a_chunk_is_not_followed(numeric, tmp_path, csv_chunks):
    out = tmp_path / "run"
    first = _grid(numeric, out)
    folder = out / "chunks"
    victim = sorted(folder.glob("chunk-*.csv"))[0]
    text = victim.read_text().replace(first["rows"][0]["phi_ss"], MARKER)
    (tmp_path / "planted.csv").write_text(text)
    victim.unlink()
    victim.symlink_to(tmp_path / "planted.csv")
    _relist(folder, victim.name, tmp_path / "planted.csv")
    with pytest.warns(ChunkWarning, match="symbolic link"):
        resumed = _grid(numeric, out, resume=True)
    assert resumed["rows"] == first["rows"] and MARKER not in (out / "table.csv").read_text()


RESUME = """
import resource, sys, warnings
resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))  # /dev/zero must not eat the machine
from pathlib import Path
from curvedswim.sweeps import chunks
chunks.parquet_available = lambda: False
from curvedswim.sweeps.cluster import run_grid
from curvedswim.sweeps.grid import Grid
from curvedswim.scenario import Scenario
from curvedswim.swimmer import Swimmer
numeric = Swimmer.from_layout("paper2022").turning_model("test")
grid = Grid(("tau_c", "phase_offset_deg"), ((1e-3, 3e-3, 5e-3), (-60.0, 30.0)))
out = Path(sys.argv[1])
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    result = run_grid(numeric, "paper2022", grid, Scenario(method="rk4", dt=0.02, t_end=40.0),
                      table=out / "table.csv", folder=out / "chunks", progress=False,
                      chunk_points=2, resume=True)
for warning in caught:
    print("warning:", warning.message)
print("ran", result["ran"])
"""


def test_a_fifo_and_a_link_to_dev_zero_among_the_chunks_are_rerun_quickly(numeric, tmp_path, csv_chunks):
    out = tmp_path / "run"
    first = _grid(numeric, out)
    original = (out / "table.csv").read_text()
    folder = out / "chunks"
    fifo, zero = sorted(folder.glob("chunk-*.csv"))[:2]
    rerun = sum(len(path.read_text().splitlines()) - 1 for path in (fifo, zero))
    fifo.unlink()
    os.mkfifo(fifo)
    zero.unlink()
    zero.symlink_to("/dev/zero")
    (out / "table.csv").unlink()
    limit = 8 * 2**30
    started = time.monotonic()
    done = subprocess.run([sys.executable, "-c", RESUME.format(limit=limit), str(out)],
                          capture_output=True, text=True, timeout=60)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert time.monotonic() - started < 60
    said = done.stdout.splitlines()
    assert said[-1] == f"ran {rerun}"
    assert any(fifo.name in line and "named pipe" in line for line in said)
    assert any(zero.name in line and "symbolic link" in line for line in said)
    assert (out / "table.csv").read_text() == original
    assert first["ran"] == 6


def test_read_regular_refuses_what_is_not_a_bounded_regular_file(tmp_path):
    os.mkfifo(tmp_path / "pipe")
    (tmp_path / "zero").symlink_to("/dev/zero")
    (tmp_path / "big").write_bytes(b"x" * 101)
    with pytest.raises(NotRegularFile, match="named pipe"):
        read_regular(tmp_path / "pipe", 100)
    with pytest.raises(NotRegularFile, match="character device"):
        read_regular(tmp_path / "zero", 100)
    with pytest.raises(NotRegularFile, match="symbolic link"):
        read_regular(tmp_path / "zero", 100, follow_links=False)
    with pytest.raises(NotRegularFile, match="larger than the 100 bytes"):
        read_regular(tmp_path / "big", 100)
    assert read_regular(tmp_path / "big", 101) == b"x" * 101


# -- 15. damaged chunks and tables: warned and rerun, or one line --------------------------


def _big_field(text: str, columns) -> str:
    """``text`` (a chunk or table) with one phi_ss cell of 200 kB (a quoted CSV field)."""
    lines = text.splitlines()
    header = next(i for i, line in enumerate(lines) if line.split(",") == list(columns))
    cells = lines[header + 1].split(",")
    cells[list(columns).index("phi_ss")] = '"' + "1" * 200_000 + '"'
    lines[header + 1] = ",".join(cells)
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("damage", ["not-utf8", "big-field"])
def test_a_chunk_that_is_not_text_or_has_a_huge_field_is_rerun(numeric, tmp_path, csv_chunks, damage):
    out = tmp_path / "run"
    first = _grid(numeric, out)
    original = (out / "table.csv").read_text()
    folder = out / "chunks"
    victim = sorted(folder.glob("chunk-*.csv"))[1]
    text = victim.read_text()
    rerun = len(text.splitlines()) - 1
    if damage == "not-utf8":
        victim.write_bytes(text.encode().replace(b"True", b"Tr\xffe", 1).replace(b"False", b"F\xfflse", 1))
    else:
        victim.write_text(_big_field(text, text.splitlines()[0].split(",")))
    _relist(folder, victim.name, victim)  # the digest matches: the content itself is read
    with pytest.warns(ChunkWarning) as caught:
        resumed = _grid(numeric, out, resume=True)
    said = [str(warning.message) for warning in caught]
    assert len(said) == 1 and victim.name in said[0] and "run again" in said[0]
    assert "111111" not in said[0]  # the file's content is not echoed
    assert resumed["ran"] == rerun and resumed["rows"] == first["rows"]
    assert (out / "table.csv").read_text() == original


@pytest.mark.parametrize("damage", ["not-utf8", "big-field"])
def test_a_table_to_resume_that_is_not_text_or_has_a_huge_field_is_one_line(tmp_path, capsys, damage):
    table = tmp_path / "t.csv"
    sweep = ["sweep", "paper2022", "--parameter", "tau_c", "--values", "1e-3,2e-3", *SHORT_FLAGS,
             "--out", str(table), "--no-progress"]  # fmt: skip
    assert main(sweep) == 0
    text = table.read_text()
    if damage == "not-utf8":
        table.write_bytes(text.encode().replace(b"True", b"Tr\xffe").replace(b"False", b"F\xfflse"))
    else:
        from curvedswim.sweeps.sweep import COLUMNS

        table.write_text(_big_field(text, COLUMNS))
    capsys.readouterr()
    assert main([*sweep, "--resume"]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert str(table) in error[-1] and "Traceback" not in "\n".join(error)
    assert "111111" not in error[-1]


# -- 16. what a killed writer leaves is cleaned by the next write -------------------------

STALLED_WRITE = """
import os, sys, time
from curvedswim import files
def stall(descriptor):  # the data is written, the rename not yet made: the kill comes here
    print("writing", flush=True)
    time.sleep(600)
files.os.fsync = stall
files.write_atomic(sys.argv[1], "x" * 1_000_000)
"""


def _stalled_writer(path):
    writer = subprocess.Popen([sys.executable, "-c", STALLED_WRITE, str(path)],
                              stdout=subprocess.PIPE, text=True)  # fmt: skip
    assert writer.stdout.readline().strip() == "writing"
    return writer


def _temporaries(folder, name):
    return sorted(p.name for p in Path(folder).glob(f".{name}.*.tmp"))


def test_a_temporary_file_of_a_killed_write_is_removed_by_the_next_write(tmp_path):
    target = tmp_path / "table.csv"
    killed = _stalled_writer(target)
    try:
        left = _temporaries(tmp_path, "table.csv")
        assert len(left) == 1 and f".{killed.pid}@" in left[0]  # the writer's pid is in the name
        living = _stalled_writer(target)
        try:
            os.kill(killed.pid, signal.SIGKILL)
            killed.wait()
            assert len(_temporaries(tmp_path, "table.csv")) == 2  # SIGKILL cleans nothing
            write_atomic(target, "t,x\n")
            assert target.read_text() == "t,x\n"
            # the killed writer's file is gone; the living writer's is not touched
            assert _temporaries(tmp_path, "table.csv") == [
                name for name in _temporaries(tmp_path, "table.csv") if f".{living.pid}@" in name
            ] and len(_temporaries(tmp_path, "table.csv")) == 1
        finally:
            living.kill()
            living.wait()
        write_atomic(target, "t,x\n1,2\n")
        assert _temporaries(tmp_path, "table.csv") == []
    finally:
        killed.kill()
        killed.wait()


def test_old_temporary_files_go_and_other_files_stay(tmp_path):
    target = tmp_path / "a.csv"
    hour_ago = time.time() - 2 * 3600
    planted = {
        ".a.csv.4242@some-other-host.abcd1234.tmp": hour_ago,  # another host, old: stale
        ".a.csv.k2j4_x9q.tmp": hour_ago,  # an older version's name, old: stale
        ".a.csv.4343@some-other-host.abcd1234.tmp": None,  # another host, fresh: kept
        ".a.csv.notes.tmp": hour_ago,  # not a name write_atomic makes: kept
        ".b.csv.k2j4_x9q.tmp": hour_ago,  # another file's: kept
    }
    for name, when in planted.items():
        (tmp_path / name).write_text("partial")
        if when is not None:
            os.utime(tmp_path / name, (when, when))
    write_atomic(target, "t,x\n")
    assert sorted(os.listdir(tmp_path)) == sorted(
        ["a.csv", ".a.csv.4343@some-other-host.abcd1234.tmp", ".a.csv.notes.tmp",
         ".b.csv.k2j4_x9q.tmp"]
    )  # fmt: skip


HELD_LOCK = """
import sys, time
from pathlib import Path
from curvedswim.sweeps.sweep import table_lock
with table_lock(Path(sys.argv[1])):
    print("locked", flush=True)
    time.sleep(600)
"""


def test_a_lock_left_by_a_killed_sweep_is_taken_and_removed(tmp_path):
    table = tmp_path / "a.csv"
    holder = subprocess.Popen([sys.executable, "-c", HELD_LOCK, str(table)],
                              stdout=subprocess.PIPE, text=True)  # fmt: skip
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(SweepError, match=rf"another sweep \(pid {holder.pid}\)"):
            with table_lock(table):
                pass
    finally:
        os.kill(holder.pid, signal.SIGKILL)
        holder.wait()
    assert (tmp_path / ".a.csv.lock").read_text().strip() == str(holder.pid)  # left by the kill
    with table_lock(table):
        assert (tmp_path / ".a.csv.lock").read_text().strip() == str(os.getpid())
    assert not (tmp_path / ".a.csv.lock").exists()


# -- 17. --csv - is standard output ------------------------------------------------------


def test_csv_dash_prints_the_trajectory_and_writes_no_file(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run = ["simulate", "paper2022", "--t-end", "2"]
    assert main([*run, "--csv", "trajectory.csv"]) == 0
    capsys.readouterr()
    assert main([*run, "--csv", "-"]) == 0
    printed = capsys.readouterr()
    assert not (tmp_path / "-").exists()
    rows = list(csv.reader(io.StringIO(printed.out)))
    assert rows[0][:4] == ["t", "phi", "phi_bar", "L"] and len(rows) > 10
    assert printed.out == (tmp_path / "trajectory.csv").read_text()  # the table alone
    assert "phi_end" in printed.err  # the summary goes to standard error


@pytest.mark.parametrize(
    "flags, words",
    [
        (["--npz", "-"], "--npz -: this output cannot go to standard output"),
        (["--plot", "-"], "--plot -: this output cannot go to standard output"),
        (["--csv", "-", "--json"], "--csv - and --json both print to standard output"),
    ],
)
def test_dash_is_refused_where_it_cannot_be_standard_output(tmp_path, capsys, monkeypatch, flags, words):
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "paper2022", "--t-end", "2", *flags]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert words in error[-1]
    assert os.listdir(tmp_path) == []


def test_dash_is_refused_for_the_other_verbs_file_outputs(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["optimize", "paper2022", "--save", "-"]) == 2
    assert "--save -: this output cannot go to standard output" in capsys.readouterr().err
    assert os.listdir(tmp_path) == []


def test_the_temporary_file_names_carry_the_pid(tmp_path, monkeypatch):
    seen = []
    real = os.replace

    def spy(source, target):
        seen.append(Path(source).name)
        return real(source, target)

    monkeypatch.setattr(os, "replace", spy)
    write_atomic(tmp_path / "a.b.csv", "x")
    assert re.fullmatch(rf"\.a\.b\.csv\.{os.getpid()}@[A-Za-z0-9-]*\.[a-z0-9_]{{8}}\.tmp", seen[0])
    assert os.listdir(tmp_path) == ["a.b.csv"]


@pytest.mark.parametrize(
    "argv",
    [
        ["sweep", "paper2022", "--parameter", "tau_c", "--values", "1e-3,2e-3", "--out", "-"],
        ["reproduce", "--only", "table", "--out", "-"],
        ["derive", "paper2022", "--write", "--out", "-"],
        ["animate", "paper2022", "--out", "-"],
    ],
    ids=["sweep", "reproduce", "derive", "animate"],
)
def test_dash_is_refused_where_out_is_a_file_or_folder(argv, tmp_path, capsys, monkeypatch):
    """On main, sweep and reproduce took '-' for a folder and wrote -/table.csv, -/summary.csv."""
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    assert "argument --out: '-' (standard output) cannot take this output" in capsys.readouterr().err
    assert os.listdir(tmp_path) == []
