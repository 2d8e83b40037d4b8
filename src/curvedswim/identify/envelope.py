"""The tilt from the envelope of a null gait (paper SI S5).

:func:`tilt_from_envelope`: a long null-gait run.  The cycle average phi_bar
(:func:`period_averages`, a moving average over one gait period) oscillates in the
tilt's well; a damped sinusoid fitted to it gives T_env and the decay rate, then
tau_g = <I^0> omega_0^2 and sin theta_g = tau_g / (m_s g R).  The paper's approximation
theta_g = (R / g) (2 pi / T_env)^2 is reported too.  :func:`envelope_from_recording`
does it for a :class:`~curvedswim.identify.recording.Recording`, with <I^0> from the
recorded shape (:func:`mean_inertia`) and m_s, R from the model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..dynamics.environment import STANDARD_GRAVITY
from .recording import IdentificationError, Recording, as_runs, read_recording
from .recording import recorded_shape, reported

__all__ = [
    "TiltFit",
    "envelope_from_recording",
    "mean_inertia",
    "period_averages",
    "tilt_from_envelope",
]


def period_averages(t, phi, period: float, spacing: float | None = None):
    """(t_c, phi_bar): the average of phi over one gait period centred at the times t_c
    (s), every ``spacing`` s (default: the period, so the windows do not overlap) from
    t[0] + period / 2 to t[-1] - period / 2.  phi is interpolated by a cubic spline and
    integrated exactly, so any sampling works; over exactly one period the gait's
    harmonics cancel.  Shapes (M,).

    >>> t = np.linspace(0.0, 4.0, 401)
    >>> centres, means = period_averages(t, 0.3 + np.sin(2 * np.pi * t), 1.0)
    >>> centres.tolist(), np.round(means, 6).tolist()
    ([0.5, 1.5, 2.5, 3.5], [0.3, 0.3, 0.3, 0.3])
    """
    from scipy.interpolate import CubicSpline

    t, phi = np.asarray(t, dtype=float), np.asarray(phi, dtype=float)
    spacing = period if spacing is None else spacing
    count = int(math.floor((t[-1] - t[0] - period) / spacing + 1e-9)) + 1
    if count < 1:
        raise IdentificationError(
            f"the run ({t[-1] - t[0]:.4g} s) is shorter than one gait period ({period:g} s)"
        )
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
        """The numbers as a dict (JSON-ready)."""
        return reported(self)

    def __str__(self) -> str:
        low, high = self.interval
        return "\n".join(
            [
                "Tilt from the envelope of a null gait:",
                f"  T_env = {self.envelope_period:.5g} +- {self.envelope_period_stderr:.2g} s "
                f"(zero crossings: {self.envelope_period_crossings:.5g} s), decay rate "
                f"{self.decay_rate:.3g} +- {self.decay_rate_stderr:.2g} 1/s",
                f"  theta_g = {self.theta_g:.5g} rad, {self.confidence:.0%} interval [{low:.5g}, "
                f"{high:.5g}] (tau_g = <I0> omega0^2 = {self.tau_g:.4g} kg m^2/s^2, <I0> = "
                f"{self.I0:.5g} kg m^2)",
                f"  paper's approximation (R/g)(2 pi/T_env)^2 = {self.theta_g_paper:.4g} rad",
            ]
        )


def _crossing_period(t, values) -> float:
    """2 x the mean spacing of the sign changes of ``values`` (linear interpolation); NaN
    with fewer than two crossings."""
    sign = np.sign(values)
    index = np.flatnonzero(sign[:-1] * sign[1:] < 0)
    if index.size < 2:
        return math.nan
    crossings = t[index] - values[index] * (t[index + 1] - t[index]) / (
        values[index + 1] - values[index]
    )
    return float(2 * np.mean(np.diff(crossings)))


def _damped_sinusoid(t, c, a, b, gamma, omega, middle):
    x = t - middle
    return c + np.exp(-gamma * x) * (a * np.cos(omega * x) + b * np.sin(omega * x))


def tilt_from_envelope(
    t,
    phi,
    period: float,
    I0: float,
    total_mass: float,
    radius: float,
    *,
    gravity: float = STANDARD_GRAVITY,
    confidence: float = 0.95,
) -> TiltFit:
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

    runs = as_runs(t, phi)
    if len(runs) != 1:
        raise IdentificationError("tilt_from_envelope takes one run")
    t, phi = runs[0]
    for name, value in (
        ("period", period),
        ("I0", I0),
        ("total_mass", total_mass),
        ("radius", radius),
        ("gravity", gravity),
    ):
        if not (math.isfinite(value) and value > 0):
            raise IdentificationError(f"{name} must be a positive number, not {value}")
    centres, envelope = period_averages(t, phi, period)
    dense_t, dense = period_averages(t, phi, period, spacing=period / 16)
    crossing_period = _crossing_period(dense_t, dense - dense.mean())
    if (
        not math.isfinite(crossing_period)
        or np.sum(np.diff(np.sign(dense - dense.mean())) != 0) < 3
    ):
        raise IdentificationError(
            f"the envelope crosses its mean fewer than three times in {t[-1] - t[0]:.4g} s: record "
            "for longer (about 1.5 envelope periods or more), start away from the well's bottom, "
            "or lower the friction"
        )
    if centres.size < 8:
        raise IdentificationError(
            f"{centres.size} gait periods in the run; the envelope fit needs at least 8"
        )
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
        raise IdentificationError(
            f"the damped-sinusoid fit of the envelope failed ({problem})"
        ) from None
    c, a, b, gamma, omega = (float(value) for value in values)
    omega = abs(omega)
    fitted = model(centres, c, a, b, gamma, omega)
    if not np.all(np.isfinite(covariance)) or math.sqrt(covariance[4, 4]) > 0.1 * omega:
        raise IdentificationError(
            f"the envelope shows no clear oscillation (its frequency {omega:.3g} rad/s is "
            "uncertain by more than 10 %): record for longer, start away from the well's bottom, "
            "or lower the friction"
        )
    residual_rms = float(np.sqrt(np.mean((envelope - fitted) ** 2)))
    sigma_gamma, sigma_omega = (float(np.sqrt(covariance[k, k])) for k in (3, 4))
    omega0_squared = omega**2 + gamma**2
    gradient = np.array([2 * gamma, 2 * omega])  # of omega0^2 in (gamma, omega)
    sigma_omega0_squared = float(np.sqrt(gradient @ covariance[3:, 3:] @ gradient))
    tau_g = I0 * omega0_squared
    sine = tau_g / (total_mass * gravity * radius)
    if not sine < 1:
        raise IdentificationError(
            f"the envelope's frequency ({math.sqrt(omega0_squared):.3g} rad/s) needs "
            f"sin(theta_g) = {sine:.3g} >= 1: not a tilt"
        )
    theta_g = math.asin(sine)
    stderr = sine / math.sqrt(1 - sine**2) * sigma_omega0_squared / omega0_squared
    quantile = float(student.ppf(0.5 + confidence / 2, max(1, centres.size - 5)))
    return TiltFit(
        theta_g=theta_g,
        theta_g_stderr=stderr,
        interval=(theta_g - quantile * stderr, theta_g + quantile * stderr),
        theta_g_paper=radius / gravity * omega**2,
        envelope_period=2 * math.pi / omega,
        envelope_period_stderr=2 * math.pi * sigma_omega / omega**2,
        envelope_period_crossings=crossing_period,
        decay_rate=gamma,
        decay_rate_stderr=sigma_gamma,
        omega0=math.sqrt(omega0_squared),
        tau_g=tau_g,
        I0=float(I0),
        total_mass=float(total_mass),
        radius=float(radius),
        gravity=float(gravity),
        confidence=confidence,
        residual_rms=residual_rms,
        t=centres,
        phi_bar=envelope,
        phi_bar_fit=fitted,
    )


def mean_inertia(numeric, recording: Recording) -> float:
    """<I^0> (kg m^2) of a recording: 1 / the time average of 1 / I(s(t)) over its span, I from
    the model at the recorded shape (checked against the layout by :func:`recorded_shape`),
    the average by the trapezoidal rule over the samples."""
    inverse = 1.0 / np.asarray(numeric.inertia_zz(recorded_shape(numeric, recording))).ravel()
    return float((recording.t[-1] - recording.t[0]) / np.trapezoid(inverse, recording.t))


def envelope_from_recording(
    numeric, recording, period: float, I0: float | None = None, **options
) -> TiltFit:
    """theta_g from the envelope of a recorded null-gait run (SI S5): :func:`tilt_from_envelope`
    with <I^0> from :func:`mean_inertia` unless given, and m_s and R from the model.

    Parameters
    ----------
    numeric : NumericModel
        The body (``Swimmer.numeric`` of a rotation_z layout).
    recording : Recording or str or Path
        The run, or a CSV path with columns t, the model's shape variables and phi.
    period : float
        The null gait's period T, s.
    I0 : float, optional
        <I^0> of the gait, kg m^2.
    **options
        Passed to :func:`tilt_from_envelope` (gravity, confidence).

    Returns
    -------
    TiltFit
        theta_g (rad) with its interval, the envelope period and the fit's details.
    """
    if not isinstance(recording, Recording):
        recording = read_recording(recording, required=("t", *numeric.names, "phi"))
    if I0 is None:
        I0 = mean_inertia(numeric, recording)
    return tilt_from_envelope(
        recording.t, recording.phi, period, I0, numeric.total_mass, numeric.radius, **options
    )
