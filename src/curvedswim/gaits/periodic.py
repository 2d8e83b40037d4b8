"""Periodic gaits written as series: :class:`Sinusoid` and :class:`Fourier`."""

from __future__ import annotations

import math
from collections.abc import Mapping

import casadi
import numpy as np

from .base import (
    TWO_PI,
    Gait,
    GaitError,
    _check_period,
    _is_symbolic,
    _like,
    _number,
    _per_name,
    _resolve_names,
    _suggest,
)

MAXIMUM_HARMONICS = (
    1000  # of a Fourier gait: more is a mistake, and its expression would not compile
)
FOURIER_KEYS = ("mean", "cos", "sin")


# -- sinusoid -----------------------------------------------------------------------


class Sinusoid(Gait):
    """s_j(t) = centre_j + amplitude_j sin(2 pi t / period + phase_j).

    Parameters
    ----------
    names : Layout or sequence of str
        The n shape variables, in the layout's order.
    period : float
        T (s).
    amplitude, centre, phase : float, sequence of n floats or dict name -> float
        amplitude_j, centre_j and phase_j (rad): one number for all, one per variable in the
        order of ``names``, or one per name (centre and phase default to 0).

    Any of these numbers may be a CasADi scalar symbol (SX or MX): then
    ``casadi(t)`` gives s, s_dot and s_ddot in those symbols (a sweep over the
    period, an amplitude or a phase compiles one function for all its values),
    the symbols are not checked, and ``symbolic`` is True: evaluating the gait in
    NumPy, ``check_limits`` and ``content_hash`` need the gait of each value.
    """

    def __init__(self, names, period, amplitude, centre=0.0, phase=0.0):
        self.names = _resolve_names(names)
        self.period = _check_period(period, symbolic=True)
        self.amplitude = _per_name(amplitude, self.names, "amplitude (rad)", symbolic=True)
        self.centre = _per_name(centre, self.names, "centre (rad)", default=0.0, symbolic=True)
        self.phase = _per_name(phase, self.names, "phase (rad)", default=0.0, symbolic=True)
        self.angular_frequency = TWO_PI / self.period  # rad/s
        parameters = (self.amplitude, self.centre, self.phase)
        self.symbolic = any(map(_is_symbolic, (self.period,) + parameters))
        self._columns = tuple(
            value if _is_symbolic(value) else casadi.DM(value) for value in parameters
        )
        if not self.symbolic:
            self._velocity_amplitude = self.amplitude * self.angular_frequency
            self._acceleration_amplitude = -self.amplitude * self.angular_frequency**2

    def _evaluate(self, t):
        angle = self.angular_frequency * t[None, :] + self.phase[:, None]
        sine, cosine = np.sin(angle), np.cos(angle)
        return (
            self.centre[:, None] + self.amplitude[:, None] * sine,
            self._velocity_amplitude[:, None] * cosine,
            self._acceleration_amplitude[:, None] * sine,
        )

    def _casadi(self, t):
        amplitude, centre, phase = self._columns
        angle = self.angular_frequency * t + phase
        sine, cosine = casadi.sin(angle), casadi.cos(angle)
        return (
            centre + amplitude * sine,
            amplitude * self.angular_frequency * cosine,
            -amplitude * self.angular_frequency**2 * sine,
        )

    def _content(self):
        return [
            ("period", self.period),
            ("amplitude", self.amplitude),
            ("centre", self.centre),
            ("phase", self.phase),
        ]

    def _critical_times(self):
        peaks = (
            np.concatenate([(math.pi / 2 - self.phase), (3 * math.pi / 2 - self.phase)])
            / self.angular_frequency
        )
        return np.mod(peaks, self.period)


# -- Fourier ------------------------------------------------------------------------


class Fourier(Gait):
    """s_j(t) = a_j0 + sum_k (a_jk cos(2 pi k t / T) + b_jk sin(2 pi k t / T)), k = 1..K.

    Parameters
    ----------
    names : Layout or sequence of str
        The n shape variables, in the layout's order.
    period : float
        T (s).
    coefficients : dict name -> dict
        For every name {"mean": a_j0, "cos": [a_j1, a_j2, ...], "sin": [b_j1, b_j2, ...]}
        (rad; each key optional, missing ones are 0; the lists may have different lengths).
    """

    def __init__(self, names, period, coefficients: Mapping):
        self.names = _resolve_names(names)
        self.period = _check_period(period)
        if not isinstance(coefficients, Mapping):
            raise GaitError(
                "coefficients must be a dict name -> {'mean': a0, 'cos': [a1, ...], "
                "'sin': [b1, ...]}"
            )
        for key in coefficients:
            if key not in self.names:
                raise GaitError(
                    "coefficients: unknown shape variable "
                    f"{key!r}{_suggest(str(key), self.names)}; the gait's variables are "
                    f"{', '.join(self.names)}"
                )
        means, cosines, sines = [], [], []
        for name in self.names:
            if name not in coefficients:
                raise GaitError(
                    f"coefficients has no entry for {name} (give {{'mean': value}} to hold it)"
                )
            entry = coefficients[name]
            if not isinstance(entry, Mapping):
                raise GaitError(
                    f"coefficients of {name} must be a dict with keys mean, cos, sin, not {entry!r}"
                )
            for key in entry:
                if key not in FOURIER_KEYS:
                    raise GaitError(
                        f"coefficients of {name}: unknown key "
                        f"{key!r}{_suggest(str(key), FOURIER_KEYS)}; the keys are "
                        f"{', '.join(FOURIER_KEYS)}"
                    )
            means.append(_number(entry.get("mean", 0.0), f"mean of {name}"))
            cosines.append(self._series(entry.get("cos", ()), f"cos of {name}"))
            sines.append(self._series(entry.get("sin", ()), f"sin of {name}"))
        harmonics = max([len(row) for row in cosines + sines] + [0])
        self.mean = np.array(means)  # (n,)
        self.cosine = np.array([row + [0.0] * (harmonics - len(row)) for row in cosines]).reshape(
            self.n, harmonics
        )
        self.sine = np.array([row + [0.0] * (harmonics - len(row)) for row in sines]).reshape(
            self.n, harmonics
        )
        self.angular_frequency = TWO_PI / self.period  # rad/s

    @staticmethod
    def _series(values, what) -> list:
        if isinstance(values, str) or not hasattr(values, "__len__"):
            raise GaitError(
                f"{what} must be a list of coefficients [k = 1, 2, ...], not {values!r}"
            )
        if len(values) > MAXIMUM_HARMONICS:
            raise GaitError(
                f"{what} has {len(values)} harmonics; a Fourier gait takes at most "
                f"{MAXIMUM_HARMONICS}"
            )
        return [
            _number(value, f"{what}[{index}] (harmonic {index + 1})")
            for index, value in enumerate(values)
        ]

    @property
    def harmonics(self) -> int:
        """K, the highest harmonic."""
        return self.cosine.shape[1]

    def _content(self):
        """The coefficients without trailing harmonics that are zero for every variable
        (they do not change s(t), so [0.1] and [0.1, 0.0] are the same gait).
        """
        nonzero = np.flatnonzero(np.any(self.cosine != 0, axis=0) | np.any(self.sine != 0, axis=0))
        harmonics = int(nonzero[-1]) + 1 if nonzero.size else 0
        return [
            ("period", self.period),
            ("mean", self.mean),
            ("cos", self.cosine[:, :harmonics]),
            ("sin", self.sine[:, :harmonics]),
        ]

    def _terms(self):
        """Per harmonic k: k w (rad/s), a_k, b_k, k w a_k, k w b_k, (k w)^2 a_k, (k w)^2 b_k,
        the same numbers for both back ends.
        """
        for index in range(self.harmonics):
            frequency = (index + 1) * self.angular_frequency
            a, b = self.cosine[:, index], self.sine[:, index]
            yield frequency, a, b, frequency * a, frequency * b, frequency**2 * a, frequency**2 * b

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
