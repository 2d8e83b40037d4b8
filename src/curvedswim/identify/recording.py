"""Recorded runs and their checks: :class:`Recording`, :func:`read_recording` (a CSV file),
:func:`recorded_shape` (the shape columns against the layout's limits) and the checks the
analyses share.  Every problem with a recording is one :class:`IdentificationError` naming
the file, the line and the column.
"""

from __future__ import annotations

import dataclasses

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..files import csv_table
from ..errors import CurvedswimError

__all__ = [
    "IdentificationError",
    "MINIMUM_ROWS",
    "Recording",
    "SHAPE_MARGIN",
    "as_recording",
    "as_runs",
    "check_times",
    "read_recording",
    "recorded_shape",
]

MINIMUM_ROWS = 10  # of a recording


class IdentificationError(CurvedswimError):
    """A recording or a setting that cannot be used; the message says where and what."""


# -- recordings ----------------------------------------------------------------------


@dataclass(frozen=True)
class Recording:
    """A recorded run: times and named columns, every array of shape (N,).

    ``columns`` holds every column read (t included), as floats; ``source``
    names where it came from (a path, or a description).
    """

    t: np.ndarray
    columns: dict
    source: str = "recording"

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float)
        check_times(t, self.source)
        columns = {name: np.asarray(values, dtype=float) for name, values in self.columns.items()}
        for name, values in columns.items():
            if values.shape != t.shape:
                raise IdentificationError(
                    f"{self.source}: column {name!r} has shape {values.shape}, "
                    f"not that of t {t.shape}"
                )
        columns.setdefault("t", t)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "columns", columns)

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.columns:
            raise IdentificationError(
                f"{self.source}: no column {name!r}; it has {', '.join(self.columns)}"
            )
        return self.columns[name]

    def __len__(self) -> int:
        return self.t.size

    @property
    def phi(self) -> np.ndarray:
        """The body's position phi (rad), shape (N,)."""
        return self["phi"]

    def shape(self, names) -> np.ndarray:
        """The shape columns ``names`` (in that order) as an array of shape (n, N)."""
        missing = [name for name in names if name not in self.columns]
        if missing:
            raise IdentificationError(
                f"{self.source}: no column(s) {', '.join(missing)} for the shape; "
                f"it has {', '.join(self.columns)}"
            )
        return np.array([self.columns[name] for name in names])

    @classmethod
    def from_arrays(
        cls, t, phi, shape=None, names=("theta_h", "theta_v"), source="arrays"
    ) -> "Recording":
        """t (N,), phi (N,) and optionally the shape (n, N) with its variable ``names``."""
        columns = {"t": t, "phi": phi}
        if shape is not None:
            shape = np.atleast_2d(np.asarray(shape, dtype=float))
            if shape.shape[0] != len(names):
                raise IdentificationError(
                    f"{source}: the shape has {shape.shape[0]} rows but {len(names)} "
                    f"names ({', '.join(names)})"
                )
            columns.update(zip(names, shape))
        return cls(np.asarray(t, dtype=float), columns, source)

    @classmethod
    def from_trajectory(cls, run, source="simulation") -> "Recording":
        """The t, phi and shape of a :class:`curvedswim.dynamics.simulate.Trajectory`."""
        return cls.from_arrays(run.t, run.phi, run.shape, run.names, source)


SHAPE_MARGIN = (
    0.02  # of each variable's range: recorded angles may overshoot the limits by sensor noise
)


def recorded_shape(numeric, recording: Recording) -> np.ndarray:
    """The recording's shape columns in the model's order, shape (n, N), checked against the
    layout's limits (with a margin of 2 % of each range for noise): a recording from another
    robot, or in other units, is refused rather than fitted."""
    shape = recording.shape(numeric.names)
    for name, values, lower, upper in zip(
        numeric.names, shape, numeric.layout.lower, numeric.layout.upper
    ):
        margin = SHAPE_MARGIN * (upper - lower)
        outside = (values < lower - margin) | (
            values > upper + margin
        )  # NaN is reported by the caller
        if outside.any():
            row = int(np.argmax(outside))
            raise IdentificationError(
                f"{recording.source}: {name} = {values[row]:.6g} rad at t = {recording.t[row]:.6g} "
                f"s (row {row + 1} of the data) is outside the layout's range [{lower:.6g}, "
                f"{upper:.6g}] rad of {numeric.layout.name}: a recording of another robot, or in "
                "other units?"
            )
    return shape


def check_times(t: np.ndarray, source: str, lines=None):
    """t must be (N,), finite and strictly increasing; ``lines`` are the file's line numbers."""
    if t.ndim != 1:
        raise IdentificationError(f"{source}: t must have shape (N,), not {t.shape}")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise IdentificationError(f"{source}: t[{bad[0]}] is {t[bad[0]]}, not a finite number")
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0)) + 1
        where = (
            f"line {lines[k]} (data row {k + 1}), column 't'" if lines is not None else f"t[{k}]"
        )
        before = f" (line {lines[k - 1]})" if lines is not None else ""
        raise IdentificationError(
            f"{source}: {where}: time {t[k]:g} s is not after the previous time "
            f"{t[k - 1]:g} s{before}; times must be strictly increasing"
        )


def read_recording(
    path, required=("t", "theta_h", "theta_v", "phi"), minimum_rows: int = MINIMUM_ROWS
) -> Recording:
    """Read a recording from a CSV file with a header line.

    The ``required`` columns (any order; other columns may follow) must hold
    finite numbers on every row, t (s) strictly increasing, angles in rad.
    Blank lines and lines starting with ``#`` are skipped.  Other columns are
    kept as floats (NaN where a cell is not a number).  Raises
    IdentificationError naming the file and the line (1 = the first line of the
    file) and column: no such file, empty file, missing columns (named), a row
    with the wrong number of cells, a cell that is not a finite number, time
    not strictly increasing, fewer than ``minimum_rows`` data rows.
    """
    source = str(path)

    def fail(problem):
        raise IdentificationError(f"{source}: {problem}")

    if "t" not in required:
        required = ("t", *required)
    header_line, header, rows = csv_table(path, fail, ",".join(required), required)
    if len(rows) < minimum_rows:
        fail(f"{len(rows)} data row(s); identification needs at least {minimum_rows}")
    table = np.full((len(rows), len(header)), np.nan)
    for index, (number, cells) in enumerate(rows):
        if len(cells) != len(header):
            fail(
                f"line {number} (data row {index + 1}): {len(cells)} cells, but the header has "
                f"{len(header)} columns"
            )
        for position, cell in enumerate(cells):
            column = header[position]
            try:
                value = float(cell)
            except ValueError:
                if column in required:
                    fail(
                        f"line {number} (data row {index + 1}), column '{column}': not a number"
                    )
                continue
            if column in required and not math.isfinite(value):
                fail(
                    f"line {number} (data row {index + 1}), column '{column}': not a finite "
                    "number"
                )
            table[index, position] = value
    t = table[:, header.index("t")]
    check_times(t, source, lines=[number for number, _ in rows])
    return Recording(t, {name: table[:, position] for position, name in enumerate(header)}, source)


def as_runs(t, phi) -> list:
    """[(t, phi), ...]: one pair of (N,) arrays, or lists of them (several runs)."""
    try:
        single = np.asarray(t, dtype=float).ndim == 1
    except ValueError:  # ragged: a list of runs of different lengths
        single = False
    if single:
        pairs = [(t, phi)]
    else:
        if len(t) != len(phi):
            raise IdentificationError(f"{len(t)} time arrays but {len(phi)} phi arrays")
        pairs = list(zip(t, phi))
    runs = []
    for index, (times, values) in enumerate(pairs):
        times, values = np.asarray(times, dtype=float), np.asarray(values, dtype=float)
        name = f"run {index}" if len(pairs) > 1 else "the decay"
        if times.shape != values.shape or times.ndim != 1:
            raise IdentificationError(
                f"{name}: t and phi must have the same shape (N,), not {times.shape} "
                f"and {values.shape}"
            )
        if not np.all(np.isfinite(values)):
            raise IdentificationError(
                f"{name}: phi[{int(np.argmax(~np.isfinite(values)))}] is not finite"
            )
        check_times(times, name)
        runs.append((times, values))
    return runs


def as_recording(numeric, data) -> Recording:
    """A :class:`Recording` of ``data``: a Recording, a CSV path (columns t, the model's shape
    variables and phi), a Trajectory or a dict of columns."""
    if isinstance(data, Recording):
        return data
    if isinstance(data, (str, Path)):
        return read_recording(data, required=("t", *numeric.names, "phi"))
    if hasattr(data, "shape") and hasattr(data, "names") and hasattr(data, "phi"):  # a Trajectory
        return Recording.from_trajectory(data)
    if isinstance(data, dict):
        if "t" not in data:
            raise IdentificationError(f"the columns have no 't'; they are {', '.join(data)}")
        return Recording(np.asarray(data["t"], dtype=float), dict(data), "arrays")
    raise IdentificationError(
        f"data must be a Recording, a CSV path, a Trajectory or a dict of columns, "
        f"not {type(data).__name__}"
    )


def reported(result, omit=(), **replaced) -> dict:
    """A fit's result (a dataclass) as a dict of the fields its repr shows (not the arrays kept
    for plots), but those in ``omit``, with ``replaced`` values (JSON-ready forms) put in."""
    fields = [
        field.name for field in dataclasses.fields(result) if field.repr and field.name not in omit
    ]
    return {name: replaced[name] if name in replaced else getattr(result, name) for name in fields}
