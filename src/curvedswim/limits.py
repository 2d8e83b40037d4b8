"""Limits on the size of a requested computation, checked before the work starts.

A flag such as ``--dt 1e-12`` or ``--cycles 1000000`` asks for more than this
machine can do in a sensible time; rather than run for hours or exhaust memory,
the request is refused with the number asked for, the limit and how to lift it.
Each limit can be raised for one run by an environment variable
``CURVEDSWIM_MAX_<NAME>`` (e.g. ``CURVEDSWIM_MAX_STEPS=1e10``).

>>> check_size("steps", 1000, "a run of 1000 steps")
>>> limit("steps") >= 1e8
True
"""

from __future__ import annotations

import math
import os
from .errors import CurvedswimError

__all__ = ["DEFAULT_LIMITS", "LimitError", "check_size", "limit"]

DEFAULT_LIMITS = {
    # fixed steps of one run: about 1.5e6 RK4 steps per second on one core, so ~10 min
    "steps": 1e9,
    # frames of an animation: each is a Matplotlib draw (~0.1 s)
    "frames": 10_000,
    # cycles of an animation: at most 400 frames are drawn by default, so more cycles than
    # that show less than a frame each, after a long simulation
    "cycles": 400,
    # total polynomial degree of one layout expression, nested powers multiplied (expressions.py):
    # (a+theta_v)**40 in a profile derived in 12 s; shipped layouts reach degree 4
    "polynomial_degree": 32,
    # terms one layout expression makes expanded (multinomial count, expressions.py): one of
    # 29 terms in a profile derived in 6.2 s CPU at 137 MB; (a+b+theta_v)**10 (66) took 56 s
    "expansion_terms": 32,
    # a layout's sum over masses of (terms of its position expanded)**2 (layout_parser.py):
    # three masses of 18 terms (972) derived in 10.2 s CPU at 133 MB, one of 32 (1028) 4.3 s
    "derivation_terms": 800,
    # bytes of a layout file read: the shipped ones are 1.2-2.3 kB; 64 masses with three
    # coordinates of the longest expression allowed (10 000 characters) are ~2 MB
    "layout_bytes": 4 * 2**20,
    # samples of a sampled gait (its spline is compiled into the march as constants): a run of
    # 100k samples compiled in 11.5 s at 0.34 GB, 300k in 45 s at 0.97 GB (simulate --t-end 20)
    "gait_samples": 100_000,
    # bytes of a gait file read (TOML or CSV): 100k rows of 8 shape variables at full precision
    # are ~20 MB
    "gait_file_bytes": 64 * 2**20,
    # bytes of a sweep table read on resume: 100 000 values (the most a sweep takes) at
    # 107-112 bytes a row (measured, paper2022; <= ~190 if every cell has 17 digits): <= 19 MB
    "table_bytes": 2**28,
    # bytes of a recording CSV read by identify: 3 million rows of t, phi and two angles at
    # full precision are ~250 MB; above that the rows alone fill gigabytes as Python lists
    "csv_bytes": 2**28,
    # bytes of one grid chunk file read on resume: a chunk is at most one grid line
    # (100 000 points) at 176-179 bytes a row (measured, two parameters): ~18 MB
    "chunk_bytes": 2**28,
    # bytes of a grid's chunk manifest read on resume: ~147 bytes a point (measured), so
    # ~7e6 points, above grid_points
    "manifest_bytes": 2**30,
    # points of one grid (the product of its lists, or the zip): the client holds every row
    # (measured 0.84 kB a row held) and a point is 26 ms of one core, so 2e6 points are
    # ~1.7 GB in the client and ~14 core-hours; 10^5 x 10^5 died with MemoryError
    "grid_points": 2e6,
}


class LimitError(CurvedswimError):
    """A request larger than a limit, with the number, the limit and how to lift it."""


def limit(name: str) -> float:
    """The limit ``name`` (a key of DEFAULT_LIMITS), or the number in CURVEDSWIM_MAX_<NAME>."""
    variable = f"CURVEDSWIM_MAX_{name.upper()}"
    text = os.environ.get(variable)
    if text is None:
        return DEFAULT_LIMITS[name]
    try:
        value = float(text)
    except ValueError:
        raise LimitError(f"{variable} must be a number, not {text!r}") from None
    if not value > 0:
        raise LimitError(f"{variable} must be positive, not {text!r}")
    return value


def check_size(name: str, requested: float, what: str):
    """Raise LimitError when ``requested`` exceeds the limit ``name``; ``what`` says what was
    asked."""
    allowed = limit(name)
    if not math.isfinite(requested) or requested > allowed:
        raise LimitError(
            f"{what} is above the limit of {allowed:.3g} {name}; set "
            f"CURVEDSWIM_MAX_{name.upper()} to allow more"
        )
