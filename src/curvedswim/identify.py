"""Identifying friction and tilt from recorded trajectories (paper SI S4, S5).

Three measurements, each a function returning a dataclass with estimates and
intervals (SI units: s, rad, kg m^2, kg m^2/s^2):

* :func:`coulomb_from_decay` (SI S4): a free decay with the shape held still.
  phi_dot and phi_ddot come from a Savitzky-Golay filter; the acceleration is
  binned against phi_dot (median and quartiles per bin, the paper's Fig. S2b),
  and tau_C = I median(|phi_ddot|) is estimated separately for
  counter-clockwise (phi_dot > 0) and clockwise (phi_dot < 0) motion, with
  their asymmetry and a block-bootstrap interval.
* :func:`tilt_from_envelope` (SI S5): a long null-gait run.  The cycle average
  phi_bar (a moving average over one gait period) oscillates in the tilt's
  well; a damped sinusoid fitted to it gives T_env and the decay rate, then
  tau_g = <I^0> omega_0^2 and sin theta_g = tau_g / (m_s g R).  The paper's
  approximation theta_g = (R / g) (2 pi / T_env)^2 is reported too.
* :func:`fit_trajectory`: least squares of the full model (smoothed Coulomb
  friction and the gravity well, optionally v_s, an extra track inertia and the
  initial state) to a recorded phi(t), with the recorded shape as the input.
  The model is integrated by RK4 as one CasADi expression (``mapaccum`` over
  the recording's intervals), its exact Jacobian by CasADi's forward
  derivatives, minimised by a hand-written Levenberg-Marquardt (damped
  Gauss-Newton) iteration; intervals come from sigma^2 (J^T J)^-1.

:func:`read_recording` reads a CSV recording; every problem with the file is
one :class:`IdentificationError` naming the file, the line and the column.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from .files import csv_lines
from .environment import STANDARD_GRAVITY

__all__ = [
    "DecayBin", "DecayFit", "IdentificationError", "PARAMETERS", "Recording", "RecordingModel", "TiltFit",
    "TrajectoryFit", "coulomb_from_decay", "period_averages", "decay_from_recording", "fit_trajectory",
    "held_inertia", "read_recording", "smooth_derivatives", "tilt_from_envelope",
]

MINIMUM_ROWS = 10  # of a recording
PAPER_SPEED_RANGE = (0.035, 0.175)  # rad/s: SI S4, the speeds of the swimmer's experiments
PAPER_SYMMETRY_TOLERANCE = 0.10  # SI S4: swimmer runs only when cw and ccw friction differ by less than 10 %


class IdentificationError(ValueError):
    """A recording or a setting that cannot be used; the message says where and what."""


# -- recordings ----------------------------------------------------------------------


@dataclass(frozen=True)
class Recording:
    """A recorded run: times and named columns, every array of shape (N,).

    ``columns`` holds every column read (t included), as floats; ``source``
    names where it came from (a path, or a description).
    """

    t: np.ndarray
    columns: dict
    source: str = "recording"

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float)
        _check_times(t, self.source)
        columns = {name: np.asarray(values, dtype=float) for name, values in self.columns.items()}
        for name, values in columns.items():
            if values.shape != t.shape:
                raise IdentificationError(f"{self.source}: column {name!r} has shape {values.shape}, "
                                          f"not that of t {t.shape}")
        columns.setdefault("t", t)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "columns", columns)

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.columns:
            raise IdentificationError(f"{self.source}: no column {name!r}; it has {', '.join(self.columns)}")
        return self.columns[name]

    def __len__(self) -> int:
        return self.t.size

    @property
    def phi(self) -> np.ndarray:
        """The body's position phi (rad), shape (N,)."""
        return self["phi"]

    def shape(self, names) -> np.ndarray:
        """The shape columns ``names`` (in that order) as an array of shape (n, N)."""
        missing = [name for name in names if name not in self.columns]
        if missing:
            raise IdentificationError(f"{self.source}: no column(s) {', '.join(missing)} for the shape; "
                                      f"it has {', '.join(self.columns)}")
        return np.array([self.columns[name] for name in names])

    @classmethod
    def from_arrays(cls, t, phi, shape=None, names=("theta_h", "theta_v"), source="arrays") -> "Recording":
        """t (N,), phi (N,) and optionally the shape (n, N) with its variable ``names``."""
        columns = {"t": t, "phi": phi}
        if shape is not None:
            shape = np.atleast_2d(np.asarray(shape, dtype=float))
            if shape.shape[0] != len(names):
                raise IdentificationError(f"{source}: the shape has {shape.shape[0]} rows but {len(names)} "
                                          f"names ({', '.join(names)})")
            columns.update(zip(names, shape))
        return cls(np.asarray(t, dtype=float), columns, source)

    @classmethod
    def from_trajectory(cls, run, source="simulation") -> "Recording":
        """The t, phi and shape of a :class:`curvedswim.simulate.Trajectory`."""
        return cls.from_arrays(run.t, run.phi, run.shape, run.names, source)


SHAPE_MARGIN = 0.02  # of each variable's range: recorded angles may overshoot the limits by sensor noise


def recorded_shape(numeric, recording: Recording) -> np.ndarray:
    """The recording's shape columns in the model's order, shape (n, N), checked against the
    layout's limits (with a margin of 2 % of each range for noise): a recording from another
    robot, or in other units, is refused rather than fitted."""
    shape = recording.shape(numeric.names)
    for name, values, lower, upper in zip(numeric.names, shape, numeric.layout.lower, numeric.layout.upper):
        margin = SHAPE_MARGIN * (upper - lower)
        outside = (values < lower - margin) | (values > upper + margin)  # NaN is reported by the caller
        if outside.any():
            row = int(np.argmax(outside))
            raise IdentificationError(
                f"{recording.source}: {name} = {values[row]:.6g} rad at t = {recording.t[row]:.6g} s (row {row + 1} "
                f"of the data) is outside the layout's range [{lower:.6g}, {upper:.6g}] rad of "
                f"{numeric.layout.name}: a recording of another robot, or in other units?")
    return shape


def _check_times(t: np.ndarray, source: str, lines=None):
    """t must be (N,), finite and strictly increasing; ``lines`` are the file's line numbers."""
    if t.ndim != 1:
        raise IdentificationError(f"{source}: t must have shape (N,), not {t.shape}")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise IdentificationError(f"{source}: t[{bad[0]}] is {t[bad[0]]}, not a finite number")
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0)) + 1
        where = f"line {lines[k]} (data row {k + 1}), column 't'" if lines is not None else f"t[{k}]"
        before = f" (line {lines[k - 1]})" if lines is not None else ""
        raise IdentificationError(f"{source}: {where}: time {t[k]:g} s is not after the previous time "
                                  f"{t[k - 1]:g} s{before}; times must be strictly increasing")


def read_recording(path, required=("t", "theta_h", "theta_v", "phi"), minimum_rows: int = MINIMUM_ROWS) -> Recording:
    """Read a recording from a CSV file with a header line.

    The ``required`` columns (any order; other columns may follow) must hold
    finite numbers on every row, t (s) strictly increasing, angles in rad.
    Blank lines and lines starting with ``#`` are skipped.  Other columns are
    kept as floats (NaN where a cell is not a number).  Raises
    IdentificationError naming the file and the line (1 = the first line of the
    file) and column: no such file, empty file, missing columns (named), a row
    with the wrong number of cells, a cell that is not a finite number, time
    not strictly increasing, fewer than ``minimum_rows`` data rows.
    """
    source = str(path)

    def fail(problem):
        raise IdentificationError(f"{source}: {problem}")

    if "t" not in required:
        required = ("t", *required)
    lines = csv_lines(path, fail, comments=True)
    if not lines:
        fail(f"the file is empty; expected a header line such as '{','.join(required)}' and one row per sample")
    header_line, header = lines[0]
    for position, column in enumerate(header):
        if not column:
            fail(f"line {header_line}: column {position + 1} of the header has no name")
        if header.count(column) > 1:
            fail(f"line {header_line}: column '{column}' appears more than once in the header")
    missing = [name for name in required if name not in header]
    if missing:
        fail(f"line {header_line}: missing column(s) {', '.join(repr(name) for name in missing)}; the header has "
             f"{', '.join(header)} (required: {', '.join(required)})")
    rows = lines[1:]
    if len(rows) < minimum_rows:
        fail(f"{len(rows)} data row(s); identification needs at least {minimum_rows}")
    table = np.full((len(rows), len(header)), np.nan)
    for index, (number, cells) in enumerate(rows):
        if len(cells) != len(header):
            fail(f"line {number} (data row {index + 1}): {len(cells)} cells, but the header has "
                 f"{len(header)} columns")
        for position, cell in enumerate(cells):
            column = header[position]
            try:
                value = float(cell)
            except ValueError:
                if column in required:
                    fail(f"line {number} (data row {index + 1}), column '{column}': {cell!r} is not a number")
                continue
            if column in required and not math.isfinite(value):
                fail(f"line {number} (data row {index + 1}), column '{column}': {cell!r} is not a finite number")
            table[index, position] = value
    t = table[:, header.index("t")]
    _check_times(t, source, lines=[number for number, _ in rows])
    return Recording(t, {name: table[:, position] for position, name in enumerate(header)}, source)


# -- S4: friction from a free decay ------------------------------------------------------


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
        keys = ("tau_c", "tau_c_ccw", "tau_c_cw", "interval", "interval_ccw", "interval_cw", "quartiles_ccw",
                "quartiles_cw", "asymmetry", "ratio", "symmetric", "inertia", "speed_range", "counts", "window",
                "polyorder", "confidence")
        result = {key: getattr(self, key) for key in keys}
        result["bins"] = [vars(entry) for entry in self.bins]
        return result

    def __str__(self) -> str:
        low, high = self.interval
        lines = [f"Coulomb friction from a free decay (I = {self.inertia:.6g} kg m^2, "
                 f"|phi_dot| in [{self.speed_range[0]:g}, {self.speed_range[1]:g}] rad/s):",
                 f"  tau_C     = {self.tau_c:.4g} kg m^2/s^2, {self.confidence:.0%} interval [{low:.4g}, {high:.4g}]",
                 f"  ccw (phi_dot > 0): {self.tau_c_ccw:.4g}  ({self.counts[0]} samples)",
                 f"  cw  (phi_dot < 0): {self.tau_c_cw:.4g}  ({self.counts[1]} samples)",
                 (f"  asymmetry (ccw - cw) / tau_C = {self.asymmetry:+.3g}, ratio ccw/cw = {self.ratio:.4g}: "
                  + ("symmetric" if self.symmetric else "NOT symmetric") + " within the paper's 10 %"
                  if math.isfinite(self.asymmetry) else "  asymmetry unknown: the decay goes one way only"),
                 "  phi_dot bin (rad/s)       n   median phi_ddot   quartiles (rad/s^2)"]
        lines += [f"  [{b.low:+.4f}, {b.high:+.4f})  {b.count:5d}   {b.median:+.4e}   [{b.q25:+.4e}, {b.q75:+.4e}]"
                  for b in self.bins]
        return "\n".join(lines)


def _as_runs(t, phi) -> list:
    """[(t, phi), ...]: one pair of (N,) arrays, or lists of them (several runs)."""
    try:
        single = np.asarray(t, dtype=float).ndim == 1
    except ValueError:  # ragged: a list of runs of different lengths
        single = False
    if single:
        pairs = [(t, phi)]
    else:
        if len(t) != len(phi):
            raise IdentificationError(f"{len(t)} time arrays but {len(phi)} phi arrays")
        pairs = list(zip(t, phi))
    runs = []
    for index, (times, values) in enumerate(pairs):
        times, values = np.asarray(times, dtype=float), np.asarray(values, dtype=float)
        name = f"run {index}" if len(pairs) > 1 else "the decay"
        if times.shape != values.shape or times.ndim != 1:
            raise IdentificationError(f"{name}: t and phi must have the same shape (N,), not {times.shape} "
                                      f"and {values.shape}")
        if not np.all(np.isfinite(values)):
            raise IdentificationError(f"{name}: phi[{int(np.argmax(~np.isfinite(values)))}] is not finite")
        _check_times(times, name)
        runs.append((times, values))
    return runs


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
        raise IdentificationError(f"the filter window ({length} samples = {length * h:.3g} s) is longer than the "
                                  f"run ({phi.size} samples); shorten window (now {window:g} s)")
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
            table.append(DecayBin(float(bounds[0]), float(bounds[1]), int(inside.sum()), float(median),
                                  float(q25), float(q75)))
    return sorted(table, key=lambda entry: entry.low)


def coulomb_from_decay(t, phi, inertia: float, *, window: float = 1.0, polyorder: int = 2,
                       speed_range=PAPER_SPEED_RANGE, bins: int = 8, confidence: float = 0.95,
                       resamples: int = 2000, seed: int = 0) -> DecayFit:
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
        raise IdentificationError(f"inertia must be a positive number (kg m^2), not {inertia!r}") from None
    if not (math.isfinite(inertia) and inertia > 0):
        raise IdentificationError(f"inertia must be a positive number (kg m^2), not {inertia!r}")
    low_speed, high_speed = (float(value) for value in speed_range)
    if not 0 <= low_speed < high_speed:
        raise IdentificationError(f"speed_range must be (low, high) with 0 <= low < high (rad/s), not {speed_range}")
    if not 0 < confidence < 1:
        raise IdentificationError(f"confidence must be in (0, 1), not {confidence}")
    pieces = [smooth_derivatives(times, values, window, polyorder) for times, values in _as_runs(t, phi)]
    block = pieces[0][3]
    grid = np.concatenate([piece[0] for piece in pieces])
    phi_dot = np.concatenate([piece[1] for piece in pieces])
    phi_ddot = np.concatenate([piece[2] for piece in pieces])
    speed = np.abs(phi_dot)
    used = (speed >= low_speed) & (speed <= high_speed)
    ccw = -phi_ddot[used & (phi_dot > 0)]  # decelerations, positive when friction opposes the motion
    cw = phi_ddot[used & (phi_dot < 0)]
    if ccw.size + cw.size == 0:
        raise IdentificationError(f"no sample has |phi_dot| in [{low_speed:g}, {high_speed:g}] rad/s "
                                  f"(the fastest is {speed.max():.3g} rad/s); change speed_range")

    def median(values):
        return inertia * float(np.median(values)) if values.size else math.nan

    rng = np.random.default_rng(seed)
    draws = {}
    for name, values in (("ccw", ccw), ("cw", cw)):
        draws[name] = (inertia * np.median(values[_block_bootstrap(values, block, resamples, rng)], axis=1)
                       if values.size else np.full(resamples, np.nan))
    draws["all"] = np.nanmean(np.vstack([draws["ccw"], draws["cw"]]), axis=0)  # one direction may be NaN
    tail = 100 * (1 - confidence) / 2

    def interval(values):
        return tuple(float(x) for x in np.percentile(values, [tail, 100 - tail])) if np.all(
            np.isfinite(values)) else (math.nan, math.nan)

    def quartiles(values):
        return tuple(inertia * float(x) for x in np.percentile(values, [25, 75])) if values.size else (
            math.nan, math.nan)

    tau_ccw, tau_cw = median(ccw), median(cw)
    tau = float(np.nanmean([tau_ccw, tau_cw]))
    both = ccw.size and cw.size
    asymmetry = (tau_ccw - tau_cw) / tau if both else math.nan
    return DecayFit(
        tau_c=tau, tau_c_ccw=tau_ccw, tau_c_cw=tau_cw, interval=interval(draws["all"]),
        interval_ccw=interval(draws["ccw"]), interval_cw=interval(draws["cw"]), quartiles_ccw=quartiles(ccw),
        quartiles_cw=quartiles(cw), asymmetry=asymmetry, ratio=tau_ccw / tau_cw if both else math.nan,
        symmetric=bool(both and abs(asymmetry) < PAPER_SYMMETRY_TOLERANCE), inertia=float(inertia),
        speed_range=(low_speed, high_speed), counts=(int(ccw.size), int(cw.size)),
        bins=_bins(phi_dot, phi_ddot, bins, low_speed), window=block * float(np.median(np.diff(pieces[0][0]))),
        polyorder=polyorder, confidence=confidence, t=grid, phi_dot=phi_dot, phi_ddot=phi_ddot)


def held_inertia(numeric, shape, tolerance: float = 1e-3) -> float:
    """I (kg m^2) of the model at a held shape: ``shape`` (n,) or recorded samples (n, N),
    whose median is used; IdentificationError if a variable moves by more than
    ``tolerance`` (rad) over the samples (the shape is not held still)."""
    shape = np.asarray(shape, dtype=float)
    if shape.ndim == 1:
        shape = shape[:, None]
    if shape.shape[0] != len(numeric.names):
        raise IdentificationError(f"the shape has {shape.shape[0]} variables, the model {len(numeric.names)} "
                                  f"({', '.join(numeric.names)})")
    spans = shape.max(axis=1) - shape.min(axis=1)
    for name, span in zip(numeric.names, spans):
        if span > tolerance:
            raise IdentificationError(f"the shape is not held still: {name} spans {span:.3g} rad "
                                      f"(> {tolerance:g}); a free decay needs the motors at rest")
    return float(numeric.inertia_zz(np.median(shape, axis=1)))


def decay_from_recording(numeric, recording, inertia: float | None = None, **options) -> DecayFit:
    """:func:`coulomb_from_decay` on a :class:`Recording` (or a CSV path with columns t and
    phi, and the model's shape columns unless ``inertia`` is given): I from the model at
    the recorded held shape unless given."""
    if not isinstance(recording, Recording):
        required = ("t", "phi") if inertia is not None else ("t", *numeric.names, "phi")
        recording = read_recording(recording, required=required)
    if inertia is None:
        inertia = held_inertia(numeric, recorded_shape(numeric, recording))
    return coulomb_from_decay(recording.t, recording.phi, inertia, **options)


# -- S5: tilt from the envelope of a null gait ---------------------------------------------


def period_averages(t, phi, period: float, spacing: float | None = None):
    """(t_c, phi_bar): the average of phi over one gait period centred at the times t_c
    (s), every ``spacing`` s (default: the period, so the windows do not overlap) from
    t[0] + period / 2 to t[-1] - period / 2.  phi is interpolated by a cubic spline and
    integrated exactly, so any sampling works; over exactly one period the gait's
    harmonics cancel.  Shapes (M,)."""
    from scipy.interpolate import CubicSpline

    t, phi = np.asarray(t, dtype=float), np.asarray(phi, dtype=float)
    spacing = period if spacing is None else spacing
    count = int(math.floor((t[-1] - t[0] - period) / spacing + 1e-9)) + 1
    if count < 1:
        raise IdentificationError(f"the run ({t[-1] - t[0]:.4g} s) is shorter than one gait period ({period:g} s)")
    centres = t[0] + period / 2 + spacing * np.arange(count)
    integral = CubicSpline(t, phi).antiderivative()
    return centres, (integral(centres + period / 2) - integral(centres - period / 2)) / period


@dataclass
class TiltFit:
    """theta_g from the envelope of a null-gait run.

    The envelope phi_bar(t_c) = c + exp(-gamma (t - t_m)) (a cos w (t - t_m) + b sin w (t - t_m))
    with t_m the middle of the run: envelope_period = 2 pi / w (s, the damped period the
    paper reads off), decay_rate = gamma (1/s), omega0 = sqrt(w^2 + gamma^2) (rad/s, the
    undamped frequency), tau_g = I0 omega0^2 (kg m^2/s^2), theta_g = asin(tau_g / (m_s g R))
    (rad) with its ``confidence`` interval; theta_g_paper = (R / g) (2 pi / T_env)^2 (SI S5).
    Standard errors from the fit's covariance with one sample per gait period (the windows
    do not overlap), sigma from the residuals.  envelope_period_crossings: 2 x the mean
    spacing of the zero crossings of phi_bar - c, a model-free check.
    """

    theta_g: float
    theta_g_stderr: float
    interval: tuple
    theta_g_paper: float
    envelope_period: float
    envelope_period_stderr: float
    envelope_period_crossings: float
    decay_rate: float
    decay_rate_stderr: float
    omega0: float
    tau_g: float
    I0: float
    total_mass: float
    radius: float
    gravity: float
    confidence: float
    residual_rms: float  # rad
    t: np.ndarray = field(repr=False)  # the window centres (s)
    phi_bar: np.ndarray = field(repr=False)  # rad
    phi_bar_fit: np.ndarray = field(repr=False)  # rad

    def summary(self) -> dict:
        keys = ("theta_g", "theta_g_stderr", "interval", "theta_g_paper", "envelope_period", "envelope_period_stderr",
                "envelope_period_crossings", "decay_rate", "decay_rate_stderr", "omega0", "tau_g", "I0",
                "total_mass", "radius", "gravity", "confidence", "residual_rms")
        return {key: getattr(self, key) for key in keys}

    def __str__(self) -> str:
        low, high = self.interval
        return "\n".join([
            "Tilt from the envelope of a null gait:",
            f"  T_env = {self.envelope_period:.5g} +- {self.envelope_period_stderr:.2g} s (zero crossings: "
            f"{self.envelope_period_crossings:.5g} s), decay rate {self.decay_rate:.3g} +- "
            f"{self.decay_rate_stderr:.2g} 1/s",
            f"  theta_g = {self.theta_g:.5g} rad, {self.confidence:.0%} interval [{low:.5g}, {high:.5g}] "
            f"(tau_g = <I0> omega0^2 = {self.tau_g:.4g} kg m^2/s^2, <I0> = {self.I0:.5g} kg m^2)",
            f"  paper's approximation (R/g)(2 pi/T_env)^2 = {self.theta_g_paper:.4g} rad"])


def _crossing_period(t, values) -> float:
    """2 x the mean spacing of the sign changes of ``values`` (linear interpolation); NaN
    with fewer than two crossings."""
    sign = np.sign(values)
    index = np.flatnonzero(sign[:-1] * sign[1:] < 0)
    if index.size < 2:
        return math.nan
    crossings = t[index] - values[index] * (t[index + 1] - t[index]) / (values[index + 1] - values[index])
    return float(2 * np.mean(np.diff(crossings)))


def _damped_sinusoid(t, c, a, b, gamma, omega, middle):
    x = t - middle
    return c + np.exp(-gamma * x) * (a * np.cos(omega * x) + b * np.sin(omega * x))


def tilt_from_envelope(t, phi, period: float, I0: float, total_mass: float, radius: float, *,
                       gravity: float = STANDARD_GRAVITY, confidence: float = 0.95) -> TiltFit:
    """theta_g (rad) from a null-gait run (SI S5).

    t, phi: (N,) arrays (s, rad) of a long run of a gait of ``period`` T (s) that
    encloses no area (the horizontal-only null gait), started away from the well's
    bottom.  I0: <I^0> of the gait (kg m^2; Theory(...).I0; m_s R^2 for the
    horizontal null gait of the paper robot); total_mass m_s (kg), radius R (m).
    The run should cover at least about 1.5 envelope periods (three crossings of
    the mean) with friction small enough that the envelope oscillates.
    """
    from scipy.optimize import curve_fit
    from scipy.stats import t as student

    runs = _as_runs(t, phi)
    if len(runs) != 1:
        raise IdentificationError("tilt_from_envelope takes one run")
    t, phi = runs[0]
    for name, value in (("period", period), ("I0", I0), ("total_mass", total_mass), ("radius", radius),
                        ("gravity", gravity)):
        if not (math.isfinite(value) and value > 0):
            raise IdentificationError(f"{name} must be a positive number, not {value}")
    centres, envelope = period_averages(t, phi, period)
    dense_t, dense = period_averages(t, phi, period, spacing=period / 16)
    crossing_period = _crossing_period(dense_t, dense - dense.mean())
    if not math.isfinite(crossing_period) or np.sum(np.diff(np.sign(dense - dense.mean())) != 0) < 3:
        raise IdentificationError(
            f"the envelope crosses its mean fewer than three times in {t[-1] - t[0]:.4g} s: record for longer "
            "(about 1.5 envelope periods or more), start away from the well's bottom, or lower the friction")
    if centres.size < 8:
        raise IdentificationError(f"{centres.size} gait periods in the run; the envelope fit needs at least 8")
    middle = float(0.5 * (centres[0] + centres[-1]))
    omega = 2 * math.pi / crossing_period
    x = centres - middle
    design = np.column_stack([np.ones_like(x), np.cos(omega * x), np.sin(omega * x)])
    c, a, b = np.linalg.lstsq(design, envelope, rcond=None)[0]

    def model(times, c, a, b, gamma, omega):
        return _damped_sinusoid(times, c, a, b, gamma, omega, middle)

    try:
        values, covariance = curve_fit(model, centres, envelope, p0=[c, a, b, 0.0, omega])
    except (RuntimeError, ValueError) as problem:
        raise IdentificationError(f"the damped-sinusoid fit of the envelope failed ({problem})") from None
    c, a, b, gamma, omega = (float(value) for value in values)
    omega = abs(omega)
    fitted = model(centres, c, a, b, gamma, omega)
    if not np.all(np.isfinite(covariance)) or math.sqrt(covariance[4, 4]) > 0.1 * omega:
        raise IdentificationError(
            f"the envelope shows no clear oscillation (its frequency {omega:.3g} rad/s is uncertain by more than "
            "10 %): record for longer, start away from the well's bottom, or lower the friction")
    residual_rms = float(np.sqrt(np.mean((envelope - fitted) ** 2)))
    sigma_gamma, sigma_omega = (float(np.sqrt(covariance[k, k])) for k in (3, 4))
    omega0_squared = omega ** 2 + gamma ** 2
    gradient = np.array([2 * gamma, 2 * omega])  # of omega0^2 in (gamma, omega)
    sigma_omega0_squared = float(np.sqrt(gradient @ covariance[3:, 3:] @ gradient))
    tau_g = I0 * omega0_squared
    sine = tau_g / (total_mass * gravity * radius)
    if not sine < 1:
        raise IdentificationError(f"the envelope's frequency ({math.sqrt(omega0_squared):.3g} rad/s) needs "
                                  f"sin(theta_g) = {sine:.3g} >= 1: not a tilt")
    theta_g = math.asin(sine)
    stderr = sine / math.sqrt(1 - sine ** 2) * sigma_omega0_squared / omega0_squared
    quantile = float(student.ppf(0.5 + confidence / 2, max(1, centres.size - 5)))
    return TiltFit(
        theta_g=theta_g, theta_g_stderr=stderr, interval=(theta_g - quantile * stderr, theta_g + quantile * stderr),
        theta_g_paper=radius / gravity * omega ** 2, envelope_period=2 * math.pi / omega,
        envelope_period_stderr=2 * math.pi * sigma_omega / omega ** 2, envelope_period_crossings=crossing_period,
        decay_rate=gamma, decay_rate_stderr=sigma_gamma, omega0=math.sqrt(omega0_squared), tau_g=tau_g,
        I0=float(I0), total_mass=float(total_mass), radius=float(radius), gravity=float(gravity),
        confidence=confidence, residual_rms=residual_rms, t=centres, phi_bar=envelope, phi_bar_fit=fitted)


# -- the joint fit: least squares over the full model ------------------------------------------

PARAMETERS = ("tau_c", "theta_g", "v_s", "I_track", "phi0", "L0", "phi_well")
UNITS = {"tau_c": "kg m^2/s^2", "theta_g": "rad", "v_s": "rad/s", "I_track": "kg m^2", "phi0": "rad",
         "L0": "kg m^2/s", "phi_well": "rad"}
DEFAULTS = {"tau_c": 3.4e-3, "theta_g": 1.2e-4, "v_s": 0.01, "I_track": 0.0, "L0": 0.0, "phi_well": 0.0}
TYPICAL = {"tau_c": 1e-3, "theta_g": 1e-4, "v_s": 1e-2, "I_track": 1e-2, "phi0": 1e-2, "L0": 1e-3,
           "phi_well": 1e-2}  # the scales of the parameters for the solver


class RecordingModel:
    """The body's motion along a recorded shape, as a CasADi function of the parameters.

    The recorded shape s(t) (n, N) is interpolated by a not-a-knot cubic spline
    over the recorded span only (no periodicity assumed; s_dot from the spline),
    and I(s(t)), a(t) = A(s) . s_dot are evaluated at the RK4 stage times.  Each
    recorded interval [t_i, t_i+1] takes ``substeps`` RK4 steps, the fewest with
    h <= max_dt (s).  State (phi, L):

        phi_dot = (L - a) / (I + I_track),
        dL/dt = -tau_c (2/pi) atan(phi_dot / v_s) - m_s g R sin(theta_g) (phi - phi_well)

    (``gravity_law`` "full": sin(phi - phi_well)), from phi(t_0) = phi0, L(t_0) = L0.
    ``phi(values)`` gives phi at the recorded times (N,) for a dict of the
    parameters (:data:`PARAMETERS`).
    """

    def __init__(self, numeric, recording: Recording, max_dt: float = 0.02, gravity_law: str = "small_angle",
                 gravity: float = STANDARD_GRAVITY):
        from scipy.interpolate import CubicSpline

        if gravity_law not in ("small_angle", "full"):
            raise IdentificationError(f"gravity_law must be small_angle or full, not {gravity_law!r}")
        if not (math.isfinite(max_dt) and max_dt > 0):
            raise IdentificationError(f"max_dt must be a positive number (s), not {max_dt}")
        self.numeric, self.recording = numeric, recording
        self.t = recording.t
        if self.t.size < 4:
            raise IdentificationError(f"{recording.source}: {self.t.size} samples; a fit needs at least 4")
        shape = recorded_shape(numeric, recording)
        bad = np.argwhere(~np.isfinite(shape))
        if bad.size:
            raise IdentificationError(f"{recording.source}: {numeric.names[bad[0][0]]}[{bad[0][1]}] is not finite")
        steps = np.diff(self.t)
        self.substeps = max(1, math.ceil(steps.max() / max_dt - 1e-9))
        m = self.substeps
        fractions = np.arange(2 * m + 1) / (2 * m)  # stage times within an interval
        stage_times = (self.t[:-1, None] + steps[:, None] * fractions[None, :]).ravel()
        spline = CubicSpline(self.t, shape, axis=1)
        s, s_dot = spline(stage_times), spline(stage_times, 1)
        inertia = np.asarray(numeric.inertia_zz(s)).reshape(-1, 2 * m + 1)
        momentum = np.asarray(numeric.internal_momentum(s, s_dot)).reshape(-1, 2 * m + 1)
        self.inputs = ca.DM(np.column_stack([steps, inertia, momentum]).T)  # (1 + 2 (2m + 1), N - 1)
        self.scale_mass_radius = numeric.total_mass * gravity * numeric.radius  # tau_g / sin(theta_g)
        self.minimum_inertia = float(inertia.min())
        self.gravity_law = gravity_law
        self._trajectory = self._build()

    def _build(self) -> ca.Function:
        """p (7) -> phi at t_1 .. t_{N-1} (1 x N-1): RK4 over each interval, mapaccum over them."""
        m = self.substeps
        x = ca.SX.sym("x", 2)
        row = ca.SX.sym("row", 1 + 2 * (2 * m + 1))
        p = ca.SX.sym("p", len(PARAMETERS))
        tau_c, theta_g, v_s, I_track, _, _, phi_well = (p[k] for k in range(len(PARAMETERS)))
        h = row[0] / m
        inertia, momentum = row[1:2 * m + 2], row[2 * m + 2:]
        tau_g = self.scale_mass_radius * ca.sin(theta_g)

        def rhs(state, j):
            phi_dot = (state[1] - momentum[j]) / (inertia[j] + I_track)
            offset = state[0] - phi_well
            well = offset if self.gravity_law == "small_angle" else ca.sin(offset)
            return ca.vertcat(phi_dot, -tau_c * (2 / math.pi) * ca.atan(phi_dot / v_s) - tau_g * well)

        state = x
        for k in range(m):
            k1 = rhs(state, 2 * k)
            k2 = rhs(state + h / 2 * k1, 2 * k + 1)
            k3 = rhs(state + h / 2 * k2, 2 * k + 1)
            k4 = rhs(state + h * k3, 2 * k + 2)
            state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        interval = ca.Function("interval", [x, row, p], [state], {"cse": True})
        intervals = self.t.size - 1
        march = interval.mapaccum("record", intervals)
        P = ca.MX.sym("p", len(PARAMETERS))
        X = march(ca.vertcat(P[4], P[5]), self.inputs, ca.repmat(P, 1, intervals))
        return ca.Function("trajectory", [P], [ca.horzcat(P[4], X[0, :]).T])

    def vector(self, values: dict) -> np.ndarray:
        """The full parameter vector (len(PARAMETERS),) from a dict (defaults filled in)."""
        known = {**DEFAULTS, "phi0": float(self.recording.phi[0]), **values}
        unknown = sorted(set(values) - set(PARAMETERS))
        if unknown:
            raise IdentificationError(f"unknown parameter(s) {', '.join(unknown)}; the model's are "
                                      f"{', '.join(PARAMETERS)}")
        return np.array([float(known[name]) for name in PARAMETERS])

    def phi(self, values: dict | None = None) -> np.ndarray:
        """phi (rad) at the recorded times, shape (N,), for the parameters ``values``."""
        return np.asarray(self._trajectory(self.vector(values or {}))).ravel()

    def residual_functions(self, fitted: tuple, fixed: dict):
        """CasADi functions z -> r and z -> (r, J) of the scaled fitted parameters z
        (p_j = z_j scale_j), r = phi_model - phi_data (N,)."""
        scales = np.array([self._scale(name, fixed) for name in fitted])
        z = ca.MX.sym("z", len(fitted))
        base = self.vector(fixed)
        entries = [z[fitted.index(name)] * scales[fitted.index(name)] if name in fitted else base[k]
                   for k, name in enumerate(PARAMETERS)]
        residual = self._trajectory(ca.vertcat(*entries)) - ca.DM(self.recording.phi)
        return (ca.Function("residual", [z], [residual]),
                ca.Function("residual_jacobian", [z], [residual, ca.jacobian(residual, z)]), scales)

    def _scale(self, name, values) -> float:
        value = abs(float(values.get(name, 0.0)))
        return value if value > 0 else TYPICAL[name]

    def feasible(self, values: dict) -> str:
        """'' if the parameters make sense, else why not."""
        if values.get("v_s", 1.0) <= 0:
            return "v_s must be positive"
        if values.get("tau_c", 0.0) < 0:
            return "tau_c must not be negative"
        if self.minimum_inertia + values.get("I_track", 0.0) <= 0:
            return "I + I_track must stay positive"
        return ""


@dataclass
class TrajectoryFit:
    """Least-squares estimates of the model's parameters from one recording.

    values: every parameter of the model (dict name -> value, fitted or held);
    fitted: the names fitted; stderr and interval (``confidence``, Student t with
    N - k degrees of freedom): dicts over the fitted names; covariance and
    correlation: (k, k) in the order of ``fitted``; residual_rms (rad): sigma of the
    residuals, used in sigma^2 (J^T J)^-1.  The intervals assume independent
    residuals (white measurement noise on phi); correlated model error makes them
    too narrow.  t, phi_data, phi_model: (N,).
    """

    values: dict
    fitted: tuple
    stderr: dict
    interval: dict
    covariance: np.ndarray
    correlation: np.ndarray
    residual_rms: float
    degrees_of_freedom: int
    iterations: int
    converged: bool
    message: str
    initial: dict
    substeps: int
    confidence: float
    t: np.ndarray = field(repr=False)
    phi_data: np.ndarray = field(repr=False)
    phi_model: np.ndarray = field(repr=False)

    def summary(self) -> dict:
        keys = ("values", "fitted", "stderr", "interval", "residual_rms", "degrees_of_freedom", "iterations",
                "converged", "message", "initial", "substeps", "confidence")
        result = {key: getattr(self, key) for key in keys}
        result["correlation"] = self.correlation.tolist()
        return result

    def __str__(self) -> str:
        lines = [f"Least-squares fit of the model ({len(self.t)} samples, {self.iterations} iterations, "
                 + ("converged" if self.converged else "NOT converged") + f": {self.message}; "
                 f"residual rms {self.residual_rms:.3g} rad):"]
        for name in PARAMETERS:
            value = self.values[name]
            if name in self.fitted:
                low, high = self.interval[name]
                lines.append(f"  {name:9s} = {value:.6g} +- {self.stderr[name]:.2g} {UNITS[name]}   "
                             f"{self.confidence:.0%} [{low:.6g}, {high:.6g}]")
            else:
                lines.append(f"  {name:9s} = {value:.6g} {UNITS[name]} (held)")
        return "\n".join(lines)


def _as_recording(numeric, data) -> Recording:
    if isinstance(data, Recording):
        return data
    if isinstance(data, (str, Path)):
        return read_recording(data, required=("t", *numeric.names, "phi"))
    if hasattr(data, "shape") and hasattr(data, "names") and hasattr(data, "phi"):  # a Trajectory
        return Recording.from_trajectory(data)
    if isinstance(data, dict):
        if "t" not in data:
            raise IdentificationError(f"the columns have no 't'; they are {', '.join(data)}")
        return Recording(np.asarray(data["t"], dtype=float), dict(data), "arrays")
    raise IdentificationError(f"data must be a Recording, a CSV path, a Trajectory or a dict of columns, "
                              f"not {type(data).__name__}")


def _levenberg_marquardt(evaluate, residual, z, infeasible, max_iterations: int, tolerance: float):
    """Minimise |r(z)|^2 / 2 from z: the step solves (J^T J + lambda diag(J^T J)) dz = -J^T r;
    a step that raises the cost or makes ``infeasible(z)`` non-empty is refused and lambda
    grows tenfold, an accepted one shrinks it tenfold.  Stops when a step moves every z_j by
    at most ``tolerance`` of its standard error, when the cost falls by at most ``tolerance``
    of itself, or when no step lowers it.  evaluate(z) -> (r, J); residual(z) -> r.
    Returns (z, r, J, iterations, converged, message)."""
    r, J = evaluate(z)
    cost = 0.5 * float(r @ r)
    if not math.isfinite(cost):
        raise IdentificationError("the model does not give a finite phi at the initial values")
    damping, iterations = 1e-3, 0
    while iterations < max_iterations:
        iterations += 1
        normal, gradient = J.T @ J, J.T @ r
        diagonal = np.maximum(np.diag(normal), 1e-30)
        step = np.linalg.solve(normal + damping * np.diag(diagonal), -gradient)
        trial = z + step
        r_trial = residual(trial)
        cost_trial = 0.5 * float(r_trial @ r_trial)
        if infeasible(trial) or not (math.isfinite(cost_trial) and cost_trial < cost):
            damping *= 10
            if damping > 1e12:  # not even a tiny gradient step lowers the cost: a minimum, to rounding
                return z, r, J, iterations, True, "no step lowers the cost"
            continue
        decrease = (cost - cost_trial) / cost
        z, cost = trial, cost_trial
        r, J = evaluate(z)
        damping = max(damping / 10, 1e-12)
        sigma2 = 2 * cost / max(1, r.size - z.size)
        try:
            stderr = np.sqrt(np.maximum(np.diag(np.linalg.inv(J.T @ J)) * sigma2, 0.0))
        except np.linalg.LinAlgError:
            stderr = np.abs(z)
        if np.all(np.abs(step) <= tolerance * np.maximum(stderr, 1e-12)):
            return z, r, J, iterations, True, "step below tolerance"
        if decrease <= tolerance:
            return z, r, J, iterations, True, "cost stopped falling"
    return z, r, J, iterations, False, "maximum number of iterations reached"


def fit_trajectory(numeric, data, fit=("tau_c", "theta_g", "phi0"), initial: dict | None = None, v_s: float = 0.01, *,
                   max_dt: float = 0.02, gravity_law: str = "small_angle", gravity: float = STANDARD_GRAVITY,
                   confidence: float = 0.95, max_iterations: int = 50, tolerance: float = 1e-8) -> TrajectoryFit:
    """Fit ``fit`` (names from :data:`PARAMETERS`) to a recorded phi(t) by least squares.

    numeric: the NumericModel of the robot; data: a :class:`Recording` (columns t,
    phi and the model's shape variables), a CSV path, a Trajectory or a dict of
    columns.  initial: starting values (dict; defaults DEFAULTS, phi0 = the first
    recorded phi) for the fitted parameters and the values of the held ones; v_s:
    the smoothing speed (rad/s), held unless fitted.  See :class:`RecordingModel`
    for the model and max_dt, gravity_law.  phi0 is fitted by default: held at the
    first recorded sample, that sample's noise shifts the whole trajectory and
    biases theta_g by more than its interval (seen at 1 mrad noise over 250 s).
    L0 is held at 0 (a start from rest) unless fitted.

    Levenberg-Marquardt on the residuals r = phi_model(t_i) - phi_i with CasADi's
    exact Jacobian J (single shooting over the whole recording): the step solves
    (J^T J + lambda diag(J^T J)) dz = -J^T r, accepted when the cost falls; it stops
    when a step changes no parameter by more than ``tolerance`` of its standard
    error, or the cost by less than ``tolerance`` of itself.  Single shooting
    through an oscillating well needs a start whose envelope period is within some
    tens of percent: use :func:`tilt_from_envelope` and :func:`coulomb_from_decay`.
    """
    from scipy.stats import t as student

    recording = _as_recording(numeric, data)
    fit = tuple(fit)
    unknown = [name for name in fit if name not in PARAMETERS]
    if unknown or not fit or len(set(fit)) != len(fit):
        raise IdentificationError(f"fit must name distinct parameters from {', '.join(PARAMETERS)}, not {fit}")
    model = RecordingModel(numeric, recording, max_dt, gravity_law, gravity)
    start = {"v_s": v_s, **(initial or {})}
    values = dict(zip(PARAMETERS, model.vector(start)))
    problem = model.feasible(values)
    if problem:
        raise IdentificationError(f"the initial values are not usable: {problem}")
    if recording.t.size <= len(fit):
        raise IdentificationError(f"{recording.t.size} samples cannot fit {len(fit)} parameters")
    residual, jacobian, scales = model.residual_functions(fit, values)
    z = np.array([values[name] for name in fit]) / scales

    def evaluate(z_):
        r_, J_ = jacobian(z_)
        return np.asarray(r_).ravel(), np.asarray(J_)

    def unscaled(z_):
        return {**values, **dict(zip(fit, z_ * scales))}

    z, r, J, iterations, converged, message = _levenberg_marquardt(
        evaluate, lambda z_: np.asarray(residual(z_)).ravel(), z, lambda z_: model.feasible(unscaled(z_)),
        max_iterations, tolerance)
    dof = r.size - len(fit)
    sigma2 = float(r @ r) / max(dof, 1)
    normal = J.T @ J  # in the scaled parameters z, where its columns are of similar size
    if np.linalg.cond(normal) > 1e14:
        raise IdentificationError(f"the parameters {', '.join(fit)} cannot all be identified from this recording "
                                  "(J^T J is singular); fit fewer of them")
    covariance = sigma2 * np.linalg.inv(normal) * np.outer(scales, scales)  # in the parameters' own units
    stderr = np.sqrt(np.diag(covariance))
    correlation = covariance / np.outer(stderr, stderr)
    quantile = float(student.ppf(0.5 + confidence / 2, max(dof, 1)))
    final = unscaled(z)
    return TrajectoryFit(
        values=final, fitted=fit, stderr=dict(zip(fit, stderr.tolist())),
        interval={name: (final[name] - quantile * error, final[name] + quantile * error)
                  for name, error in zip(fit, stderr)},
        covariance=covariance, correlation=correlation, residual_rms=math.sqrt(float(r @ r) / r.size),
        degrees_of_freedom=int(dof), iterations=iterations, converged=converged, message=message,
        initial={name: float(values[name]) for name in fit}, substeps=model.substeps, confidence=confidence,
        t=recording.t, phi_data=recording.phi, phi_model=model.phi(final))
