"""Coulomb friction from a free decay (paper SI S4).

:func:`coulomb_from_decay`: a run with the shape held still.  phi_dot and phi_ddot come
from a Savitzky-Golay filter (:func:`smooth_derivatives`); the acceleration is binned
against phi_dot (median and quartiles per bin, the paper's Fig. S2b), and
tau_C = I median(|phi_ddot|) is estimated separately for counter-clockwise
(phi_dot > 0) and clockwise (phi_dot < 0) motion, with their asymmetry and a
block-bootstrap interval.  :func:`decay_from_recording` does it for a
:class:`~curvedswim.identify.recording.Recording`, with I from :func:`held_inertia`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..paper import PAPER_SPEED_RANGE, PAPER_SYMMETRY_TOLERANCE
from .recording import IdentificationError, Recording, as_runs, read_recording
from .recording import recorded_shape, reported

__all__ = [
    "DecayBin",
    "DecayFit",
    "coulomb_from_decay",
    "decay_from_recording",
    "held_inertia",
    "smooth_derivatives",
]


@dataclass(frozen=True)
class DecayBin:
    """phi_ddot (rad/s^2) of the samples with phi_dot in [low, high) (rad/s)."""

    low: float
    high: float
    count: int
    median: float
    q25: float
    q75: float


@dataclass
class DecayFit:
    """Coulomb friction from a free decay.  Torques in kg m^2/s^2.

    tau_c_ccw and tau_c_cw: I times the median deceleration for phi_dot > 0
    (counter-clockwise) and phi_dot < 0 (clockwise), over ``speed_range``;
    NaN where a direction has no samples.  tau_c: their mean (the one there is,
    if only one).  interval: the ``confidence`` interval of tau_c by a
    moving-block bootstrap; quartiles: I times the quartiles of the
    deceleration per direction (the spread of the data, not an interval).
    asymmetry: (tau_c_ccw - tau_c_cw) / tau_c; ratio: tau_c_ccw / tau_c_cw;
    symmetric: |asymmetry| < 10 % (the paper's criterion for a swimmer run).
    bins: the binned acceleration against phi_dot, sorted by phi_dot.
    t, phi_dot, phi_ddot: the filtered derivatives (uniform grid), shape (M,).
    """

    tau_c: float
    tau_c_ccw: float
    tau_c_cw: float
    interval: tuple
    interval_ccw: tuple
    interval_cw: tuple
    quartiles_ccw: tuple
    quartiles_cw: tuple
    asymmetry: float
    ratio: float
    symmetric: bool
    inertia: float
    speed_range: tuple
    counts: tuple  # samples used (ccw, cw)
    bins: list
    window: float  # s, of the Savitzky-Golay filter
    polyorder: int
    confidence: float
    t: np.ndarray = field(repr=False)
    phi_dot: np.ndarray = field(repr=False)
    phi_ddot: np.ndarray = field(repr=False)

    def summary(self) -> dict:
        """The numbers as a dict (JSON-ready), bins as lists."""
        return reported(self, bins=[vars(entry) for entry in self.bins])

    def __str__(self) -> str:
        low, high = self.interval
        lines = [
            f"Coulomb friction from a free decay (I = {self.inertia:.6g} kg m^2, "
            f"|phi_dot| in [{self.speed_range[0]:g}, {self.speed_range[1]:g}] rad/s):",
            f"  tau_C     = {self.tau_c:.4g} kg m^2/s^2, {self.confidence:.0%} interval "
            f"[{low:.4g}, {high:.4g}]",
            f"  ccw (phi_dot > 0): {self.tau_c_ccw:.4g}  ({self.counts[0]} samples)",
            f"  cw  (phi_dot < 0): {self.tau_c_cw:.4g}  ({self.counts[1]} samples)",
            (
                f"  asymmetry (ccw - cw) / tau_C = {self.asymmetry:+.3g}, ratio ccw/cw = "
                f"{self.ratio:.4g}: "
                + ("symmetric" if self.symmetric else "NOT symmetric")
                + " within the paper's 10 %"
                if math.isfinite(self.asymmetry)
                else "  asymmetry unknown: the decay goes one way only"
            ),
            "  phi_dot bin (rad/s)       n   median phi_ddot   quartiles (rad/s^2)",
        ]
        lines += [
            f"  [{b.low:+.4f}, {b.high:+.4f})  {b.count:5d}   {b.median:+.4e}   [{b.q25:+.4e}, "
            f"{b.q75:+.4e}]"
            for b in self.bins
        ]
        return "\n".join(lines)


def _uniform(t: np.ndarray, phi: np.ndarray, tolerance: float = 1e-3):
    """(h, phi on a uniform grid of spacing h): as recorded when the spacing varies by less
    than ``tolerance`` of its median, else a cubic spline through the samples on the grid."""
    steps = np.diff(t)
    h = float(np.median(steps))
    if np.all(np.abs(steps - h) <= tolerance * h):
        return t, phi, h
    from scipy.interpolate import CubicSpline

    grid = t[0] + h * np.arange(int(math.floor((t[-1] - t[0]) / h)) + 1)
    return grid, CubicSpline(t, phi)(grid), h


def smooth_derivatives(t, phi, window: float = 1.0, polyorder: int = 2):
    """(t, phi_dot, phi_ddot, length) by a Savitzky-Golay filter: a least-squares polynomial of
    degree ``polyorder`` over ``window`` seconds (rounded to an odd number of samples)
    around each sample, differentiated there (scipy.signal.savgol_filter, mode "interp"
    at the ends).  Non-uniform samples are first put on a uniform grid by a cubic
    spline.  A quadratic is exact where the deceleration is constant (a Coulomb slide);
    the window trades noise (phi_ddot noise ~ sigma_phi / window^2.5) against bias at
    the stops and turns, which only samples slower than ~ |phi_ddot| window / 2 see.
    Arrays of shape (M,) (s, rad/s, rad/s^2) and the window's length in samples."""
    from scipy.signal import savgol_filter

    t, phi, h = _uniform(np.asarray(t, dtype=float), np.asarray(phi, dtype=float))
    length = max(polyorder + 2 + (polyorder % 2 == 0), 2 * int(round(window / (2 * h))) + 1)
    if length > phi.size:
        raise IdentificationError(
            f"the filter window ({length} samples = {length * h:.3g} s) is longer than the "
            f"run ({phi.size} samples); shorten window (now {window:g} s)"
        )
    phi_dot = savgol_filter(phi, length, polyorder, deriv=1, delta=h, mode="interp")
    phi_ddot = savgol_filter(phi, length, polyorder, deriv=2, delta=h, mode="interp")
    return t, phi_dot, phi_ddot, length


def _block_bootstrap(values: np.ndarray, block: int, resamples: int, rng) -> np.ndarray:
    """Indices (resamples, n) of moving-block bootstrap samples of a series of n values
    (blocks of ``block`` consecutive samples: the filtered derivatives are correlated
    over a window, so single samples are not independent)."""
    n = values.size
    block = max(1, min(block, n))
    count = -(-n // block)
    starts = rng.integers(0, n - block + 1, size=(resamples, count))
    return (starts[:, :, None] + np.arange(block)).reshape(resamples, -1)[:, :n]


def _bins(phi_dot, phi_ddot, count: int, low_speed: float) -> list:
    """count bins per direction over low_speed <= |phi_dot| <= max |phi_dot|."""
    fastest = float(np.max(np.abs(phi_dot))) if phi_dot.size else 0.0
    if fastest <= low_speed:
        return []
    edges = np.linspace(low_speed, fastest * (1 + 1e-12), count + 1)
    table = []
    for sign in (-1.0, 1.0):
        for low, high in zip(edges[:-1], edges[1:]):
            speed = sign * phi_dot
            inside = (speed >= low) & (speed < high)
            if not inside.any():
                continue
            values = phi_ddot[inside]
            q25, median, q75 = np.percentile(values, [25, 50, 75])
            bounds = (low, high) if sign > 0 else (-high, -low)
            table.append(
                DecayBin(
                    float(bounds[0]),
                    float(bounds[1]),
                    int(inside.sum()),
                    float(median),
                    float(q25),
                    float(q75),
                )
            )
    return sorted(table, key=lambda entry: entry.low)


def coulomb_from_decay(
    t,
    phi,
    inertia: float,
    *,
    window: float = 1.0,
    polyorder: int = 2,
    speed_range=PAPER_SPEED_RANGE,
    bins: int = 8,
    confidence: float = 0.95,
    resamples: int = 2000,
    seed: int = 0,
) -> DecayFit:
    """Coulomb friction torque from a free decay (SI S4).

    t, phi: arrays of shape (N,) (s, rad) of a run with the shape held still, or
    lists of such arrays (several runs: both directions, several azimuths; each
    is filtered on its own, then pooled).  inertia: I of the body at the held
    shape (kg m^2; :func:`held_inertia`, or the paper's m_s R^2).
    window (s) and polyorder: the Savitzky-Golay filter (:func:`smooth_derivatives`).
    speed_range (rad/s): the |phi_dot| whose decelerations give tau_C (the
    paper's 0.035-0.175 rad/s); bins: bins per direction in the table, from
    the lower speed to the fastest sample.  The interval is a moving-block
    bootstrap (blocks one filter window long, ``resamples`` draws, ``seed``).
    A residual tilt adds -tau_g phi / I to phi_ddot: average runs at several
    azimuths, as the paper does.
    """
    try:
        inertia = float(inertia)
    except (TypeError, ValueError):
        raise IdentificationError(
            f"inertia must be a positive number (kg m^2), not {inertia!r}"
        ) from None
    if not (math.isfinite(inertia) and inertia > 0):
        raise IdentificationError(f"inertia must be a positive number (kg m^2), not {inertia!r}")
    low_speed, high_speed = (float(value) for value in speed_range)
    if not 0 <= low_speed < high_speed:
        raise IdentificationError(
            f"speed_range must be (low, high) with 0 <= low < high (rad/s), not {speed_range}"
        )
    if not 0 < confidence < 1:
        raise IdentificationError(f"confidence must be in (0, 1), not {confidence}")
    pieces = [
        smooth_derivatives(times, values, window, polyorder) for times, values in as_runs(t, phi)
    ]
    block = pieces[0][3]
    grid = np.concatenate([piece[0] for piece in pieces])
    phi_dot = np.concatenate([piece[1] for piece in pieces])
    phi_ddot = np.concatenate([piece[2] for piece in pieces])
    speed = np.abs(phi_dot)
    used = (speed >= low_speed) & (speed <= high_speed)
    ccw = -phi_ddot[
        used & (phi_dot > 0)
    ]  # decelerations, positive when friction opposes the motion
    cw = phi_ddot[used & (phi_dot < 0)]
    if ccw.size + cw.size == 0:
        raise IdentificationError(
            f"no sample has |phi_dot| in [{low_speed:g}, {high_speed:g}] rad/s "
            f"(the fastest is {speed.max():.3g} rad/s); change speed_range"
        )

    def median(values):
        return inertia * float(np.median(values)) if values.size else math.nan

    rng = np.random.default_rng(seed)
    draws = {}
    for name, values in (("ccw", ccw), ("cw", cw)):
        draws[name] = (
            inertia * np.median(values[_block_bootstrap(values, block, resamples, rng)], axis=1)
            if values.size
            else np.full(resamples, np.nan)
        )
    draws["all"] = np.nanmean(
        np.vstack([draws["ccw"], draws["cw"]]), axis=0
    )  # one direction may be NaN
    tail = 100 * (1 - confidence) / 2

    def interval(values):
        return (
            tuple(float(x) for x in np.percentile(values, [tail, 100 - tail]))
            if np.all(np.isfinite(values))
            else (math.nan, math.nan)
        )

    def quartiles(values):
        return (
            tuple(inertia * float(x) for x in np.percentile(values, [25, 75]))
            if values.size
            else (math.nan, math.nan)
        )

    tau_ccw, tau_cw = median(ccw), median(cw)
    tau = float(np.nanmean([tau_ccw, tau_cw]))
    both = ccw.size and cw.size
    asymmetry = (tau_ccw - tau_cw) / tau if both else math.nan
    return DecayFit(
        tau_c=tau,
        tau_c_ccw=tau_ccw,
        tau_c_cw=tau_cw,
        interval=interval(draws["all"]),
        interval_ccw=interval(draws["ccw"]),
        interval_cw=interval(draws["cw"]),
        quartiles_ccw=quartiles(ccw),
        quartiles_cw=quartiles(cw),
        asymmetry=asymmetry,
        ratio=tau_ccw / tau_cw if both else math.nan,
        symmetric=bool(both and abs(asymmetry) < PAPER_SYMMETRY_TOLERANCE),
        inertia=float(inertia),
        speed_range=(low_speed, high_speed),
        counts=(int(ccw.size), int(cw.size)),
        bins=_bins(phi_dot, phi_ddot, bins, low_speed),
        window=block * float(np.median(np.diff(pieces[0][0]))),
        polyorder=polyorder,
        confidence=confidence,
        t=grid,
        phi_dot=phi_dot,
        phi_ddot=phi_ddot,
    )


def held_inertia(numeric, shape, tolerance: float = 1e-3) -> float:
    """I (kg m^2) of the model at a held shape: ``shape`` (n,) or recorded samples (n, N),
    whose median is used; IdentificationError if a variable moves by more than
    ``tolerance`` (rad) over the samples (the shape is not held still)."""
    shape = np.asarray(shape, dtype=float)
    if shape.ndim == 1:
        shape = shape[:, None]
    if shape.shape[0] != len(numeric.names):
        raise IdentificationError(
            f"the shape has {shape.shape[0]} variables, the model {len(numeric.names)} "
            f"({', '.join(numeric.names)})"
        )
    spans = shape.max(axis=1) - shape.min(axis=1)
    for name, span in zip(numeric.names, spans):
        if span > tolerance:
            raise IdentificationError(
                f"the shape is not held still: {name} spans {span:.3g} rad "
                f"(> {tolerance:g}); a free decay needs the motors at rest"
            )
    return float(numeric.inertia_zz(np.median(shape, axis=1)))


def decay_from_recording(numeric, recording, inertia: float | None = None, **options) -> DecayFit:
    """The Coulomb torque of a recorded free decay (SI S4): :func:`coulomb_from_decay` with I
    from the model at the recorded held shape unless given.

    Parameters
    ----------
    numeric : NumericModel
        The body (``Swimmer.numeric`` of a rotation_z layout).
    recording : Recording or str or Path
        The run, or a CSV path with columns t and phi, and the model's shape columns unless
        ``inertia`` is given (shape values outside the layout's limits are refused).
    inertia : float, optional
        I of the body at the held shape, kg m^2.
    **options
        Passed to :func:`coulomb_from_decay` (window, polyorder, speed_range, bins, ...).

    Returns
    -------
    DecayFit
        tau_C (kg m^2/s^2) with its interval, each direction's, and the table by speed.
    """
    if not isinstance(recording, Recording):
        required = ("t", "phi") if inertia is not None else ("t", *numeric.names, "phi")
        recording = read_recording(recording, required=required)
    if inertia is None:
        inertia = held_inertia(numeric, recorded_shape(numeric, recording))
    return coulomb_from_decay(recording.t, recording.phi, inertia, **options)
