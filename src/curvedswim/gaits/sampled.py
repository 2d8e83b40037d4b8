"""Sampled: commanded samples over one period, interpolated by a periodic cubic spline, and the
CSV file they are read from.

:func:`read_samples_csv` reads the CSV of one period of shape values, or of servo commands (the
file of :meth:`curvedswim.dynamics.commands.ServoCommands.to_csv`, columns NAME_command, turned
into shape values through the layout's command map, each command within its servo's range to
:func:`command_tolerance`), as untrusted text: a problem is named by its line and column (and a
column by its position unless it is one the gait expects), never quoting the file.
"""

from __future__ import annotations

import csv
import io
import math
import sys
from collections.abc import Mapping

import casadi
import numpy as np

from ..limits import check_size, limit
from ..model.layout_schema import Layout, ShapeVariable
from .base import (
    LIMIT_TOLERANCE,
    Gait,
    GaitError,
    _check_period,
    _known_names,
    _reduce,
    _resolve_names,
    _select,
    _suggest,
    read_gait_file,
)

MINIMUM_SAMPLES = 4  # of a Sampled gait (periodic cubic spline)
# The largest magnitudes a sample may have: far beyond any joint or track (rad or m) and any
# period (s, 30 years), and far below where the spline's coefficients (differences over
# spacings cubed) overflow a double.
MAX_SAMPLE_VALUE = 1e6
MAX_SAMPLE_TIME = 1e9


def check_sample_count(count: int, where: str) -> None:
    """Raise LimitError when ``count`` samples are more than the limit ``gait_samples``: the
    compiled march holds the spline's coefficients as constants, whose compile time and memory
    grow with the samples (docs/gaits.md).  ``where`` names the file or the gait.
    """
    check_size("gait_samples", count, f"{where}: {count} samples")


class Sampled(Gait):
    """Commanded samples over one period, interpolated by a periodic cubic spline.

    times: shape (N,), s, strictly increasing, starting at 0, N >= 4;
    values: a dict name -> N values or an array of shape (n, N) (rad), the
    commands at those times; period (s): by default the last spacing once more,
    t_{N-1} + (t_{N-1} - t_{N-2}); otherwise any value above the last time.
    The value at t = period is the value at t = 0 (do not repeat it).  N is at most the
    limit ``gait_samples`` (CURVEDSWIM_MAX_GAIT_SAMPLES lifts it), times are within
    [0, MAX_SAMPLE_TIME] s and values within +-MAX_SAMPLE_VALUE, each checked before the
    spline is built.

    The interpolant is scipy's CubicSpline with bc_type="periodic" through the
    samples and the wrap point: it passes through every sample and s, s_dot
    and s_ddot are continuous everywhere (C2), across t = 0 = period too.
    The CasADi expression is the same piecewise cubic (t reduced modulo the
    period; the piece found by comparisons for N <= 8, otherwise looked up by
    interpolants in O(log N), so long sampled commands compile quickly).

    Parameters
    ----------
    names : Layout or sequence of str
        The n shape variables, in the layout's order.
    times : array of shape (N,)
        The sample times (s).
    values : dict name -> N floats, or array of shape (n, N)
        The commanded shape at those times (rad).
    period : float, optional
        T (s); by default the last spacing once more.
    """

    def __init__(self, names, times, values, period=None):
        self.names = _resolve_names(names)
        self.times = self._check_times_array(times)
        self.values = self._values(values, self.times.size)  # (n, N)
        last = self.times[-1]
        if period is None:
            period = last + (last - self.times[-2])
        else:
            period = _check_period(period)
            if period <= last:
                raise GaitError(
                    f"period ({period} s) must be after the last sample time ({last} s); the value "
                    "at t = period is the value at t = 0, so do not repeat the first sample"
                )
        self.period = float(period)
        breakpoints = np.append(self.times, self.period)
        closed = np.concatenate([self.values, self.values[:, :1]], axis=1)
        from scipy.interpolate import CubicSpline  # here: scipy.interpolate takes ~0.5 s to import

        self.spline = CubicSpline(breakpoints, closed.T, bc_type="periodic", axis=0)
        if not np.all(np.isfinite(self.spline.c)):
            raise GaitError(
                "the spline through the samples is not finite (samples too close in time for "
                "their values); space the times further apart"
            )
        self.breakpoints = self.spline.x  # (N + 1,)
        c = self.spline.c  # (4, N, n): piece i is sum_k c[k, i] (t - x_i)^(3 - k)
        self._c3, self._c2, self._c1, self._c0 = c[0].T, c[1].T, c[2].T, c[3].T  # each (n, N)
        self._interpolants = None  # CasADi lookups, made on first use

    @staticmethod
    def _check_times_array(times) -> np.ndarray:
        try:
            array = np.array(times, dtype=float)
        except (TypeError, ValueError):
            raise GaitError(f"times must be a sequence of numbers (s), not {times!r}") from None
        if array.ndim != 1:
            raise GaitError(f"times must have shape (N,), not {array.shape}")
        if array.size < MINIMUM_SAMPLES:
            raise GaitError(
                f"{array.size} samples; a periodic cubic spline needs at least {MINIMUM_SAMPLES}"
            )
        check_sample_count(array.size, "times")
        bad = np.flatnonzero(~np.isfinite(array))
        if bad.size:
            raise GaitError(f"times[{bad[0]}] is {array[bad[0]]}, not a finite number")
        bad = np.flatnonzero(np.abs(array) > MAX_SAMPLE_TIME)
        if bad.size:
            raise GaitError(f"times[{bad[0]}] is {array[bad[0]]:g} s, beyond {MAX_SAMPLE_TIME:g} s")
        if array[0] != 0.0:
            raise GaitError(f"times must start at 0 (one period of commands), not at {array[0]}")
        steps = np.diff(array)
        if np.any(steps <= 0):
            index = int(np.argmax(steps <= 0)) + 1
            raise GaitError(
                f"times must be strictly increasing: times[{index}] = {array[index]} s is not "
                f"after times[{index - 1}] = {array[index - 1]} s"
            )
        return array

    def _values(self, values, count) -> np.ndarray:
        if isinstance(values, Mapping):
            _known_names(values, self.names, "values")
            missing = [name for name in self.names if name not in values]
            if missing:
                raise GaitError(f"values has no samples for {', '.join(missing)}")
            rows = [values[name] for name in self.names]
        else:
            rows = values
        try:
            array = np.array(rows, dtype=float)
        except (TypeError, ValueError):
            raise GaitError(
                "values must be numbers: a dict name -> N values or an array of shape (n, N)"
            ) from None
        if array.shape != (self.n, count):
            hint = (
                " (transpose it: one row per shape variable)"
                if array.shape == (count, self.n)
                else ""
            )
            raise GaitError(
                f"values must have shape (n, N) = ({self.n}, {count}), not {array.shape}{hint}"
            )
        bad = np.argwhere(~np.isfinite(array))
        if bad.size:
            row, column = bad[0]
            raise GaitError(
                f"the value of {self.names[row]} at sample {column} is {array[row, column]}, "
                "not a finite number"
            )
        bad = np.argwhere(np.abs(array) > MAX_SAMPLE_VALUE)
        if bad.size:
            row, column = bad[0]
            raise GaitError(
                f"the value of {self.names[row]} at sample {column} is {array[row, column]:g}, "
                f"beyond +-{MAX_SAMPLE_VALUE:g}"
            )
        return array

    @classmethod
    def from_csv(cls, path, names=None, period=None) -> "Sampled":
        """Read one period of commands from a CSV file with a header line.

        Columns: ``t`` (s, from 0, strictly increasing) and one per shape
        variable (rad), in any order.  names: a Layout or the expected variable
        names (then the columns must be exactly t and these); None takes every
        column but t, in file order.  Blank lines and lines starting with # (such as
        a provenance line above the header) are skipped.  Every problem
        raises GaitError naming the file and the line or column.

        Parameters
        ----------
        path : str or Path
            The CSV file (of shape values, or with a Layout of servo commands).
        names : Layout, sequence of str or None
            The expected shape variables; None takes every column but t.
        period : float, optional
            T (s); by default the last spacing once more.

        Returns
        -------
        Sampled
            The gait through the file's samples.
        """
        columns, times, values = read_samples_csv(path, names)
        try:
            return cls(columns, times, values, period=period)
        except GaitError as problem:
            raise GaitError(f"{path}: {problem}") from None

    def _evaluate(self, t):
        tau = _reduce(t, self.period, np.floor)
        index = np.searchsorted(self.breakpoints[1:-1], tau, side="right")
        d = (tau - self.breakpoints[index])[None, :]
        c3, c2, c1, c0 = (
            self._c3[:, index],
            self._c2[:, index],
            self._c1[:, index],
            self._c0[:, index],
        )
        return (
            ((c3 * d + c2) * d + c1) * d + c0,
            ((3.0 * c3) * d + 2.0 * c2) * d + c1,
            (6.0 * c3) * d + 2.0 * c2,
        )

    def _casadi(self, t):
        n = self.n
        tau = _reduce(t, self.period, casadi.floor)
        starts = self.breakpoints[:-1]
        rows = np.column_stack(
            [starts, self._c3.T, self._c2.T, self._c1.T, self._c0.T]
        )  # (N, 1 + 4n)
        row = self._lookup(tau, rows)
        start = row[0]
        c3, c2, c1, c0 = (row[1 + k * n : 1 + (k + 1) * n] for k in range(4))
        d = tau - start
        return (
            ((c3 * d + c2) * d + c1) * d + c0,
            ((3.0 * c3) * d + 2.0 * c2) * d + c1,
            (6.0 * c3) * d + 2.0 * c2,
        )

    def _lookup(self, tau, rows: np.ndarray):
        """CasADi: rows[i] for the piece i holding tau, in O(log N) by two linear interpolants
        (the piece number over the breakpoints, floored; then the rows over integer nodes,
        exact there), so the expression does not grow with the number of samples.
        """
        pieces = len(rows)
        if pieces <= 8:
            return _select(tau, self.breakpoints[:-1], rows)
        if self._interpolants is None:
            number = casadi.interpolant(
                "sample_piece",
                "linear",
                [list(self.breakpoints)],
                list(np.arange(pieces + 1, dtype=float)),
            )
            table = casadi.interpolant(
                "sample_rows", "linear", [list(np.arange(pieces, dtype=float))], list(rows.ravel())
            )  # output index fastest
            self._interpolants = (number, table)
        number, table = self._interpolants
        index = casadi.fmin(casadi.floor(number(tau)), pieces - 1)
        return table(index)

    def _content(self):
        return [("period", self.period), ("times", self.times), ("values", self.values)]

    def _critical_times(self):
        from scipy.interpolate import PPoly

        extremes = [self.times]
        for j in range(self.n):
            slope = PPoly(self.spline.c[:, :, j], self.breakpoints).derivative()
            extremes.append(slope.roots(discontinuity=False, extrapolate=False))
        return np.concatenate(extremes)


COMMAND_SUFFIX = "_command"  # the column of a servo command of shape variable NAME: NAME_command
EPSILON = sys.float_info.epsilon


def command_tolerance(variable: ShapeVariable, command) -> float:
    """How far a command may pass command_min or command_max (in commands): the shape box's
    LIMIT_TOLERANCE (rad) mapped to commands, plus the rounding of the map at ``command``.
    """
    size = float(np.max(np.abs(command), initial=abs(variable.command_offset)))
    return LIMIT_TOLERANCE * abs(variable.command_per_rad) + 4.0 * EPSILON * max(size, 1.0)


def _csv_records(text: str, source: str, fail) -> list:
    """[(line number, stripped cells)] of the lines of ``text`` (CSV) that are neither blank nor
    comments (#), stopping with LimitError past the limit ``gait_samples`` of data rows (one
    header line besides), before a large file's rows are all held.
    """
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

    Parameters
    ----------
    path : str or Path
        The CSV file.
    names : Layout, sequence of str or None
        The expected shape variables (a Layout also reads servo commands); None takes every
        column but t.

    Returns
    -------
    columns : list of str
        The n shape variable names, in the order of ``values``.
    times : ndarray of shape (N,)
        The sample times (s).
    values : ndarray of shape (n, N)
        The shape values at those times (rad; commands turned into shape values).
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
    _check_header_names(header, header_line, fail)
    shape_columns, commands, known = _header_columns(header, header_line, expected, layout, fail)
    if len(rows) < MINIMUM_SAMPLES:
        fail(f"{len(rows)} data row(s); a periodic cubic spline needs at least {MINIMUM_SAMPLES}")
    check_sample_count(len(rows), source)
    table = _sample_table(rows, header, known, fail)
    times = table[:, header.index("t")]
    _check_times(times, [number for number, _ in rows], fail)
    values = np.array([table[:, header.index(name)] for name in shape_columns])
    if commands:
        values = _shape_of_commands(layout, values, [number for number, _ in rows], fail)
        shape_columns = list(expected)
    return shape_columns, times, values


def _check_header_names(header: list, header_line: int, fail) -> None:
    """``fail`` unless every column of the header has a name, and a name of its own."""
    for position, column in enumerate(header):
        if not column:
            fail(f"line {header_line}: column {position + 1} of the header has no name")
        if header.index(column) != position:
            fail(
                f"line {header_line}: columns {header.index(column) + 1} and {position + 1} of the "
                "header have the same name"
            )


def _header_columns(header: list, header_line: int, expected, layout, fail) -> tuple:
    """(the columns of the samples in the order they are returned, whether they are servo
    commands, the set of column names a message may quote) of a checked header: t and, when
    ``expected`` names are given, exactly those (or NAME_command for each, with ``layout``).
    """
    shape_columns = [column for column in header if column != "t"]
    commands = _is_commands_header(shape_columns, expected)
    wanted = None
    if expected is not None:
        wanted = [name + (COMMAND_SUFFIX if commands else "") for name in expected]
    # the header's text is quoted only where it is a column the gait expects: the file may be
    # anything, and its line is never printed
    known = {"t", *(wanted or [])}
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
    if wanted is not None:
        what = "the command of a motor" if commands else "a shape variable"
        _check_wanted_columns(header, header_line, wanted, what, listed, layout, fail)
        shape_columns = wanted
    if not shape_columns:
        fail(f"line {header_line}: no shape variable columns besides 't'")
    for position, column in enumerate(header):
        if column not in known and not column.isidentifier():  # names=None: unchecked text
            fail(
                f"line {header_line}: column {position + 1} of the header is not a shape "
                "variable name (an identifier such as theta_h)"
            )
    return shape_columns, commands, known


def _check_wanted_columns(
    header: list, header_line: int, wanted: list, what: str, listed: str, layout, fail
) -> None:
    """``fail`` unless the header's columns besides t are exactly ``wanted``; ``what`` says what
    a column holds and ``listed`` which columns are expected, for the message.
    """
    for position, column in enumerate(header):
        if column != "t" and column not in wanted:
            hint = _suggest(column, wanted)  # quotes only the expected name
            if not hint and layout is not None and column.endswith(COMMAND_SUFFIX):
                hint = f" (servo commands are a column NAME{COMMAND_SUFFIX} for every motor)"
            fail(
                f"line {header_line}: column {position + 1} of the header is not {what} of "
                f"the gait{hint}; {listed}"
            )
    present = [column for column in header if column != "t"]
    for column in wanted:
        if column not in present:
            fail(f"line {header_line}: no column '{column}' ({what} of the gait); {listed}")


def _sample_table(rows: list, header: list, known: set, fail) -> np.ndarray:
    """The numbers (N, columns) of the data ``rows`` [(line number, cells)], each finite and
    within MAX_SAMPLE_TIME (s, column t) or MAX_SAMPLE_VALUE; a column is named in a message
    by its name only when it is in ``known``.
    """
    table = np.empty((len(rows), len(header)))
    time_column = header.index("t")
    for row_index, (number, cells) in enumerate(rows):
        if len(cells) != len(header):
            fail(f"line {number}: {len(cells)} cells, but the header has {len(header)} columns")
        for column_index, cell in enumerate(cells):
            column = header[column_index]
            label = f"column '{column}'" if column in known else f"column {column_index + 1}"
            bound = MAX_SAMPLE_TIME if column_index == time_column else MAX_SAMPLE_VALUE
            table[row_index, column_index] = _sample_value(
                cell, bound, f"line {number}, {label}", fail
            )
    return table


def _sample_value(cell: str, bound: float, where: str, fail) -> float:
    """The finite number in ``cell``, at most ``bound`` in magnitude; ``where`` is its line and
    column for the message.
    """
    try:
        value = float(cell)
    except ValueError:
        fail(f"{where}: not a number")
    if not math.isfinite(value):
        fail(f"{where}: not a finite number")
    if abs(value) > bound:
        fail(f"{where}: {value:g} is beyond +-{bound:g}")
    return value


def _check_times(times: np.ndarray, lines: list, fail) -> None:
    """``fail`` unless the times (N,) in s start at 0 and strictly increase; ``lines`` are the
    rows' line numbers in the file.
    """
    if times[0] != 0.0:
        fail(
            f"line {lines[0]}, column 't': the first time must be 0 (one period of commands from "
            f"t = 0), not {times[0]:g}"
        )
    for index in range(1, len(times)):
        if times[index] <= times[index - 1]:
            fail(
                f"line {lines[index]}, column 't': time {times[index]:g} s is not after "
                f"the previous time {times[index - 1]:g} s (line {lines[index - 1]}); "
                "times must be strictly increasing"
            )


def _is_commands_header(columns: list, expected) -> bool:
    """Whether the columns but t are servo commands (each NAME_command) rather than shape
    values: they all end in the suffix and are not simply the shape variables' names.
    """
    if not columns or not all(column.endswith(COMMAND_SUFFIX) for column in columns):
        return False
    return expected is None or set(columns) != set(expected)


def _shape_of_commands(layout: Layout, commands: np.ndarray, lines: list, fail) -> np.ndarray:
    """The shape values (n, N) of the commands (n, N) of a commands CSV, each command checked
    against its servo's range; ``lines`` are the rows' line numbers in the file.
    """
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
