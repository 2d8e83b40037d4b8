"""Identifying friction and tilt from recorded trajectories (paper SI S4, S5).

Three measurements, each a function returning a dataclass with estimates and
intervals (SI units: s, rad, kg m^2, kg m^2/s^2), one module each:

* :mod:`.recording`: :class:`Recording` (times and named columns),
  :func:`read_recording` (a CSV file; every problem is one
  :class:`IdentificationError` naming the file, the line and the column),
  :func:`recorded_shape` (the shape columns, checked against the layout's limits)
  and the checks the analyses share.
* :mod:`.decay` (SI S4): :func:`coulomb_from_decay`, Coulomb friction per direction
  from a free decay with the shape held still (Savitzky-Golay derivatives,
  :func:`smooth_derivatives`; binned decelerations; a block-bootstrap interval),
  :func:`decay_from_recording` and :func:`held_inertia`.
* :mod:`.envelope` (SI S5): :func:`tilt_from_envelope`, theta_g from the damped
  oscillation of the cycle average (:func:`period_averages`) of a long null-gait run,
  and :func:`envelope_from_recording` (with <I^0> of the recording, :func:`mean_inertia`).
* :mod:`.fit`: :func:`fit_trajectory`, least squares of the full model
  (:class:`RecordingModel`, :data:`PARAMETERS`) to a recorded phi(t), with the
  recorded shape as the input, by Levenberg-Marquardt on CasADi's exact Jacobian.
"""

from .decay import (
    DecayBin,
    DecayFit,
    coulomb_from_decay,
    decay_from_recording,
    held_inertia,
    smooth_derivatives,
)
from .envelope import (
    TiltFit,
    envelope_from_recording,
    mean_inertia,
    period_averages,
    tilt_from_envelope,
)
from .fit import DEFAULTS, PARAMETERS, TYPICAL, UNITS, RecordingModel, TrajectoryFit, fit_trajectory
from .recording import (
    MINIMUM_ROWS,
    SHAPE_MARGIN,
    IdentificationError,
    Recording,
    read_recording,
    recorded_shape,
)

__all__ = [
    "DEFAULTS",
    "DecayBin",
    "DecayFit",
    "IdentificationError",
    "MINIMUM_ROWS",
    "PARAMETERS",
    "Recording",
    "RecordingModel",
    "SHAPE_MARGIN",
    "TYPICAL",
    "TiltFit",
    "TrajectoryFit",
    "UNITS",
    "coulomb_from_decay",
    "decay_from_recording",
    "envelope_from_recording",
    "fit_trajectory",
    "held_inertia",
    "mean_inertia",
    "period_averages",
    "read_recording",
    "recorded_shape",
    "smooth_derivatives",
    "tilt_from_envelope",
]
