"""Gait files: :func:`load_gait` (TOML, or a CSV of samples), and the keys of the TOML schema.
The CSV of sampled shape values or of servo commands is read by
:func:`curvedswim.gaits.sampled.read_samples_csv`.

A gait file is untrusted text: :func:`~curvedswim.gaits.base.read_gait_file` reads only a
regular file (never a device, a FIFO or a folder, and without blocking on one), at most the limit
``gait_file_bytes``, as UTF-8 (a leading BOM is dropped); a TOML's ``csv`` must stay inside
the TOML's folder; and no message quotes the file's text -- a problem is named by its line and
column (and a column by its position unless it is one the gait expects).
"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Mapping
from pathlib import Path

from ..model.layout import load_layout
from ..model.layout_schema import Layout
from .base import Gait, GaitError, _suggest, read_gait_file
from .periodic import FOURIER_KEYS, Fourier, Sinusoid
from .sampled import Sampled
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

    Parameters
    ----------
    spec : str, Path, dict or Gait
        The gait file, ``file:PATH``, a parsed TOML table or a gait.
    layout : Layout, str or Path
        The layout the gait drives (a name or path is read by load_layout).
    check : bool
        Whether to check the gait against the layout's limits.

    Returns
    -------
    Gait
        The gait, of the layout's shape variables in its order.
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
    ``confined`` (a TOML file) the csv must resolve inside it.
    """
    names = tuple(variable.name for variable in layout.shape)

    def fail(key, problem):
        raise GaitError(f"{source}: {key}: {problem}" if key else f"{source}: {problem}")

    kind = _table_kind(table, fail)
    for key, value in table.items():
        _check_key(key, value, kind, names, fail)
    _check_variable_tables(table, kind, names, fail)
    try:
        if kind == "sampled":
            return _sampled_from_table(table, layout, folder, confined, fail)
        return _periodic_from_table(table, kind, names, fail)
    except GaitError as problem:
        if str(problem).startswith(source):
            raise
        raise GaitError(f"{source}: {problem}") from None


def _table_kind(table: Mapping, fail) -> str:
    """The table's ``kind``, one of TOP_KEYS, or ``fail("kind", ...)``."""
    kind = table.get("kind")
    if kind is None:
        fail("kind", f"missing; one of {', '.join(TOP_KEYS)}")
    if kind not in TOP_KEYS:
        fail("kind", f"must be one of {', '.join(TOP_KEYS)}, not {kind!r}")
    return kind


def _check_key(key: str, value, kind: str, names: tuple, fail) -> None:
    """``fail`` unless ``key`` is a top-level key of a ``kind`` gait or the table of one of the
    shape variables ``names`` holding only that kind's per-variable keys.
    """
    top, per_variable = TOP_KEYS[kind], VARIABLE_KEYS[kind]
    if key in top:
        return
    if key in names:
        if not per_variable:
            fail(key, f"a {kind} gait takes no shape variable tables (its commands are in the csv)")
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


def _check_variable_tables(table: Mapping, kind: str, names: tuple, fail) -> None:
    """``fail`` unless a kind with per-variable keys has a table for every shape variable."""
    if not VARIABLE_KEYS[kind]:
        return
    missing = [name for name in names if name not in table]
    if missing:
        fail(
            missing[0],
            f"missing: a {kind} gait needs a table [{missing[0]}] for every shape variable "
            f"of the layout ({', '.join(names)})",
        )


def _require(table: Mapping, names: tuple, key: str, hint: str, fail, in_each_variable=False):
    """Fail unless ``key`` is in the table (or in every shape variable's table)."""
    for container, label in (
        [(table[name], f"{name}.{key}") for name in names] if in_each_variable else [(table, key)]
    ):
        if key not in container:
            fail(label, f"missing ({hint})")


def _periodic_from_table(table: Mapping, kind: str, names: tuple, fail) -> Gait:
    """The sinusoid, fourier or strokes gait of a checked table (period and durations in s,
    amplitudes, centres, phases and corners in rad).
    """
    if kind == "sinusoid":
        _require(table, names, "period", "s", fail)
        _require(table, names, "amplitude", "rad; 0 holds the variable at its centre", fail, True)
        return Sinusoid(
            names,
            table["period"],
            {name: table[name]["amplitude"] for name in names},
            {name: table[name].get("centre", 0.0) for name in names},
            {name: table[name].get("phase", 0.0) for name in names},
        )
    if kind == "fourier":
        _require(table, names, "period", "s", fail)
        return Fourier(names, table["period"], {name: dict(table[name]) for name in names})
    _require(table, names, "durations", "s, one per stroke, or one number for all", fail)
    _require(table, names, "corners", "rad, one value per corner", fail, True)
    return Strokes(
        names,
        {name: table[name]["corners"] for name in names},
        table["durations"],
        profile=table.get("profile", "cycloidal"),
    )


def _sampled_from_table(table: Mapping, layout: Layout, folder: Path, confined: bool, fail) -> Gait:
    """The sampled gait of the CSV the table's ``csv`` names, relative to ``folder`` (and, when
    ``confined``, inside it).
    """
    if "csv" not in table:
        fail("csv", "missing: the path of the CSV of commands (relative to this file)")
    if not isinstance(table["csv"], str):
        fail("csv", f"must be a path in quotes, not {table['csv']!r}")
    csv_path = folder / table["csv"]
    if confined:
        csv_path = _inside(folder, table["csv"], fail)
    return Sampled.from_csv(csv_path, names=layout, period=table.get("period"))


def _inside(folder: Path, name: str, fail) -> Path:
    """The real path of ``name`` (a TOML's csv) below ``folder``, or ``fail("csv", ...)`` when
    it resolves (through .., an absolute path or symbolic links) outside the folder.
    """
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
