"""The joint fit: least squares of the full model to a recorded phi(t).

:func:`fit_trajectory` fits smoothed Coulomb friction and the gravity well, optionally
v_s, an extra track inertia, the well's equilibrium and the initial state
(:data:`PARAMETERS`), with the recorded shape as the input.  :class:`RecordingModel`
integrates the model by RK4 (or another fixed-step scheme) as one CasADi expression
(``mapaccum`` over the recording's intervals), its exact Jacobian by CasADi's forward
derivatives, minimised by a hand-written Levenberg-Marquardt (damped Gauss-Newton)
iteration; intervals come from sigma^2 (J^T J)^-1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

import casadi as ca
import numpy as np

from ..dynamics.body import body_rates
from ..dynamics.environment import (
    GRAVITY_LAWS,
    STANDARD_GRAVITY,
    Environment,
    GravityWell,
    SmoothCoulomb,
    environment_parameters,
)
from ..paper import PAPER_TAU_C, PAPER_THETA_G, PAPER_V_S
from ..dynamics.schemes import DEFAULT_SCHEME, scheme
from .recording import IdentificationError, Recording, as_recording, recorded_shape, reported

__all__ = [
    "DEFAULTS",
    "PARAMETERS",
    "RecordingModel",
    "TYPICAL",
    "TrajectoryFit",
    "UNITS",
    "fit_trajectory",
]

PARAMETERS = ("tau_c", "theta_g", "v_s", "I_track", "phi0", "L0", "phi_well")
UNITS = {  # the laws' parameters' units from their registry, the others the fit's own
    **{name: environment_parameters()[name].unit for name in ("tau_c", "theta_g", "v_s")},
    "I_track": "kg m^2",
    "phi0": "rad",
    "L0": "kg m^2/s",
    "phi_well": "rad",
}
DEFAULTS = {
    "tau_c": PAPER_TAU_C,
    "theta_g": PAPER_THETA_G,
    "v_s": PAPER_V_S,
    "I_track": 0.0,
    "L0": 0.0,
    "phi_well": 0.0,
}
TYPICAL = {
    "tau_c": 1e-3,
    "theta_g": 1e-4,
    "v_s": 1e-2,
    "I_track": 1e-2,
    "phi0": 1e-2,
    "L0": 1e-3,
    "phi_well": 1e-2,
}  # the scales of the parameters for the solver


class RecordingModel:
    """The body's motion along a recorded shape, as a CasADi function of the parameters.

    The recorded shape s(t) (n, N) is interpolated by a not-a-knot cubic spline
    over the recorded span only (no periodicity assumed; s_dot from the spline),
    and I(s(t)), a(t) = A(s) . s_dot are evaluated at the stage times of the fixed-step
    scheme ``method`` (RK4 by default: t, t + h/2, t + h).  Each recorded interval
    [t_i, t_i+1] takes ``substeps`` steps, the fewest with h <= max_dt (s).  State
    (phi, L), the body's right-hand side
    (:func:`curvedswim.dynamics.body.body_rates`) in the environment
    ``Environment(SmoothCoulomb(tau_c, v_s), GravityWell(theta_g, m_s, R, gravity_law,
    phi_well=phi_well))`` with the parameters as CasADi symbols:

        phi_dot = (L - a) / (I + I_track),
        dL/dt = -tau_c (2/pi) atan(phi_dot / v_s) - m_s g R sin(theta_g) (phi - phi_well)

    (``gravity_law`` "full": sin(phi - phi_well); "layout": the well of the layout's mass
    moment at the recorded shape, -g sin(theta_g) (sin(phi - phi_well) M_x(s(t)) +
    cos(phi - phi_well) M_y(s(t))), M taken at the same stage times as I and a; any law of
    GRAVITY_LAWS), from phi(t_0) = phi0, L(t_0) = L0.
    ``phi(values)`` gives phi at the recorded times (N,) for a dict of the
    parameters (:data:`PARAMETERS`).
    """

    def __init__(
        self,
        numeric,
        recording: Recording,
        max_dt: float = 0.02,
        gravity_law: str = "small_angle",
        gravity: float = STANDARD_GRAVITY,
        method: str = DEFAULT_SCHEME,
    ):
        from scipy.interpolate import CubicSpline

        self.scheme = scheme(method, IdentificationError)
        if self.scheme.adaptive:
            raise IdentificationError(f"the fit takes a fixed-step method, not {method}")
        # the stage times as multiples of h / spacing (2 for RK4: t, t + h/2, t + h)
        self.spacing = math.lcm(
            *(Fraction(f).limit_denominator(1000).denominator for f in self.scheme.fractions)
        )

        if gravity_law not in GRAVITY_LAWS:
            raise IdentificationError(
                f"gravity_law must be one of {', '.join(GRAVITY_LAWS)}, not {gravity_law!r}"
            )
        self.takes_moment = GRAVITY_LAWS[gravity_law].needs_mass_moment  # M(s(t)) as terms
        if not (math.isfinite(max_dt) and max_dt > 0):
            raise IdentificationError(f"max_dt must be a positive number (s), not {max_dt}")
        self.numeric, self.recording = numeric, recording
        self.t = recording.t
        if self.t.size < 4:
            raise IdentificationError(
                f"{recording.source}: {self.t.size} samples; a fit needs at least 4"
            )
        shape = recorded_shape(numeric, recording)
        bad = np.argwhere(~np.isfinite(shape))
        if bad.size:
            raise IdentificationError(
                f"{recording.source}: {numeric.names[bad[0][0]]}[{bad[0][1]}] is not finite"
            )
        steps = np.diff(self.t)
        self.substeps = max(1, math.ceil(steps.max() / max_dt - 1e-9))
        m, q = self.substeps, self.spacing
        fractions = np.arange(q * m + 1) / (q * m)  # stage times within an interval
        stage_times = (self.t[:-1, None] + steps[:, None] * fractions[None, :]).ravel()
        spline = CubicSpline(self.t, shape, axis=1)
        s, s_dot = spline(stage_times), spline(stage_times, 1)
        inertia = np.asarray(numeric.inertia_zz(s)).reshape(-1, q * m + 1)
        momentum = np.asarray(numeric.internal_momentum(s, s_dot)).reshape(-1, q * m + 1)
        columns = [steps, inertia, momentum]
        if self.takes_moment:  # the layout's well moves with the recorded shape: M at each stage
            moment = np.asarray(numeric.require_mass_moment()(s), dtype=float)  # (2, stages)
            columns += [moment[0].reshape(-1, q * m + 1), moment[1].reshape(-1, q * m + 1)]
        self.inputs = ca.DM(np.column_stack(columns).T)  # (1 + terms (q m + 1), N - 1)
        self.minimum_inertia = float(inertia.min())
        self.gravity_law, self.gravity = gravity_law, gravity
        self._trajectory = self._build()

    def _build(self) -> ca.Function:
        """p (7) -> phi at t_1 .. t_{N-1} (1 x N-1): the scheme over each interval, mapaccum
        over them."""
        m, q = self.substeps, self.spacing
        x = ca.SX.sym("x", 2)
        stages = q * m + 1
        row = ca.SX.sym("row", 1 + (4 if self.takes_moment else 2) * stages)
        p = ca.SX.sym("p", len(PARAMETERS))
        tau_c, theta_g, v_s, I_track, _, _, phi_well = (p[k] for k in range(len(PARAMETERS)))
        well = GravityWell(
            theta_g,
            self.numeric.total_mass,
            self.numeric.radius,
            self.gravity_law,
            self.gravity,
            phi_well=phi_well,
        )
        rates = body_rates(Environment(SmoothCoulomb(tau_c, v_s), well), p)
        h = row[0] / m
        inertia, momentum = row[1 : stages + 1], row[stages + 1 : 2 * stages + 1]
        moment = row[2 * stages + 1 :]  # M_x then M_y at the stages (the law layout), or none

        def substep(first):
            """The rhs of substep k, whose stage at fraction f is the tabulated stage
            first + q f; (phi, L) only, the quadratures Phi, Lambda left out."""

            def rhs(state, fraction):
                stage = first + round(q * fraction)
                terms = ca.vertcat(inertia[stage] + I_track, momentum[stage])
                if self.takes_moment:
                    terms = ca.vertcat(terms, moment[stage], moment[stages + stage])
                return rates(ca.vertcat(state, 0, 0), terms, p)[:2]

            return rhs

        state = x
        for k in range(m):
            state = self.scheme.step(substep(q * k), state, h)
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
            raise IdentificationError(
                f"unknown parameter(s) {', '.join(unknown)}; the model's are "
                f"{', '.join(PARAMETERS)}"
            )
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
        entries = [
            z[fitted.index(name)] * scales[fitted.index(name)] if name in fitted else base[k]
            for k, name in enumerate(PARAMETERS)
        ]
        residual = self._trajectory(ca.vertcat(*entries)) - ca.DM(self.recording.phi)
        return (
            ca.Function("residual", [z], [residual]),
            ca.Function("residual_jacobian", [z], [residual, ca.jacobian(residual, z)]),
            scales,
        )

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
        """The numbers as a dict (JSON-ready): the correlation matrix as lists, no covariance."""
        return reported(self, omit=("covariance",), correlation=self.correlation.tolist())

    def __str__(self) -> str:
        lines = [
            f"Least-squares fit of the model ({len(self.t)} samples, {self.iterations} iterations, "
            + ("converged" if self.converged else "NOT converged")
            + f": {self.message}; "
            f"residual rms {self.residual_rms:.3g} rad):"
        ]
        for name in PARAMETERS:
            value = self.values[name]
            if name in self.fitted:
                low, high = self.interval[name]
                lines.append(
                    f"  {name:9s} = {value:.6g} +- {self.stderr[name]:.2g} {UNITS[name]}   "
                    f"{self.confidence:.0%} [{low:.6g}, {high:.6g}]"
                )
            else:
                lines.append(f"  {name:9s} = {value:.6g} {UNITS[name]} (held)")
        return "\n".join(lines)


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
            if (
                damping > 1e12
            ):  # not even a tiny gradient step lowers the cost: a minimum, to rounding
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


def fit_trajectory(
    numeric,
    data,
    fit=("tau_c", "theta_g", "phi0"),
    initial: dict | None = None,
    v_s: float = 0.01,
    *,
    max_dt: float = 0.02,
    gravity_law: str = "small_angle",
    gravity: float = STANDARD_GRAVITY,
    confidence: float = 0.95,
    max_iterations: int = 50,
    tolerance: float = 1e-8,
    method: str = DEFAULT_SCHEME,
) -> TrajectoryFit:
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

    Parameters
    ----------
    numeric : NumericModel
        The body (``Swimmer.numeric`` of a rotation_z layout).
    data : Recording, str, Path, Trajectory or dict
        The recorded run (t, phi and the shape columns).
    fit : tuple of str
        The parameters to fit, from PARAMETERS.
    initial : dict, optional
        Starting values of the fitted parameters and values of the held ones.
    v_s : float
        The smoothing speed, rad/s, held unless fitted.
    method : str
        The fixed-step scheme of the model's integration (:mod:`curvedswim.dynamics.schemes`).

    Returns
    -------
    TrajectoryFit
        The estimates with standard errors and ``confidence`` intervals, the residuals and
        the iterations.
    """
    from scipy.stats import t as student

    recording = as_recording(numeric, data)
    fit = tuple(fit)
    unknown = [name for name in fit if name not in PARAMETERS]
    if unknown or not fit or len(set(fit)) != len(fit):
        raise IdentificationError(
            f"fit must name distinct parameters from {', '.join(PARAMETERS)}, not {fit}"
        )
    model = RecordingModel(numeric, recording, max_dt, gravity_law, gravity, method)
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
        evaluate,
        lambda z_: np.asarray(residual(z_)).ravel(),
        z,
        lambda z_: model.feasible(unscaled(z_)),
        max_iterations,
        tolerance,
    )
    dof = r.size - len(fit)
    sigma2 = float(r @ r) / max(dof, 1)
    normal = J.T @ J  # in the scaled parameters z, where its columns are of similar size
    if np.linalg.cond(normal) > 1e14:
        raise IdentificationError(
            f"the parameters {', '.join(fit)} cannot all be identified from this recording "
            "(J^T J is singular); fit fewer of them"
        )
    covariance = (
        sigma2 * np.linalg.inv(normal) * np.outer(scales, scales)
    )  # in the parameters' own units
    stderr = np.sqrt(np.diag(covariance))
    correlation = covariance / np.outer(stderr, stderr)
    quantile = float(student.ppf(0.5 + confidence / 2, max(dof, 1)))
    final = unscaled(z)
    return TrajectoryFit(
        values=final,
        fitted=fit,
        stderr=dict(zip(fit, stderr.tolist())),
        interval={
            name: (final[name] - quantile * error, final[name] + quantile * error)
            for name, error in zip(fit, stderr)
        },
        covariance=covariance,
        correlation=correlation,
        residual_rms=math.sqrt(float(r @ r) / r.size),
        degrees_of_freedom=int(dof),
        iterations=iterations,
        converged=converged,
        message=message,
        initial={name: float(values[name]) for name in fit},
        substeps=model.substeps,
        confidence=confidence,
        t=recording.t,
        phi_data=recording.phi,
        phi_model=model.phi(final),
    )
