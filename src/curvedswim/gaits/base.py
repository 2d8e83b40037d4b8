"""The Gait base class, GaitError, and the small helpers every kind of gait shares:
number and name checks, time arrays, CasADi scalars, limit checks, content hashes, and the
reading of a gait file as untrusted text.
"""

from __future__ import annotations

import abc
import difflib
import hashlib
import math
import numbers
from collections.abc import Mapping

import casadi
import numpy as np

from ..checks import is_symbolic, real_number
from ..files import read_text

from ..model.layout_schema import Layout
from ..errors import CurvedswimError

LIMIT_TOLERANCE = 1e-9  # rad: how far s may pass a layout limit (rounding)
TWO_PI = 2.0 * math.pi


class GaitError(CurvedswimError):
    """A gait that cannot be built or used; the message says where and what is wrong."""


# -- small helpers ---------------------------------------------------------------


def _is_symbolic(value) -> bool:
    """Whether ``value`` is a CasADi symbol or expression (SX or MX) rather than a number."""
    return is_symbolic(value)


def _number(
    value, what: str, *, positive: bool = False, nonnegative: bool = False, symbolic: bool = False
):
    """A finite real number (not a bool), optionally positive or non-negative.  With
    ``symbolic``, a CasADi scalar (SX or MX) passes unchecked: whoever gives it values
    checks them (a sweep builds the numeric gait of every value it runs).
    """
    return real_number(
        value, what, GaitError, positive=positive, non_negative=nonnegative, symbolic=symbolic
    )


def _suggest(name: str, known) -> str:
    close = difflib.get_close_matches(name, list(known), n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _known_names(table, names, what: str):
    """GaitError for the first key of ``table`` (a mapping name -> values) that is not one of
    the gait's shape variables ``names``; ``what`` names the argument (e.g. "values").
    """
    for key in table:
        if key not in names:
            raise GaitError(
                f"{what}: unknown shape variable {key!r}{_suggest(str(key), names)}; "
                f"the gait's variables are {', '.join(names)}"
            )


def _resolve_names(names) -> tuple[str, ...]:
    """The shape variable names: from a Layout (its order) or a sequence of strings."""
    if isinstance(names, Layout):
        return tuple(variable.name for variable in names.shape)
    if isinstance(names, str) or not hasattr(names, "__iter__"):
        raise GaitError(
            f"names must be a layout or a sequence of shape variable names such as "
            f"('theta_h', 'theta_v'), not {names!r}"
        )
    names = tuple(names)
    if not names:
        raise GaitError("names is empty; a gait needs at least one shape variable")
    for name in names:
        if not isinstance(name, str) or not name.isidentifier():
            raise GaitError(f"shape variable name {name!r} is not an identifier such as 'theta_h'")
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise GaitError(f"shape variable name(s) {', '.join(repeated)} given more than once")
    return names


def _per_name(
    value, names: tuple, what: str, default: float | None = None, *, symbolic: bool = False
):
    """One finite number per name, shape (n,), from a dict name -> number, a
    sequence in the order of ``names``, or a single number for all of them.  With
    ``symbolic`` any of them may be a CasADi scalar (see :func:`_number`); then the
    result is an n x 1 CasADi column of the numbers and symbols.
    """

    def number(entry, label):
        return _number(entry, label, symbolic=symbolic)

    if value is None:
        if default is None:
            raise GaitError(f"{what} is missing")
        return np.full(len(names), float(default))
    if isinstance(value, Mapping):
        return _column(_from_mapping(value, names, what, default, number))
    if (
        isinstance(value, (numbers.Real, np.ndarray))
        and np.ndim(value) == 0
        or symbolic
        and _is_symbolic(value)
    ):
        return _column([number(value, what)] * len(names))
    if isinstance(value, str) or not hasattr(value, "__len__"):
        raise GaitError(
            f"{what} must be a number, a sequence of {len(names)} numbers or a dict "
            f"name -> number, not {value!r}"
        )
    if len(value) != len(names):
        raise GaitError(
            f"{what} has {len(value)} values but the gait has {len(names)} shape variables "
            f"({', '.join(names)})"
        )
    return _column([number(entry, f"{what} of {name}") for entry, name in zip(value, names)])


def _from_mapping(value: Mapping, names: tuple, what: str, default, number) -> list:
    """The entries of a dict name -> number in the order of ``names``, each checked by
    ``number(entry, label)``; a name the dict lacks takes ``default`` (GaitError if None).
    """
    _known_names(value, names, what)
    result = []
    for name in names:
        if name in value:
            result.append(number(value[name], f"{what} of {name}"))
        elif default is None:
            raise GaitError(f"{what} has no value for {name}")
        else:
            result.append(float(default))
    return result


def _column(entries: list):
    """The numbers as an array of shape (n,), or, where one is a CasADi symbol, all as an
    n x 1 CasADi column.
    """
    return casadi.vertcat(*entries) if any(map(_is_symbolic, entries)) else np.array(entries)


def _times(t) -> tuple[np.ndarray, bool]:
    """Times as a float array of shape (N,), and whether ``t`` was a scalar."""
    try:
        times = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise GaitError(f"time must be a number or an array of shape (N,), not {t!r}") from None
    if times.ndim > 1:
        raise GaitError(f"time must be a number or an array of shape (N,), not shape {times.shape}")
    if not np.all(np.isfinite(times)):
        raise GaitError("time must be finite")
    return np.atleast_1d(times), times.ndim == 0


def _casadi_time(t):
    """A CasADi scalar: SX and MX pass through, numbers become DM."""
    if isinstance(t, (casadi.SX, casadi.MX, casadi.DM)):
        if t.shape != (1, 1):
            raise GaitError(f"gait.casadi(t) needs a scalar t, not shape {t.shape}")
        return t
    return casadi.DM(_number(t, "time t"))


def _like(t, values):
    """A constant column of the CasADi type of t (SX, MX or DM)."""
    return type(t)(casadi.DM(values))


def _reduce(t, period: float, floor):
    """T modulo the period, in [0, period] (the same operations in NumPy and CasADi)."""
    return t - period * floor(t / period)


def _select(t, starts: np.ndarray, rows: np.ndarray):
    """CasADi: the row ``rows[i]`` (a column vector) with starts[i] <= t < starts[i + 1]
    (the first row also below starts[1], the last one beyond its start).
    """
    expression = casadi.DM(rows[-1])
    for index in range(len(rows) - 2, -1, -1):
        expression = casadi.if_else(t < starts[index + 1], casadi.DM(rows[index]), expression)
    return expression


# -- the base class ----------------------------------------------------------------


class Gait(abc.ABC):
    """A path s(t) in shape space with exact first and second derivatives.

    Attributes: ``names``, the shape variable names (tuple of n strings, in the
    layout's order); ``period``, the period T in s (for a :class:`Sequence`,
    its total duration).
    """

    names: tuple[str, ...]
    period: float
    symbolic = False  # True where some parameter is a CasADi symbol: then only .casadi(t) works

    def __call__(self, t):
        """s(t), ds/dt, d2s/dt2 for t in s (a number or an array of shape (N,)).

        Parameters
        ----------
        t : float or array of shape (N,)
            Time (s).

        Returns
        -------
        s, s_dot, s_ddot : ndarray
            The shape (rad), its rate (rad/s) and acceleration (rad/s^2), each of shape (n,)
            for a scalar t or (n, N) for an array.
        """
        self._needs_numbers("evaluating it in NumPy")
        times, scalar = _times(t)
        s, s_dot, s_ddot = self._evaluate(times)
        if scalar:
            return s[:, 0], s_dot[:, 0], s_ddot[:, 0]
        return s, s_dot, s_ddot

    def casadi(self, t) -> tuple:
        """The same as ``__call__`` as CasADi expressions of a scalar t (SX or MX).

        Parameters
        ----------
        t : casadi.SX, casadi.MX or float
            Time (s); a number gives DM.

        Returns
        -------
        s, s_dot, s_ddot : CasADi n x 1 columns
            The shape (rad), its rate (rad/s) and acceleration (rad/s^2).
        """
        return self._casadi(_casadi_time(t))

    def casadi_function(self, name: str = "gait") -> casadi.Function:
        """A CasADi Function t -> (s, s_dot, s_ddot) built from SX expressions.

        Parameters
        ----------
        name : str
            The Function's name.

        Returns
        -------
        casadi.Function
            Input ``t`` (s), outputs ``s``, ``s_dot``, ``s_ddot`` (n x 1: rad, rad/s, rad/s^2).
        """
        t = casadi.SX.sym("t")
        return casadi.Function(name, [t], list(self.casadi(t)), ["t"], ["s", "s_dot", "s_ddot"])

    @property
    def n(self) -> int:
        """The number of shape variables."""
        return len(self.names)

    @property
    def cycle_period(self) -> float:
        """The period of one stroke cycle (s): what cycle averages average over."""
        return self.period

    def check_limits(
        self, layout: Layout, samples: int = 2001, tolerance: float = LIMIT_TOLERANCE
    ) -> None:
        """Raise GaitError if s(t) leaves a layout limit [min, max] (by more than
        ``tolerance``, rad) over one period (a Sequence: over its whole duration).

        s is checked at ``samples`` evenly spaced times and at the times of the
        extremes each kind knows (sinusoid peaks, stroke corners, spline extremes).
        The message names the variable, the time and the value.

        Parameters
        ----------
        layout : Layout
            The layout whose limits (rad) s must stay within; same shape variables, same order.
        samples : int
            Evenly spaced times checked over one period (at least 2).
        tolerance : float
            How far s may pass a limit (rad).

        Returns
        -------
        None
            It raises GaitError instead of returning when a limit is left.
        """
        self._needs_numbers("check_limits")
        if not isinstance(layout, Layout):
            raise GaitError(f"check_limits needs a Layout (from load_layout), not {layout!r}")
        expected = tuple(variable.name for variable in layout.shape)
        if self.names != expected:
            raise GaitError(
                f"the gait's shape variables ({', '.join(self.names)}) are not the layout "
                f"{layout.name}'s ({', '.join(expected)}, in this order)"
            )
        if isinstance(samples, bool) or not isinstance(samples, numbers.Integral) or samples < 2:
            raise GaitError(f"samples must be an integer of at least 2, not {samples!r}")
        times = np.unique(self._check_times(int(samples)))
        s = self(times)[0]
        lower, upper = layout.lower[:, None], layout.upper[:, None]
        excess = np.maximum(lower - s, s - upper)
        problems = []
        for j, variable in enumerate(layout.shape):  # the worst point of each variable that leaves
            index = int(np.argmax(excess[j]))
            if excess[j, index] > tolerance:
                value = s[j, index]
                side = (
                    f"below its minimum {variable.min}"
                    if value < variable.min
                    else f"above its maximum {variable.max}"
                )
                problems.append(
                    f"{variable.name} = {value:.6g} rad at t = {times[index]:.6g} s is {side}"
                )
        if problems:
            raise GaitError(
                f"the gait leaves the limits of layout {layout.name}: " + "; ".join(problems)
            )

    def _check_times(self, samples: int) -> np.ndarray:
        """Times (s) at which check_limits looks: one period and the known extremes."""
        extra = np.asarray(self._critical_times(), dtype=float)
        return np.concatenate(
            [np.linspace(0.0, self.period, samples), extra[(extra >= 0) & (extra <= self.period)]]
        )

    def _critical_times(self) -> np.ndarray:
        """Times in one period where some s_j may reach an extreme (beyond sampling)."""
        return np.empty(0)

    @abc.abstractmethod
    def _evaluate(self, t: np.ndarray) -> tuple:
        """(s, s_dot, s_ddot), each of shape (n, N), for times t of shape (N,)."""

    @abc.abstractmethod
    def _casadi(self, t) -> tuple:
        """(s, s_dot, s_ddot) as n x 1 CasADi columns for a CasADi scalar t."""

    @property
    def content_hash(self) -> str:
        """SHA-256 (hex) of what the gait is: its kind, its shape variables and every number
        that defines s(t).  The same gait built from a TOML file, a CSV or code has the same
        hash, and changing any of its numbers changes it, so results can be keyed by it.
        """
        self._needs_numbers("content_hash")
        digest = hashlib.sha256(type(self).__name__.encode())
        digest.update(repr(self.names).encode())
        for label, value in self._content():
            digest.update(f"|{label}".encode())
            if isinstance(value, str):
                digest.update(f"={value}".encode())
            else:
                array = (
                    np.asarray(value, dtype="<f8") + 0.0
                )  # + 0.0: -0.0 and 0.0 are the same number
                digest.update(repr(array.shape).encode())
                digest.update(array.tobytes())
        return digest.hexdigest()

    @abc.abstractmethod
    def _content(self) -> list:
        """[(label, numbers or a word)]: everything that defines s(t), for content_hash."""

    def _needs_numbers(self, what: str) -> None:
        """GaitError if the gait has CasADi symbols among its parameters."""
        if self.symbolic:
            raise GaitError(
                f"{what} needs a gait of numbers, but this one has CasADi symbols among its "
                "parameters (only gait.casadi(t) takes them); build the gait of each value"
            )

    def _describe(self) -> str:
        period = self.period if _is_symbolic(self.period) else f"{self.period:.6g}"
        return f"{type(self).__name__}(period={period} s)"

    def __repr__(self) -> str:
        """The kind, its period (s) and the shape variables, such as <Sinusoid(...) of a, b>."""
        return f"<{self._describe()} of {', '.join(self.names)}>"


# The periods a gait may have (s): beyond them 2 pi / T under- or overflows a double (a TOML's
# period = 1e-300 or 1e300 was an OverflowError traceback).  Far inside them: a period too short
# for the step is refused by the step check, which says so; twice 1e9 s (a sampled gait's latest
# time) is sixty years.
PERIOD_RANGE = (1e-12, 2e9)


def _check_period(period, *, symbolic: bool = False):
    """A gait's period T (s): finite, within PERIOD_RANGE (a symbol passes, as for _number)."""
    period = _number(period, "period (s)", positive=True, symbolic=symbolic)
    if isinstance(period, (int, float)) and not PERIOD_RANGE[0] <= period <= PERIOD_RANGE[1]:
        raise GaitError(
            f"period ({period:g} s) is outside {PERIOD_RANGE[0]:g} s to {PERIOD_RANGE[1]:g} s"
        )
    return period


def read_gait_file(path, source: str | None = None) -> str:
    """The text of the gait file ``path`` (TOML or CSV), read as untrusted input by
    :func:`curvedswim.files.read_text`: only a regular file (a device, a FIFO, a socket or a
    folder is refused before it blocks or fills the memory), at most the limit
    ``gait_file_bytes`` (CURVEDSWIM_MAX_GAIT_FILE_BYTES lifts it), UTF-8 with a leading BOM
    dropped.  ``source`` names the file in messages (default: the path); every problem is one
    GaitError line that never quotes the file's bytes.
    """
    label = str(path) if source is None else source

    def fail(problem):
        raise GaitError(f"{label}: {problem}") from None

    return read_text(path, "gait_file_bytes", fail)
