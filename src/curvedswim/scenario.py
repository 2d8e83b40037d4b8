"""The settings of one run, the one home of the defaults, and the gait and environment they
describe.

The defaults are the paper's parameters (:mod:`curvedswim.paper`); every verb of the command line
reads its flags into a :class:`Scenario`, whose fields the flags are made from
(``--tau-c`` is ``tau_c``; each field's metadata holds its help, its unit and the group
of flags it belongs to), and a sweep varies one of its numbers.  Every verb integrates
with RK4 and dt = 0.01 s by default; ``--method euler`` without ``--dt`` is the paper's
forward Euler with h = 3.1e-4 s.

>>> scenario = Scenario()
>>> scenario.tau_c, scenario.phase_offset_deg, scenario.method, scenario.dt
(0.0034, 90.0, 'rk4', 0.01)
>>> Scenario(method="euler").dt
0.00031
>>> scenario.replace(tau_c=0.01).tau_c
0.01
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from .dynamics.schemes import DEFAULT_SCHEME, SCHEMES, fixed_step_schemes, scheme
from .dynamics.environment import (
    ETA,
    FRICTION_LAWS,
    GRAVITY_LAWS,
    EnvironmentSettingError,
    environment_parameters,
)
from .paper import (
    PAPER_AMPLITUDE,
    PAPER_PERIOD,
    SWEEPABLE_GAIT,
)

__all__ = [
    "FLAG_GROUPS",
    "FRICTIONS",
    "GAITS",
    "Scenario",
    "SWEEPABLE",
    "later_law_parameters",
    "parameter_help",
]


GAITS = ("sinusoid", "null", "strokes")  # and file:PATH
FRICTIONS = FRICTION_LAWS  # the --friction choices: a live view of the registered laws
# The groups of flags a verb can take: a verb takes only the groups it uses.
FLAG_GROUPS = ("gait", "environment", "integrator", "tolerances", "duration", "start")


def _setting(default, group: str, help: str, **flag):
    """A Scenario field: its default, the group of flags it belongs to and its flag's help
    (``{default}`` in the help is replaced by the default); ``flag`` adds argparse keywords
    such as choices.
    """
    return field(default=default, metadata={"group": group, "help": help, **flag})


class _Names(Sequence):
    """A tuple of names read afresh at each use (``in``, ``join``, ``+``), so that a law
    registered after this module was imported is among them.
    """

    def __init__(self, read):
        self._read = read

    def __getitem__(self, index):
        return self._read()[index]

    def __len__(self) -> int:
        return len(self._read())

    def __add__(self, other) -> tuple:
        return self._read() + tuple(other)

    def __radd__(self, other) -> tuple:
        return tuple(other) + self._read()

    def __eq__(self, other) -> bool:
        return isinstance(other, (tuple, _Names)) and self._read() == tuple(other)

    __hash__ = None

    def __repr__(self) -> str:
        return repr(self._read())


# What a sweep may vary: the laws' sweepable parameters (tau_c, v_s, eta, theta_g, and those of
# any law registered later), the start, and the sinusoid's numbers.
SWEEPABLE = _Names(
    lambda: (
        tuple(name for name, p in environment_parameters().items() if p.sweepable)
        + ("phi0", "L0")
        + SWEEPABLE_GAIT
    )
)


def _friction_help(default) -> str:
    """--friction's help, from the registered laws."""
    laws = "; ".join(f"{name}: {law.formula_text}" for name, law in FRICTION_LAWS.items())
    return f"the friction torque of phi_dot (rad/s): {laws} (default {default})"


def _gravity_help(default) -> str:
    """--gravity-law's help, from the registered laws."""
    laws = "; ".join(f"{name}: {law.formula_text}" for name, law in GRAVITY_LAWS.items())
    return f"the well's torque, tau_g = m_s g R sin(theta_g): {laws} (default {default})"


def _parameter_help(parameter):
    """The help of an environment parameter's flag: its words, unit, laws and default."""

    def text(default=parameter.default) -> str:
        laws = [name for name, law in FRICTION_LAWS.items() if parameter in law.parameters]
        added = [name for name, law in FRICTION_LAWS.items() if law.takes_viscous]
        parts = [f"of {', '.join(laws)}"] if laws else []
        if parameter is ETA and added:
            parts.append(f"added to {', '.join(added)}")
        which = f" ({'; '.join(parts)})" if parts else ""
        return f"{parameter.help}, {parameter.unit}{which}, default {default:g}"

    return text


def parameter_help(parameter) -> str:
    """The help of an environment parameter's flag (``--tau-c``), from the registry."""
    return _parameter_help(parameter)()


def _environment_setting(parameter):
    """The Scenario field of an environment parameter (the registry's default, unit, help)."""
    return _setting(
        parameter.default, "environment", _parameter_help(parameter), unit=parameter.unit
    )


def _with_environment_parameters(cls):
    """Give ``cls`` (before it is made a dataclass) a field per registered environment
    parameter (:func:`curvedswim.dynamics.environment.environment_parameters`: the friction
    laws' and the well's), after ``friction`` and in the order registered.
    """
    annotations = {}
    for name, kind in cls.__dict__.get("__annotations__", {}).items():
        annotations[name] = kind
        if name == "friction":
            for parameter in environment_parameters().values():
                annotations[parameter.name] = "float"
                setattr(cls, parameter.name, _environment_setting(parameter))
    cls.__annotations__ = annotations
    return cls


@dataclass(frozen=True)
@_with_environment_parameters
class Scenario:
    """One run: the gait, the environment, the integrator and the initial state.

    Units: degrees for phase_offset_deg, rad for amplitudes and angles, s for
    times, kg m^2/s for L0; the environment's numbers (tau_c, v_s, eta, theta_g, one field
    each) are made from the registered laws, whose parameters hold their units
    (``environment_parameters()``).  A law registered after this class was made keeps its
    parameters in ``law_parameters`` ((name, value) pairs, sorted), read and replaced by name
    as the fields are: ``scenario.replace(eta2=0.1).eta2``.
    The gaits and their flags are described in docs/gaits.md.

    Each field is also a flag of the command line (``--tau-c`` is ``tau_c``; its help:
    ``curvedswim simulate --help``).

    Parameters
    ----------
    gait : str
        ``sinusoid``, ``null``, ``strokes`` or ``file:PATH`` (a gait TOML or a CSV of commands).
    phase_offset_deg : float
        The sinusoid's phase offset phi_d (degrees; 0 is the null gait).
    period : float
        The gait's period T (s).
    amplitude_h : float
        The amplitude of theta_h (rad); with other than two shape variables, of every one.
    amplitude_v : float
        The amplitude of theta_v (rad).
    centre_v : float
        The centre of theta_v (rad).
    friction : str
        The friction law's registered name (``smooth``, ``coulomb``, ...).
    tau_c : float
        The Coulomb torque (kg m^2/s^2).
    v_s : float
        The smoothing speed of the atan law (rad/s).
    eta : float
        The viscous coefficient (kg m^2/s), added to the laws that take one.
    theta_g : float
        The tilt of the equator (rad), which makes the gravity well.
    gravity_law : str
        The gravity well's registered law (``small_angle``, ...).
    method : str
        The integration scheme's registered name (``rk4``, ``euler``, ``adaptive``, ...).
    dt : float or None
        The fixed step (s); None takes the method's default (RK4 0.01 s, Euler 3.1e-4 s).
    t_end : float
        The end of a run (s), from t = 0.
    rtol, atol : float
        The relative and absolute (rad, kg m^2/s) tolerances of the adaptive method.
    phi0 : float
        phi(0), the body's heading at t = 0 (rad).
    L0 : float
        L(0), the angular momentum about z at t = 0 (kg m^2/s).
    law_parameters : tuple
        (name, value) pairs of the parameters of laws registered after this class was made
        (their units: ``environment_parameters()``); also taken by name (``eta2=0.1``).
    """

    gait: str = _setting(
        "sinusoid",
        "gait",
        "sinusoid | null | strokes | file:PATH (a gait TOML or a CSV of commands; docs/gaits.md)",
    )
    phase_offset_deg: float = _setting(
        90.0,
        "gait",
        "phase offset phi_d of the sinusoidal gait, degrees "
        "(default {default}; 0 is the null gait)",
    )
    period: float = _setting(PAPER_PERIOD, "gait", "gait period T, s (default {default})")
    amplitude_h: float = _setting(
        PAPER_AMPLITUDE,
        "gait",
        "amplitude of theta_h, rad (default {default}); "
        "with other than two shape variables, of every variable",
    )
    amplitude_v: float = _setting(
        PAPER_AMPLITUDE, "gait", "amplitude of theta_v, rad (default {default})"
    )
    centre_v: float = _setting(
        PAPER_AMPLITUDE, "gait", "centre of theta_v, rad (default {default})"
    )
    # the registered laws' parameters (tau_c, v_s, eta, theta_g) follow friction as fields
    friction: str = _setting("smooth", "environment", _friction_help, choices=FRICTION_LAWS)
    gravity_law: str = _setting("small_angle", "environment", _gravity_help, choices=GRAVITY_LAWS)
    method: str = _setting(
        DEFAULT_SCHEME,
        "integrator",
        "integrator (default {default}): "
        + "; ".join(f"{name}: {known.description}" for name, known in SCHEMES.items()),
        choices=SCHEMES.keys(),  # a live view: a scheme registered later is a choice too
    )
    dt: float | None = _setting(
        None,
        "integrator",
        "fixed step, s (default "
        + ", ".join(f"{scheme(name).default_dt:g} for {name}" for name in fixed_step_schemes())
        + ")",
    )
    t_end: float = _setting(1000.0, "duration", "s (default {default})")
    rtol: float = _setting(
        1e-10, "tolerances", "relative tolerance of adaptive (default {default})"
    )
    atol: float = _setting(
        1e-13, "tolerances", "absolute tolerance of adaptive (default {default})"
    )
    phi0: float = _setting(0.0, "start", "phi(0), rad")
    L0: float = _setting(0.0, "start", "L(0), kg m^2/s")
    law_parameters: tuple = field(default=(), metadata={"group": None})

    def __post_init__(self):
        """Check the laws' names and take the method's own step when dt is None."""
        FRICTION_LAWS[self.friction]  # an unknown law: EnvironmentSettingError naming the laws
        GRAVITY_LAWS[self.gravity_law]
        beyond = later_law_parameters()
        for name, _ in self.law_parameters:
            if name not in beyond:
                raise EnvironmentSettingError(
                    f"{name!r} is not a parameter of a registered friction law"
                )
        chosen = scheme(self.method)  # an unknown method is refused here, with or without dt
        if self.dt is None:  # the method's own default step
            object.__setattr__(self, "dt", chosen.default_dt)

    @classmethod
    def from_options(cls, options) -> "Scenario":
        """The scenario of a command line's flags.

        Parameters
        ----------
        options : argparse.Namespace
            The parsed flags: each attribute named as a field (or as a parameter of a law
            registered after this class was made) is taken, in that field's unit; the
            others keep their defaults.

        Returns
        -------
        Scenario
            The scenario those flags describe.
        """
        names = [setting.name for setting in dataclasses.fields(cls)] + list(later_law_parameters())
        return cls(**{name: getattr(options, name) for name in names if hasattr(options, name)})

    def run(self, swimmer):
        """Simulate this scenario on ``swimmer`` (a Swimmer, or a layout name, path or Layout).

        Parameters
        ----------
        swimmer : Swimmer, str, Path or Layout
            The robot; a name, path or Layout is made a Swimmer with ``Swimmer.from_layout``.

        Returns
        -------
        Trajectory or SO3Trajectory
            The run from t = 0 to t_end with this scenario's gait, environment and integrator;
            ``steady_state()`` gives phi_ss and L_ss of a body turning about z.
        """
        from .swimmer import Swimmer

        swimmer = Swimmer.from_layout(swimmer)
        return swimmer.simulate(self.build_gait(swimmer.layout), self)

    def replace(self, **changes) -> "Scenario":
        """A copy of this scenario with some fields changed.

        Parameters
        ----------
        **changes
            Field name -> new value (in the field's unit), a later law's parameters too.

        Returns
        -------
        Scenario
            A new scenario (this one, frozen, is left as it was).
        """
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        """The fields by name, so that ``Scenario(**scenario.as_dict())`` is the same scenario.

        Returns
        -------
        dict
            Field name -> value (in the field's unit); a later law's parameters
            (``law_parameters``) as fields too.
        """
        values = dataclasses.asdict(self)
        values.update(values.pop("law_parameters"))
        return values

    def __getattr__(self, name):
        """A parameter of a law registered after this class was made: its value, or its
        default (only called for names that are not fields).
        """
        beyond = later_law_parameters()
        if name in beyond:
            return dict(self.__dict__.get("law_parameters", ())).get(name, beyond[name].default)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @property
    def friction_law(self):
        """The class of the friction law (of FRICTION_LAWS) this scenario names."""
        return FRICTION_LAWS[self.friction]

    @property
    def sharp_friction(self) -> bool:
        """True if the friction law has a sharp Coulomb part (stick-slip events)."""
        return self.friction_law.sharp

    @property
    def is_sinusoid(self) -> bool:
        """True if the gait is the sinusoid or the null gait (the one with sweepable numbers)."""
        return self.gait in ("sinusoid", "null")

    def check_gait_parameters(self, names, error, verb: str = "swept") -> None:
        """Refuse the gait parameters among ``names`` unless the gait is the sinusoid (or null).

        No other gait has them.

        Parameters
        ----------
        names : iterable of str
            Field names; those of SWEEPABLE_GAIT among them are checked, in their order.
        error : type
            The exception class to raise (it takes one message).
        verb : str, optional
            What was asked of them ("swept", "followed"), for the message.

        Returns
        -------
        None

        Raises
        ------
        error
            A gait parameter named while the gait is not the sinusoid.
        """
        gait_names = [name for name in names if name in SWEEPABLE_GAIT]
        if gait_names and not self.is_sinusoid:
            raise error(
                f"only the sinusoid's parameters can be {verb}; {', '.join(gait_names)} "
                f"of the gait {self.gait!r} cannot"
            )

    @property
    def phase_offset(self) -> float:
        """phi_d in rad (0 for the null gait)."""
        return 0.0 if self.gait == "null" else math.radians(self.phase_offset_deg)

    def ignored_gait_fields(self, layout) -> list:
        """The gait fields set away from their defaults that the gait on ``layout`` does not use.

        A file gait uses none of them, the null gait no phase offset, the strokes no phase
        offset, and the staggered sinusoid of a layout with other than two shape variables
        uses amplitude_h for every variable and neither amplitude_v nor centre_v.

        Parameters
        ----------
        layout : Layout
            The layout the gait would drive (its number of shape variables matters).

        Returns
        -------
        list of str
            The names of those fields, in SWEEPABLE_GAIT's order; empty if none.
        """
        if self.gait.startswith("file:"):
            unused = SWEEPABLE_GAIT
        elif self.gait in ("null", "strokes"):
            unused = ("phase_offset_deg",)
        elif len(layout.shape) != 2:
            unused = ("amplitude_v", "centre_v")
        else:
            unused = ()
        default = Scenario()
        return [name for name in unused if getattr(self, name) != getattr(default, name)]

    def build_gait(self, layout):
        """The gait this scenario names, on a layout, checked against its limits.

        Parameters
        ----------
        layout : Layout
            The layout whose shape variables (rad or m) the gait drives.

        Returns
        -------
        Gait
            A Sinusoid (sinusoid, null; staggered with other than two shape variables),
            Strokes, or the gait of a file; s(t) in the shape variables' units, t in s.

        Raises
        ------
        GaitError
            The gait leaves the layout's box, names other shape variables, or a gait field
            is set that this gait does not use.
        """
        from . import gaits

        ignored = self.ignored_gait_fields(layout)
        if ignored:
            flags = ", ".join(f"--{name.replace('_', '-')}" for name in ignored)
            kind = (
                f"the staggered sinusoid of {layout.name} ({len(layout.shape)} shape variables: "
                f"{', '.join(v.name for v in layout.shape)}; --amplitude-h sets every amplitude)"
                if self.gait == "sinusoid"
                else f"the {self.gait} gait"
            )
            raise gaits.GaitError(
                f"{flags} {'does' if len(ignored) == 1 else 'do'} not apply to {kind}"
            )
        if self.gait.startswith("file:"):
            gait = gaits.load_gait(self.gait[len("file:") :], layout)
        elif self.is_sinusoid and len(layout.shape) != 2:
            gait = self._staggered_sinusoid(layout)
        elif self.is_sinusoid:
            gait = gaits.paper_gait(
                layout,
                phase_offset=self.phase_offset,
                period=self.period,
                horizontal_amplitude=self.amplitude_h,
                vertical_amplitude=self.amplitude_v,
                vertical_centre=self.centre_v,
            )
        elif self.gait == "strokes":
            gait = gaits.square_strokes(
                names=tuple(v.name for v in layout.shape),
                durations=self.period / 4,
                centre=(0.0, self.centre_v),
                half_width=(self.amplitude_h, self.amplitude_v),
            )
        else:
            raise gaits.GaitError(
                f"the gait must be sinusoid, null, strokes or file:PATH, not {self.gait!r}"
            )
        gait.check_limits(layout)
        return gait

    def _staggered_sinusoid(self, layout):
        """For n != 2 shape variables: s_j = centre_j + a_j sin(w t + j phi_d), each centred in
        its range with amplitude_h, or 80 % of the half-range where that is smaller.
        """
        from .gaits import Sinusoid

        half = (layout.upper - layout.lower) / 2
        amplitude = [min(self.amplitude_h, 0.8 * h) for h in half]
        phases = [j * self.phase_offset for j in range(len(layout.shape))]
        return Sinusoid(layout, self.period, amplitude, (layout.lower + layout.upper) / 2, phases)

    def gait_casadi(self, layout, t, symbols: dict):
        """The gait's shape, velocity and acceleration with some fields as CasADi symbols.

        Only the sinusoid's fields can be symbols (a sweep).

        Parameters
        ----------
        layout : Layout
            The layout whose shape variables the gait drives.
        t : casadi.SX or float
            The time (s).
        symbols : dict
            Field name -> CasADi symbol that replaces its value.

        Returns
        -------
        tuple of casadi.SX
            (s, s_dot, s_ddot), each of shape (n, 1) for n shape variables (their units, per
            s and per s^2).
        """
        from .gaits import GaitError, paper_gait

        gait_symbols = set(symbols) & set(SWEEPABLE_GAIT)
        if not gait_symbols:
            return self.build_gait(layout).casadi(t)
        self.check_gait_parameters(sorted(gait_symbols), GaitError)
        value = {name: symbols.get(name, getattr(self, name)) for name in SWEEPABLE_GAIT}
        phase_offset = 0.0 if self.gait == "null" else value["phase_offset_deg"] * (math.pi / 180)
        gait = paper_gait(
            layout,
            phase_offset,
            value["period"],
            horizontal_amplitude=value["amplitude_h"],
            vertical_amplitude=value["amplitude_v"],
            vertical_centre=value["centre_v"],
        )
        return gait.casadi(t)  # in the swept symbol; build_gait checks each value's numeric gait

    def build_environment(self, numeric, symbols: dict | None = None):
        """The Environment (friction and the gravity well) this scenario names, for one model.

        Parameters
        ----------
        numeric : NumericModel
            The model; its total mass (kg) and radius (m) set the well's depth.
        symbols : dict, optional
            Field name -> CasADi symbol that replaces its value (a sweep).

        Returns
        -------
        Environment
            Its friction torque (kg m^2/s^2) of phi_dot (rad/s) and the gravity well's torque
            of phi (rad).

        Raises
        ------
        EnvironmentSettingError
            The gravity law needs a rotation_z layout.
        """
        from .dynamics.environment import Environment, GravityWell, friction_from

        symbols = symbols or {}
        value = {name: symbols.get(name, getattr(self, name)) for name in environment_parameters()}
        friction = friction_from(self.friction, value, viscous="eta" in symbols or self.eta != 0)
        potential = GravityWell(
            value["theta_g"], numeric.total_mass, numeric.radius, law=self.gravity_law
        )
        if potential.needs_mass_moment:
            if not hasattr(numeric, "require_mass_moment"):
                raise EnvironmentSettingError(
                    f"the gravity law {self.gravity_law} is derived for rotation_z layouts only"
                )
            numeric.require_mass_moment()  # a body with a mass and no centre: LayoutError
        return Environment(friction, potential)


_FIELD_NAMES = frozenset(setting.name for setting in dataclasses.fields(Scenario))


def later_law_parameters() -> dict:
    """Name -> Parameter of the laws registered after Scenario was made (not its fields)."""
    return {
        name: parameter
        for name, parameter in environment_parameters().items()
        if name not in _FIELD_NAMES
    }


def _taking_law_parameters(init):
    """Scenario's __init__, which also takes a later law's parameters by name (``eta2=``)
    into ``law_parameters``; any other unknown name is still a TypeError.
    """

    @functools.wraps(init)
    def __init__(self, *args, law_parameters=(), **values):
        beyond = later_law_parameters()
        extra = dict(law_parameters)
        extra.update({name: values.pop(name) for name in list(values) if name in beyond})
        init(self, *args, law_parameters=tuple(sorted(extra.items())), **values)

    return __init__


Scenario.__init__ = _taking_law_parameters(Scenario.__init__)
