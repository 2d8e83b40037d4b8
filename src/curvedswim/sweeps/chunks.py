"""The chunk store of a grid sweep: one file per finished chunk, a manifest, the table.

A sweep with ``--out DIR`` keeps ``DIR/chunks/``: each finished chunk (a line of the grid or
part of one, :mod:`curvedswim.sweeps.grid`) is one file ``chunk-<hash>.parquet`` (when pyarrow is
importable) or ``.csv``, with the columns ``point_hash``, the parameters, then the
one-parameter table's columns after ``value``, every cell a string as the sweep table
writes it.  ``manifest.json`` holds the table's header, ``points`` (each grid point's hash
-> the file holding its row) and ``files`` (each file's SHA-256).  Both are written
atomically (:func:`curvedswim.files.write_atomic`) as each chunk finishes, the chunk
before the manifest, so a killed process loses only the chunks it had not finished; a
chunk file written but not yet in the manifest is adopted on resume when every row's hash
checks.  On resume a chunk file that cannot be used (unreadable, not UTF-8, a CSV field over
csv.field_size_limit, wrong columns, a cell the writer cannot have written, a digest or point
hash that does not match) is named in a warning and its points are run again.  The table is
assembled from the rows, atomically.

A manifest is confined to its folder: only names of the form the store writes
(:data:`CHUNK_NAME`, no separator, no ``..``) are read; any other name is one warning and is
left out of the rewritten manifest.  A chunk file (and the manifest) is read only if it is a
regular file, not a symbolic link, of bounded size (the limits chunk_bytes and
manifest_bytes): a FIFO or a link to /dev/zero is warned about and rerun, never waited on.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import re
import stat
import time
import warnings
from pathlib import Path

from ..files import NotRegularFile, read_regular, write_atomic
from .grid import point_hash, result_columns
from ..limits import limit
from .sweep import FLOAT_CELL, SweepError, check_cells, header_differences

__all__ = ["ChunkStore", "ChunkWarning", "parquet_available"]

MANIFEST = "manifest.json"
# The names ChunkStore.write gives chunk files, and the only ones a resume reads: a plain
# name in the store's folder, never a path (a manifest naming ../x or /x is not followed).
CHUNK_NAME = re.compile(r"chunk-[0-9a-f]{24}\.(csv|parquet)")
# The manifest is rewritten after every chunk while it lists at most EVERY_CHUNK points, then
# at most every MANIFEST_SECONDS (a 10^6-point manifest is ~110 MB): a chunk file not yet in
# it is adopted on resume, so the throttle loses nothing.
EVERY_CHUNK = 20_000
MANIFEST_SECONDS = 10.0


class ChunkWarning(UserWarning):
    """A chunk file that cannot be used; its points are run again."""


def parquet_available() -> bool:
    try:
        import pyarrow  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True


class ChunkStore:
    """The chunks of one grid sweep in ``folder``.

    header: the table's header (grid.grid_header); parameters: the grid's names in order;
    steady: STEADY_COLUMNS rows; steps, t_end: what every row must have (None: varying).
    """

    def __init__(self, folder, header: dict, parameters, steady: bool, steps=None, t_end=None):
        self.folder = Path(folder)
        self.header, self.parameters, self.steady = header, tuple(parameters), steady
        self.steps, self.t_end = steps, t_end
        self.columns = ("point_hash", *self.parameters, *result_columns(steady))
        self.points: dict = {}  # point hash -> file name
        self.files: dict = {}  # file name -> SHA-256 of its bytes
        self.rows: dict = {}  # point hash -> row (dict of strings)
        self.suffix = ".parquet" if parquet_available() else ".csv"
        self.unsaved, self.saved = False, time.monotonic()

    @property
    def manifest_path(self) -> Path:
        return self.folder / MANIFEST

    def exists(self) -> bool:
        return self.manifest_path.exists()

    def load(self) -> list[str]:
        """Read the manifest (SweepError if it records another study, naming what differs)
        and every usable chunk file; returns the warnings about the files not used."""
        try:
            text = read_regular(
                self.manifest_path, int(limit("manifest_bytes")), follow_links=False
            ).decode("utf-8")
            manifest = json.loads(text)
            if not isinstance(manifest, dict) or not isinstance(manifest.get("header"), dict):
                raise ValueError("no header")
        except NotRegularFile as problem:
            raise SweepError(f"{self.manifest_path}: {problem}; remove it") from None
        except OSError as problem:
            raise SweepError(f"{self.manifest_path}: cannot be read ({problem.strerror})") from None
        except UnicodeDecodeError as problem:
            raise SweepError(
                f"{self.manifest_path}: not a chunk manifest (byte {problem.start + 1} is not "
                "UTF-8)"
            ) from None
        except (ValueError, RecursionError) as problem:
            reason = problem.msg if isinstance(problem, json.JSONDecodeError) else problem
            raise SweepError(f"{self.manifest_path}: not a chunk manifest ({reason})") from None
        differences = header_differences(manifest["header"], self.header)
        if differences:
            raise SweepError(
                f"{self.folder} holds another sweep: {'; '.join(differences)}; "
                "choose another --out or drop --resume"
            )
        listed = manifest.get("files") if isinstance(manifest.get("files"), dict) else {}
        problems = [
            f"{self.manifest_path}: names {_shown_name(name)}, which is not a chunk file of "
            f"{self.folder} (chunk-<hash>.csv or .parquet); it is not read, its points are run "
            "again"
            for name in sorted(map(str, listed))
            if not CHUNK_NAME.fullmatch(name)
        ]
        found = {p.name for p in self.folder.glob("chunk-*.*") if CHUNK_NAME.fullmatch(p.name)}
        for name in sorted({name for name in listed if CHUNK_NAME.fullmatch(name)} | found):
            path = self.folder / name
            try:
                content = read_regular(path, int(limit("chunk_bytes")), follow_links=False)
                digest = hashlib.sha256(content).hexdigest()
                if name in listed and listed[name] != digest:
                    raise SweepError("its SHA-256 is not the manifest's")
                rows = self._checked_rows(path, content)
            except FileNotFoundError:
                problems.append(f"{path}: is in the manifest but missing; its points are run again")
                continue
            except (OSError, SweepError) as problem:
                reason = getattr(problem, "strerror", None) or problem  # no "[Errno 13] path"
                problems.append(f"{path}: {reason}; its points are run again")
                continue
            self._add(name, digest, rows)
        for text in problems:
            warnings.warn(text, ChunkWarning, stacklevel=2)
        return problems

    def _checked_rows(self, path: Path, content: bytes) -> list:
        if path.suffix == ".parquet":
            rows = _parquet_rows(content)
            found = tuple(rows[0]) if rows else self.columns
        else:
            try:
                reader = csv.DictReader(io.StringIO(content.decode("utf-8", "strict")))
                rows = list(reader)
            except UnicodeDecodeError as problem:
                raise SweepError(f"byte {problem.start + 1} is not UTF-8 text") from None
            except csv.Error as problem:  # a field over csv.field_size_limit, a NUL byte, ...
                raise SweepError(
                    f"line {reader.line_num} is not CSV a chunk holds ({problem})"
                ) from None
            found = tuple(reader.fieldnames or ())
        if found != self.columns:
            raise SweepError(f"the columns must be {','.join(self.columns)}")
        if not rows:
            raise SweepError("no rows")
        for number, row in enumerate(rows, start=1):
            where = f"row {number}"
            if None in row or any(not isinstance(v, str) for v in row.values()):
                raise SweepError(f"{where} is not a complete row")
            for name in self.parameters:
                cell = row[name]
                if not FLOAT_CELL.fullmatch(cell) or not math.isfinite(float(cell)):
                    raise SweepError(f"{where}, column {name}: {cell!r} is not a finite number")
            single = {"value": row[self.parameters[0]], **row}
            check_cells(where, single, self.steps, self.t_end, self.steady)
            point = [float(row[name]) for name in self.parameters]
            if row["point_hash"] != point_hash(self.header, self.parameters, point):
                raise SweepError(f"{where}: point_hash does not match its settings and values")
        return rows

    def _add(self, name: str, digest: str, rows: list):
        self.files[name] = digest
        for row in rows:
            self.points[row["point_hash"]] = name
            self.rows[row["point_hash"]] = row

    def write(self, rows: list):
        """Keep one finished chunk: ``rows`` dicts with the grid's columns but point_hash,
        which is added; the chunk file first, then the manifest, both atomically."""
        rows = [
            {
                "point_hash": point_hash(
                    self.header, self.parameters, [float(row[n]) for n in self.parameters]
                ),
                **{column: row[column] for column in self.columns[1:]},
            }
            for row in rows
        ]
        key = hashlib.sha256("".join(row["point_hash"] for row in rows).encode()).hexdigest()
        name = f"chunk-{key[:24]}{self.suffix}"
        if self.suffix == ".parquet":
            content = _parquet_bytes(rows, self.columns)
        else:
            buffer = io.StringIO()
            writer = csv.DictWriter(buffer, fieldnames=self.columns, lineterminator="\n")
            writer.writeheader()
            writer.writerows(rows)
            content = buffer.getvalue().encode("utf-8")
        _unlink_unless_regular(self.folder / name)
        write_atomic(self.folder / name, content)
        self._add(name, hashlib.sha256(content).hexdigest(), rows)
        self.unsaved = True
        if len(self.points) <= EVERY_CHUNK or time.monotonic() - self.saved > MANIFEST_SECONDS:
            self.flush()

    def flush(self):
        """Write the manifest (atomically) if a chunk came since it was last written."""
        if self.unsaved:
            manifest = {"header": self.header, "points": self.points, "files": self.files}
            write_atomic(self.manifest_path, json.dumps(manifest, sort_keys=True) + "\n")
            self.unsaved, self.saved = False, time.monotonic()

    def write_table(self, path, points) -> list:
        """The table of ``points`` (value tuples in grid order, every one done) at ``path``,
        atomically; returns its rows.  One parameter: the one-parameter sweep's table."""
        from .sweep import write_table

        rows = [self.rows[point_hash(self.header, self.parameters, p)] for p in points]
        if len(self.parameters) == 1:
            single = [{"value": row[self.parameters[0]], **row} for row in rows]
            columns = ("value", *result_columns(self.steady))
            single = [{column: row[column] for column in columns} for row in single]
            write_table(Path(path), self.header, single)
            return single
        shown = [{column: row[column] for column in self.columns[1:]} for row in rows]
        write_table(Path(path), self.header, shown, self.columns[1:])
        return shown


def _unlink_unless_regular(path: Path):
    """Remove a symbolic link, FIFO, socket or device node found where a chunk file goes (a
    resume refused to read it): the new chunk replaces the name, not what it points to."""
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return
    if not stat.S_ISREG(mode) and not stat.S_ISDIR(mode):
        path.unlink(missing_ok=True)


def _shown_name(name: str) -> str:
    """A file name from a manifest, quoted (control characters escaped) and cut to 60 chars."""
    return repr(name if len(name) <= 60 else name[:57] + "...")


def _parquet_bytes(rows: list, columns) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({column: [row[column] for row in rows] for column in columns})
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    return sink.getvalue().to_pybytes()


def _parquet_rows(content: bytes) -> list:
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(pa.BufferReader(content))
    except Exception as problem:  # pyarrow raises its own kinds for a damaged file
        raise SweepError(f"not a readable Parquet file ({problem})") from None
    return table.to_pylist()
