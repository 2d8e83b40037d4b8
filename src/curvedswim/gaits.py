"""Gaits: closed paths in shape space in time, s(t), with exact derivatives.

A gait gives the commanded shape s(t) (rad, or m for a length) of every shape
variable of a layout, and its exact first and second time derivatives
(rad/s, rad/s^2): no finite differences anywhere.  Every gait evaluates

* in NumPy, ``gait(t) -> (s, s_dot, s_ddot)``, each of shape (n,) for a scalar
  ``t`` (s) or (n, N) for ``t`` of shape (N,); and
* in CasADi, ``gait.casadi(t) -> (s, s_dot, s_ddot)``, each an n x 1 column
  for a CasADi SX or MX scalar ``t``, built from the same floating-point
  operations in the same order, so that the two agree to rounding and the
  expressions can be compiled into a generated C integrator.

The kinds (all periodic with period ``T`` in s, except :class:`Sequence`):

* :class:`Sinusoid`: s_j = centre_j + amplitude_j sin(2 pi t / T + phase_j);
  :func:`paper_gait` and :func:`horizontal_null_gait` build the paper's ones.
* :class:`Fourier`: a finite Fourier series per variable.
* :class:`Strokes`: the smoothed piecewise strokes of the paper's SI S2, a loop
  through corner points; :func:`square_strokes` builds the square gait.
* :class:`Sampled`: commanded samples over one period, interpolated by a
  periodic cubic spline (C2); :meth:`Sampled.from_csv` reads them from a CSV.
* :class:`Sequence`: gaits played one after the other (null -> swim -> null,
  the paper's Fig. 5a), continuous in s and s_dot, with optional C2
  :class:`Blend` transitions where two gaits do not meet.

:func:`load_gait` reads the gait file of DESIGN.md (TOML, or a CSV of samples).
Every problem is raised as one :class:`GaitError` saying what is wrong.

The paper does not publish its gait's period or amplitudes; the defaults here
(T = 10.73 s, amplitudes 0.35 rad, see DESIGN.md "Paper defaults") are
assumptions chosen so that |theta_h_ddot| = 0.12 rad/s^2 where theta_h_dot = 0
(the paper's value, SI S7).

>>> gait = paper_gait()
>>> s, s_dot, s_ddot = gait(0.0)
>>> gait.names, [round(float(x), 12) for x in s]
(('theta_h', 'theta_v'), [0.0, 0.7])
>>> round(float(-gait(gait.period / 4)[2][0]), 4)
0.12
"""

from __future__ import annotations

import abc
import difflib
import hashlib
import math
import numbers
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import casadi
import numpy as np
from scipy.interpolate import CubicSpline, PPoly

from .files import csv_lines
from .layout import Layout, load_layout

__all__ = [
    "Blend",
    "Fourier",
    "Gait",
    "GaitError",
    "PROFILES",
    "Sampled",
    "Segment",
    "Sequence",
    "Sinusoid",
    "Strokes",
    "horizontal_null_gait",
    "load_gait",
    "paper_gait",
    "paper_gait_casadi",
    "sinusoid_casadi",
    "square_strokes",
]

PAPER_PERIOD = 10.73  # s, an assumption (DESIGN.md "Paper defaults")
PAPER_AMPLITUDE = 0.35  # rad
LIMIT_TOLERANCE = 1e-9  # rad: how far s may pass a layout limit (rounding)
CONTINUITY_TOLERANCE = 1e-9  # rad and rad/s: the jump a Sequence accepts at a switch
MINIMUM_SAMPLES = 4  # of a Sampled gait (periodic cubic spline)
MAXIMUM_HARMONICS = 1000  # of a Fourier gait: more is a mistake, and its expression would not compile

# Stroke profiles f(u) for the fraction u in [0, 1] of a stroke: s = s0 + (s1 - s0) f(u).
PROFILES = ("cycloidal", "cosine")
TWO_PI = 2.0 * math.pi


class GaitError(ValueError):
    """A gait that cannot be built or used; the message says where and what is wrong."""


# -- small helpers ---------------------------------------------------------------


def _number(value, what: str, *, positive: bool = False, nonnegative: bool = False) -> float:
    """A finite real number (not a bool), optionally positive or non-negative."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise GaitError(f"{what} must be a real number, not {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise GaitError(f"{what} must be a finite number, not {value}")
    if positive and value <= 0:
        raise GaitError(f"{what} must be positive, not {value}")
    if nonnegative and value < 0:
        raise GaitError(f"{what} must not be negative, not {value}")
    return value


def _suggest(name: str, known) -> str:
    close = difflib.get_close_matches(name, list(known), n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _resolve_names(names) -> tuple[str, ...]:
    """The shape variable names: from a Layout (its order) or a sequence of strings."""
    if isinstance(names, Layout):
        return tuple(variable.name for variable in names.shape)
    if isinstance(names, str) or not hasattr(names, "__iter__"):
        raise GaitError(f"names must be a layout or a sequence of shape variable names such as "
                        f"('theta_h', 'theta_v'), not {names!r}")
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


def _per_name(value, names: tuple, what: str, default: float | None = None) -> np.ndarray:
    """One finite number per name, shape (n,), from a dict name -> number, a
    sequence in the order of ``names``, or a single number for all of them."""
    if value is None:
        if default is None:
            raise GaitError(f"{what} is missing")
        return np.full(len(names), float(default))
    if isinstance(value, Mapping):
        for key in value:
            if key not in names:
                raise GaitError(f"{what}: unknown shape variable {key!r}{_suggest(str(key), names)}; "
                                f"the gait's variables are {', '.join(names)}")
        result = []
        for name in names:
            if name in value:
                result.append(_number(value[name], f"{what} of {name}"))
            elif default is None:
                raise GaitError(f"{what} has no value for {name}")
            else:
                result.append(float(default))
        return np.array(result)
    if isinstance(value, (numbers.Real, np.ndarray)) and np.ndim(value) == 0:
        return np.full(len(names), _number(value, what))
    if isinstance(value, str) or not hasattr(value, "__len__"):
        raise GaitError(f"{what} must be a number, a sequence of {len(names)} numbers or a dict "
                        f"name -> number, not {value!r}")
    if len(value) != len(names):
        raise GaitError(f"{what} has {len(value)} values but the gait has {len(names)} shape variables "
                        f"({', '.join(names)})")
    return np.array([_number(entry, f"{what} of {name}") for entry, name in zip(value, names)])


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
    """t modulo the period, in [0, period] (the same operations in NumPy and CasADi)."""
    return t - period * floor(t / period)


def _select(t, starts: np.ndarray, rows: np.ndarray):
    """CasADi: the row ``rows[i]`` (a column vector) with starts[i] <= t < starts[i + 1]
    (the first row also below starts[1], the last one beyond its start)."""
    expression = casadi.DM(rows[-1])
    for index in range(len(rows) - 2, -1, -1):
        expression = casadi.if_else(t < starts[index + 1], casadi.DM(rows[index]), expression)
    return expression


def _profile(kind: str, u, ops):
    """Stroke profile f(u), f'(u), f''(u) (derivatives with respect to u), with
    ``ops`` the module of sin and cos (numpy or casadi)."""
    if kind == "cycloidal":  # C2: f' and f'' vanish at both ends
        angle = TWO_PI * u
        return u - ops.sin(angle) / TWO_PI, 1.0 - ops.cos(angle), TWO_PI * ops.sin(angle)
    # "cosine", C1: f' vanishes at both ends, f'' = +-pi^2/2 there
    angle = math.pi * u
    return (1.0 - ops.cos(angle)) / 2.0, (math.pi / 2.0) * ops.sin(angle), (math.pi ** 2 / 2.0) * ops.cos(angle)


def _check_profile(profile) -> str:
    if profile not in PROFILES:
        raise GaitError(f"profile must be one of {', '.join(PROFILES)}, not {profile!r}")
    return profile


# -- the base class ----------------------------------------------------------------


class Gait(abc.ABC):
    """A path s(t) in shape space with exact first and second derivatives.

    Attributes: ``names``, the shape variable names (tuple of n strings, in the
    layout's order); ``period``, the period T in s (for a :class:`Sequence`,
    its total duration).
    """

    names: tuple[str, ...]
    period: float

    def __call__(self, t):
        """s(t), ds/dt, d2s/dt2 for t in s (a number or an array of shape (N,)).

        Returns three arrays in rad, rad/s, rad/s^2, each of shape (n,) for a
        scalar t or (n, N) for an array.
        """
        times, scalar = _times(t)
        s, s_dot, s_ddot = self._evaluate(times)
        if scalar:
            return s[:, 0], s_dot[:, 0], s_ddot[:, 0]
        return s, s_dot, s_ddot

    def casadi(self, t) -> tuple:
        """The same as ``__call__`` as CasADi expressions of a scalar t (SX or MX;
        a number gives DM): three n x 1 columns (s, s_dot, s_ddot)."""
        return self._casadi(_casadi_time(t))

    def casadi_function(self, name: str = "gait") -> casadi.Function:
        """A CasADi Function t -> (s, s_dot, s_ddot) built from SX expressions."""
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

    def check_limits(self, layout: Layout, samples: int = 2001, tolerance: float = LIMIT_TOLERANCE) -> None:
        """Raise GaitError if s(t) leaves a layout limit [min, max] (by more than
        ``tolerance``, rad) over one period (a Sequence: over its whole duration).

        s is checked at ``samples`` evenly spaced times and at the times of the
        extremes each kind knows (sinusoid peaks, stroke corners, spline extremes).
        The message names the variable, the time and the value.
        """
        if not isinstance(layout, Layout):
            raise GaitError(f"check_limits needs a Layout (from load_layout), not {layout!r}")
        expected = tuple(variable.name for variable in layout.shape)
        if self.names != expected:
            raise GaitError(f"the gait's shape variables ({', '.join(self.names)}) are not the layout "
                            f"{layout.name}'s ({', '.join(expected)}, in this order)")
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
                side = f"below its minimum {variable.min}" if value < variable.min else f"above its maximum {variable.max}"
                problems.append(f"{variable.name} = {value:.6g} rad at t = {times[index]:.6g} s is {side}")
        if problems:
            raise GaitError(f"the gait leaves the limits of layout {layout.name}: " + "; ".join(problems))

    def _check_times(self, samples: int) -> np.ndarray:
        """Times (s) at which check_limits looks: one period and the known extremes."""
        extra = np.asarray(self._critical_times(), dtype=float)
        return np.concatenate([np.linspace(0.0, self.period, samples), extra[(extra >= 0) & (extra <= self.period)]])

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
        hash, and changing any of its numbers changes it, so results can be keyed by it."""
        digest = hashlib.sha256(type(self).__name__.encode())
        digest.update(repr(self.names).encode())
        for label, value in self._content():
            digest.update(f"|{label}".encode())
            if isinstance(value, str):
                digest.update(f"={value}".encode())
            else:
                array = np.asarray(value, dtype="<f8") + 0.0  # + 0.0: -0.0 and 0.0 are the same number
                digest.update(repr(array.shape).encode())
                digest.update(array.tobytes())
        return digest.hexdigest()

    @abc.abstractmethod
    def _content(self) -> list:
        """[(label, numbers or a word)]: everything that defines s(t), for content_hash."""

    def _describe(self) -> str:
        return f"{type(self).__name__}(period={self.period:.6g} s)"

    def __repr__(self) -> str:
        return f"<{self._describe()} of {', '.join(self.names)}>"


def _check_period(period) -> float:
    return _number(period, "period (s)", positive=True)


# -- sinusoid -----------------------------------------------------------------------


class Sinusoid(Gait):
    """s_j(t) = centre_j + amplitude_j sin(2 pi t / period + phase_j).

    names: a Layout or a sequence of n shape variable names; period: T in s;
    amplitude, centre (rad) and phase (rad): each a dict name -> number, a
    sequence of n numbers, or one number for all (centre and phase default to 0).
    """

    def __init__(self, names, period, amplitude, centre=0.0, phase=0.0):
        self.names = _resolve_names(names)
        self.period = _check_period(period)
        self.amplitude = _per_name(amplitude, self.names, "amplitude (rad)")
        self.centre = _per_name(centre, self.names, "centre (rad)", default=0.0)
        self.phase = _per_name(phase, self.names, "phase (rad)", default=0.0)
        self.angular_frequency = TWO_PI / self.period  # rad/s
        self._velocity_amplitude = self.amplitude * self.angular_frequency
        self._acceleration_amplitude = -self.amplitude * self.angular_frequency ** 2

    def _evaluate(self, t):
        angle = self.angular_frequency * t[None, :] + self.phase[:, None]
        sine, cosine = np.sin(angle), np.cos(angle)
        return (self.centre[:, None] + self.amplitude[:, None] * sine,
                self._velocity_amplitude[:, None] * cosine,
                self._acceleration_amplitude[:, None] * sine)

    def _casadi(self, t):
        return sinusoid_casadi(t, self.period, casadi.DM(self.amplitude), casadi.DM(self.centre),
                               casadi.DM(self.phase))

    def _content(self):
        return [("period", self.period), ("amplitude", self.amplitude), ("centre", self.centre),
                ("phase", self.phase)]

    def _critical_times(self):
        peaks = np.concatenate([(math.pi / 2 - self.phase), (3 * math.pi / 2 - self.phase)]) / self.angular_frequency
        return np.mod(peaks, self.period)


def sinusoid_casadi(t, period, amplitude, centre, phase) -> tuple:
    """(s, s_dot, s_ddot) of s_j = centre_j + amplitude_j sin(2 pi t / period + phase_j) as
    CasADi columns, where any argument may be a CasADi symbol (a sweep over the period,
    the amplitudes or the phases compiles one function for all its values)."""
    angular_frequency = TWO_PI / period
    angle = angular_frequency * t + phase
    sine, cosine = casadi.sin(angle), casadi.cos(angle)
    return (centre + amplitude * sine,
            amplitude * angular_frequency * cosine,
            -amplitude * angular_frequency ** 2 * sine)


def paper_gait_casadi(t, layout_or_names=("theta_h", "theta_v"), phase_offset=math.pi / 2,
                      period=PAPER_PERIOD, horizontal_amplitude=PAPER_AMPLITUDE,
                      vertical_amplitude=PAPER_AMPLITUDE, vertical_centre=PAPER_AMPLITUDE) -> tuple:
    """``paper_gait(...).casadi(t)`` with symbols allowed for every parameter.

    Nothing is checked here: build the numeric gait with :func:`paper_gait` for
    each value to check its parameters and limits.
    """
    _, horizontal, vertical = _paper_roles(layout_or_names)
    amplitude, centre, phase = [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]
    amplitude[horizontal], amplitude[vertical] = horizontal_amplitude, vertical_amplitude
    centre[vertical], phase[vertical] = vertical_centre, phase_offset
    return sinusoid_casadi(t, period, casadi.vertcat(*amplitude), casadi.vertcat(*centre), casadi.vertcat(*phase))


def _paper_roles(layout_or_names) -> tuple[tuple, int, int]:
    """Names and the indices of the horizontal and vertical variables: by name
    theta_h and theta_v if both are there, otherwise the first and the second."""
    names = _resolve_names(layout_or_names)
    if len(names) != 2:
        raise GaitError(f"the paper's gaits need exactly two shape variables (horizontal, vertical), "
                        f"not {len(names)} ({', '.join(names)})")
    if set(names) == {"theta_h", "theta_v"}:
        return names, names.index("theta_h"), names.index("theta_v")
    return names, 0, 1


def paper_gait(layout_or_names=("theta_h", "theta_v"), phase_offset: float = math.pi / 2,
               period: float = PAPER_PERIOD, *, horizontal_amplitude: float = PAPER_AMPLITUDE,
               vertical_amplitude: float = PAPER_AMPLITUDE, vertical_centre: float = PAPER_AMPLITUDE) -> Sinusoid:
    """The paper's sinusoidal gait (DESIGN.md default; T and amplitudes are assumptions):

    theta_h = 0.35 sin(w t), theta_v = 0.35 + 0.35 sin(w t + phase_offset), w = 2 pi / period,

    so at t = 0, theta_h = 0 and (phase_offset = pi/2) theta_v = 0.7 rad.
    phase_offset (rad) = pi/2 swims, 0 is the null gait, -pi/2 swims backwards.
    layout_or_names: a two-variable Layout or names; theta_h/theta_v are found by
    name, otherwise the first variable is the horizontal one.
    """
    names, horizontal, vertical = _paper_roles(layout_or_names)
    phase_offset = _number(phase_offset, "phase_offset (rad)")
    amplitude, centre, phase = np.zeros(2), np.zeros(2), np.zeros(2)
    amplitude[horizontal] = _number(horizontal_amplitude, "horizontal_amplitude (rad)")
    amplitude[vertical] = _number(vertical_amplitude, "vertical_amplitude (rad)")
    centre[vertical] = _number(vertical_centre, "vertical_centre (rad)")
    phase[vertical] = phase_offset
    return Sinusoid(names, period, amplitude, centre, phase)


def horizontal_null_gait(period: float = PAPER_PERIOD, layout_or_names=("theta_h", "theta_v"), *,
                         amplitude: float = PAPER_AMPLITUDE) -> Sinusoid:
    """The null gait of SI S5: theta_h = 0.35 sin(2 pi t / period), theta_v held at 0.

    It encloses no area in shape space (no geometric phase) and keeps the
    horizontal masses moving, so static friction never holds the robot.
    """
    names, horizontal, _ = _paper_roles(layout_or_names)
    amplitudes = np.zeros(2)
    amplitudes[horizontal] = _number(amplitude, "amplitude (rad)")
    return Sinusoid(names, period, amplitudes, 0.0, 0.0)


# -- Fourier ------------------------------------------------------------------------

FOURIER_KEYS = ("mean", "cos", "sin")


class Fourier(Gait):
    """s_j(t) = a_j0 + sum_k (a_jk cos(2 pi k t / T) + b_jk sin(2 pi k t / T)), k = 1..K.

    coefficients: a dict name -> {"mean": a_j0, "cos": [a_j1, a_j2, ...],
    "sin": [b_j1, b_j2, ...]} (rad; each key optional, missing ones are 0;
    the lists may have different lengths), one entry for every name.
    """

    def __init__(self, names, period, coefficients: Mapping):
        self.names = _resolve_names(names)
        self.period = _check_period(period)
        if not isinstance(coefficients, Mapping):
            raise GaitError("coefficients must be a dict name -> {'mean': a0, 'cos': [a1, ...], 'sin': [b1, ...]}")
        for key in coefficients:
            if key not in self.names:
                raise GaitError(f"coefficients: unknown shape variable {key!r}{_suggest(str(key), self.names)}; "
                                f"the gait's variables are {', '.join(self.names)}")
        means, cosines, sines = [], [], []
        for name in self.names:
            if name not in coefficients:
                raise GaitError(f"coefficients has no entry for {name} (give {{'mean': value}} to hold it)")
            entry = coefficients[name]
            if not isinstance(entry, Mapping):
                raise GaitError(f"coefficients of {name} must be a dict with keys mean, cos, sin, not {entry!r}")
            for key in entry:
                if key not in FOURIER_KEYS:
                    raise GaitError(f"coefficients of {name}: unknown key {key!r}{_suggest(str(key), FOURIER_KEYS)}; "
                                    f"the keys are {', '.join(FOURIER_KEYS)}")
            means.append(_number(entry.get("mean", 0.0), f"mean of {name}"))
            cosines.append(self._series(entry.get("cos", ()), f"cos of {name}"))
            sines.append(self._series(entry.get("sin", ()), f"sin of {name}"))
        harmonics = max([len(row) for row in cosines + sines] + [0])
        self.mean = np.array(means)  # (n,)
        self.cosine = np.array([row + [0.0] * (harmonics - len(row)) for row in cosines]).reshape(self.n, harmonics)
        self.sine = np.array([row + [0.0] * (harmonics - len(row)) for row in sines]).reshape(self.n, harmonics)
        self.angular_frequency = TWO_PI / self.period  # rad/s

    @staticmethod
    def _series(values, what) -> list:
        if isinstance(values, str) or not hasattr(values, "__len__"):
            raise GaitError(f"{what} must be a list of coefficients [k = 1, 2, ...], not {values!r}")
        if len(values) > MAXIMUM_HARMONICS:
            raise GaitError(f"{what} has {len(values)} harmonics; a Fourier gait takes at most "
                            f"{MAXIMUM_HARMONICS}")
        return [_number(value, f"{what}[{index}] (harmonic {index + 1})") for index, value in enumerate(values)]

    @property
    def harmonics(self) -> int:
        """K, the highest harmonic."""
        return self.cosine.shape[1]

    def _content(self):
        """The coefficients without trailing harmonics that are zero for every variable
        (they do not change s(t), so [0.1] and [0.1, 0.0] are the same gait)."""
        nonzero = np.flatnonzero(np.any(self.cosine != 0, axis=0) | np.any(self.sine != 0, axis=0))
        harmonics = int(nonzero[-1]) + 1 if nonzero.size else 0
        return [("period", self.period), ("mean", self.mean), ("cos", self.cosine[:, :harmonics]),
                ("sin", self.sine[:, :harmonics])]

    def _terms(self):
        """Per harmonic k: k w (rad/s), a_k, b_k, k w a_k, k w b_k, (k w)^2 a_k, (k w)^2 b_k,
        the same numbers for both back ends."""
        for index in range(self.harmonics):
            frequency = (index + 1) * self.angular_frequency
            a, b = self.cosine[:, index], self.sine[:, index]
            yield frequency, a, b, frequency * a, frequency * b, frequency ** 2 * a, frequency ** 2 * b

    def _evaluate(self, t):
        s = np.repeat(self.mean[:, None], t.size, axis=1)
        s_dot, s_ddot = np.zeros_like(s), np.zeros_like(s)
        for frequency, a, b, wa, wb, wwa, wwb in self._terms():
            angle = frequency * t[None, :]
            cosine, sine = np.cos(angle), np.sin(angle)
            s = s + (a[:, None] * cosine + b[:, None] * sine)
            s_dot = s_dot + (wb[:, None] * cosine - wa[:, None] * sine)
            s_ddot = s_ddot - (wwa[:, None] * cosine + wwb[:, None] * sine)
        return s, s_dot, s_ddot

    def _casadi(self, t):
        s = _like(t, self.mean)
        s_dot, s_ddot = _like(t, np.zeros(self.n)), _like(t, np.zeros(self.n))
        for frequency, a, b, wa, wb, wwa, wwb in self._terms():
            angle = frequency * t
            cosine, sine = casadi.cos(angle), casadi.sin(angle)
            s = s + (casadi.DM(a) * cosine + casadi.DM(b) * sine)
            s_dot = s_dot + (casadi.DM(wb) * cosine - casadi.DM(wa) * sine)
            s_ddot = s_ddot - (casadi.DM(wwa) * cosine + casadi.DM(wwb) * sine)
        return s, s_dot, s_ddot


# -- strokes ------------------------------------------------------------------------


class Strokes(Gait):
    """A loop through corner points in shape space, one smooth stroke per edge.

    corners: a dict name -> sequence of K values, or an array of shape (n, K)
    (rad); corner k is the point (s_1[k], ..., s_n[k]).  Stroke k moves every
    variable from corner k to corner k + 1 (the last stroke back to corner 0)
    in ``durations[k]`` seconds (a number for all strokes, or K numbers);
    period = sum(durations).  A variable equal at both ends holds still; a
    stroke whose two corners are equal is a hold (a duration with no motion).
    The gait starts at corner 0 at t = 0.

    Within a stroke, with u = (t - t_k) / duration_k in [0, 1],
    s = s_k + (s_{k+1} - s_k) f(u), and ``profile`` chooses f:

    * "cycloidal" (default, C2): f(u) = u - sin(2 pi u) / (2 pi); velocity and
      acceleration are zero at both ends of every stroke, so s, s_dot and
      s_ddot are continuous everywhere; peak |s_ddot| = 2 pi |Delta s| / D^2.
    * "cosine" (C1): f(u) = (1 - cos(pi u)) / 2, the half-cosine smoothing; the
      velocity is zero at both ends but s_ddot jumps there (by pi^2 |Delta s| / (2 D^2)).

    s_dot and s_ddot are the exact derivatives of the chosen f.  Both profiles
    are monotone, so s stays within the box of the corners.
    """

    def __init__(self, names, corners, durations, profile: str = "cycloidal"):
        self.names = _resolve_names(names)
        self.profile = _check_profile(profile)
        self.corners = self._corners(corners)  # (n, K)
        count = self.corners.shape[1]
        if isinstance(durations, numbers.Real) and not isinstance(durations, bool):
            durations = [durations] * count
        if isinstance(durations, str) or not hasattr(durations, "__len__"):
            raise GaitError(f"durations must be a number or a sequence of {count} numbers (s), not {durations!r}")
        if len(durations) != count:
            raise GaitError(f"durations has {len(durations)} values but there are {count} corners, "
                            f"so {count} strokes (the last one back to corner 0)")
        self.durations = np.array([_number(value, f"durations[{index}] (s)", positive=True)
                                   for index, value in enumerate(durations)])
        self.starts = np.concatenate([[0.0], np.cumsum(self.durations)[:-1]])  # s, (K,)
        self.period = float(np.sum(self.durations))
        self._delta = np.roll(self.corners, -1, axis=1) - self.corners  # (n, K)

    def _corners(self, corners) -> np.ndarray:
        if isinstance(corners, Mapping):
            for key in corners:
                if key not in self.names:
                    raise GaitError(f"corners: unknown shape variable {key!r}{_suggest(str(key), self.names)}; "
                                    f"the gait's variables are {', '.join(self.names)}")
            rows = []
            for name in self.names:
                if name not in corners:
                    raise GaitError(f"corners has no values for {name}")
                values = corners[name]
                if isinstance(values, str) or not hasattr(values, "__len__"):
                    raise GaitError(f"corners of {name} must be a sequence of values (rad), not {values!r}")
                rows.append([_number(value, f"corners of {name}[{index}]") for index, value in enumerate(values)])
            lengths = {len(row) for row in rows}
            if len(lengths) > 1:
                raise GaitError("corners: every shape variable needs the same number of corners, not "
                                + ", ".join(f"{name}: {len(row)}" for name, row in zip(self.names, rows)))
            array = np.array(rows, dtype=float)
        else:
            try:
                array = np.array(corners, dtype=float)
            except (TypeError, ValueError):
                raise GaitError(f"corners must be a dict name -> values or an array of shape (n, K), "
                                f"not {corners!r}") from None
            if array.ndim != 2 or array.shape[0] != self.n:
                raise GaitError(f"corners must have shape (n, K) = ({self.n}, K), one row per shape variable, "
                                f"not {array.shape}")
            if not np.all(np.isfinite(array)):
                raise GaitError("corners must be finite numbers")
        if array.shape[1] < 2:
            raise GaitError(f"a loop of strokes needs at least 2 corners, not {array.shape[1]}")
        return array

    def _evaluate(self, t):
        tau = _reduce(t, self.period, np.floor)
        index = np.searchsorted(self.starts[1:], tau, side="right")
        duration = self.durations[index]
        u = (tau - self.starts[index]) / duration
        f, f1, f2 = _profile(self.profile, u, np)
        delta = self._delta[:, index]
        return (self.corners[:, index] + delta * f, delta * f1 / duration, delta * f2 / (duration * duration))

    def _casadi(self, t):
        n = self.n
        tau = _reduce(t, self.period, casadi.floor)
        rows = np.column_stack([self.starts, self.durations, self.corners.T, self._delta.T])  # (K, 2 + 2n)
        row = _select(tau, self.starts, rows)
        start, duration, corner, delta = row[0], row[1], row[2:2 + n], row[2 + n:2 + 2 * n]
        u = (tau - start) / duration
        f, f1, f2 = _profile(self.profile, u, casadi)
        return corner + delta * f, delta * f1 / duration, delta * f2 / (duration * duration)

    def _content(self):
        return [("profile", self.profile), ("corners", self.corners), ("durations", self.durations)]

    def _critical_times(self):
        return self.starts  # the profiles are monotone: extremes sit at the corners


def square_strokes(centre=(0.0, PAPER_AMPLITUDE), half_width=(PAPER_AMPLITUDE, PAPER_AMPLITUDE),
                   durations=PAPER_PERIOD / 4, names=("theta_h", "theta_v"), *, hold: float = 0.0,
                   direction: str = "clockwise", profile: str = "cycloidal") -> Strokes:
    """The paper's square gait (SI S2) as four smoothed strokes, with optional holds.

    In the plane of the two variables (the first one horizontal, the second
    vertical), with centre (c_1, c_2) and half widths (a_1, a_2) in rad, each a
    pair or a dict by name:

    * direction = "clockwise" (default): start at (c_1 - a_1, c_2 + a_2); the
      first variable moves -a -> +a, then the second one down, the first back,
      the second up.  This goes round the same way as
      ``paper_gait(phase_offset=+pi/2)``.
    * direction = "counterclockwise": start at (c_1 - a_1, c_2 - a_2); the first
      variable moves -a -> +a, then the second one up, and so on (swims the
      other way).

    durations: the time (s) of each of the four moving strokes (one number or
    four); hold: seconds of rest at each corner after arriving (0: none).  The
    defaults give the paper robot's square, theta_h in [-0.35, 0.35] and
    theta_v in [0, 0.7], with period 10.73 s.
    """
    names = _resolve_names(names)
    if len(names) != 2:
        raise GaitError(f"square_strokes needs two shape variables, not {len(names)} ({', '.join(names)})")
    (c1, c2), (a1, a2) = _per_name(centre, names, "centre (rad)"), _per_name(half_width, names, "half_width (rad)")
    if a1 <= 0 or a2 <= 0:
        raise GaitError(f"half_width must be positive, not ({a1}, {a2})")
    if direction == "clockwise":
        points = [(c1 - a1, c2 + a2), (c1 + a1, c2 + a2), (c1 + a1, c2 - a2), (c1 - a1, c2 - a2)]
    elif direction == "counterclockwise":
        points = [(c1 - a1, c2 - a2), (c1 + a1, c2 - a2), (c1 + a1, c2 + a2), (c1 - a1, c2 + a2)]
    else:
        raise GaitError(f"direction must be 'clockwise' or 'counterclockwise', not {direction!r}")
    if isinstance(durations, numbers.Real) and not isinstance(durations, bool):
        durations = [durations] * 4
    if isinstance(durations, str) or not hasattr(durations, "__len__") or len(durations) != 4:
        raise GaitError(f"durations must be one number or four (s), one per moving stroke, not {durations!r}")
    hold = _number(hold, "hold (s)", nonnegative=True)
    corners, times = [], []
    for index, point in enumerate(points):
        corners.append(point)
        times.append(durations[index])
        if hold > 0:  # rest at the corner this stroke arrives at
            corners.append(points[(index + 1) % 4])
            times.append(hold)
    return Strokes(names, np.array(corners).T, times, profile=profile)


# -- sampled commands -----------------------------------------------------------------


class Sampled(Gait):
    """Commanded samples over one period, interpolated by a periodic cubic spline.

    times: shape (N,), s, strictly increasing, starting at 0, N >= 4;
    values: a dict name -> N values or an array of shape (n, N) (rad), the
    commands at those times; period (s): by default the last spacing once more,
    t_{N-1} + (t_{N-1} - t_{N-2}); otherwise any value above the last time.
    The value at t = period is the value at t = 0 (do not repeat it).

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
                raise GaitError(f"period ({period} s) must be after the last sample time ({last} s); the value at "
                                "t = period is the value at t = 0, so do not repeat the first sample")
        self.period = float(period)
        breakpoints = np.append(self.times, self.period)
        closed = np.concatenate([self.values, self.values[:, :1]], axis=1)
        self.spline = CubicSpline(breakpoints, closed.T, bc_type="periodic", axis=0)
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
            raise GaitError(f"{array.size} samples; a periodic cubic spline needs at least {MINIMUM_SAMPLES}")
        bad = np.flatnonzero(~np.isfinite(array))
        if bad.size:
            raise GaitError(f"times[{bad[0]}] is {array[bad[0]]}, not a finite number")
        if array[0] != 0.0:
            raise GaitError(f"times must start at 0 (one period of commands), not at {array[0]}")
        steps = np.diff(array)
        if np.any(steps <= 0):
            index = int(np.argmax(steps <= 0)) + 1
            raise GaitError(f"times must be strictly increasing: times[{index}] = {array[index]} s is not after "
                            f"times[{index - 1}] = {array[index - 1]} s")
        return array

    def _values(self, values, count) -> np.ndarray:
        if isinstance(values, Mapping):
            for key in values:
                if key not in self.names:
                    raise GaitError(f"values: unknown shape variable {key!r}{_suggest(str(key), self.names)}; "
                                    f"the gait's variables are {', '.join(self.names)}")
            missing = [name for name in self.names if name not in values]
            if missing:
                raise GaitError(f"values has no samples for {', '.join(missing)}")
            rows = [values[name] for name in self.names]
        else:
            rows = values
        try:
            array = np.array(rows, dtype=float)
        except (TypeError, ValueError):
            raise GaitError("values must be numbers: a dict name -> N values or an array of shape (n, N)") from None
        if array.shape != (self.n, count):
            hint = " (transpose it: one row per shape variable)" if array.shape == (count, self.n) else ""
            raise GaitError(f"values must have shape (n, N) = ({self.n}, {count}), not {array.shape}{hint}")
        bad = np.argwhere(~np.isfinite(array))
        if bad.size:
            row, column = bad[0]
            raise GaitError(f"the value of {self.names[row]} at sample {column} is {array[row, column]}, "
                            "not a finite number")
        return array

    @classmethod
    def from_csv(cls, path, names=None, period=None) -> "Sampled":
        """Read one period of commands from a CSV file with a header line.

        Columns: ``t`` (s, from 0, strictly increasing) and one per shape
        variable (rad), in any order.  names: a Layout or the expected variable
        names (then the columns must be exactly t and these); None takes every
        column but t, in file order.  Blank lines are skipped.  Every problem
        raises GaitError naming the file and the line or column.
        """
        source = str(path)
        expected = None if names is None else _resolve_names(names)

        def fail(problem):
            raise GaitError(f"{source}: {problem}")

        lines = csv_lines(path, fail)
        if not lines:
            fail("the file is empty; expected a header line such as 't,theta_h,theta_v' and one row per sample")
        header_line, header = lines[0]
        for position, column in enumerate(header):
            if not column:
                fail(f"line {header_line}: column {position + 1} of the header has no name")
            if header.count(column) > 1:
                fail(f"line {header_line}: column '{column}' appears more than once in the header")
        if "t" not in header:
            fail(f"line {header_line}: no column 't' (time, s) in the header; the columns are {', '.join(header)}")
        shape_columns = [column for column in header if column != "t"]
        if expected is not None:
            for column in shape_columns:
                if column not in expected:
                    fail(f"line {header_line}: column '{column}' is not a shape variable of the gait"
                         f"{_suggest(column, expected)}; expected t and {', '.join(expected)}")
            for name in expected:
                if name not in shape_columns:
                    fail(f"line {header_line}: no column '{name}' (a shape variable of the gait); "
                         f"expected t and {', '.join(expected)}")
            shape_columns = list(expected)
        if not shape_columns:
            fail(f"line {header_line}: no shape variable columns besides 't'")
        rows = lines[1:]
        if len(rows) < MINIMUM_SAMPLES:
            fail(f"{len(rows)} data row(s); a periodic cubic spline needs at least {MINIMUM_SAMPLES}")
        table = np.empty((len(rows), len(header)))
        for row_index, (number, cells) in enumerate(rows):
            if len(cells) != len(header):
                fail(f"line {number}: {len(cells)} cells, but the header has {len(header)} columns")
            for column_index, cell in enumerate(cells):
                column = header[column_index]
                try:
                    value = float(cell)
                except ValueError:
                    fail(f"line {number}, column '{column}': {cell!r} is not a number")
                if not math.isfinite(value):
                    fail(f"line {number}, column '{column}': {cell!r} is not a finite number")
                table[row_index, column_index] = value
        times = table[:, header.index("t")]
        if times[0] != 0.0:
            fail(f"line {rows[0][0]}, column 't': the first time must be 0 (one period of commands from t = 0), "
                 f"not {times[0]:g}")
        for row_index in range(1, len(rows)):
            if times[row_index] <= times[row_index - 1]:
                fail(f"line {rows[row_index][0]}, column 't': time {times[row_index]:g} s is not after the "
                     f"previous time {times[row_index - 1]:g} s (line {rows[row_index - 1][0]}); times must be "
                     "strictly increasing")
        values = np.array([table[:, header.index(name)] for name in shape_columns])
        try:
            return cls(shape_columns, times, values, period=period)
        except GaitError as problem:
            fail(str(problem))

    def _evaluate(self, t):
        tau = _reduce(t, self.period, np.floor)
        index = np.searchsorted(self.breakpoints[1:-1], tau, side="right")
        d = (tau - self.breakpoints[index])[None, :]
        c3, c2, c1, c0 = self._c3[:, index], self._c2[:, index], self._c1[:, index], self._c0[:, index]
        return (((c3 * d + c2) * d + c1) * d + c0,
                ((3.0 * c3) * d + 2.0 * c2) * d + c1,
                (6.0 * c3) * d + 2.0 * c2)

    def _casadi(self, t):
        n = self.n
        tau = _reduce(t, self.period, casadi.floor)
        starts = self.breakpoints[:-1]
        rows = np.column_stack([starts, self._c3.T, self._c2.T, self._c1.T, self._c0.T])  # (N, 1 + 4n)
        row = self._lookup(tau, rows)
        start = row[0]
        c3, c2, c1, c0 = (row[1 + k * n:1 + (k + 1) * n] for k in range(4))
        d = tau - start
        return (((c3 * d + c2) * d + c1) * d + c0,
                ((3.0 * c3) * d + 2.0 * c2) * d + c1,
                (6.0 * c3) * d + 2.0 * c2)

    def _lookup(self, tau, rows: np.ndarray):
        """CasADi: rows[i] for the piece i holding tau, in O(log N) by two linear interpolants
        (the piece number over the breakpoints, floored; then the rows over integer nodes,
        exact there), so the expression does not grow with the number of samples."""
        pieces = len(rows)
        if pieces <= 8:
            return _select(tau, self.breakpoints[:-1], rows)
        if self._interpolants is None:
            number = casadi.interpolant("sample_piece", "linear", [list(self.breakpoints)],
                                        list(np.arange(pieces + 1, dtype=float)))
            table = casadi.interpolant("sample_rows", "linear", [list(np.arange(pieces, dtype=float))],
                                       list(rows.ravel()))  # output index fastest
            self._interpolants = (number, table)
        number, table = self._interpolants
        index = casadi.fmin(casadi.floor(number(tau)), pieces - 1)
        return table(index)

    def _content(self):
        return [("period", self.period), ("times", self.times), ("values", self.values)]

    def _critical_times(self):
        extremes = [self.times]
        for j in range(self.n):
            slope = PPoly(self.spline.c[:, :, j], self.breakpoints).derivative()
            extremes.append(slope.roots(discontinuity=False, extrapolate=False))
        return np.concatenate(extremes)


# -- sequences ------------------------------------------------------------------------


@dataclass(frozen=True)
class Segment:
    """One gait in a Sequence, played for ``cycles`` periods or ``duration`` s (give one)."""

    gait: Gait
    cycles: float | None = None
    duration: float | None = None


@dataclass(frozen=True)
class Blend:
    """A C2 transition of ``duration`` s between the gaits before and after it in a Sequence.

    During the blend, with u = (t - t_start) / duration and the weight
    w(u) = u - sin(2 pi u) / (2 pi) (0 -> 1, with w' = w'' = 0 at both ends),
    s = (1 - w) s_before + w s_after, where the gait before runs on past its
    end on its own clock and the gait after runs on its own clock from
    -duration (so its own t = 0 falls at the end of the blend, and its cycles
    are counted from there).  s, s_dot and s_ddot are continuous, and s stays
    in any box (such as the layout limits) that both gaits stay in.
    """

    duration: float


class Sequence(Gait):
    """Gaits played one after another, such as null -> swim -> null (paper Fig. 5a).

    segments: a list of pieces, each ``(gait, cycles)`` (cycles: a positive
    number of the gait's periods), ``Segment(gait, cycles=...)``,
    ``Segment(gait, duration=...)`` (s), or ``Blend(duration)`` between two gaits.
    Each gait runs on its own clock, which reads 0 when its segment starts (see
    :class:`Blend` for the clocks during a blend).

    At each switch with no Blend, s and s_dot of the gait that ends must equal
    those of the gait that starts (within ``tolerance``, rad and rad/s), else
    GaitError names the switch time and the jumps; s_ddot may jump.  With
    ``blend`` (s) a Blend of that duration is put at every such switch where
    they do not match, instead of raising.  The paper's null gait
    (phase_offset = 0) and swimming gait (pi/2) do not match: at a whole number
    of cycles theta_v is 0.35 rad moving at 0.35 w on the null gait but 0.7 rad
    at rest on the swimming gait, so they need a blend.

    ``period`` is the total duration (s).  Before t = 0 the first gait runs on
    its clock (negative times); after the end the last gait keeps running on
    its clock.  All gaits need the same shape variables in the same order.
    ``timeline`` lists the pieces as ("gait", gait, start, end) and ("blend",
    start, end, gait_before, its_start, gait_after, its_start), times in s.
    """

    def __init__(self, segments, *, blend: float | None = None, tolerance: float = CONTINUITY_TOLERANCE):
        if isinstance(segments, (str, Mapping)) or not hasattr(segments, "__iter__"):
            raise GaitError("segments must be a list of (gait, cycles), Segment(...) or Blend(duration)")
        self.tolerance = _number(tolerance, "tolerance", nonnegative=True)
        blend = None if blend is None else _number(blend, "blend (s)", positive=True)
        pieces = [self._piece(entry, index) for index, entry in enumerate(segments)]
        if not pieces:
            raise GaitError("a Sequence needs at least one segment")
        if isinstance(pieces[0], Blend) or isinstance(pieces[-1], Blend):
            raise GaitError("a Blend must sit between two gaits, not at the start or the end of a Sequence")
        for first, second in zip(pieces, pieces[1:]):
            if isinstance(first, Blend) and isinstance(second, Blend):
                raise GaitError("two Blends in a row; a Blend must sit between two gaits")
        self.names = pieces[0][0].names
        for index, piece in enumerate(pieces):
            if not isinstance(piece, Blend) and piece[0].names != self.names:
                raise GaitError(f"segment {index} has shape variables ({', '.join(piece[0].names)}), but the "
                                f"first has ({', '.join(self.names)}); all must match, in order")
        # The timeline (s, sequence time): ("gait", gait, start, end) and
        # ("blend", start, end, gait_before, its_start, gait_after, its_start).
        self.timeline, time, previous = [], 0.0, None
        for index, piece in enumerate(pieces):
            if isinstance(piece, Blend):
                self.timeline.append(["blend", time, time + piece.duration])
                time += piece.duration
                continue
            gait, duration = piece
            if previous is not None and self.timeline[-1][0] == "gait":
                jump = self._jump(previous, gait, time)
                if jump:
                    if blend is None:
                        raise GaitError(f"Sequence: the switch at t = {time:.6g} s from segment {previous[2]} "
                                        f"({previous[0]._describe()}) to segment {index} ({gait._describe()}) "
                                        f"is not continuous: {jump}; put a Blend(duration) between them, or "
                                        "give Sequence(..., blend=duration)")
                    self.timeline.append(["blend", time, time + blend])
                    time += blend
            self.timeline.append(["gait", gait, time, time + duration])
            previous = (gait, time, index, duration)
            time += duration
        for position, entry in enumerate(self.timeline):
            if entry[0] == "blend":  # the gaits either side, with their clock origins
                before, after = self.timeline[position - 1], self.timeline[position + 1]
                entry.extend([before[1], before[2], after[1], after[2]])
        self.timeline = [tuple(entry) for entry in self.timeline]
        self.period = time
        self._ends = np.array([entry[-1] if entry[0] == "gait" else entry[2] for entry in self.timeline])

    @staticmethod
    def _piece(entry, index):
        if isinstance(entry, Blend):
            _number(entry.duration, f"segment {index}: Blend duration (s)", positive=True)
            return Blend(float(entry.duration))
        if isinstance(entry, Segment):
            gait, cycles, duration = entry.gait, entry.cycles, entry.duration
        elif isinstance(entry, tuple) and len(entry) == 2:
            (gait, cycles), duration = entry, None
        else:
            raise GaitError(f"segment {index} must be (gait, cycles), Segment(gait, cycles=... or duration=...) "
                            f"or Blend(duration), not {entry!r}")
        if not isinstance(gait, Gait):
            raise GaitError(f"segment {index}: {gait!r} is not a Gait")
        if (cycles is None) == (duration is None):
            raise GaitError(f"segment {index}: give either cycles or duration")
        if cycles is not None:
            duration = _number(cycles, f"segment {index}: cycles", positive=True) * gait.period
        else:
            duration = _number(duration, f"segment {index}: duration (s)", positive=True)
        return gait, duration

    def _jump(self, previous, gait, time) -> str:
        """'' if the switch is continuous in s and s_dot, else the jumps in words."""
        before_gait, _, _, before_duration = previous  # (gait, start, index, duration)
        s0, v0, _ = before_gait(before_duration)
        s1, v1, _ = gait(0.0)
        words = []
        for j, name in enumerate(self.names):
            if abs(s1[j] - s0[j]) > self.tolerance:
                words.append(f"{name} jumps by {s1[j] - s0[j]:+.6g} rad ({s0[j]:.6g} -> {s1[j]:.6g})")
            if abs(v1[j] - v0[j]) > self.tolerance:
                words.append(f"{name}_dot jumps by {v1[j] - v0[j]:+.6g} rad/s ({v0[j]:.6g} -> {v1[j]:.6g})")
        return "; ".join(words)

    @property
    def cycle_period(self) -> float:
        """The shortest period of the gaits played (s): cycle averages of a sequence average
        over a stroke, not over the whole sequence."""
        return min(entry[1].period for entry in self.timeline if entry[0] == "gait")

    @property
    def duration(self) -> float:
        """The total duration (s), the same as ``period``."""
        return self.period

    @property
    def switch_times(self) -> np.ndarray:
        """The times (s) where one timeline entry (gait or blend) gives way to the next."""
        return self._ends[:-1].copy()

    def _describe(self):
        return f"Sequence({len(self.timeline)} pieces, {self.period:.6g} s)"

    def _content(self):
        """Each piece's place in time; for a gait, also its own content hash."""
        content = []
        for entry in self.timeline:
            if entry[0] == "gait":
                _, gait, start, end = entry
                content += [("gait", gait.content_hash), ("from", [start, end])]
            else:
                content.append(("blend", [entry[1], entry[2]]))
        return content

    @staticmethod
    def _blend(before, after, start, duration, t, ops):
        """Mix (s, s_dot, s_ddot) of two gaits with the C2 weight over [start, start + duration]."""
        (sa, va, aa), (sb, vb, ab) = before, after
        weight, weight1, weight2 = _profile("cycloidal", (t - start) / duration, ops)
        rate1, rate2 = weight1 / duration, weight2 / (duration * duration)
        ds, dv, da = sb - sa, vb - va, ab - aa
        return (sa + weight * ds, va + weight * dv + rate1 * ds,
                aa + weight * da + 2.0 * rate1 * dv + rate2 * ds)

    def _evaluate(self, t):
        which = np.searchsorted(self._ends[:-1], t, side="right")
        s, s_dot, s_ddot = (np.empty((self.n, t.size)) for _ in range(3))
        for position, entry in enumerate(self.timeline):
            mask = which == position
            if not mask.any():
                continue
            times = t[mask]
            if entry[0] == "gait":
                _, gait, start, _ = entry
                result = gait(times - start)
            else:
                _, start, end, before, before_start, after, after_start = entry
                result = self._blend(before(times - before_start), after(times - after_start),
                                     start, end - start, times[None, :], np)
            s[:, mask], s_dot[:, mask], s_ddot[:, mask] = result
        return s, s_dot, s_ddot

    def _piece_casadi(self, entry, t):
        if entry[0] == "gait":
            _, gait, start, _ = entry
            return gait.casadi(t - start)
        _, start, end, before, before_start, after, after_start = entry
        return self._blend(before.casadi(t - before_start), after.casadi(t - after_start),
                           start, end - start, t, casadi)

    def _casadi(self, t):
        s, s_dot, s_ddot = self._piece_casadi(self.timeline[-1], t)
        for position in range(len(self.timeline) - 2, -1, -1):
            piece = self._piece_casadi(self.timeline[position], t)
            below = t < self._ends[position]
            s = casadi.if_else(below, piece[0], s)
            s_dot = casadi.if_else(below, piece[1], s_dot)
            s_ddot = casadi.if_else(below, piece[2], s_ddot)
        return s, s_dot, s_ddot

    def _check_times(self, samples):
        times = []
        for entry in self.timeline:
            if entry[0] == "gait":
                _, gait, start, end = entry
                local = gait._check_times(samples)
                local = np.concatenate([local[local <= end - start], np.linspace(0.0, end - start, samples)])
                times.append(start + local)
            else:
                times.append(np.linspace(entry[1], entry[2], samples))
        return np.concatenate(times)


# -- gait files -------------------------------------------------------------------------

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
    file (DESIGN.md "Gait file") or to a CSV of sampled commands (columns t
    and one per shape variable, one period); an already parsed TOML table
    (dict; a csv path in it is relative to the working directory); or a Gait.
    The TOML file has ``kind`` = "sinusoid" | "fourier" | "strokes" | "sampled"
    and one table per shape variable of the layout:

    * sinusoid: ``period``; per variable ``amplitude``, ``centre`` (0), ``phase`` (0);
    * fourier: ``period``; per variable ``mean``, ``cos = [...]``, ``sin = [...]``;
    * strokes: ``durations = [...]`` (or one number), ``profile`` ("cycloidal");
      per variable ``corners = [...]``;
    * sampled: ``csv = "PATH"`` (relative to the TOML file), ``period`` (optional);
      no variable tables.

    With ``check`` (default) the gait is checked against the layout's limits.
    Unknown keys or variables raise GaitError naming the file and the key.
    """
    if not isinstance(layout, Layout):
        layout = load_layout(layout)
    names = tuple(variable.name for variable in layout.shape)
    if isinstance(spec, Gait):
        gait = spec
        source = repr(spec)
    elif isinstance(spec, Mapping):
        source = "gait table"
        gait = _gait_from_table(spec, names, source, Path.cwd())
    elif isinstance(spec, (str, Path)):
        text = str(spec)
        if text.startswith("file:"):
            text = text[len("file:"):]
        path = Path(text)
        source = str(path)
        if path.suffix.lower() == ".csv":
            gait = Sampled.from_csv(path, names=names)
        else:
            try:
                content = path.read_text(encoding="utf-8")
            except FileNotFoundError:
                raise GaitError(f"{source}: no such file") from None
            except (OSError, UnicodeDecodeError) as problem:
                raise GaitError(f"{source}: cannot be read ({problem})") from None
            try:
                table = tomllib.loads(content)
            except tomllib.TOMLDecodeError as problem:
                raise GaitError(f"{source}: not a valid TOML file ({problem}); a gait file is TOML "
                                "(or a .csv of sampled commands)") from None
            gait = _gait_from_table(table, names, source, path.parent)
    else:
        raise GaitError(f"a gait spec must be a path to a .toml or .csv file, a table or a Gait, not {spec!r}")
    if check:
        try:
            gait.check_limits(layout)
        except GaitError as problem:
            raise GaitError(f"{source}: {problem}") from None
    return gait


def _gait_from_table(table: Mapping, names: tuple, source: str, folder: Path) -> Gait:
    def fail(key, problem):
        raise GaitError(f"{source}: {key}: {problem}" if key else f"{source}: {problem}")

    def require(key, hint, in_each_variable=False):
        """Fail unless ``key`` is in the table (or in every shape variable's table)."""
        for container, label in ([(table[name], f"{name}.{key}") for name in names] if in_each_variable
                                 else [(table, key)]):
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
                fail(key, f"a {kind} gait takes no shape variable tables (its commands are in the csv)")
            if not isinstance(value, Mapping):
                fail(key, f"must be a table, written [{key}]")
            for inner in value:
                if inner not in per_variable:
                    fail(f"{key}.{inner}", f"unknown key{_suggest(inner, per_variable)}; a {kind} gait takes "
                         f"{', '.join(per_variable)}")
        elif isinstance(value, Mapping):
            fail(key, f"unknown shape variable{_suggest(key, names)}; the layout has {', '.join(names)}")
        else:
            other = sorted({k for keys in TOP_KEYS.values() for k in keys} - set(top))
            hint = " (it belongs to another kind of gait)" if key in other else _suggest(key, top)
            fail(key, f"unknown key{hint}; a {kind} gait takes {', '.join(top)} and a table per shape variable")
    if per_variable:
        missing = [name for name in names if name not in table]
        if missing:
            fail(missing[0], f"missing: a {kind} gait needs a table [{missing[0]}] for every shape variable "
                 f"of the layout ({', '.join(names)})")
    try:
        if kind == "sinusoid":
            require("period", "s")
            require("amplitude", "rad; 0 holds the variable at its centre", in_each_variable=True)
            return Sinusoid(names, table["period"], {name: table[name]["amplitude"] for name in names},
                            {name: table[name].get("centre", 0.0) for name in names},
                            {name: table[name].get("phase", 0.0) for name in names})
        if kind == "fourier":
            require("period", "s")
            return Fourier(names, table["period"], {name: dict(table[name]) for name in names})
        if kind == "strokes":
            require("durations", "s, one per stroke, or one number for all")
            require("corners", "rad, one value per corner", in_each_variable=True)
            return Strokes(names, {name: table[name]["corners"] for name in names}, table["durations"],
                           profile=table.get("profile", "cycloidal"))
        # sampled
        if "csv" not in table:
            fail("csv", "missing: the path of the CSV of commands (relative to this file)")
        if not isinstance(table["csv"], str):
            fail("csv", f"must be a path in quotes, not {table['csv']!r}")
        return Sampled.from_csv(folder / table["csv"], names=names, period=table.get("period"))
    except GaitError as problem:
        if str(problem).startswith(source):
            raise
        raise GaitError(f"{source}: {problem}") from None
