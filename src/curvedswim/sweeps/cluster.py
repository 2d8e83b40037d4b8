"""Running a grid's chunks: on CasADi threads in this process, or on dask.distributed.

``scheduler="threads"`` (the default, no new dependency) runs the chunks one after the
other in this process, each through CasADi's map over ``workers`` threads.  ``"local"``
starts a dask.distributed LocalCluster (``workers`` processes of one thread each, default
all cores) and any ``tcp://HOST:PORT`` (or ``tls://HOST:PORT``, with the certificates of
dask's own configuration ``distributed.comm.tls.*``) uses an existing dask scheduler.  dask
is imported only here, inside :func:`_dask_client`; without it a cluster scheduler is a
:class:`ClusterUnavailable` naming the extra (``pip install -e ".[cluster]"``).

Trust: dask moves tasks and results with pickle, so a scheduler and its workers can run any
code in this process; they must be fully trusted (docs/scaling.md).  What is checked here
guards against wrong numbers, not code: each task carries this process's version and code
hash (:func:`code_identity`) and a worker refuses to run another's (:class:`WorkerMismatch`);
each chunk that comes back is checked (:func:`checked_rows`: plain types, the columns, cells
the writer can have written, each row's point hash) before any of its rows is kept.

A worker gets plain data (:func:`chunk_spec`: the layout's text and name, the scenario's
settings as a dict, the inner parameter, its values and the others' values) and builds its
model and compiled integrator from the content-keyed caches (model_cache, compile_cache)
on its machine, once per process (:func:`_numeric`); no live CasADi object is pickled.
The results come back to this process, which writes each finished chunk
(:class:`curvedswim.sweeps.chunks.ChunkStore`) as it arrives, so a killed worker, a lost
scheduler or Ctrl-C loses only the chunks not yet back.  A gait file (``--gait file:..``)
must be readable at the same path on the workers.
"""

from __future__ import annotations

import functools
import hashlib
import logging
import math
import os
import tempfile
from pathlib import Path

from .. import __version__
from ..scenario import Scenario
from .sweep import FLOAT_CELL, SweepError, check_cells

__all__ = [
    "BadChunk",
    "ClusterUnavailable",
    "GridInterrupted",
    "WorkerMismatch",
    "checked_rows",
    "chunk_spec",
    "code_identity",
    "run_chunk",
    "run_chunks",
    "run_grid",
]

EXTRA = 'pip install -e ".[cluster]"'
CONNECT_TIMEOUT = "10s"  # to reach an existing scheduler, and for its first worker to be there
SCHEMES = ("tcp://", "tls://")  # the dask addresses taken: tls:// uses dask's Security config
_MODELS: dict = {}  # layout text hash -> NumericModel, per worker process


class ClusterUnavailable(SweepError):
    """A dask scheduler was asked for but dask.distributed cannot be imported."""


class WorkerMismatch(SweepError):
    """A dask worker runs another curvedswim (version or code) than the client."""


class BadChunk(SweepError):
    """A chunk's result that cannot be kept: wrong types, columns, cells or point hashes."""


class SchedulerLost(ConnectionError):
    """The dask scheduler went away while chunks were out; the finished ones are kept."""


@functools.cache
def code_identity() -> dict:
    """{"version", "code_hash"} of this process's curvedswim: the package version and the
    SHA-256 of its .py files (each file's relative path and bytes, sorted by path), computed
    once per process."""
    package = Path(__file__).resolve().parent.parent  # the package, not sweeps/
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py"), key=lambda p: p.relative_to(package).as_posix()):
        digest.update(path.relative_to(package).as_posix().encode("utf-8") + b"\0")
        digest.update(hashlib.sha256(path.read_bytes()).digest())
    return {"version": __version__, "code_hash": digest.hexdigest()}


def _check_identity(client: dict):
    """WorkerMismatch unless the client's identity (``spec["client"]``) is this process's."""
    own = code_identity()
    if not isinstance(client, dict) or {k: client.get(k) for k in own} != own:
        client = client if isinstance(client, dict) else {}
        where = ""
        try:
            from distributed import get_worker

            where = f" {get_worker().address}"
        except (ImportError, ValueError):
            pass
        raise WorkerMismatch(
            f"the dask worker{where} runs curvedswim {own['version']} (code "
            f"{own['code_hash'][:12]}), the client {str(client.get('version'))[:20]} (code "
            f"{str(client.get('code_hash'))[:12]}): install the same curvedswim everywhere"
        )


def chunk_spec(
    layout_text: str, layout_name: str, scenario: Scenario, chunk, steady: bool, parameters=None
):  # fmt: skip
    """What a worker needs for ``chunk`` (grid.Chunk) of a grid of ``parameters`` (names in
    order; default the chunk's own, inner first), as plain data, with the client's identity."""
    others = {name: float(value) for name, value in chunk.others}
    return {
        "client": code_identity(),
        "layout_text": layout_text,
        "layout_name": layout_name,
        "scenario": scenario.as_dict(),
        "parameters": list(parameters or (chunk.inner, *others)),
        "inner": chunk.inner,
        "values": [float(value) for value in chunk.values],
        "others": others,
        "steady": steady,
    }


def _numeric(text: str, name: str):
    """The numeric model of the layout ``text`` (a shipped layout's ``name`` when its text is
    the shipped one, else the text written to a temporary folder of this process's own),
    once per process."""
    from ..model.layout import load_layout
    from ..swimmer import Swimmer

    key = hashlib.sha256(text.encode("utf-8")).hexdigest()
    if key not in _MODELS:
        try:
            layout = load_layout(name)
            same = layout.content_hash == key
        except (ValueError, OSError):
            same = False
        if same:
            _MODELS[key] = Swimmer.from_layout(layout).turning_model("sweep")
            return _MODELS[key]
        # the text in a folder of this process's own, checked after reading, removed after
        # the model is built (the model holds everything it needs)
        from ..files import write_atomic

        with tempfile.TemporaryDirectory(prefix="curvedswim-layout-") as folder:
            path = Path(folder) / f"{Path(name).stem or 'layout'}.toml"
            write_atomic(path, text)
            layout = load_layout(path)
            if layout.content_hash != key:
                raise SweepError(f"the layout written to {path} is not the one sent")
            _MODELS[key] = Swimmer.from_layout(layout).turning_model("sweep")
    return _MODELS[key]


def run_chunk(spec: dict, workers: int = 1, numeric=None) -> dict:
    """One chunk's result: {"version", "code_hash" (this process's), "rows": dicts of strings
    (the parameters, the results, and ``point_hash`` from this process's own header)}.
    WorkerMismatch, before any work, when the spec comes from another curvedswim."""
    from .grid import Grid, grid_header, point_hash
    from .sweep import run_sweep

    _check_identity(spec.get("client"))
    numeric = numeric or _numeric(spec["layout_text"], spec["layout_name"])
    base = Scenario(**spec["scenario"])
    scenario = base.replace(**spec["others"])
    result = run_sweep(
        numeric,
        scenario,
        spec["inner"],
        spec["values"],
        workers=workers,
        progress=False,
        steady=spec["steady"],
    )
    parameters = tuple(spec["parameters"])
    values = tuple(
        tuple(spec["values"]) if name == spec["inner"] else (spec["others"][name],)
        for name in parameters
    )
    header, _, _ = grid_header(numeric.layout, Grid(parameters, values), base, spec["steady"])
    rows = []
    for row in result.rows:
        row = dict(row)
        value = row.pop("value")
        row = {spec["inner"]: value, **{n: repr(v) for n, v in spec["others"].items()}, **row}
        row["point_hash"] = point_hash(header, parameters, [float(row[n]) for n in parameters])
        rows.append(row)
    return {**code_identity(), "rows": rows}


_PLAIN = (dict, list, str, int, float, bool, type(None))
MAXIMUM_CELL = 40  # characters: a float as repr writes it has at most 24


def _plain(value, depth: int = 0) -> str | None:
    """What is not plain data in ``value`` (the first thing found), or None: only the exact
    builtin types of _PLAIN, dict keys strings, nested at most 4 deep."""
    kind = type(value)
    if kind not in _PLAIN:
        return f"a value of type {kind.__name__}"
    if depth > 4 and kind in (dict, list):
        return "data nested too deep"
    if kind is dict:
        for key, item in value.items():
            if type(key) is not str:
                return f"a key of type {type(key).__name__}"
            problem = _plain(item, depth + 1)
            if problem:
                return problem
    elif kind is list:
        for item in value:
            problem = _plain(item, depth + 1)
            if problem:
                return problem
    return None


def checked_rows(spec: dict, result, store) -> list:
    """The rows of ``result`` (what :func:`run_chunk` returned for ``spec``) once every one is
    checked against what ``store`` (chunks.ChunkStore: header, parameters, steady, steps,
    t_end) keeps: plain data only, the client's identity, one row per point of the spec in
    order, exactly the grid's columns, string cells the writer can have written (finite
    parameters, t_end and values), and each row's point hash the one computed here for
    that point.  BadChunk naming the chunk and the first problem; no row is kept then."""
    others = ", ".join(f"{n} = {v!r}" for n, v in spec["others"].items())
    values = spec["values"]
    chunk = f"chunk of {len(values)} {spec['inner']} from {values[0]!r}" if values else "chunk"
    chunk += f" at {others}" if others else ""

    def refuse(problem):
        raise BadChunk(f"the {chunk} came back wrong ({problem}); none of its rows is kept")

    rows = _checked_envelope(result, len(values), refuse)
    for number, (row, value) in enumerate(zip(rows, values), start=1):
        point = [value if n == spec["inner"] else spec["others"][n] for n in store.parameters]
        _check_row(f"row {number}", row, point, store, refuse)
    return rows


def _checked_envelope(result, points: int, refuse) -> list:
    """The rows of a chunk ``result`` once it is plain data, a dict {version, code_hash, rows}
    made by this curvedswim (its code identity), and holds a list of ``points`` rows;
    ``refuse`` names the first problem."""
    problem = _plain(result)
    if problem:
        refuse(problem)
    if type(result) is not dict or set(result) != {"version", "code_hash", "rows"}:
        refuse("not a chunk result of this curvedswim: {version, code_hash, rows}")
    own = code_identity()
    if {k: result[k] for k in own} != own:
        refuse(
            f"made by curvedswim {str(result['version'])[:20]} (code "
            f"{str(result['code_hash'])[:12]}), this is {own['version']} "
            f"(code {own['code_hash'][:12]})"
        )
    rows = result["rows"]
    if type(rows) is not list or len(rows) != points:
        refuse(f"{len(rows) if type(rows) is list else 'no'} rows for {points} points")
    return rows


def _check_row(where: str, row, point: list, store, refuse) -> None:
    """``refuse`` unless ``row`` has exactly the store's columns, all string cells of at most
    MAXIMUM_CELL characters (the hash aside), finite parameters equal to ``point`` (the
    parameters' values, in the store's order), cells the writer can have written, and the
    point hash of that point."""
    from .grid import point_hash

    if type(row) is not dict or set(row) != set(store.columns):
        refuse(f"{where}: the columns must be {', '.join(store.columns)}")
    bad = [column for column, cell in row.items() if type(cell) is not str]
    if bad:
        refuse(f"{where}, column {bad[0]}: not a string cell")
    long = [c for c, cell in row.items() if len(cell) > MAXIMUM_CELL and c != "point_hash"]
    if long:
        refuse(f"{where}, column {long[0]}: {len(row[long[0]])} characters, not a number")
    for name in store.parameters:
        cell = row[name]
        if not FLOAT_CELL.fullmatch(cell) or not math.isfinite(float(cell)):
            refuse(f"{where}, column {name}: not a finite number")
    try:
        single = {"value": row[store.parameters[0]], **row}
        check_cells(where, single, store.steps, store.t_end, store.steady)
    except SweepError as problem:
        refuse(str(problem))  # it quotes a cell: at most MAXIMUM_CELL characters
    if [float(row[n]) for n in store.parameters] != point:
        refuse(f"{where}: its values are not the point asked for")
    if row["point_hash"] != point_hash(store.header, store.parameters, point):
        refuse(f"{where}: its point hash is not this study's (other settings or code)")


def run_chunks(
    specs: list, store, *, scheduler="threads", workers=None, numeric=None, bar=None,
    connection=None, task=None,
):  # fmt: skip
    """Run every spec, writing each chunk's rows to ``store`` as it finishes (in the order
    they finish) once :func:`checked_rows` passes them; ``bar`` (tqdm) advances by the
    chunk's points.  ``connection``: a dask (client, cluster) made beforehand (closed here),
    else one is made for ``scheduler``; ``task``: what dask runs per spec (run_chunk)."""
    task = task or run_chunk
    if not specs:
        if connection is not None:
            _close(*connection)
        return
    if scheduler == "threads":
        for spec in specs:
            result = run_chunk(spec, workers or os.cpu_count() or 1, numeric)
            rows = checked_rows(spec, result, store)
            store.write(rows)
            if bar is not None:
                bar.update(len(rows))
        return
    client, cluster = connection if connection is not None else _dask_client(scheduler, workers)
    try:
        from distributed import as_completed
        from distributed.client import FutureCancelledError
        from distributed.comm.core import CommClosedError

        futures = [client.submit(task, spec, pure=False) for spec in specs]
        spec_of = {future.key: spec for future, spec in zip(futures, specs)}
        try:
            for future in as_completed(futures):
                # a worker's exception (WorkerMismatch, a bad layout) is raised here as its own
                rows = checked_rows(spec_of[future.key], future.result(), store)
                store.write(rows)
                if bar is not None:
                    bar.update(len(rows))
        except (FutureCancelledError, CommClosedError) as problem:
            raise SchedulerLost(f"lost the dask scheduler {scheduler} ({problem})") from None
    finally:
        _close(client, cluster)


def _close(client, cluster):
    client.close()
    if cluster is not None:
        cluster.close()


def check_scheduler(scheduler: str):
    """SweepError for a scheduler that is none of threads, local, tcp://HOST:PORT, and
    ClusterUnavailable when a dask one is asked for without dask.distributed."""
    if scheduler == "threads":
        return
    if scheduler != "local" and not scheduler.startswith(SCHEMES):
        raise SweepError(
            f"--scheduler must be threads, local, tcp://HOST:PORT or tls://HOST:PORT, "
            f"not {scheduler!r}"
        )
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ClusterUnavailable(
            f"--scheduler {scheduler} needs dask.distributed: install the cluster extra ({EXTRA})"
        ) from None


def _dask_client(scheduler: str, workers):
    """(client, cluster): a LocalCluster of ``workers`` one-thread processes for "local"
    (cluster closed by the caller), else a client of the scheduler at that address."""
    check_scheduler(scheduler)
    from distributed import Client, LocalCluster

    if scheduler == "local":
        cluster = LocalCluster(
            n_workers=workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,  # not a warning per worker stopped by Ctrl-C
        )
        return Client(cluster), cluster
    try:  # tls:// takes its certificates from dask's config (distributed.comm.tls.*)
        client = Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as problem:  # nothing ran: not interrupted
        raise SweepError(f"cannot reach the dask scheduler {scheduler}: {problem}") from None
    except TypeError:  # dask's way of saying that tls:// has no certificates configured
        raise SweepError(
            f"--scheduler {scheduler}: tls:// needs dask's TLS configuration "
            "(distributed.comm.tls.ca-file, .client.cert, .client.key; docs/scaling.md)"
        ) from None
    try:  # tasks would wait for a worker forever, without a word
        client.wait_for_workers(1, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError):
        client.close()
        raise SweepError(
            f"the dask scheduler {scheduler} has no workers (none within {CONNECT_TIMEOUT}): "
            "start some (dask worker ADDRESS) or choose another --scheduler"
        ) from None
    return client, None


class GridInterrupted(KeyboardInterrupt):
    """Ctrl-C (or a lost scheduler) during a grid: ``kept`` points are in the chunk store
    ``folder``, of ``total``."""

    def __init__(self, folder, kept: int, total: int, reason: str = "interrupted"):
        self.folder, self.kept, self.total, self.reason = folder, kept, total, reason
        super().__init__(f"{reason}; {folder} keeps {kept} of {total} point(s)")


def run_grid(
    numeric,
    layout_source,
    grid,
    scenario: Scenario,
    *,
    table,
    folder,
    resume: bool = False,
    steady: bool = False,
    scheduler: str = "threads",
    workers: int | None = None,
    chunk_points: int | None = None,
    progress: bool = True,
) -> dict:
    """Run every point of ``grid`` (grid.Grid) not yet in the chunk store ``folder``, then
    write the assembled table ``table``; both locked against a second sweep.

    Returns {"rows": the table's rows in grid order, "ran": points run now, "warnings":
    the chunk files not used}.  Ctrl-C raises :class:`GridInterrupted`; SweepError for a
    store or table of another study, or one that exists without ``resume``.
    """
    from .chunks import ChunkStore
    from .grid import CHUNK_POINTS, Chunk, PointHasher, grid_header
    from ..model.layout import read_layout_text
    from .sweep import progress_bar, table_lock

    layout = numeric.layout
    scenario.check_gait_parameters(grid.parameters, SweepError)
    header, steps, t_end = grid_header(layout, grid, scenario, steady)
    table, folder = Path(table), Path(folder)
    text, _ = read_layout_text(layout_source)
    with table_lock(table):
        store = ChunkStore(folder, header, grid.parameters, steady, steps, t_end)
        problems = []
        if store.exists() or table.exists():
            if not resume:
                raise SweepError(f"{table} exists: give --resume to continue it, or another --out")
            if not store.exists():
                raise SweepError(f"{table} has no chunk store ({folder}); choose another --out")
            problems = store.load()
        hashed = PointHasher(header, grid.parameters)
        specs, todo_points = [], 0
        for chunk in grid.chunks(chunk_points or CHUNK_POINTS):
            missing = chunk.values
            if store.rows:  # a new store has none: no point to hash (21 us a point)
                missing = tuple(
                    value
                    for value, point in zip(chunk.values, chunk.points(grid.parameters))
                    if hashed(point) not in store.rows
                )
            if missing:
                part = Chunk(chunk.inner, missing, chunk.others)
                specs.append(
                    chunk_spec(text, str(layout_source), scenario, part, steady, grid.parameters)
                )
                todo_points += len(missing)
        # reach the scheduler before the bar: an address that answers nothing is bad input
        connection = _dask_client(scheduler, workers) if specs and scheduler != "threads" else None
        bar = progress_bar(todo_points, " x ".join(grid.parameters), progress, "point")
        before = len(store.rows)
        try:
            run_chunks(
                specs, store, scheduler=scheduler, workers=workers, numeric=numeric, bar=bar,
                connection=connection,
            )  # fmt: skip
        except (KeyboardInterrupt, OSError) as problem:
            done = sum(hashed(p) in store.rows for p in grid.points())
            reason = "interrupted" if isinstance(problem, KeyboardInterrupt) else str(problem)
            raise GridInterrupted(folder, done, grid.size, reason) from None
        finally:
            store.flush()
            if bar is not None:
                bar.close()
        rows = store.write_table(table, grid.points())
    return {"rows": rows, "ran": len(store.rows) - before, "warnings": problems}
