"""Torques from the environment: the friction laws in phi_dot and the gravity laws in phi,
each kind a registered class that describes itself.

    dL/dt = tau_friction(phi_dot) + tau_potential(phi)        (kg m^2 / s^2)

A friction law is one class (:class:`FrictionLaw`): its ``name`` (the ``--friction``
choice), its ``parameters`` (each a :class:`Parameter`: the name of its Scenario field and
flag, unit, default, help, whether a sweep may vary it), its torque written once as
``formula(phi_dot, ops)``, its words for figures and whether it has a sharp Coulomb part.
:func:`register_friction_law` puts it in :data:`FRICTION_LAWS`, from which the Scenario's
fields, the ``--friction`` choices and help, the sweepable parameters and the unit tables
are made.  The gravity laws (:class:`GravityLaw`, :data:`GRAVITY_LAWS`: small_angle, full,
layout) are registered the same way, and an unknown name is an EnvironmentSettingError
naming the choices.

``formula`` is written against an ops namespace: ``torque`` evaluates it with
:data:`CASADI` (CasADi's functions, which take SX, MX, DM and floats, so the same law is
compiled into an integrator and evaluated by the theory), ``numpy`` with :data:`NUMPY` on
an array.  A parameter may be a CasADi symbol, so that a sweep compiles one integrator for
all its values.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

from ..checks import is_symbolic, real_number
from ..errors import CurvedswimError
from ..paper import PAPER_TAU_C, PAPER_THETA_G, PAPER_V_S

__all__ = [
    "CASADI",
    "Coulomb",
    "Environment",
    "EnvironmentSettingError",
    "FRICTION_LAWS",
    "FrictionLaw",
    "FrictionSum",
    "GRAVITY_LAWS",
    "GravityLaw",
    "GravityWell",
    "NUMPY",
    "NoFriction",
    "Parameter",
    "Registry",
    "SmoothCoulomb",
    "Tabulated",
    "Viscous",
    "STANDARD_GRAVITY",
    "THETA_G_RANGE",
    "environment_parameters",
    "friction_from",
    "register_friction_law",
    "register_gravity_law",
    "well_warnings",
]

STANDARD_GRAVITY = 9.81  # m/s^2, g to three figures


class EnvironmentSettingError(CurvedswimError):
    """A friction law or potential with unusable parameters."""


def _finite(value, name, positive=False, non_negative=False) -> float:
    """A finite number, or a sweep's CasADi symbol (each of its values is checked on its own)."""
    return real_number(
        value,
        name,
        EnvironmentSettingError,
        positive=positive,
        non_negative=non_negative,
        symbolic=True,
    )


def _casadi_functions():
    import casadi as ca

    def interpolate(x, xs, ys):  # linear, the end values held beyond the table
        table = ca.interpolant("friction_table", "linear", [list(xs)], list(ys))
        return table(ca.fmin(ca.fmax(x, xs[0]), xs[-1]))

    return dict(
        pi=math.pi,
        atan=ca.atan,
        atan2=ca.atan2,
        tanh=ca.tanh,
        exp=ca.exp,
        log=ca.log,
        sqrt=ca.sqrt,
        sin=ca.sin,
        cos=ca.cos,
        sign=ca.sign,
        fabs=ca.fabs,
        fmin=ca.fmin,
        fmax=ca.fmax,
        interpolate=interpolate,
    )


def _numpy_functions():
    import numpy as np

    return dict(
        pi=math.pi,
        atan=np.arctan,
        atan2=np.arctan2,
        tanh=np.tanh,
        exp=np.exp,
        log=np.log,
        sqrt=np.sqrt,
        sin=np.sin,
        cos=np.cos,
        sign=np.sign,
        fabs=np.abs,
        fmin=np.minimum,
        fmax=np.maximum,
        interpolate=np.interp,  # linear, the end values held beyond the table, as CASADI's
    )


class _Functions:
    """The functions a law's formula may call (pi, atan, atan2, tanh, exp, log, sqrt, sin,
    cos, sign, fabs, fmin, fmax, interpolate(x, xs, ys)), by the same names in both
    namespaces, their module imported at the first use: so the registries, which the
    command line's flags are made from, import neither CasADi nor NumPy."""

    def __init__(self, functions):
        self._functions = functions

    def __getattr__(self, name):  # the first use only: then the names are attributes
        if name.startswith("_"):
            raise AttributeError(name)
        self.__dict__.update(self._functions())
        return self.__dict__[name]


CASADI = _Functions(_casadi_functions)  # SX, MX, DM and floats: integrators, the theory at a point
NUMPY = _Functions(_numpy_functions)  # arrays: the theory's means over a period


@dataclass(frozen=True)
class Parameter:
    """One number of a law: its Scenario field and flag (``tau_c`` is ``--tau-c``), its SI
    unit in plain text (``kg m^2/s^2``), its default, a few words of help, its symbol in
    mathtext for figures, whether a sweep may vary it, and the sign it must have."""

    name: str
    unit: str
    default: float
    help: str
    symbol: str
    sweepable: bool = True
    positive: bool = False
    non_negative: bool = False

    @property
    def unit_mathtext(self) -> str:
        """The unit for a figure: powers as mathtext superscripts (``kg m$^2$/s$^2$``)."""
        return re.sub(r"\^(-?\d+)", r"$^\1$", self.unit)

    def checked(self, value):
        """``value`` as a finite float of the right sign (or a sweep's CasADi symbol), else
        EnvironmentSettingError naming the parameter."""
        return _finite(value, self.name, positive=self.positive, non_negative=self.non_negative)


class Registry(Mapping):
    """The kinds of one axis by name, filled by registration: a read-only mapping name ->
    class, in the order registered.  An unknown name is an EnvironmentSettingError naming
    the choices; ``check(kind, registry)`` refuses a malformed kind at registration."""

    def __init__(self, noun: str, check):
        self.noun, self._check, self._kinds = noun, check, {}

    def register(self, kind):
        """Add ``kind`` under ``kind.name`` (a class decorator: returns ``kind``); TypeError
        if the name is taken or the class does not describe itself fully."""
        name = getattr(kind, "name", None)
        if not isinstance(name, str) or not re.fullmatch(r"[a-z][a-z0-9_]*", name):
            raise TypeError(f"a {self.noun} needs a name of lower-case letters, digits and _")
        if name in self._kinds:
            raise TypeError(f"the {self.noun} {name!r} is registered already")
        self._check(kind, self)
        self._kinds[name] = kind
        return kind

    def unregister(self, name: str):
        """Remove the kind ``name`` (one a test or a plugin registered)."""
        self[name]  # an unknown name: the one-line error
        del self._kinds[name]

    def __getitem__(self, name):
        try:
            return self._kinds[name]
        except (KeyError, TypeError):  # TypeError: an unhashable value given as a name
            raise EnvironmentSettingError(
                f"the {self.noun} must be one of {', '.join(self._kinds)}, not {name!r}"
            ) from None

    def __contains__(self, name) -> bool:
        return isinstance(name, str) and name in self._kinds

    def get(self, name, default=None):
        return self._kinds.get(name, default) if name in self else default

    def __iter__(self):
        return iter(tuple(self._kinds))

    def __len__(self) -> int:
        return len(self._kinds)

    def __repr__(self) -> str:
        return f"Registry({self.noun!r}: {', '.join(self._kinds)})"


THETA_G = Parameter("theta_g", "rad", PAPER_THETA_G, "tilt of the equator", r"$\theta_g$")
GRAVITY_PARAMETERS = (THETA_G,)  # the Scenario's numbers of the well, whatever its law
_GRAVITY_PARAMETER_NAMES = frozenset(p.name for p in GRAVITY_PARAMETERS)
THETA_G_RANGE = (0.0, math.pi / 2)  # rad: the tilt of the axis from the vertical (GravityWell)


def environment_parameters() -> dict:
    """name -> :class:`Parameter` of every registered friction law's parameters (in the
    order registered, each once) and of the gravity well (theta_g): the Scenario's
    environment numbers, their flags, units and whether a sweep may vary them."""
    found = {p.name: p for law in FRICTION_LAWS.values() for p in law.parameters}
    return {**found, **{p.name: p for p in GRAVITY_PARAMETERS}}


class FrictionLaw:
    """A torque law tau(phi_dot) (kg m^2/s^2, phi_dot in rad/s); laws add with ``+``.

    A law is a frozen dataclass whose fields are its parameters.  A registered one
    (:func:`register_friction_law`) also says, as class attributes:

    - ``name``: the ``--friction`` choice (lower case);
    - ``parameters``: a :class:`Parameter` per field, same names in the same order (a name
      two laws share, such as tau_c, is one Parameter: one unit, one default);
    - ``formula_text``: the torque in plain text, for ``--help``;
    - ``words``: the law for a figure, ``{tau_c}`` standing for "tau_C = value unit";
    - ``sharp``: True where the torque jumps at phi_dot = 0 (stick-slip); ``split`` then
      gives its Coulomb torque (the default: its ``tau_c``, nothing left);
    - ``smoothed_form``: for a sharp law, the name of the registered smooth law an optimiser
      solves in its place (coulomb: smooth), made from the same parameters (``smoothed``);
      None: it has none, and ``optimize`` refuses it;
    - ``takes_viscous``: True if a nonzero ``eta`` adds -eta phi_dot to it;
    - ``coulomb``: True if its ``tau_c`` is a Coulomb torque, sharp or smoothed (the paper's
      tau_C of the averaged theory's closed forms; ``coulomb_torque`` reads it);

    and writes its torque once, ``formula(phi_dot, ops)``, with the functions of ``ops``
    (:data:`CASADI` or :data:`NUMPY`: ``ops.atan``, ``ops.sign``, ``ops.fabs``, ...).
    """

    name: ClassVar[str | None] = None  # not a --friction choice (a table, a sum)
    parameters: ClassVar[tuple] = ()
    formula_text: ClassVar[str] = ""
    words: ClassVar[str] = ""
    sharp: ClassVar[bool] = False
    takes_viscous: ClassVar[bool] = False
    coulomb: ClassVar[bool] = False
    smoothed_form: ClassVar[str | None] = None

    def __post_init__(self):
        for parameter in self.parameters:
            value = parameter.checked(getattr(self, parameter.name))
            object.__setattr__(self, parameter.name, value)

    def formula(self, phi_dot, ops):
        """The torque (kg m^2/s^2) at phi_dot (rad/s), with the functions of ``ops``."""
        raise NotImplementedError

    def torque(self, phi_dot):
        """The torque on a CasADi expression (SX, MX, DM) or a float, kg m^2/s^2."""
        return self.formula(phi_dot, CASADI)

    def numpy(self, phi_dot) -> "numpy.ndarray":
        """The torque on an array of phi_dot (rad/s), same shape, kg m^2/s^2."""
        import numpy as np

        phi_dot = np.asarray(phi_dot, dtype=float)
        torque = self.formula(phi_dot, NUMPY)
        if not isinstance(torque, np.ndarray) or torque.shape != phi_dot.shape:
            torque = np.broadcast_to(np.asarray(torque, dtype=float), phi_dot.shape).copy()
        return torque

    def split(self) -> tuple:
        """(tau_c, rest): the total torque of the sharp Coulomb parts (kg m^2/s^2) and the
        smooth rest of the law (None if nothing is left)."""
        return (self.tau_c, None) if self.sharp else (0.0, self)

    def coulomb_torque(self) -> float:
        """tau_C of its Coulomb parts, sharp or smoothed (kg m^2/s^2; 0 for a law without)."""
        return float(self.tau_c) if self.coulomb else 0.0

    def smoothed(self, values: dict):
        """The law as an optimiser (which needs a differentiable torque) solves it: itself if
        smooth, else its ``smoothed_form`` with this law's parameters and, for those this one
        lacks (v_s), ``values`` (name -> number); None for a sharp law that names none."""
        if not self.sharp:
            return self
        if self.smoothed_form is None:
            return None
        own = {p.name: getattr(self, p.name) for p in self.parameters}
        return FRICTION_LAWS[self.smoothed_form].from_values({**values, **own})

    def figure_words(self, number) -> list:
        """The law for a figure, one entry per part of a sum; ``number`` writes a value."""
        if not self.words:
            return [f"friction {type(self).__name__}"]
        return [
            self.words.format(
                **{
                    p.name: f"{p.symbol} = {number(getattr(self, p.name))} {p.unit_mathtext}"
                    for p in self.parameters
                }
            )
        ]

    @classmethod
    def from_values(cls, values: dict):
        """The law with its parameters taken from ``values`` (name -> number or CasADi
        symbol; a missing one takes its default)."""
        return cls(**{p.name: values.get(p.name, p.default) for p in cls.parameters})

    def __add__(self, other):
        return FrictionSum((self, other))


def _check_friction_law(law, registry):
    """Refuse (TypeError) a friction law that does not describe itself fully."""
    what = f"the friction law {law.name!r}"
    if not (isinstance(law, type) and issubclass(law, FrictionLaw)):
        raise TypeError(f"{what} must subclass FrictionLaw")
    if not dataclasses.is_dataclass(law):
        raise TypeError(f"{what} must be a frozen dataclass whose fields are its parameters")
    fields = tuple(field.name for field in dataclasses.fields(law))
    if not all(isinstance(p, Parameter) for p in law.parameters):
        raise TypeError(f"{what}: every entry of parameters must be a Parameter")
    if fields != tuple(p.name for p in law.parameters):
        raise TypeError(f"{what}: its fields {fields} must be its parameters' names, in order")
    if law.formula is FrictionLaw.formula:
        raise TypeError(f"{what} must write its torque in formula(phi_dot, ops)")
    if not (law.formula_text and law.words):
        raise TypeError(f"{what} needs formula_text (for --help) and words (for figures)")
    known = environment_parameters()
    for parameter in law.parameters:
        if not parameter.name.isidentifier() or parameter.name in _GRAVITY_PARAMETER_NAMES:
            raise TypeError(f"{what}: {parameter.name!r} cannot name a friction parameter")
        if known.get(parameter.name, parameter) != parameter:
            raise TypeError(
                f"{what}: {parameter.name} differs from the registered laws' {parameter.name} "
                "(one name, one unit and default: use the same Parameter)"
            )
        parameter.checked(parameter.default)


FRICTION_LAWS = Registry("friction", _check_friction_law)
register_friction_law = FRICTION_LAWS.register

TAU_C = Parameter(
    "tau_c", "kg m^2/s^2", PAPER_TAU_C, "Coulomb torque", r"$\tau_C$", non_negative=True
)
V_S = Parameter(
    "v_s", "rad/s", PAPER_V_S, "smoothing speed of the atan law", r"$v_s$", positive=True
)
ETA = Parameter("eta", "kg m^2/s", 0.0, "viscous coefficient", r"$\eta$", non_negative=True)


@register_friction_law
@dataclass(frozen=True)
class SmoothCoulomb(FrictionLaw):
    """The paper's smoothed Coulomb law -tau_c (2/pi) atan(phi_dot / v_s); v_s in rad/s."""

    tau_c: float
    v_s: float = PAPER_V_S

    name = "smooth"
    parameters = (TAU_C, V_S)
    formula_text = "-tau_C (2/pi) atan(phi_dot/v_s)"
    words = "smoothed Coulomb friction {tau_c} ({v_s})"
    takes_viscous = True
    coulomb = True

    def formula(self, phi_dot, ops):
        return -self.tau_c * (2 / ops.pi) * ops.atan(phi_dot / self.v_s)


@register_friction_law
@dataclass(frozen=True)
class Coulomb(FrictionLaw):
    """Sharp Coulomb friction -tau_c sgn(phi_dot) (tau_c in kg m^2/s^2)."""

    tau_c: float

    name = "coulomb"
    parameters = (TAU_C,)
    formula_text = "-tau_C sgn(phi_dot), sharp, with stick-slip events"
    words = "Coulomb friction (stick-slip) {tau_c}"
    sharp = True
    takes_viscous = True
    coulomb = True
    smoothed_form = "smooth"

    def formula(self, phi_dot, ops):
        return -self.tau_c * ops.sign(phi_dot)


@register_friction_law
@dataclass(frozen=True)
class Viscous(FrictionLaw):
    """Viscous friction -eta phi_dot; eta in kg m^2/s."""

    eta: float

    name = "viscous"
    parameters = (ETA,)
    formula_text = "-eta phi_dot"
    words = "viscous friction {eta}"

    def formula(self, phi_dot, ops):
        return -self.eta * phi_dot


@register_friction_law
@dataclass(frozen=True)
class NoFriction(FrictionLaw):
    """No friction: the environment of ``--friction none`` has no friction law at all."""

    name = "none"
    formula_text = "no friction"
    words = "no friction"

    def formula(self, phi_dot, ops):
        return 0.0 * phi_dot

    @classmethod
    def from_values(cls, values: dict):
        return None  # Environment(None, ...): no friction term in the compiled steps


@dataclass(frozen=True)
class Tabulated(FrictionLaw):
    """Friction torque measured against phi_dot, interpolated linearly; beyond the
    table the end values hold.  ``velocities`` (rad/s) strictly increasing."""

    velocities: tuple
    torques: tuple

    def __post_init__(self):
        import numpy as np

        velocities = np.asarray(self.velocities, dtype=float)
        torques = np.asarray(self.torques, dtype=float)
        if velocities.ndim != 1 or velocities.shape != torques.shape or len(velocities) < 2:
            raise EnvironmentSettingError(
                "a friction table needs two equal-length columns of at least 2 rows"
            )
        if not (np.all(np.isfinite(velocities)) and np.all(np.isfinite(torques))):
            raise EnvironmentSettingError("a friction table must hold finite numbers")
        if np.any(np.diff(velocities) <= 0):
            row = int(np.argmax(np.diff(velocities) <= 0)) + 1
            raise EnvironmentSettingError(
                f"friction table velocities must increase strictly (row {row})"
            )
        object.__setattr__(self, "velocities", tuple(velocities))
        object.__setattr__(self, "torques", tuple(torques))

    def formula(self, phi_dot, ops):
        return ops.interpolate(phi_dot, self.velocities, self.torques)

    def figure_words(self, number) -> list:
        return [f"tabulated friction ({len(self.velocities)} rows)"]


@dataclass(frozen=True)
class FrictionSum(FrictionLaw):
    """The sum of several friction laws."""

    laws: tuple

    @property
    def sharp(self):
        return any(law.sharp for law in self.laws)

    def formula(self, phi_dot, ops):
        first, *rest = self.laws
        return sum((law.formula(phi_dot, ops) for law in rest), first.formula(phi_dot, ops))

    def split(self):
        parts = [law.split() for law in self.laws]
        rest = [law for _, law in parts if law is not None]
        smooth = None if not rest else rest[0] if len(rest) == 1 else FrictionSum(tuple(rest))
        return sum(tau_c for tau_c, _ in parts), smooth

    def coulomb_torque(self) -> float:
        return sum(law.coulomb_torque() for law in self.laws)

    def smoothed(self, values: dict):
        parts = [law.smoothed(values) for law in self.laws]
        return None if any(part is None for part in parts) else FrictionSum(tuple(parts))

    def figure_words(self, number) -> list:
        return [words for law in self.laws for words in law.figure_words(number)]


def friction_from(name: str, values: dict, viscous: bool = False):
    """The friction law ``name`` (of FRICTION_LAWS; EnvironmentSettingError naming the
    choices if unknown) with its parameters from ``values`` (name -> number or CasADi
    symbol, a missing one at its default), None for ``none``; ``viscous`` adds
    -eta phi_dot (``values["eta"]``) to a law that takes it."""
    law = FRICTION_LAWS[name]
    friction = law.from_values(values)
    if viscous and law.takes_viscous:
        friction = friction + Viscous(values.get("eta", ETA.default))
    return friction


class GravityLaw:
    """A gravity law: the well's torque tau(phi) (kg m^2/s^2) of a tilt, one registered class
    (:func:`register_gravity_law`) saying, as class attributes:

    - ``name``: the ``--gravity-law`` choice;
    - ``formula_text``: the torque in plain text, for ``--help``;
    - ``words``: the well for a figure (``gravity well, full sine law``);
    - ``needs_mass_moment``: True if the torque takes the shape's mass moment (M_x, M_y);

    and writing the torque once, ``formula(well, offset, mass_moment, ops)``: ``well`` the
    :class:`GravityWell` (``tau_g``, ``gravity_sine``), ``offset`` = phi - phi_well (rad),
    ``ops`` :data:`CASADI` or :data:`NUMPY`.  It also answers what the verbs ask of a well:
    ``largest_slope`` (its largest torque per radian, for the step checks and whether there
    is a well at all; a law that takes the mass moment must write it) and ``offset_of`` with
    ``reach`` (where its torque balances a given one, for the plateaus of the theory and
    Newton's start).
    """

    name: ClassVar[str | None] = None
    formula_text: ClassVar[str] = ""
    words: ClassVar[str] = ""
    needs_mass_moment: ClassVar[bool] = False
    reach: ClassVar[float] = math.inf  # the largest |torque| / tau_g its well holds

    @classmethod
    def formula(cls, well, offset, mass_moment, ops):
        raise NotImplementedError

    @classmethod
    def largest_slope(cls, well, mass_moment, ops):
        """The largest -d tau / d phi over phi (kg m^2/s^2 per rad) at the mass moment
        ``mass_moment`` (M_x, M_y) in kg m (unused by a law that takes none): the well's
        stiffness where it is stiffest, which bounds its rate sqrt(k / I).  The default is
        tau_g, the slope at the bottom of a well of the paper's scale."""
        return well.tau_g

    @classmethod
    def offset_of(cls, ratio: float) -> float:
        """The offset phi - phi_well (rad) where the well's torque is -tau_g ``ratio``, on the
        branch through the bottom (the inverse of formula / -tau_g); NaN beyond ``reach``.
        The default is the linear well's: the ratio itself."""
        return ratio if abs(ratio) <= cls.reach else math.nan


def _check_gravity_law(law, registry):
    """Refuse (TypeError) a gravity law that does not describe itself fully."""
    if not (isinstance(law, type) and issubclass(law, GravityLaw)):
        raise TypeError(f"the gravity law {law.name!r} must subclass GravityLaw")
    if law.formula.__func__ is GravityLaw.formula.__func__:
        raise TypeError(f"the gravity law {law.name!r} must write formula(well, offset, ...)")
    if not (law.formula_text and law.words):
        raise TypeError(f"the gravity law {law.name!r} needs formula_text and words")
    if law.needs_mass_moment and law.largest_slope.__func__ is GravityLaw.largest_slope.__func__:
        raise TypeError(
            f"the gravity law {law.name!r} takes the mass moment: it must write its "
            "largest_slope(well, mass_moment, ops), the stiffness the step checks bound"
        )


GRAVITY_LAWS = Registry("gravity law", _check_gravity_law)
register_gravity_law = GRAVITY_LAWS.register


@register_gravity_law
class SmallAngleWell(GravityLaw):
    """The paper's well, linear in phi."""

    name = "small_angle"
    formula_text = "-tau_g phi"
    words = "gravity well"

    @classmethod
    def formula(cls, well, offset, mass_moment, ops):
        return -well.tau_g * offset


@register_gravity_law
class FullSineWell(GravityLaw):
    """All the mass at radius R on the tilt's great circle."""

    name = "full"
    formula_text = "-tau_g sin(phi)"
    words = "gravity well, full sine law"

    reach = 1.0

    @classmethod
    def formula(cls, well, offset, mass_moment, ops):
        return -well.tau_g * ops.sin(offset)

    @classmethod
    def offset_of(cls, ratio: float) -> float:
        return math.asin(ratio) if abs(ratio) <= cls.reach else math.nan


@register_gravity_law
class MassMomentWell(GravityLaw):
    """The well of every mass where it is, from the layout's mass moment (M_x, M_y)(s)."""

    name = "layout"
    formula_text = (
        "-g sin(theta_g) (sin(phi) M_x(s) + cos(phi) M_y(s)) from the layout's mass moment "
        "(M_x, M_y) in the body frame"
    )
    words = "gravity well of the layout's mass moment"
    needs_mass_moment = True

    reach = 1.0  # of the sine its mean well is (curvedswim.theory.well)

    @classmethod
    def formula(cls, well, offset, mass_moment, ops):
        M_x, M_y = mass_moment[0], mass_moment[1]
        return -well.gravity_sine * (ops.sin(offset) * M_x + ops.cos(offset) * M_y)

    @classmethod
    def largest_slope(cls, well, mass_moment, ops):
        # -d tau / d phi = g sin(theta_g) (cos(phi) M_x - sin(phi) M_y), at most g sin(theta_g) |M|
        M_x, M_y = mass_moment[0], mass_moment[1]
        return well.gravity_sine * ops.sqrt(M_x * M_x + M_y * M_y)

    @classmethod
    def offset_of(cls, ratio: float) -> float:
        return math.asin(ratio) if abs(ratio) <= cls.reach else math.nan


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
    a number outside the range is refused (EnvironmentSettingError), naming the tilt to give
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
            raise EnvironmentSettingError(
                f"theta_g = {self.theta_g:g} rad is outside [0, pi/2], the tilt of the sphere's "
                f"axis from the vertical: {why}"
            )
        GRAVITY_LAWS[self.law]  # an unknown law: EnvironmentSettingError naming the laws

    @property
    def needs_mass_moment(self) -> bool:
        """True for the law ``layout``: its torque takes the shape's (M_x, M_y)."""
        return GRAVITY_LAWS[self.law].needs_mass_moment

    @property
    def kind(self) -> type:
        """The law's class in GRAVITY_LAWS (what the law answers: its slope, its inverse)."""
        return GRAVITY_LAWS[self.law]

    def largest_slope(self, mass_moment=None, ops=None):
        """The well's largest torque per radian, -d tau / d phi at its stiffest phi
        (kg m^2/s^2 per rad), at the mass moment ``mass_moment`` (M_x, M_y) in kg m (numbers,
        arrays or CasADi expressions; needed by a law that ``needs_mass_moment``): tau_g for
        small_angle and full, g sin(theta_g) |M| for layout.  ``ops``: :data:`NUMPY` (the
        default) or :data:`CASADI`."""
        if self.needs_mass_moment and mass_moment is None:
            raise EnvironmentSettingError(
                f"the gravity law {self.law} needs the mass moment (M_x, M_y) of the shape"
            )
        return self.kind.largest_slope(self, mass_moment, NUMPY if ops is None else ops)

    @property
    def _sin_theta_g(self):
        """sin(theta_g) (an SX expression for a sweep's symbolic theta_g)."""
        return (CASADI.sin if is_symbolic(self.theta_g) else math.sin)(self.theta_g)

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
        (and only used by) a law that ``needs_mass_moment`` (layout)."""
        return self._formula(phi, mass_moment, CASADI)

    def numpy(self, phi, mass_moment=None) -> "numpy.ndarray":
        """The torque on an array of phi (rad), kg m^2/s^2; ``mass_moment`` as in ``torque``
        (arrays of the same shape as phi, or numbers)."""
        import numpy as np

        phi = np.asarray(phi, dtype=float)
        torque = self._formula(phi, mass_moment, NUMPY)
        if not isinstance(torque, np.ndarray) or torque.shape != phi.shape:
            torque = np.broadcast_to(np.asarray(torque, dtype=float), phi.shape).copy()
        return torque

    def _formula(self, phi, mass_moment, ops):
        law = GRAVITY_LAWS[self.law]
        centred = (
            isinstance(self.phi_well, (int, float)) and self.phi_well == 0
        )  # the default: phi as it is
        offset = phi if centred else phi - self.phi_well
        if law.needs_mass_moment and mass_moment is None:
            raise EnvironmentSettingError(
                f"the gravity law {self.law} needs the mass moment (M_x, M_y) of the shape"
            )
        return law.formula(self, offset, mass_moment, ops)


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
    if well is None or surface is None or surface.paper_well or well.needs_mass_moment:
        return []
    if isinstance(well.theta_g, (int, float)) and well.theta_g == 0:
        return []
    return [
        f"the {well.law} well takes every mass at R = {surface.radius:g} m from the axis; on a "
        "surface of revolution the masses sit elsewhere: --gravity-law layout derives the well "
        "from where they are"
    ]
