"""Running a grid's chunks: on CasADi threads in this process, or on dask.distributed.

``scheduler="threads"`` (the default, no new dependency) runs the chunks one after the
other in this process, each through CasADi's map over ``workers`` threads.  ``"local"``
starts a dask.distributed LocalCluster (``workers`` processes of one thread each, default
all cores) and any ``tcp://HOST:PORT`` uses an existing dask scheduler.  dask is imported
only here, inside :func:`_dask_client`; without it a cluster scheduler is a
:class:`ClusterUnavailable` naming the extra (``pip install -e ".[cluster]"``).

A worker gets plain data (:func:`chunk_spec`: the layout's text and name, the scenario's
settings as a dict, the inner parameter, its values and the others' values) and builds its
model and compiled integrator from the content-keyed caches (model_cache, compile_cache)
on its machine, once per process (:func:`_numeric`); no live CasADi object is pickled.
The results come back to this process, which writes each finished chunk
(:class:`curvedswim.chunks.ChunkStore`) as it arrives, so a killed worker, a lost
scheduler or Ctrl-C loses only the chunks not yet back.  A gait file (``--gait file:..``)
must be readable at the same path on the workers.
"""

from __future__ import annotations

import hashlib
import logging
import os
import tempfile
from pathlib import Path

from .scenario import SWEEPABLE_GAIT, Scenario
from .sweep import SweepError

__all__ = [
    "ClusterUnavailable",
    "GridInterrupted",
    "chunk_spec",
    "run_chunk",
    "run_chunks",
    "run_grid",
]

EXTRA = 'pip install -e ".[cluster]"'
CONNECT_TIMEOUT = "10s"  # to reach an existing scheduler: an address that answers nothing fails
_MODELS: dict = {}  # layout text hash -> NumericModel, per worker process


class ClusterUnavailable(SweepError):
    """A dask scheduler was asked for but dask.distributed cannot be imported."""


class SchedulerLost(ConnectionError):
    """The dask scheduler went away while chunks were out; the finished ones are kept."""


def chunk_spec(layout_text: str, layout_name: str, scenario: Scenario, chunk, steady: bool):
    """What a worker needs for ``chunk`` (grid.Chunk), as plain data."""
    return {
        "layout_text": layout_text,
        "layout_name": layout_name,
        "scenario": scenario.as_dict(),
        "inner": chunk.inner,
        "values": [float(value) for value in chunk.values],
        "others": {name: float(value) for name, value in chunk.others},
        "steady": steady,
    }


def _numeric(text: str, name: str):
    """The numeric model of the layout ``text`` (a shipped layout's ``name`` when its text is
    the shipped one, else the text written to a temporary folder of this process's own),
    once per process."""
    from .layout import load_layout
    from .swimmer import Swimmer

    key = hashlib.sha256(text.encode("utf-8")).hexdigest()
    if key not in _MODELS:
        try:
            layout = load_layout(name)
            same = layout.content_hash == key
        except (ValueError, OSError):
            same = False
        if not same:  # the text in a folder of this process's own, checked after reading
            from .files import write_atomic

            folder = Path(tempfile.mkdtemp(prefix="curvedswim-layout-"))
            path = folder / f"{Path(name).stem or 'layout'}.toml"
            write_atomic(path, text)
            layout = load_layout(path)
            if layout.content_hash != key:
                raise SweepError(f"the layout written to {path} is not the one sent")
        _MODELS[key] = Swimmer.from_layout(layout).turning_model("sweep")
    return _MODELS[key]


def run_chunk(spec: dict, workers: int = 1, numeric=None) -> list:
    """The rows (dicts of strings: the parameters, then the results) of one chunk."""
    from .sweep import run_sweep

    numeric = numeric or _numeric(spec["layout_text"], spec["layout_name"])
    scenario = Scenario(**spec["scenario"]).replace(**spec["others"])
    result = run_sweep(
        numeric,
        scenario,
        spec["inner"],
        spec["values"],
        workers=workers,
        progress=False,
        steady=spec["steady"],
    )
    rows = []
    for row in result.rows:
        row = dict(row)
        value = row.pop("value")
        rows.append(
            {spec["inner"]: value, **{n: repr(v) for n, v in spec["others"].items()}, **row}
        )
    return rows


def run_chunks(
    specs: list, store, *, scheduler="threads", workers=None, numeric=None, bar=None,
    connection=None,
):  # fmt: skip
    """Run every spec, writing each chunk's rows to ``store`` as it finishes (in the order
    they finish); ``bar`` (tqdm) advances by the chunk's points.  ``connection``: a dask
    (client, cluster) made beforehand (closed here), else one is made for ``scheduler``."""
    if not specs:
        if connection is not None:
            _close(*connection)
        return
    if scheduler == "threads":
        for spec in specs:
            rows = run_chunk(spec, workers or os.cpu_count() or 1, numeric)
            store.write(rows)
            if bar is not None:
                bar.update(len(rows))
        return
    client, cluster = connection if connection is not None else _dask_client(scheduler, workers)
    try:
        from distributed import as_completed
        from distributed.client import FutureCancelledError
        from distributed.comm.core import CommClosedError

        futures = [client.submit(run_chunk, spec, pure=False) for spec in specs]
        try:
            for future in as_completed(futures):
                rows = future.result()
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
    if scheduler != "local" and not scheduler.startswith("tcp://"):
        raise SweepError(
            f"--scheduler must be threads, local or tcp://HOST:PORT, not {scheduler!r}"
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
    try:
        return Client(scheduler, timeout=CONNECT_TIMEOUT), None
    except (OSError, TimeoutError) as problem:  # nothing ran: not an interrupted sweep
        raise SweepError(f"cannot reach the dask scheduler {scheduler}: {problem}") from None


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
    from .grid import CHUNK_POINTS, Chunk, grid_header, point_hash
    from .layout import read_layout_text
    from .sweep import progress_bar, table_lock

    layout = numeric.layout
    for name in grid.parameters:
        if name in SWEEPABLE_GAIT and not scenario.is_sinusoid:
            raise SweepError(
                f"only the sinusoid's parameters can be swept; {name} of the gait "
                f"{scenario.gait!r} cannot"
            )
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
        points = grid.points()
        specs, todo_points = [], 0
        for chunk in grid.chunks(chunk_points or CHUNK_POINTS):
            missing = [
                value
                for value, point in zip(chunk.values, chunk.points(grid.parameters))
                if point_hash(header, grid.parameters, point) not in store.rows
            ]
            if missing:
                part = Chunk(chunk.inner, tuple(missing), chunk.others)
                specs.append(chunk_spec(text, str(layout_source), scenario, part, steady))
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
            done = sum(point_hash(header, grid.parameters, p) in store.rows for p in points)
            reason = "interrupted" if isinstance(problem, KeyboardInterrupt) else str(problem)
            raise GridInterrupted(folder, done, len(points), reason) from None
        finally:
            store.flush()
            if bar is not None:
                bar.close()
        rows = store.write_table(table, points)
    return {"rows": rows, "ran": len(store.rows) - before, "warnings": problems}
