"""Gait files: :func:`load_gait` (TOML, or a CSV of samples), the keys of the TOML schema,
and the reader of the CSV of sampled shape values or of servo commands (the file of
:meth:`curvedswim.dynamics.commands.ServoCommands.to_csv`, turned into shape values through the
layout's command map).

A gait file is untrusted text: :func:`read_gait_file` reads only a regular file (never a
device, a FIFO or a folder, and without blocking on one), at most the limit
``gait_file_bytes``, as UTF-8 (a leading BOM is dropped); a TOML's ``csv`` must stay inside
the TOML's folder; and no message quotes the file's text -- a problem is named by its line and
column (and a column by its position unless it is one the gait expects).
"""

from __future__ import annotations

import csv
import io
import math
import os
import tomllib
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..files import read_text
from ..model.layout import Layout, load_layout
from ..limits import check_size, limit
from .base import Gait, GaitError, _resolve_names, _suggest
from .periodic import FOURIER_KEYS, Fourier, Sinusoid
from .sampled import (
    MAX_SAMPLE_TIME,
    MAX_SAMPLE_VALUE,
    MINIMUM_SAMPLES,
    Sampled,
    check_sample_count,
)
from .strokes import Strokes

TOP_KEYS = {
    "sinusoid": ("kind", "description", "period"),
    "fourier": ("kind", "description", "period"),
    "strokes": ("kind", "description", "durations", "profile"),
    "sampled": ("kind", "description", "csv", "period"),
}
VARIABLE_KEYS = {
    "sinusoid": ("amplitude", "centre", "phase"),
    "fourier": FOURIER_KEYS,
    "strokes": ("corners",),
    "sampled": (),
}
COMMAND_SUFFIX = "_command"  # the column of a servo command of shape variable NAME: NAME_command


def read_gait_file(path, source: str | None = None) -> str:
    """The text of the gait file ``path`` (TOML or CSV), read as untrusted input by
    :func:`curvedswim.files.read_text`: only a regular file (a device, a FIFO, a socket or a
    folder is refused before it blocks or fills the memory), at most the limit
    ``gait_file_bytes`` (CURVEDSWIM_MAX_GAIT_FILE_BYTES lifts it), UTF-8 with a leading BOM
    dropped.  ``source`` names the file in messages (default: the path); every problem is one
    GaitError line that never quotes the file's bytes."""
    label = str(path) if source is None else source

    def fail(problem):
        raise GaitError(f"{label}: {problem}") from None

    return read_text(path, "gait_file_bytes", fail)


def load_gait(spec, layout, *, check: bool = True) -> Gait:
    """Read a gait for ``layout`` (a Layout, or a name or path for load_layout).

    spec: a path (str or Path, optionally written ``file:PATH``) to a TOML gait
    file (docs/gaits.md, "Gait files (TOML)") or to a CSV of samples (columns t and one per
    shape variable, one period), or of servo commands (columns t and NAME_command per shape
    variable, turned into shape values by the layout's command map, each command within the
    servo's range; docs/gaits.md "Servo commands"); an already parsed TOML table
    (dict; a csv path in it is relative to the working directory); or a Gait.
    The TOML file has ``kind`` = "sinusoid" | "fourier" | "strokes" | "sampled"
    and one table per shape variable of the layout:

    * sinusoid: ``period``; per variable ``amplitude``, ``centre`` (0), ``phase`` (0);
    * fourier: ``period``; per variable ``mean``, ``cos = [...]``, ``sin = [...]``;
    * strokes: ``durations = [...]`` (or one number), ``profile`` ("cycloidal");
      per variable ``corners = [...]``;
    * sampled: ``csv = "PATH"`` (relative to the TOML file's folder, and inside it: a path
      that leaves the folder, by ``..``, an absolute path or a symbolic link, is refused),
      ``period`` (optional); no variable tables.

    Files are read by :func:`read_gait_file` (regular files only, a size limit, a BOM
    allowed); no message quotes their text.

    With ``check`` (default) the gait is checked against the layout's limits.
    Unknown keys or variables raise GaitError naming the file and the key.
    """
    if not isinstance(layout, Layout):
        layout = load_layout(layout)
    if isinstance(spec, Gait):
        gait = spec
        source = repr(spec)
    elif isinstance(spec, Mapping):
        source = "gait table"
        gait = _gait_from_table(spec, layout, source, Path.cwd())
    elif isinstance(spec, (str, Path)):
        text = str(spec)
        if text.startswith("file:"):
            text = text[len("file:") :]
        path = Path(text)
        source = str(path)
        if path.suffix.lower() == ".csv":
            gait = Sampled.from_csv(path, names=layout)
        else:
            content = read_gait_file(path, source)
            try:
                table = tomllib.loads(content)
            except tomllib.TOMLDecodeError as problem:
                # tomllib's message is a position (line, column), never the file's text
                raise GaitError(
                    f"{source}: not a valid TOML file ({problem}); a gait file is TOML "
                    "(or a .csv of sampled commands)"
                ) from None
            except RecursionError:
                raise GaitError(
                    f"{source}: not a valid gait file (its tables or arrays are nested too "
                    "deeply to read); a gait file is TOML (or a .csv of sampled commands)"
                ) from None
            gait = _gait_from_table(table, layout, source, path.parent, confined=True)
    else:
        raise GaitError(
            f"a gait spec must be a path to a .toml or .csv file, a table or a Gait, not {spec!r}"
        )
    if check:
        try:
            gait.check_limits(layout)
        except GaitError as problem:
            raise GaitError(f"{source}: {problem}") from None
    return gait


def _gait_from_table(
    table: Mapping, layout: Layout, source: str, folder: Path, confined: bool = False
) -> Gait:
    """The gait of a parsed TOML table; ``folder`` is where its csv is found, and with
    ``confined`` (a TOML file) the csv must resolve inside it."""
    names = tuple(variable.name for variable in layout.shape)

    def fail(key, problem):
        raise GaitError(f"{source}: {key}: {problem}" if key else f"{source}: {problem}")

    def require(key, hint, in_each_variable=False):
        """Fail unless ``key`` is in the table (or in every shape variable's table)."""
        for container, label in (
            [(table[name], f"{name}.{key}") for name in names]
            if in_each_variable
            else [(table, key)]
        ):
            if key not in container:
                fail(label, f"missing ({hint})")

    kind = table.get("kind")
    if kind is None:
        fail("kind", f"missing; one of {', '.join(TOP_KEYS)}")
    if kind not in TOP_KEYS:
        fail("kind", f"must be one of {', '.join(TOP_KEYS)}, not {kind!r}")
    top, per_variable = TOP_KEYS[kind], VARIABLE_KEYS[kind]
    for key, value in table.items():
        if key in top:
            continue
        if key in names:
            if not per_variable:
                fail(
                    key,
                    f"a {kind} gait takes no shape variable tables (its commands are in the csv)",
                )
            if not isinstance(value, Mapping):
                fail(key, f"must be a table, written [{key}]")
            for inner in value:
                if inner not in per_variable:
                    fail(
                        f"{key}.{inner}",
                        f"unknown key{_suggest(inner, per_variable)}; a {kind} gait takes "
                        f"{', '.join(per_variable)}",
                    )
        elif isinstance(value, Mapping):
            fail(
                key,
                f"unknown shape variable{_suggest(key, names)}; the layout has {', '.join(names)}",
            )
        else:
            other = sorted({k for keys in TOP_KEYS.values() for k in keys} - set(top))
            hint = " (it belongs to another kind of gait)" if key in other else _suggest(key, top)
            fail(
                key,
                f"unknown key{hint}; a {kind} gait takes {', '.join(top)} and a table per shape "
                "variable",
            )
    if per_variable:
        missing = [name for name in names if name not in table]
        if missing:
            fail(
                missing[0],
                f"missing: a {kind} gait needs a table [{missing[0]}] for every shape variable "
                f"of the layout ({', '.join(names)})",
            )
    try:
        if kind == "sinusoid":
            require("period", "s")
            require("amplitude", "rad; 0 holds the variable at its centre", in_each_variable=True)
            return Sinusoid(
                names,
                table["period"],
                {name: table[name]["amplitude"] for name in names},
                {name: table[name].get("centre", 0.0) for name in names},
                {name: table[name].get("phase", 0.0) for name in names},
            )
        if kind == "fourier":
            require("period", "s")
            return Fourier(names, table["period"], {name: dict(table[name]) for name in names})
        if kind == "strokes":
            require("durations", "s, one per stroke, or one number for all")
            require("corners", "rad, one value per corner", in_each_variable=True)
            return Strokes(
                names,
                {name: table[name]["corners"] for name in names},
                table["durations"],
                profile=table.get("profile", "cycloidal"),
            )
        # sampled
        if "csv" not in table:
            fail("csv", "missing: the path of the CSV of commands (relative to this file)")
        if not isinstance(table["csv"], str):
            fail("csv", f"must be a path in quotes, not {table['csv']!r}")
        csv_path = folder / table["csv"]
        if confined:
            csv_path = _inside(folder, table["csv"], fail)
        return Sampled.from_csv(csv_path, names=layout, period=table.get("period"))
    except GaitError as problem:
        if str(problem).startswith(source):
            raise
        raise GaitError(f"{source}: {problem}") from None


def _inside(folder: Path, name: str, fail) -> Path:
    """The real path of ``name`` (a TOML's csv) below ``folder``, or ``fail("csv", ...)`` when
    it resolves (through .., an absolute path or symbolic links) outside the folder."""
    if "\0" in name:  # no file name holds one (and realpath would raise)
        fail("csv", "the path holds a NUL character; give the CSV's file name")
    root = os.path.realpath(folder)
    target = os.path.realpath(os.path.join(root, name))
    if os.path.commonpath([root, target]) != root:
        fail(
            "csv",
            f"the path leaves the folder of this file ({folder}); a gait's csv must be inside "
            'it: copy the CSV beside the TOML and give its name, csv = "NAME.csv"',
        )
    return Path(target)


def _csv_records(text: str, source: str, fail) -> list:
    """[(line number, stripped cells)] of the lines of ``text`` (CSV) that are neither blank nor
    comments (#), stopping with LimitError past the limit ``gait_samples`` of data rows (one
    header line besides), before a large file's rows are all held."""
    allowed = limit("gait_samples")
    records = []
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        for row in reader:
            cells = [cell.strip() for cell in row]
            if not any(cells) or cells[0].startswith("#"):
                continue
            records.append((reader.line_num, cells))
            if len(records) > allowed + 1:
                check_size(
                    "gait_samples", len(records) - 1, f"{source}: more than {allowed:g} rows"
                )
    except csv.Error as problem:  # its messages name the problem, not the text
        fail(f"line {reader.line_num}: cannot be read as CSV ({problem})")
    return records


def read_samples_csv(path, names=None) -> tuple[list, np.ndarray, np.ndarray]:
    """The columns, times (N,) and values (n, N) of one period of shape samples in the CSV file
    ``path`` (the format of :meth:`Sampled.from_csv`, which reads it so).

    names: a Layout or the expected variable names (then the columns must be exactly t and
    these); None takes every column but t, in file order.  With a Layout, a CSV of servo
    commands (columns t and NAME_command for every shape variable, docs/gaits.md "Servo
    commands") is read too: each command is checked against the servo's range
    [command_min, command_max] and turned into its shape value through the layout's command map
    (``ShapeVariable.shape_of``).  Every problem raises GaitError naming the file and the line
    or column, never quoting the file's text; more rows than the limit ``gait_samples`` raise
    LimitError before any is converted.
    """
    source = str(path)
    layout = names if isinstance(names, Layout) else None
    expected = None if names is None else _resolve_names(names)

    def fail(problem):
        raise GaitError(f"{source}: {problem}")

    # a provenance line such as '# written by ...' may stand above the header
    lines = _csv_records(read_gait_file(path, source), source, fail)
    if not lines:
        fail(
            "the file is empty; expected a header line such as 't,theta_h,theta_v' and one row "
            "per sample"
        )
    (header_line, header), rows = lines[0], lines[1:]
    for position, column in enumerate(header):
        if not column:
            fail(f"line {header_line}: column {position + 1} of the header has no name")
        if header.index(column) != position:
            fail(
                f"line {header_line}: columns {header.index(column) + 1} and {position + 1} of the "
                "header have the same name"
            )
    shape_columns = [column for column in header if column != "t"]
    commands = _is_commands_header(shape_columns, expected)
    wanted = None
    if expected is not None:
        wanted = [name + (COMMAND_SUFFIX if commands else "") for name in expected]
    # the header's text is quoted only where it is a column the gait expects: the file may be
    # anything, and its line is never printed
    known = {"t", *(wanted or [])}

    def column_label(position: int) -> str:
        column = header[position]
        return f"column '{column}'" if column in known else f"column {position + 1}"

    listed = (
        f"expected t and {', '.join(wanted)}"
        if wanted
        else "expected t and one column per shape variable"
    )
    if "t" not in header:
        fail(f"line {header_line}: no column 't' (time, s) in the header; {listed}")
    if commands and layout is None:
        fail(
            f"line {header_line}: the columns besides t are servo commands, which are read "
            f"through a layout's command map (NAME{COMMAND_SUFFIX}): load_gait(path, layout), or "
            "--gait file:PATH with the layout"
        )
    what = "the command of a motor" if commands else "a shape variable"
    if wanted is not None:
        for position, column in enumerate(header):
            if column != "t" and column not in wanted:
                hint = _suggest(column, wanted)  # quotes only the expected name
                if not hint and layout is not None and column.endswith(COMMAND_SUFFIX):
                    hint = f" (servo commands are a column NAME{COMMAND_SUFFIX} for every motor)"
                fail(
                    f"line {header_line}: column {position + 1} of the header is not {what} of "
                    f"the gait{hint}; {listed}"
                )
        for column in wanted:
            if column not in shape_columns:
                fail(f"line {header_line}: no column '{column}' ({what} of the gait); {listed}")
        shape_columns = wanted
    if not shape_columns:
        fail(f"line {header_line}: no shape variable columns besides 't'")
    for position, column in enumerate(header):
        if column not in known and not column.isidentifier():  # names=None: unchecked text
            fail(
                f"line {header_line}: column {position + 1} of the header is not a shape "
                "variable name (an identifier such as theta_h)"
            )
    if len(rows) < MINIMUM_SAMPLES:
        fail(f"{len(rows)} data row(s); a periodic cubic spline needs at least {MINIMUM_SAMPLES}")
    check_sample_count(len(rows), source)
    table = np.empty((len(rows), len(header)))
    time_column = header.index("t")
    for row_index, (number, cells) in enumerate(rows):
        if len(cells) != len(header):
            fail(f"line {number}: {len(cells)} cells, but the header has {len(header)} columns")
        for column_index, cell in enumerate(cells):
            where = f"line {number}, {column_label(column_index)}"
            try:
                value = float(cell)
            except ValueError:
                fail(f"{where}: not a number")
            if not math.isfinite(value):
                fail(f"{where}: not a finite number")
            bound = MAX_SAMPLE_TIME if column_index == time_column else MAX_SAMPLE_VALUE
            if abs(value) > bound:
                fail(f"{where}: {value:g} is beyond +-{bound:g}")
            table[row_index, column_index] = value
    times = table[:, time_column]
    if times[0] != 0.0:
        fail(
            f"line {rows[0][0]}, column 't': the first time must be 0 (one period of commands from "
            f"t = 0), not {times[0]:g}"
        )
    for row_index in range(1, len(rows)):
        if times[row_index] <= times[row_index - 1]:
            fail(
                f"line {rows[row_index][0]}, column 't': time {times[row_index]:g} s is not after "
                f"the previous time {times[row_index - 1]:g} s (line {rows[row_index - 1][0]}); "
                "times must be strictly increasing"
            )
    values = np.array([table[:, header.index(name)] for name in shape_columns])
    if commands:
        values = _shape_of_commands(layout, values, [number for number, _ in rows], fail)
        shape_columns = list(expected)
    return shape_columns, times, values


def _is_commands_header(columns: list, expected) -> bool:
    """Whether the columns but t are servo commands (each NAME_command) rather than shape
    values: they all end in the suffix and are not simply the shape variables' names."""
    if not columns or not all(column.endswith(COMMAND_SUFFIX) for column in columns):
        return False
    return expected is None or set(columns) != set(expected)


def _shape_of_commands(layout: Layout, commands: np.ndarray, lines: list, fail) -> np.ndarray:
    """The shape values (n, N) of the commands (n, N) of a commands CSV, each command checked
    against its servo's range; ``lines`` are the rows' line numbers in the file."""
    from ..dynamics.commands import command_tolerance  # commands.py imports the gaits

    for variable, row in zip(layout.shape, commands):
        tolerance = command_tolerance(variable, row)
        column = variable.name + COMMAND_SUFFIX
        for bound, sign, key in (
            (variable.command_min, -1.0, "min"),
            (variable.command_max, 1.0, "max"),
        ):
            if bound is None:
                continue
            beyond = sign * (row - bound)
            index = int(np.argmax(beyond))
            if beyond[index] > tolerance:
                fail(
                    f"line {lines[index]}, column '{column}': the command {row[index]:g} is "
                    f"{'below' if sign < 0 else 'above'} the servo's command_{key} = {bound:g} "
                    f"of motor {variable.name} in layout {layout.name}"
                )
    return np.array([variable.shape_of(row) for variable, row in zip(layout.shape, commands)])
