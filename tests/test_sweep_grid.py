"""Grids of sweeps (issue 18): every point equals its own simulation, the dask backend gives
the threads' numbers, a killed sweep loses no finished chunk and resumes to the same table,
damaged chunks are named and rerun, and the one-parameter table is unchanged."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from curvedswim.sweeps import chunks as chunks_module
from curvedswim.sweeps.chunks import ChunkStore, ChunkWarning
from curvedswim.cli import main
from curvedswim.sweeps.cluster import run_grid
from curvedswim.sweeps.grid import Grid, grid_header
from curvedswim.scenario import Scenario
from curvedswim.dynamics.simulate import simulate
from curvedswim.sweeps.sweep import SweepError, parse_values, run_sweep
from curvedswim.swimmer import Swimmer

SHORT = Scenario(method="rk4", dt=0.02, t_end=40.0)
SHORT_FLAGS = ["--method", "rk4", "--dt", "0.02", "--t-end", "40"]
GRID = Grid(("tau_c", "phase_offset_deg"), ((1e-3, 3e-3, 5e-3), (-60.0, 30.0)))


@pytest.fixture(scope="module")
def numeric():
    return Swimmer.from_layout("paper2022").turning_model("test")


def _grid(numeric, folder, grid=GRID, scenario=SHORT, **options):
    folder = Path(folder)
    return run_grid(
        numeric,
        "paper2022",
        grid,
        scenario,
        table=folder / "table.csv",
        folder=folder / "chunks",
        progress=False,
        **options,
    )


def _table(path):
    lines = Path(path).read_text().splitlines()
    return json.loads(lines[0].split(" ", 3)[3]), list(csv.DictReader(lines[1:]))


def test_every_grid_point_equals_its_own_simulation(numeric, tmp_path):
    result = _grid(numeric, tmp_path, chunk_points=2)
    header, rows = _table(tmp_path / "table.csv")
    assert list(rows[0]) == [
        "tau_c",
        "phase_offset_deg",
        "phi_end",
        "L_end",
        "phi_ss",
        "L_ss",
        "steady_converged",
        "t_end",
        "steps",
    ]
    assert header["parameter"] == ["tau_c", "phase_offset_deg"] and header["grid"] == "product"
    assert "tau_c" not in header["scenario"] and "phase_offset_deg" not in header["scenario"]
    points = [(float(r["tau_c"]), float(r["phase_offset_deg"])) for r in rows]
    assert points == [(t, p) for t in GRID.values[0] for p in GRID.values[1]]  # each once, in order
    assert result["ran"] == 6 and rows == result["rows"]
    for row in rows:
        run = SHORT.replace(
            tau_c=float(row["tau_c"]), phase_offset_deg=float(row["phase_offset_deg"])
        )
        alone = simulate(
            numeric,
            run.build_gait(numeric.layout),
            run.build_environment(numeric),
            run.t_end,
            run.dt,
            run.method,
        )
        assert float(row["phi_end"]) == pytest.approx(alone.phi[-1], rel=1e-12, abs=1e-15)
        assert float(row["L_end"]) == pytest.approx(alone.L[-1], rel=1e-12, abs=1e-17)


def test_the_inner_parameter_leaves_the_gait_alone():
    assert Grid(("phase_offset_deg", "tau_c"), ((0.0, 1.0), (1e-3,))).inner == "tau_c"
    assert Grid(("period", "amplitude_h"), ((9.0,), (0.2,))).inner == "period"
    chunks = Grid(("phase_offset_deg", "tau_c"), ((0.0, 1.0), (1e-3, 2e-3, 3e-3))).chunks(2)
    assert [len(c.values) for c in chunks] == [2, 1, 2, 1]
    assert all(c.inner == "tau_c" for c in chunks)


def test_the_local_cluster_gives_the_threads_numbers(numeric, tmp_path):
    pytest.importorskip("distributed")
    threads = _grid(numeric, tmp_path / "threads", chunk_points=2)
    cluster = _grid(numeric, tmp_path / "local", chunk_points=2, scheduler="local", workers=2)
    assert len(threads["rows"]) == len(cluster["rows"]) == 6
    for one, other in zip(threads["rows"], cluster["rows"]):
        assert one.keys() == other.keys()
        for key in one:
            if key == "steady_converged":
                assert one[key] == other[key]
            else:
                assert float(one[key]) == pytest.approx(float(other[key]), rel=1e-12, abs=1e-300)


def test_zip_pairs_the_values(numeric, tmp_path):
    grid = Grid(("tau_c", "phase_offset_deg"), ((1e-3, 3e-3), (-60.0, 30.0)), zip=True)
    rows = _grid(numeric, tmp_path, grid)["rows"]
    assert [(float(r["tau_c"]), float(r["phase_offset_deg"])) for r in rows] == [
        (1e-3, -60.0),
        (3e-3, 30.0),
    ]
    with pytest.raises(SweepError, match="equal length"):
        Grid(("tau_c", "phase_offset_deg"), ((1e-3, 3e-3), (30.0,)), zip=True)


def test_resume_with_other_settings_is_refused(numeric, tmp_path):
    _grid(numeric, tmp_path)
    with pytest.raises(SweepError, match="exists"):
        _grid(numeric, tmp_path)
    with pytest.raises(SweepError, match=r"scenario\.t_end: 40 in the table, 41 now"):
        _grid(numeric, tmp_path, scenario=SHORT.replace(t_end=41.0), resume=True)
    assert _grid(numeric, tmp_path, resume=True)["ran"] == 0


@pytest.mark.parametrize("damage", ["unparsable", "columns", "hash"])
def test_a_damaged_chunk_is_named_and_rerun(numeric, tmp_path, damage, monkeypatch):
    monkeypatch.setattr(chunks_module, "parquet_available", lambda: False)  # text to damage
    first = _grid(numeric, tmp_path, chunk_points=2)
    original = (tmp_path / "table.csv").read_text()
    folder = tmp_path / "chunks"
    victim = sorted(folder.glob("chunk-*"))[1]
    text = victim.read_text()
    points = len(text.splitlines()) - 1
    if damage == "unparsable":
        victim.write_bytes(b"\xff\xfe\x00 not a table")
    elif damage == "columns":
        victim.write_text(text.replace("phi_end", "phi_final", 1))
    else:  # a value changed and the manifest's digest made to match: the point hash catches it
        lines = text.splitlines()
        cells = lines[1].split(",")
        cells[1] = repr(float(cells[1]) * 1.5)
        lines[1] = ",".join(cells)
        victim.write_text("\n".join(lines) + "\n")
        manifest = json.loads((folder / "manifest.json").read_text())
        import hashlib

        manifest["files"][victim.name] = hashlib.sha256(victim.read_bytes()).hexdigest()
        (folder / "manifest.json").write_text(json.dumps(manifest))
    with pytest.warns(ChunkWarning, match=victim.name):
        resumed = _grid(numeric, tmp_path, chunk_points=2, resume=True)
    assert resumed["ran"] == points and resumed["warnings"]
    assert (tmp_path / "table.csv").read_text() == original
    assert resumed["rows"] == first["rows"]


def test_a_killed_sweep_keeps_its_chunks_and_resumes_to_the_same_table(numeric, tmp_path):
    flags = ["--method", "rk4", "--dt", "0.02", "--t-end", "400"]
    grid = [
        "--parameter",
        "tau_c",
        "--values",
        "1e-3:6e-3:6",
        "--parameter",
        "phase_offset_deg",
        "--values",
        "-60,30",
    ]
    command = [
        sys.executable,
        "-m",
        "curvedswim",
        "sweep",
        "paper2022",
        *grid,
        *flags,
        "--chunk",
        "1",
        "--workers",
        "1",
        "--no-progress",
    ]
    out = tmp_path / "killed"
    process = subprocess.Popen([*command, "--out", str(out)], cwd=tmp_path)
    deadline = time.monotonic() + 120
    manifest = out / "chunks" / "manifest.json"

    def a_chunk_is_listed():  # the chunk file is written before the manifest names it
        try:
            return "chunk-" in manifest.read_text()
        except OSError:
            return False

    while not a_chunk_is_listed() and time.monotonic() < deadline:
        assert process.poll() is None, "the sweep ended before writing a chunk"
        time.sleep(0.01)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    assert not (out / "table.csv").exists(), "the sweep finished before it was killed"
    store = ChunkStore(
        out / "chunks",
        *_store_settings(
            numeric,
            Scenario(method="rk4", dt=0.02, t_end=400.0),
            Grid(("tau_c", "phase_offset_deg"), (tuple(parse_values("1e-3:6e-3:6")), (-60.0, 30.0))),
        ),
    )
    assert store.load() == [] and 1 <= len(store.rows) < 12  # every chunk written is whole
    kept = dict(store.rows)
    assert (
        main(
            [
                "sweep",
                "paper2022",
                *grid,
                *flags,
                "--chunk",
                "1",
                "--no-progress",
                "--resume",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    assert (
        main(
            ["sweep", "paper2022", *grid, *flags, "--no-progress", "--out", str(tmp_path / "whole")]
        )
        == 0
    )
    assert (out / "table.csv").read_text() == (tmp_path / "whole" / "table.csv").read_text()
    store.load()
    assert all(store.rows[key] == row for key, row in kept.items())


def _store_settings(numeric, scenario, grid=None):
    grid = grid or Grid(("tau_c", "phase_offset_deg"), ((1e-3,), (30.0,)))
    header, steps, t_end = grid_header(numeric.layout, grid, scenario, False)
    return header, grid.parameters, False, steps, t_end


def test_a_grid_resumed_with_other_values_is_refused(numeric, tmp_path):
    arguments = ["sweep", "paper2022", *SHORT_FLAGS, "--parameter", "tau_c", "--values", "1e-3,2e-3",
                 "--parameter", "phase_offset_deg", "--values", "30", "--out", str(tmp_path / "g") + "/",
                 "--no-progress"]
    assert main(arguments) == 0
    table = (tmp_path / "g" / "table.csv").read_text()
    changed = [value if value != "1e-3,2e-3" else "1e-3,3e-3" for value in arguments]
    assert main([*changed, "--resume"]) == 2  # refused: the table keeps the grid it holds
    assert (tmp_path / "g" / "table.csv").read_text() == table


def test_the_one_parameter_table_is_unchanged(numeric, tmp_path):
    values = [1e-3, 2e-3, 4e-3]
    run_sweep(numeric, SHORT, "tau_c", values, out=tmp_path / "plain.csv", progress=False)
    assert (
        main(
            [
                "sweep",
                "paper2022",
                "--parameter",
                "tau_c",
                "--values",
                "1e-3,2e-3,4e-3",
                *SHORT_FLAGS,
                "--no-progress",
                "--out",
                str(tmp_path / "folder"),
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "sweep",
                "paper2022",
                "--parameter",
                "tau_c",
                "--values",
                "1e-3,2e-3,4e-3",
                *SHORT_FLAGS,
                "--no-progress",
                "--out",
                str(tmp_path / "file.csv"),
            ]
        )
        == 0
    )
    plain = (tmp_path / "plain.csv").read_text()
    assert plain.splitlines()[1] == "value,phi_end,L_end,phi_ss,L_ss,steady_converged,t_end,steps"
    assert (tmp_path / "folder" / "table.csv").read_text() == plain
    assert (tmp_path / "file.csv").read_text() == plain
    assert not (tmp_path / "file.chunks").exists()  # one parameter, FILE.csv: today's sweep


def test_without_dask_threads_work_and_local_names_the_extra(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    monkeypatch.setitem(sys.modules, "dask", None)
    grid = [
        "--parameter",
        "tau_c",
        "--values",
        "1e-3,2e-3",
        "--parameter",
        "phase_offset_deg",
        "--values",
        "30",
    ]
    assert (
        main(
            [
                "sweep",
                "paper2022",
                *grid,
                *SHORT_FLAGS,
                "--no-progress",
                "--out",
                str(tmp_path / "threads"),
                "--plot",
                str(tmp_path / "map.png"),
            ]
        )
        == 0
    )
    assert (tmp_path / "map.png").stat().st_size > 0
    capsys.readouterr()
    assert (
        main(
            [
                "sweep",
                "paper2022",
                *grid,
                *SHORT_FLAGS,
                "--scheduler",
                "local",
                "--out",
                str(tmp_path / "local"),
            ]
        )
        == 2
    )
    assert 'pip install -e ".[cluster]"' in capsys.readouterr().err
    assert not (tmp_path / "local").exists()


def test_bad_grid_flags_are_refused(tmp_path, capsys):
    base = ["sweep", "paper2022", *SHORT_FLAGS, "--out", str(tmp_path / "g")]
    two_and_three = [
        "--parameter",
        "tau_c",
        "--values",
        "1e-3",
        "--parameter",
        "eta",
        "--values",
        "0",
        "--values",
        "1e-5",
    ]
    assert main([*base, *two_and_three]) == 2
    assert "one --values per --parameter" in capsys.readouterr().err
    three = [
        "--parameter",
        "tau_c",
        "--values",
        "1e-3",
        "--parameter",
        "eta",
        "--values",
        "0",
        "--parameter",
        "v_s",
        "--values",
        "0.01",
    ]
    assert main([*base, *three, "--plot", str(tmp_path / "p.png")]) == 2
    assert "--plot draws one or two parameters" in capsys.readouterr().err
    assert (
        main(
            [
                *base,
                "--parameter",
                "tau_c",
                "--values",
                "1e-3",
                "--parameter",
                "tau_c",
                "--values",
                "2e-3",
            ]
        )
        == 2
    )
    assert "given twice" in capsys.readouterr().err
    assert main([*base, "--parameter", "tau_c", "--values", "1e-3", "--scheduler", "udp://x"]) == 2
    assert "--scheduler must be" in capsys.readouterr().err


def test_a_steady_grid_row_is_the_orbit_of_its_point(numeric, tmp_path):
    grid = Grid(("tau_c", "phase_offset_deg"), ((2e-3, 4e-3), (60.0,)))
    scenario = Scenario(method="rk4", dt=0.02)
    rows = _grid(numeric, tmp_path, grid, scenario, steady=True)["rows"]
    assert list(rows[0])[-2:] == ["floquet_max", "drift_per_cycle"]
    swimmer = Swimmer.from_layout("paper2022")
    for row in rows:
        point = scenario.replace(tau_c=float(row["tau_c"]), phase_offset_deg=60.0)
        orbit = swimmer.steady(point.build_gait(numeric.layout), point)
        assert float(row["phi_ss"]) == pytest.approx(orbit.phi_ss, rel=1e-6, abs=1e-9)


def test_parquet_chunks_when_pyarrow_is_there(numeric, tmp_path):
    pytest.importorskip("pyarrow.parquet")
    first = _grid(numeric, tmp_path, chunk_points=2)
    files = sorted((tmp_path / "chunks").glob("chunk-*"))
    assert files and all(f.suffix == ".parquet" for f in files)
    import pyarrow.parquet

    points = pyarrow.parquet.read_table(files[0]).num_rows
    files[0].write_bytes(files[0].read_bytes()[: len(files[0].read_bytes()) // 2])
    with pytest.warns(ChunkWarning, match=files[0].name):
        resumed = _grid(numeric, tmp_path, chunk_points=2, resume=True)
    assert resumed["ran"] == points and resumed["rows"] == first["rows"]
