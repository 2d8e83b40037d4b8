"""The paper's gaits: the sinusoidal gait, the null gait of SI S5, the square strokes of
SI S2, and the period and amplitude they default to.

The paper does not publish its gait's period or amplitudes; the defaults here
(T = 10.73 s, amplitudes 0.35 rad; docs/gaits.md, "The built-in gaits and their flags") are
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

import math
import numbers

import numpy as np

from ..paper import PAPER_AMPLITUDE, PAPER_PERIOD  # both are assumptions
from .base import GaitError, _number, _per_name, _resolve_names
from .periodic import Sinusoid
from .strokes import Strokes


def _paper_roles(layout_or_names) -> tuple[tuple, int, int]:
    """Names and the indices of the horizontal and vertical variables: by name
    theta_h and theta_v if both are there, otherwise the first and the second.
    """
    names = _resolve_names(layout_or_names)
    if len(names) != 2:
        raise GaitError(
            f"the paper's gaits need exactly two shape variables (horizontal, vertical), "
            f"not {len(names)} ({', '.join(names)})"
        )
    if set(names) == {"theta_h", "theta_v"}:
        return names, names.index("theta_h"), names.index("theta_v")
    return names, 0, 1


def paper_gait(
    layout_or_names=("theta_h", "theta_v"),
    phase_offset: float = math.pi / 2,
    period: float = PAPER_PERIOD,
    *,
    horizontal_amplitude: float = PAPER_AMPLITUDE,
    vertical_amplitude: float = PAPER_AMPLITUDE,
    vertical_centre: float = PAPER_AMPLITUDE,
) -> Sinusoid:
    """The paper's sinusoidal gait (the default of docs/gaits.md).

    T and the amplitudes are assumptions:

    theta_h = 0.35 sin(w t), theta_v = 0.35 + 0.35 sin(w t + phase_offset), w = 2 pi / period,

    so at t = 0, theta_h = 0 and (phase_offset = pi/2) theta_v = 0.7 rad.
    phase_offset (rad) = pi/2 swims, 0 is the null gait, -pi/2 swims backwards.
    layout_or_names: a two-variable Layout or names; theta_h/theta_v are found by
    name, otherwise the first variable is the horizontal one.  Any of the numbers
    may be a CasADi scalar symbol (see :class:`Sinusoid`): a sweep builds its gait
    so, and the numeric gait of each value to check it.

    Parameters
    ----------
    layout_or_names : Layout or sequence of two str
        The two shape variables.
    phase_offset : float
        The phase of theta_v after theta_h (rad).
    period : float
        T (s).
    horizontal_amplitude, vertical_amplitude, vertical_centre : float
        The 0.35, 0.35 and 0.35 rad above (the paper's values by default).

    Returns
    -------
    Sinusoid
        The gait, of the layout's two shape variables in its order.
    """
    names, horizontal, vertical = _paper_roles(layout_or_names)
    phase_offset = _number(phase_offset, "phase_offset (rad)", symbolic=True)
    amplitude, centre, phase = [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]
    amplitude[horizontal] = _number(
        horizontal_amplitude, "horizontal_amplitude (rad)", symbolic=True
    )
    amplitude[vertical] = _number(vertical_amplitude, "vertical_amplitude (rad)", symbolic=True)
    centre[vertical] = _number(vertical_centre, "vertical_centre (rad)", symbolic=True)
    phase[vertical] = phase_offset
    return Sinusoid(names, period, amplitude, centre, phase)


def horizontal_null_gait(
    period: float = PAPER_PERIOD,
    layout_or_names=("theta_h", "theta_v"),
    *,
    amplitude: float = PAPER_AMPLITUDE,
) -> Sinusoid:
    """The null gait of SI S5: theta_h = 0.35 sin(2 pi t / period), theta_v held at 0.

    It encloses no area in shape space (no geometric phase) and keeps the
    horizontal masses moving, so static friction never holds the robot.

    Parameters
    ----------
    period : float
        T (s).
    layout_or_names : Layout or sequence of two str
        The two shape variables (theta_h by name, otherwise the first is horizontal).
    amplitude : float
        The amplitude of theta_h (rad).

    Returns
    -------
    Sinusoid
        The null gait.
    """
    names, horizontal, _ = _paper_roles(layout_or_names)
    amplitudes = [0.0, 0.0]
    amplitudes[horizontal] = _number(amplitude, "amplitude (rad)", symbolic=True)
    return Sinusoid(names, period, amplitudes, 0.0, 0.0)


def square_strokes(
    centre=(0.0, PAPER_AMPLITUDE),
    half_width=(PAPER_AMPLITUDE, PAPER_AMPLITUDE),
    durations=PAPER_PERIOD / 4,
    names=("theta_h", "theta_v"),
    *,
    hold: float = 0.0,
    direction: str = "clockwise",
    profile: str = "cycloidal",
) -> Strokes:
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

    Parameters
    ----------
    centre, half_width : pair of floats or dict name -> float
        (c_1, c_2) and (a_1, a_2) (rad); the half widths positive.
    durations : float or sequence of four floats
        The time of each moving stroke (s).
    names : Layout or sequence of two str
        The two shape variables, horizontal first.
    hold : float
        Rest at each corner after arriving (s).
    direction : {"clockwise", "counterclockwise"}
        Which way the square is gone round.
    profile : {"cycloidal", "cosine"}
        The smoothing of every stroke (see :class:`Strokes`).

    Returns
    -------
    Strokes
        The square gait; its period (s) is the sum of the four durations and four holds.
    """
    names = _resolve_names(names)
    if len(names) != 2:
        raise GaitError(
            f"square_strokes needs two shape variables, not {len(names)} ({', '.join(names)})"
        )
    (c1, c2), (a1, a2) = (
        _per_name(centre, names, "centre (rad)"),
        _per_name(half_width, names, "half_width (rad)"),
    )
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
        raise GaitError(
            f"durations must be one number or four (s), one per moving stroke, not {durations!r}"
        )
    hold = _number(hold, "hold (s)", nonnegative=True)
    corners, times = [], []
    for index, point in enumerate(points):
        corners.append(point)
        times.append(durations[index])
        if hold > 0:  # rest at the corner this stroke arrives at
            corners.append(points[(index + 1) % 4])
            times.append(hold)
    return Strokes(names, np.array(corners).T, times, profile=profile)
