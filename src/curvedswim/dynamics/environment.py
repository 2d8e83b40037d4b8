"""Torques from the environment: friction laws in phi_dot and potentials in phi.

    dL/dt = tau_friction(phi_dot) + tau_potential(phi)        (kg m^2 / s^2)

Each law's ``torque`` works on CasADi expressions (SX, MX, DM) and on floats,
so the same law is compiled into an integrator and evaluated by the theory;
``numpy`` evaluates it on an array.  A parameter may be a CasADi symbol, so that
a sweep compiles one integrator for all its values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..checks import real_number

__all__ = [
    "Coulomb",
    "Environment",
    "EnvironmentError",
    "FrictionSum",
    "GRAVITY_LAWS",
    "GravityWell",
    "SmoothCoulomb",
    "Tabulated",
    "Viscous",
    "STANDARD_GRAVITY",
    "THETA_G_RANGE",
    "well_warnings",
]

STANDARD_GRAVITY = 9.81  # m/s^2, g to three figures


class EnvironmentError(ValueError):
    """A friction law or potential with unusable parameters."""


def _finite(value, name, positive=False, non_negative=False) -> float:
    """A finite number, or a sweep's CasADi symbol (each of its values is checked on its own)."""
    return real_number(
        value, name, EnvironmentError, positive=positive, non_negative=non_negative, symbolic=True
    )


class FrictionLaw:
    """A torque law tau(phi_dot); laws add with ``+``."""

    sharp = False  # True where the torque jumps at phi_dot = 0 (stick-slip)

    def torque(self, phi_dot):
        raise NotImplementedError

    def split(self) -> tuple:
        """(tau_c, rest): the total torque of the sharp Coulomb parts (kg m^2/s^2) and the
        smooth rest of the law (None if nothing is left)."""
        return (self.tau_c, None) if self.sharp else (0.0, self)

    def numpy(self, phi_dot) -> np.ndarray:
        """The torque on an array of phi_dot (rad/s), same shape, kg m^2/s^2."""
        phi_dot = np.asarray(phi_dot, dtype=float)
        torque = self.torque(ca.DM(phi_dot.ravel()))  # element by element on numbers
        return ca.DM(torque).full().reshape(phi_dot.shape)

    def __add__(self, other):
        return FrictionSum((self, other))


@dataclass(frozen=True)
class Coulomb(FrictionLaw):
    """Sharp Coulomb friction -tau_c sgn(phi_dot) (tau_c in kg m^2/s^2)."""

    tau_c: float
    sharp = True

    def __post_init__(self):
        object.__setattr__(self, "tau_c", _finite(self.tau_c, "tau_c", non_negative=True))

    def torque(self, phi_dot):
        return -self.tau_c * ca.sign(phi_dot)

    def numpy(self, phi_dot) -> np.ndarray:  # the same law in NumPy: DM is slow on big arrays
        return -self.tau_c * np.sign(np.asarray(phi_dot, dtype=float))


@dataclass(frozen=True)
class SmoothCoulomb(FrictionLaw):
    """The paper's smoothed Coulomb law -tau_c (2/pi) atan(phi_dot / v_s); v_s in rad/s."""

    tau_c: float
    v_s: float = 0.01

    def __post_init__(self):
        object.__setattr__(self, "tau_c", _finite(self.tau_c, "tau_c", non_negative=True))
        object.__setattr__(self, "v_s", _finite(self.v_s, "v_s", positive=True))

    def torque(self, phi_dot):
        return -self.tau_c * (2 / math.pi) * ca.atan(phi_dot / self.v_s)

    def numpy(self, phi_dot) -> np.ndarray:  # the same law in NumPy: DM is slow on big arrays
        return -self.tau_c * (2 / math.pi) * np.arctan(np.asarray(phi_dot, dtype=float) / self.v_s)


@dataclass(frozen=True)
class Viscous(FrictionLaw):
    """Viscous friction -eta phi_dot; eta in kg m^2/s."""

    eta: float

    def __post_init__(self):
        object.__setattr__(self, "eta", _finite(self.eta, "eta", non_negative=True))

    def torque(self, phi_dot):
        return -self.eta * phi_dot

    def numpy(self, phi_dot) -> np.ndarray:  # the same law in NumPy: DM is slow on big arrays
        return -self.eta * np.asarray(phi_dot, dtype=float)


@dataclass(frozen=True)
class Tabulated(FrictionLaw):
    """Friction torque measured against phi_dot, interpolated linearly; beyond the
    table the end values hold.  ``velocities`` (rad/s) strictly increasing."""

    velocities: tuple
    torques: tuple

    def __post_init__(self):
        velocities = np.asarray(self.velocities, dtype=float)
        torques = np.asarray(self.torques, dtype=float)
        if velocities.ndim != 1 or velocities.shape != torques.shape or len(velocities) < 2:
            raise EnvironmentError(
                "a friction table needs two equal-length columns of at least 2 rows"
            )
        if not (np.all(np.isfinite(velocities)) and np.all(np.isfinite(torques))):
            raise EnvironmentError("a friction table must hold finite numbers")
        if np.any(np.diff(velocities) <= 0):
            row = int(np.argmax(np.diff(velocities) <= 0)) + 1
            raise EnvironmentError(f"friction table velocities must increase strictly (row {row})")
        object.__setattr__(self, "velocities", tuple(velocities))
        object.__setattr__(self, "torques", tuple(torques))

    def torque(self, phi_dot):
        table = ca.interpolant(
            "friction_table", "linear", [list(self.velocities)], list(self.torques)
        )
        clamped = ca.fmin(ca.fmax(phi_dot, self.velocities[0]), self.velocities[-1])
        return table(clamped)


@dataclass(frozen=True)
class FrictionSum(FrictionLaw):
    """The sum of several friction laws."""

    laws: tuple

    @property
    def sharp(self):
        return any(law.sharp for law in self.laws)

    def torque(self, phi_dot):
        return sum((law.torque(phi_dot) for law in self.laws[1:]), self.laws[0].torque(phi_dot))

    def numpy(self, phi_dot) -> np.ndarray:
        return sum((law.numpy(phi_dot) for law in self.laws[1:]), self.laws[0].numpy(phi_dot))

    def split(self):
        parts = [law.split() for law in self.laws]
        rest = [law for _, law in parts if law is not None]
        smooth = None if not rest else rest[0] if len(rest) == 1 else FrictionSum(tuple(rest))
        return sum(tau_c for tau_c, _ in parts), smooth


GRAVITY_LAWS = ("small_angle", "full", "layout")
THETA_G_RANGE = (0.0, math.pi / 2)  # rad: the tilt of the axis from the vertical (GravityWell)


@dataclass(frozen=True)
class GravityWell:
    """The residual gravity of a tilt theta_g (rad) toward the lab's +x.

    ``small_angle`` (the paper's) and ``full`` put all the mass m_s at radius R on the
    tilt's great circle at all times: tau_g = m_s g R sin(theta_g) and a torque
    -tau_g (phi - phi_well) or -tau_g sin(phi - phi_well), phi_well (rad) the well's
    equilibrium.  ``layout`` derives it from the layout's horizontal mass moment
    (M_x, M_y)(s) in the body frame (kg m, :class:`curvedswim.model.symbolic.LayoutWell`):

        tau(phi, s) = -g sin(theta_g) (sin(phi - phi_well) M_x + cos(phi - phi_well) M_y),

    the potential U = -g sin(theta_g) (cos(phi - phi_well) M_x - sin(phi - phi_well) M_y):
    phi_well turns the tilt's direction to the lab angle phi_well (for a mass on the body's
    +x axis it is again the equilibrium).  That torque needs the shape: ``torque`` takes
    ``mass_moment`` (M_x, M_y) then, and ``needs_mass_moment`` says so.

    >>> well = GravityWell(1e-4, total_mass=1.0, radius=1.0, gravity=10.0, phi_well=0.5)
    >>> round(well.torque(0.7) / well.tau_g, 12)
    -0.2
    >>> layout = GravityWell(0.1, total_mass=1.0, radius=1.0, law="layout")
    >>> layout.torque(0.3, (1.0, 0.0)) == GravityWell(0.1, 1.0, 1.0, "full").torque(0.3)
    True

    theta_g is the angle between the sphere's axis and the vertical, a magnitude in
    [0, pi/2] (THETA_G_RANGE): 0 is no well; pi/2, the axis horizontal, is the strongest well,
    tau_g = m_s g R.  The direction of the tilt is phi_well, not the sign of theta_g: outside
    the range sin(theta_g) either turns negative (theta_g < 0 or > pi), which makes
    small_angle's -tau_g phi a hill, not a well (and full's a well at phi_well + pi), or
    repeats a tilt inside it (sin(pi - x) = sin x: the same well, the sphere upside down).  So
    a number outside the range is refused (EnvironmentError), naming the tilt to give
    instead; a sweep's symbol is checked value by value where each value's environment is
    built.
    """

    theta_g: float
    total_mass: float  # kg, m_s
    radius: float  # m
    law: str = "small_angle"
    gravity: float = STANDARD_GRAVITY
    phi_well: float = 0.0  # rad, the equilibrium (layout: the tilt's direction)

    def __post_init__(self):
        _finite(self.theta_g, "theta_g")
        _finite(self.phi_well, "phi_well")
        low, high = THETA_G_RANGE
        if isinstance(self.theta_g, (int, float)) and not low <= self.theta_g <= high:
            why = (
                f"pi - theta_g = {math.pi - self.theta_g:.6g} rad is the same well"
                if math.pi / 2 < self.theta_g <= math.pi
                else "sin(theta_g) < 0 turns the well into a hill; the tilt's direction is "
                "phi_well (phi_well + pi tilts the other way), not the sign of theta_g"
            )
            raise EnvironmentError(
                f"theta_g = {self.theta_g:g} rad is outside [0, pi/2], the tilt of the sphere's "
                f"axis from the vertical: {why}"
            )
        if self.law not in GRAVITY_LAWS:
            raise EnvironmentError(
                f"the gravity law must be one of {', '.join(GRAVITY_LAWS)}, not {self.law!r}"
            )

    @property
    def needs_mass_moment(self) -> bool:
        """True for the law ``layout``: its torque takes the shape's (M_x, M_y)."""
        return self.law == "layout"

    @property
    def stiffest_moment(self) -> tuple:
        """(m_s R, 0) kg m: the mass moment of all the mass at radius R on the tilt's great
        circle, whose well is ``full``'s; a bound of |M| on a sphere, for the step checks."""
        return (self.total_mass * self.radius, 0.0)

    @property
    def _sin_theta_g(self):
        """sin(theta_g) (an SX expression for a sweep's symbolic theta_g)."""
        symbolic = isinstance(self.theta_g, (ca.SX, ca.MX))  # a sweep's symbol
        return (ca.sin if symbolic else math.sin)(self.theta_g)

    @property
    def gravity_sine(self):
        """g sin(theta_g), m/s^2."""
        return self.gravity * self._sin_theta_g

    @property
    def tau_g(self) -> float:
        """m_s g R sin(theta_g), kg m^2/s^2."""
        return self.total_mass * self.gravity * self.radius * self._sin_theta_g

    def torque(self, phi, mass_moment=None):
        """The torque (kg m^2/s^2) at phi (rad); ``mass_moment`` (M_x, M_y) in kg m, needed by
        (and only used by) the law ``layout``."""
        centred = (
            isinstance(self.phi_well, (int, float)) and self.phi_well == 0
        )  # the default: phi as it is
        offset = phi if centred else phi - self.phi_well
        if self.law == "layout":
            if mass_moment is None:
                raise EnvironmentError(
                    "the gravity law layout needs the mass moment (M_x, M_y) of the shape"
                )
            M_x, M_y = mass_moment[0], mass_moment[1]
            sine, cosine = (
                (math.sin(offset), math.cos(offset))
                if isinstance(offset, (int, float))
                else (ca.sin(offset), ca.cos(offset))
            )
            return -self.gravity_sine * (sine * M_x + cosine * M_y)
        return -self.tau_g * (offset if self.law == "small_angle" else ca.sin(offset))


@dataclass(frozen=True)
class Environment:
    """Friction and potential acting on the body; either may be absent."""

    friction: FrictionLaw | None = None
    potential: GravityWell | None = None

    def split(self) -> tuple:
        """(tau_c, smooth): the sharp Coulomb torque (kg m^2/s^2) and the environment of
        everything else, for the stick-slip integrator."""
        if self.friction is None:
            return 0.0, self
        tau_c, rest = self.friction.split()
        return tau_c, Environment(rest, self.potential)

    @property
    def needs_mass_moment(self) -> bool:
        """True when the well's torque takes the shape's mass moment (the law ``layout``)."""
        return self.potential is not None and self.potential.needs_mass_moment

    def torque(self, phi, phi_dot, mass_moment=None):
        """tau_friction(phi_dot) + tau_potential(phi) (kg m^2/s^2); ``mass_moment`` (M_x, M_y),
        kg m, is passed to a well that needs it (and is not used otherwise)."""
        total = 0.0
        if self.friction is not None:
            total = total + self.friction.torque(phi_dot)
        if self.potential is not None:
            total = total + self.potential.torque(phi, mass_moment)
        return total


def well_warnings(numeric, environment: "Environment") -> list:
    """A warning (str) when the paper's well (small_angle or full: every mass at the length
    scale R) acts on a surface of revolution, where the masses sit at their own distance
    from the axis: there the well derived from the layout (gravity law layout) holds."""
    well = getattr(environment, "potential", None)
    surface = getattr(getattr(numeric, "layout", None), "surface", None)
    if well is None or surface is None or surface.kind != "revolution" or well.needs_mass_moment:
        return []
    if isinstance(well.theta_g, (int, float)) and well.theta_g == 0:
        return []
    return [
        f"the {well.law} well takes every mass at R = {surface.radius:g} m from the axis; on a "
        "surface of revolution the masses sit elsewhere: --gravity-law layout derives the well "
        "from where they are"
    ]
