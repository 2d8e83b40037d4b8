"""Strokes: a loop through corner points, one smoothed stroke per edge (the paper's SI S2),
and the stroke profiles f(u) it (and a Sequence's Blend) moves by.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping

import casadi
import numpy as np

from .base import TWO_PI, Gait, GaitError, _known_names, _number, _reduce, _resolve_names, _select

# Stroke profiles f(u) for the fraction u in [0, 1] of a stroke: s = s0 + (s1 - s0) f(u).
PROFILES = ("cycloidal", "cosine")


def _profile(kind: str, u, ops):
    """Stroke profile f(u), f'(u), f''(u) (derivatives with respect to u), with
    ``ops`` the module of sin and cos (numpy or casadi).
    """
    if kind == "cycloidal":  # C2: f' and f'' vanish at both ends
        angle = TWO_PI * u
        return u - ops.sin(angle) / TWO_PI, 1.0 - ops.cos(angle), TWO_PI * ops.sin(angle)
    # "cosine", C1: f' vanishes at both ends, f'' = +-pi^2/2 there
    angle = math.pi * u
    return (
        (1.0 - ops.cos(angle)) / 2.0,
        (math.pi / 2.0) * ops.sin(angle),
        (math.pi**2 / 2.0) * ops.cos(angle),
    )


def _check_profile(profile) -> str:
    if profile not in PROFILES:
        raise GaitError(f"profile must be one of {', '.join(PROFILES)}, not {profile!r}")
    return profile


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

    Parameters
    ----------
    names : Layout or sequence of str
        The n shape variables, in the layout's order.
    corners : dict name -> sequence of K floats, or array of shape (n, K)
        The corner points (rad).
    durations : float or sequence of K floats
        Each stroke's duration (s); one number for all strokes.
    profile : {"cycloidal", "cosine"}
        The smoothing f of every stroke.
    """

    def __init__(self, names, corners, durations, profile: str = "cycloidal"):
        self.names = _resolve_names(names)
        self.profile = _check_profile(profile)
        self.corners = self._corners(corners)  # (n, K)
        count = self.corners.shape[1]
        if isinstance(durations, numbers.Real) and not isinstance(durations, bool):
            durations = [durations] * count
        if isinstance(durations, str) or not hasattr(durations, "__len__"):
            raise GaitError(
                f"durations must be a number or a sequence of {count} numbers (s), not "
                f"{durations!r}"
            )
        if len(durations) != count:
            raise GaitError(
                f"durations has {len(durations)} values but there are {count} corners, "
                f"so {count} strokes (the last one back to corner 0)"
            )
        self.durations = np.array(
            [
                _number(value, f"durations[{index}] (s)", positive=True)
                for index, value in enumerate(durations)
            ]
        )
        self.starts = np.concatenate([[0.0], np.cumsum(self.durations)[:-1]])  # s, (K,)
        self.period = float(np.sum(self.durations))
        self._delta = np.roll(self.corners, -1, axis=1) - self.corners  # (n, K)

    def _corners(self, corners) -> np.ndarray:
        if isinstance(corners, Mapping):
            _known_names(corners, self.names, "corners")
            rows = []
            for name in self.names:
                if name not in corners:
                    raise GaitError(f"corners has no values for {name}")
                values = corners[name]
                if isinstance(values, str) or not hasattr(values, "__len__"):
                    raise GaitError(
                        f"corners of {name} must be a sequence of values (rad), not {values!r}"
                    )
                rows.append(
                    [
                        _number(value, f"corners of {name}[{index}]")
                        for index, value in enumerate(values)
                    ]
                )
            lengths = {len(row) for row in rows}
            if len(lengths) > 1:
                raise GaitError(
                    "corners: every shape variable needs the same number of corners, not "
                    + ", ".join(f"{name}: {len(row)}" for name, row in zip(self.names, rows))
                )
            array = np.array(rows, dtype=float)
        else:
            try:
                array = np.array(corners, dtype=float)
            except (TypeError, ValueError):
                raise GaitError(
                    f"corners must be a dict name -> values or an array of shape (n, K), "
                    f"not {corners!r}"
                ) from None
            if array.ndim != 2 or array.shape[0] != self.n:
                raise GaitError(
                    f"corners must have shape (n, K) = ({self.n}, K), one row per shape variable, "
                    f"not {array.shape}"
                )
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
        return (
            self.corners[:, index] + delta * f,
            delta * f1 / duration,
            delta * f2 / (duration * duration),
        )

    def _casadi(self, t):
        n = self.n
        tau = _reduce(t, self.period, casadi.floor)
        rows = np.column_stack(
            [self.starts, self.durations, self.corners.T, self._delta.T]
        )  # (K, 2 + 2n)
        row = _select(tau, self.starts, rows)
        start, duration, corner, delta = row[0], row[1], row[2 : 2 + n], row[2 + n : 2 + 2 * n]
        u = (tau - start) / duration
        f, f1, f2 = _profile(self.profile, u, casadi)
        return corner + delta * f, delta * f1 / duration, delta * f2 / (duration * duration)

    def _content(self):
        return [("profile", self.profile), ("corners", self.corners), ("durations", self.durations)]

    def _critical_times(self):
        return self.starts  # the profiles are monotone: extremes sit at the corners
