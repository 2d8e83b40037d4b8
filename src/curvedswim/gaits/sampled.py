"""Sampled: commanded samples over one period, interpolated by a periodic cubic spline."""

from __future__ import annotations

from collections.abc import Mapping

import casadi
import numpy as np

from ..limits import check_size
from .base import Gait, GaitError, _check_period, _reduce, _resolve_names, _known_names, _select

MINIMUM_SAMPLES = 4  # of a Sampled gait (periodic cubic spline)
# The largest magnitudes a sample may have: far beyond any joint or track (rad or m) and any
# period (s, 30 years), and far below where the spline's coefficients (differences over
# spacings cubed) overflow a double.
MAX_SAMPLE_VALUE = 1e6
MAX_SAMPLE_TIME = 1e9


def check_sample_count(count: int, where: str) -> None:
    """Raise LimitError when ``count`` samples are more than the limit ``gait_samples``: the
    compiled march holds the spline's coefficients as constants, whose compile time and memory
    grow with the samples (docs/gaits.md).  ``where`` names the file or the gait."""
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
        """
        from .files import read_samples_csv  # files.py imports this module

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
        exact there), so the expression does not grow with the number of samples."""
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
