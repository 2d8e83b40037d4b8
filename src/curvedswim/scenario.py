"""The settings of one run, the one home of the defaults, and the gait and environment they
describe.

The paper's parameters are written here once (PAPER_*); every verb of the command line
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
import math
from dataclasses import dataclass, field

__all__ = [
    "FLAG_GROUPS",
    "FRICTIONS",
    "GAITS",
    "PAPER_AMPLITUDE",
    "PAPER_EULER_STEP",
    "PAPER_PERIOD",
    "PAPER_TAU_C",
    "PAPER_THETA_G",
    "PAPER_V_S",
    "Scenario",
    "SWEEPABLE",
    "SWEEPABLE_GAIT",
]

# The paper's parameters (SI units).  The gait's period and amplitudes are assumptions: the
# paper does not state them (docs/conventions.md, "The paper's parameters and the defaults").
PAPER_PERIOD = 10.73  # s, T of the sinusoidal gait
PAPER_AMPLITUDE = 0.35  # rad, amplitudes of theta_h and theta_v and the centre of theta_v
PAPER_TAU_C = 3.4e-3  # kg m^2/s^2, the Coulomb torque of Fig. 4a
PAPER_V_S = 0.01  # rad/s, the smoothing speed of the atan law
PAPER_THETA_G = 1.2e-4  # rad, the tilt of the equator
PAPER_EULER_STEP = 3.1e-4  # s, the paper's forward-Euler step
DEFAULT_STEP = {
    "rk4": 0.01,
    "euler": PAPER_EULER_STEP,
    "rk6": 0.1,  # ~7e-10 rad at 1000 s of the paper's run (benchmarks/simulation_speed.py)
    "adaptive": 0.01,
}  # s; adaptive: the output grid

GAITS = ("sinusoid", "null", "strokes")  # and file:PATH
FRICTIONS = ("smooth", "coulomb", "viscous", "none")
METHODS = ("euler", "rk4", "rk6", "adaptive")
SWEEPABLE_GAIT = ("phase_offset_deg", "period", "amplitude_h", "amplitude_v", "centre_v")
SWEEPABLE = ("tau_c", "v_s", "eta", "theta_g", "phi0", "L0") + SWEEPABLE_GAIT
# The groups of flags a verb can take: a verb takes only the groups it uses.
FLAG_GROUPS = ("gait", "environment", "integrator", "tolerances", "duration", "start")


def _setting(default, group: str, help: str, **flag):
    """A Scenario field: its default, the group of flags it belongs to and its flag's help
    (``{default}`` in the help is replaced by the default); ``flag`` adds argparse keywords
    such as choices."""
    return field(default=default, metadata={"group": group, "help": help, **flag})


@dataclass(frozen=True)
class Scenario:
    """One run: the gait, the environment, the integrator and the initial state.

    Units: degrees for phase_offset_deg, rad for amplitudes and angles, s for
    times, kg m^2/s^2 for tau_c, rad/s for v_s, kg m^2/s for eta and L0.
    The gaits and their flags are described in docs/gaits.md.

    Parameters
    ----------
    gait : str
        ``sinusoid``, ``null``, ``strokes`` or ``file:PATH`` (a gait TOML or a CSV of commands).
    dt : float or None
        The fixed step (s); None takes the method's default (RK4 0.01 s, Euler 3.1e-4 s).
    (the other fields: see their flags' help, ``curvedswim simulate --help``)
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
    friction: str = _setting(
        "smooth",
        "environment",
        "smooth: -tau_C (2/pi) atan(phi_dot/v_s); coulomb: "
        "sharp, with stick-slip events (default {default})",
        choices=FRICTIONS,
    )
    tau_c: float = _setting(
        PAPER_TAU_C, "environment", "Coulomb torque, kg m^2/s^2 (default {default})"
    )
    v_s: float = _setting(
        PAPER_V_S, "environment", "smoothing speed of the atan law, rad/s (default {default})"
    )
    eta: float = _setting(
        0.0, "environment", "viscous coefficient, kg m^2/s (added to Coulomb laws)"
    )
    theta_g: float = _setting(
        PAPER_THETA_G, "environment", "tilt of the equator, rad (default {default})"
    )
    gravity_law: str = _setting(
        "small_angle",
        "environment",
        "the well's torque: -tau_g phi (small_angle) or -tau_g sin(phi) (full), tau_g = m_s g R "
        "sin(theta_g), or layout: -g sin(theta_g) (sin(phi) M_x(s) + cos(phi) M_y(s)) from the "
        "layout's mass moment (M_x, M_y) in the body frame (default {default})",
        choices=("small_angle", "full", "layout"),
    )
    method: str = _setting(
        "rk4",
        "integrator",
        "integrator (default {default}); euler without --dt is the "
        "paper's h = 3.1e-4 s; adaptive is CVODES with --rtol/--atol",
        choices=METHODS,
    )
    dt: float | None = _setting(
        None, "integrator", "fixed step, s (default 0.01 for rk4, 0.1 for rk6, 3.1e-4 for euler)"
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

    def __post_init__(self):
        if self.dt is None:  # the method's own default step
            object.__setattr__(self, "dt", DEFAULT_STEP.get(self.method, DEFAULT_STEP["rk4"]))

    @classmethod
    def from_options(cls, options) -> "Scenario":
        """The fields found on an argparse namespace (flags of the same names)."""
        return cls(
            **{
                field.name: getattr(options, field.name)
                for field in dataclasses.fields(cls)
                if hasattr(options, field.name)
            }
        )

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
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    @property
    def is_sinusoid(self) -> bool:
        return self.gait in ("sinusoid", "null")

    @property
    def phase_offset(self) -> float:
        """phi_d in rad (0 for the null gait)."""
        return 0.0 if self.gait == "null" else math.radians(self.phase_offset_deg)

    def ignored_gait_fields(self, layout) -> list:
        """The gait fields set away from their defaults that the gait on ``layout`` does not use:
        a file gait uses none of them, the null gait no phase offset, the strokes no phase
        offset, and the staggered sinusoid of a layout with other than two shape variables
        uses amplitude_h for every variable and neither amplitude_v nor centre_v."""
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
        """The gait on ``layout``, checked against its limits (GaitError if not, and where a
        gait field is set that this gait does not use)."""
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
        its range with amplitude_h, or 80 % of the half-range where that is smaller."""
        from .gaits import Sinusoid

        half = (layout.upper - layout.lower) / 2
        amplitude = [min(self.amplitude_h, 0.8 * h) for h in half]
        phases = [j * self.phase_offset for j in range(len(layout.shape))]
        return Sinusoid(layout, self.period, amplitude, (layout.lower + layout.upper) / 2, phases)

    def gait_casadi(self, layout, t, symbols: dict):
        """(s, s_dot, s_ddot) at CasADi time t with some fields replaced by CasADi symbols
        (a sweep).  Only the sinusoid's fields can be symbols."""
        from .gaits import GaitError, paper_gait

        gait_symbols = set(symbols) & set(SWEEPABLE_GAIT)
        if not gait_symbols:
            return self.build_gait(layout).casadi(t)
        if not self.is_sinusoid:
            raise GaitError(
                f"only the sinusoid's parameters can be swept; {', '.join(sorted(gait_symbols))} "
                f"of the gait {self.gait!r} cannot"
            )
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
        """The Environment (friction and the gravity well) for the model ``numeric`` (its mass
        and radius); ``symbols`` replaces fields by CasADi symbols (a sweep)."""
        from .dynamics.environment import (
            Coulomb,
            Environment,
            EnvironmentError,
            GravityWell,
            SmoothCoulomb,
            Viscous,
        )

        value = {
            name: (symbols or {}).get(name, getattr(self, name))
            for name in ("tau_c", "v_s", "eta", "theta_g")
        }
        if self.friction not in FRICTIONS:
            raise EnvironmentError(
                f"the friction must be one of {', '.join(FRICTIONS)}, not {self.friction!r}"
            )
        friction = {
            "smooth": lambda: SmoothCoulomb(value["tau_c"], value["v_s"]),
            "coulomb": lambda: Coulomb(value["tau_c"]),
            "viscous": lambda: Viscous(value["eta"]),
            "none": lambda: None,
        }[self.friction]()
        if self.friction in ("smooth", "coulomb") and (symbols and "eta" in symbols or self.eta):
            friction = friction + Viscous(value["eta"])
        potential = GravityWell(
            value["theta_g"], numeric.total_mass, numeric.radius, law=self.gravity_law
        )
        if potential.needs_mass_moment:
            if not hasattr(numeric, "require_mass_moment"):
                raise EnvironmentError(
                    "the gravity law layout is derived for rotation_z layouts only"
                )
            numeric.require_mass_moment()  # a body with a mass and no centre: LayoutError
        return Environment(friction, potential)
