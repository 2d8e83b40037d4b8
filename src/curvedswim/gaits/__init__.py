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

Every problem is raised as one :class:`GaitError` saying what is wrong.  The modules:

* ``base``: :class:`Gait` (evaluation, ``check_limits`` against a layout,
  ``content_hash``), :class:`GaitError`, ``LIMIT_TOLERANCE`` and the helpers
  the kinds share (numbers, names, times, CasADi scalars).
* ``periodic``: :class:`Sinusoid`, s_j = centre_j + amplitude_j sin(2 pi t / T + phase_j),
  and :class:`Fourier`, a finite Fourier series per variable.
* ``strokes``: :class:`Strokes`, the smoothed piecewise strokes of the paper's
  SI S2, a loop through corner points, and their ``PROFILES``.
* ``sampled``: :class:`Sampled`, commanded samples over one period,
  interpolated by a periodic cubic spline (C2); :meth:`Sampled.from_csv` and the reader of
  its CSV (of shape values or of servo commands).
* ``sequence``: :class:`Sequence`, gaits played one after the other
  (null -> swim -> null, the paper's Fig. 5a), continuous in s and s_dot, with
  :class:`Segment` and optional C2 :class:`Blend` transitions where two gaits
  do not meet.
* ``paper``: the paper's gaits, :func:`paper_gait`, :func:`horizontal_null_gait`
  and :func:`square_strokes` (their defaults: :mod:`curvedswim.paper`).
* ``files``: :func:`load_gait`, which reads the gait files of docs/gaits.md (TOML,
  or a CSV of samples), and the keys of its TOML schema.

All kinds but :class:`Sequence` are periodic with period ``T`` (s).
"""

from .base import LIMIT_TOLERANCE, Gait, GaitError
from .files import load_gait
from .paper import horizontal_null_gait, paper_gait, square_strokes
from .periodic import MAXIMUM_HARMONICS, Fourier, Sinusoid
from .sampled import MINIMUM_SAMPLES, Sampled
from .sequence import CONTINUITY_TOLERANCE, Blend, Segment, Sequence
from .strokes import PROFILES, Strokes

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
    "square_strokes",
    # the constants other modules read
    "CONTINUITY_TOLERANCE",
    "LIMIT_TOLERANCE",
    "MAXIMUM_HARMONICS",
    "MINIMUM_SAMPLES",
]
