"""Issue 23, items 4, 12 and 16 (workers' folders): the dask path checks what it is sent and
what comes back, a grid's size is capped before its points are made, and workers leave no
temporary folders.

The dask tests share one small LocalCluster (one worker) whose temporary folder is a test
folder; the chunks are 2 points of a 40 s run.
"""

from __future__ import annotations

import copy
import dataclasses
import os
import sys
import threading
import time
import tracemalloc
from pathlib import Path

import pytest

from curvedswim.sweeps import cluster as cluster_module
from curvedswim.sweeps.chunks import ChunkStore
from curvedswim.cli import main
from curvedswim.sweeps.cluster import (
    BadChunk,
    WorkerMismatch,
    checked_rows,
    chunk_spec,
    code_identity,
    run_chunk,
    run_chunks,
)
from curvedswim.sweeps.grid import Chunk, Grid, grid_header, point_hash
from curvedswim.model.layout import read_layout_text
from curvedswim.limits import LimitError
from curvedswim.scenario import Scenario
from curvedswim.swimmer import Swimmer

SHORT = Scenario(method="rk4", dt=0.02, t_end=40.0)
PARAMETERS = ("tau_c", "phase_offset_deg")
CHUNK = Chunk("tau_c", (1e-3, 3e-3), (("phase_offset_deg", 30.0),))


@pytest.fixture(scope="module")
def numeric():
    return Swimmer.from_layout("paper2022").turning_model("test")


def _store(numeric, folder):
    grid = Grid(PARAMETERS, (CHUNK.values, (30.0,)))
    header, steps, t_end = grid_header(numeric.layout, grid, SHORT, False)
    return ChunkStore(folder, header, PARAMETERS, False, steps, t_end)


def _spec(layout_name="paper2022"):
    text, _ = read_layout_text("paper2022")
    return chunk_spec(text, layout_name, SHORT, CHUNK, False, PARAMETERS)


@pytest.fixture(scope="module")
def good(numeric):
    """A spec and the result run_chunk makes of it here (what an honest worker returns)."""
    spec = _spec()
    return spec, run_chunk(spec, 1, numeric)


def test_the_code_hash_is_the_sha256_of_the_package_sources(monkeypatch):
    import hashlib

    import curvedswim

    package = Path(curvedswim.__file__).resolve().parent

    def independent():
        digest = hashlib.sha256()
        for path in sorted(package.rglob("*.py"), key=lambda p: str(p.relative_to(package))):
            digest.update(str(path.relative_to(package)).encode() + b"\0")
            digest.update(hashlib.sha256(path.read_bytes()).digest())
        return digest.hexdigest()

    for _ in range(5):  # the sources may be edited while the tests run: retry then
        before = independent()
        monkeypatch.setattr(cluster_module, "code_identity", code_identity.__wrapped__)
        identity = cluster_module.code_identity()
        if independent() == before:
            break
    assert identity == {"version": curvedswim.__version__, "code_hash": before}


@pytest.mark.parametrize("key", ["version", "code_hash"])
def test_a_worker_refuses_a_task_of_another_curvedswim(numeric, key):
    spec = _spec()
    spec["client"] = {**spec["client"], key: "9.9.9" if key == "version" else "ab" * 32}
    with pytest.raises(WorkerMismatch) as refused:
        run_chunk(spec, 1, numeric)
    message = str(refused.value)
    assert "\n" not in message and "install the same curvedswim" in message
    own = code_identity()
    assert own["code_hash"][:12] in message and own["version"] in message
    assert ("9.9.9" if key == "version" else "abababababab") in message


class Sneaky(str):
    """A str whose type is not str: what a pickled payload could hand back."""


def _plant(result, change):
    planted = {**result, "rows": [dict(row) for row in result["rows"]]}
    change(planted)
    return planted


def _other_hash(result):
    header = {"version": "another"}
    row = result["rows"][0]
    row["point_hash"] = point_hash(header, PARAMETERS, [float(row[n]) for n in PARAMETERS])


PLANTS = {
    "a str subclass": (lambda r: r["rows"][0].update(phi_end=Sneaky("0.1")), "type Sneaky"),
    "a float cell": (lambda r: r["rows"][0].update(phi_end=0.1), "not a string cell"),
    "a numpy cell": (
        lambda r: r["rows"][1].update(L_end=__import__("numpy").float64(1.0)),
        "type float64",
    ),
    "a tuple": (lambda r: r.update(rows=tuple(r["rows"])), "type tuple"),
    "an object": (lambda r: r["rows"][0].update(extra=object()), "type object"),
    "an extra column": (lambda r: r["rows"][0].update(extra="1.0"), "the columns must be"),
    "a missing column": (lambda r: r["rows"][0].pop("L_ss"), "the columns must be"),
    "an infinite t_end": (lambda r: r["rows"][0].update(t_end="inf"), "t_end"),
    "a text cell": (lambda r: r["rows"][0].update(phi_ss="1; rm"), "not a number"),
    "a huge cell": (lambda r: r["rows"][0].update(phi_ss="1" * 10**6), "characters"),
    "another point": (lambda r: r["rows"][0].update(tau_c="0.002"), "not the point asked"),
    "rows swapped": (lambda r: r["rows"].reverse(), "not the point asked"),
    "a row short": (lambda r: r["rows"].pop(), "1 rows for 2 points"),
    "another study's hash": (_other_hash, "point hash is not this study's"),
    "another version": (lambda r: r.update(version="0.0.1"), "made by curvedswim 0.0.1"),
    "a bare list": (lambda r: r.update(rows=None) or r.pop("version"), "not a chunk result"),
}


@pytest.mark.parametrize("name", list(PLANTS))
def test_a_planted_row_is_refused_naming_the_chunk(numeric, good, tmp_path, name):
    spec, result = good
    store = _store(numeric, tmp_path)
    assert len(checked_rows(spec, result, store)) == 2  # the honest result passes
    change, words = PLANTS[name]
    with pytest.raises(BadChunk) as refused:
        checked_rows(spec, _plant(result, change), store)
    message = str(refused.value)
    assert "\n" not in message and len(message) < 400
    assert "chunk of 2 tau_c from 0.001 at phase_offset_deg = 30.0" in message
    assert words in message and "none of its rows is kept" in message


def test_the_worker_hash_covers_the_layout_it_built(numeric, good, tmp_path):
    """A worker that built another layout (or gait) under the same name: its rows' point
    hashes are not the client's."""
    spec, _ = good
    other = copy.copy(numeric)
    object.__setattr__(other, "layout", dataclasses.replace(numeric.layout, content_hash="0" * 64))
    result = run_chunk(spec, 1, other)
    with pytest.raises(BadChunk, match="point hash is not this study's"):
        checked_rows(spec, result, _store(numeric, tmp_path))


# --- on a LocalCluster -------------------------------------------------------------------


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory):
    """(cluster, its workers' TMPDIR): one worker process whose temporary folder is a test
    folder, so what it leaves there can be seen."""
    distributed = pytest.importorskip("distributed")
    import cloudpickle

    temporary = tmp_path_factory.mktemp("worker-tmp")
    before = os.environ.get("TMPDIR")
    os.environ["TMPDIR"] = str(temporary)  # the worker processes inherit it
    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the planted task below
    cluster = distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    )
    try:
        yield cluster, temporary
    finally:
        cluster.close()
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
        if before is None:
            os.environ.pop("TMPDIR", None)
        else:
            os.environ["TMPDIR"] = before


def _connection(cluster):
    from distributed import Client

    return Client(cluster), None  # run_chunks closes the client, the fixture the cluster


def test_a_worker_leaves_no_layout_folder(numeric, dask_cluster, tmp_path):
    cluster, temporary = dask_cluster
    store = _store(numeric, tmp_path / "chunks")
    # a layout the worker cannot read at the client's path: it writes the text to a folder
    spec = _spec(layout_name=str(tmp_path / "elsewhere" / "mine.toml"))
    run_chunks([spec], store, scheduler="local", connection=_connection(cluster))
    assert len(store.rows) == 2
    assert not list(Path(temporary).rglob("curvedswim-layout-*"))


def planted_task(spec):
    """A worker that runs the chunk honestly, then changes one number of its first row's
    point (a patched worker claiming another point)."""
    result = run_chunk(spec)
    result["rows"][0]["tau_c"] = repr(float(result["rows"][0]["tau_c"]) * 2)
    return result


def test_a_planted_worker_result_keeps_no_row(numeric, dask_cluster, tmp_path):
    cluster, _ = dask_cluster
    store = _store(numeric, tmp_path / "chunks")
    with pytest.raises(BadChunk, match="row 1: its values are not the point asked for"):
        run_chunks(
            [_spec()], store, scheduler="local", connection=_connection(cluster),
            task=planted_task,
        )  # fmt: skip
    assert store.rows == {} and not list((tmp_path / "chunks").glob("chunk-*"))


def test_a_worker_of_another_curvedswim_stops_the_sweep_in_one_line(
    numeric, dask_cluster, tmp_path
):
    cluster, _ = dask_cluster
    spec = _spec()
    spec["client"] = {**spec["client"], "code_hash": "cd" * 32}
    store = _store(numeric, tmp_path / "chunks")
    with pytest.raises(WorkerMismatch) as refused:
        run_chunks([spec], store, scheduler="local", connection=_connection(cluster))
    assert "\n" not in str(refused.value) and "cdcdcdcdcdcd" in str(refused.value)
    assert store.rows == {}


def test_a_scheduler_without_workers_is_reported_within_the_timeout(monkeypatch, capsys, tmp_path):
    distributed = pytest.importorskip("distributed")
    monkeypatch.setattr(cluster_module, "CONNECT_TIMEOUT", "2s")
    monkeypatch.chdir(tmp_path)
    empty = distributed.LocalCluster(
        n_workers=0, processes=False, protocol="tcp://", host="127.0.0.1", dashboard_address=None
    )
    try:
        outcome = {}
        command = [
            "sweep", "paper2022", "--parameter", "tau_c", "--values", "1e-3,3e-3",
            "--parameter", "phase_offset_deg", "--values", "30", "--method", "rk4",
            "--dt", "0.02", "--t-end", "40", "--no-progress",
            "--scheduler", empty.scheduler_address, "--out", str(tmp_path / "grid"),
        ]  # fmt: skip
        started = time.monotonic()
        runner = threading.Thread(target=lambda: outcome.update(code=main(command)), daemon=True)
        runner.start()
        runner.join(60)
        assert not runner.is_alive(), "the sweep waits for a worker forever"
        assert time.monotonic() - started < 30
    finally:
        empty.close()
    error = capsys.readouterr().err.strip()
    assert outcome["code"] == 2
    assert len(error.splitlines()) == 1 and "has no workers" in error
    assert empty.scheduler_address in error


def test_tls_addresses_are_taken_and_the_help_says_whom_to_trust(capsys):
    pytest.importorskip("distributed")
    cluster_module.check_scheduler("tls://127.0.0.1:8786")
    with pytest.raises(Exception, match="tls://HOST:PORT"):
        cluster_module.check_scheduler("udp://127.0.0.1:8786")
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    shown = " ".join(capsys.readouterr().out.split())
    assert "must be fully trusted" in shown and "pickle" in shown
    assert "tls://" in shown and "distributed.comm.tls" in shown and "safe" in shown
    text = " ".join((Path(__file__).parents[1] / "docs" / "scaling.md").read_text().split())
    assert "must be fully trusted" in text and "DASK_DISTRIBUTED__COMM__TLS__CA_FILE" in text
    assert "before curvedswim sees it" in text


def test_a_tls_scheduler_is_reached_with_dasks_own_config(monkeypatch, tmp_path):
    distributed = pytest.importorskip("distributed")
    import dask
    import shutil
    import subprocess

    if shutil.which("openssl") is None:
        pytest.skip("no openssl to make a certificate")
    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run(
        ["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", str(key),
         "-out", str(cert), "-days", "1", "-subj", "/CN=127.0.0.1",
         "-addext", "subjectAltName=IP:127.0.0.1"],
        check=True, capture_output=True,
    )  # fmt: skip
    roles = ("scheduler", "worker", "client")
    security = distributed.security.Security(
        tls_ca_file=str(cert),
        **{f"tls_{role}_cert": str(cert) for role in roles},
        **{f"tls_{role}_key": str(key) for role in roles},
        require_encryption=True,
    )
    monkeypatch.setattr(cluster_module, "CONNECT_TIMEOUT", "3s")
    with distributed.LocalCluster(
        n_workers=1, processes=False, protocol="tls://", host="127.0.0.1", security=security,
        dashboard_address=None,
    ) as tls:  # fmt: skip
        address = tls.scheduler_address
        with pytest.raises(cluster_module.SweepError, match="needs dask's TLS configuration"):
            cluster_module._dask_client(address, None)
        monkeypatch.setenv("DASK_DISTRIBUTED__COMM__TLS__CA_FILE", str(cert))
        monkeypatch.setenv("DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT", str(cert))
        monkeypatch.setenv("DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY", str(key))
        dask.config.refresh()
        try:
            client, _ = cluster_module._dask_client(address, None)
            try:
                assert client.submit(sum, [1, 2]).result() == 3
            finally:
                client.close()
        finally:
            monkeypatch.undo()
            dask.config.refresh()


# --- the grid's size -----------------------------------------------------------------


def test_a_huge_grid_is_refused_before_its_points_are_made():
    values = tuple(float(i) for i in range(100_000))
    tracemalloc.start()
    started = time.perf_counter()
    try:
        with pytest.raises(LimitError) as refused:
            Grid(("tau_c", "eta"), (values, values))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert time.perf_counter() - started < 5 and peak < 50e6  # 10^10 points would be ~TB
    message = str(refused.value)
    assert "100000 tau_c x 100000 eta" in message and "CURVEDSWIM_MAX_GRID_POINTS" in message


def test_the_grid_limit_counts_the_product_and_can_be_lifted(monkeypatch):
    values = tuple(float(i) for i in range(1500))
    with pytest.raises(LimitError, match="2.25e\\+06|2250000"):
        Grid(("tau_c", "eta"), (values, values))  # each list is allowed; the product is not
    zipped = Grid(("tau_c", "eta"), (values, values), zip=True)  # 1500 points
    assert zipped.size == 1500
    monkeypatch.setenv("CURVEDSWIM_MAX_GRID_POINTS", "3e6")
    grid = Grid(("tau_c", "eta"), (values, values))
    assert grid.size == 2_250_000
    chunks = grid.chunks(256)
    assert sum(len(chunk.values) for chunk in chunks) == 2_250_000
    assert chunks[0].others == (("eta", 0.0),) and chunks[-1].values[-1] == 1499.0


def test_the_cli_refuses_a_huge_grid_in_one_line(capsys, tmp_path):
    code = main(
        [
            "sweep",
            "paper2022",
            "--parameter",
            "tau_c",
            "--values",
            "1e-3:1e-2:100000",
            "--parameter",
            "eta",
            "--values",
            "0.1:1:100000",
            "--out",
            str(tmp_path / "g"),
        ]  # fmt: skip
    )
    error = capsys.readouterr().err.strip()
    assert code == 2 and len(error.splitlines()) == 1 and "grid_points" in error
