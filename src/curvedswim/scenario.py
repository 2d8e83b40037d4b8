"""The settings of one run, with the paper's defaults (docs/conventions.md), and the gait and
environment they describe.

``curvedswim simulate`` and ``curvedswim sweep`` read their flags into a
:class:`Scenario`; a sweep varies one of its numbers.  The field names are the
flags' (``--tau-c`` is ``tau_c``).

>>> scenario = Scenario()
>>> scenario.tau_c, scenario.phase_offset_deg, scenario.method
(0.0034, 90.0, 'euler')
>>> scenario.replace(tau_c=0.01).tau_c
0.01
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from .environment import Coulomb, Environment, EnvironmentError, GravityWell, SmoothCoulomb, Viscous
from .gaits import PAPER_AMPLITUDE, PAPER_PERIOD

__all__ = ["GAITS", "FRICTIONS", "Scenario", "SWEEPABLE", "SWEEPABLE_GAIT"]

GAITS = ("sinusoid", "null", "strokes")  # and file:PATH
FRICTIONS = ("smooth", "coulomb", "viscous", "none")
SWEEPABLE_GAIT = ("phase_offset_deg", "period", "amplitude_h", "amplitude_v", "centre_v")
SWEEPABLE = ("tau_c", "v_s", "eta", "theta_g", "phi0", "L0") + SWEEPABLE_GAIT


@dataclass(frozen=True)
class Scenario:
    """One run: the gait, the environment, the integrator and the initial state.

    Units: degrees for phase_offset_deg, rad for amplitudes and angles, s for
    times, kg m^2/s^2 for tau_c, rad/s for v_s, kg m^2/s for eta and L0.
    The period and amplitudes of the paper's gait are assumptions (docs/conventions.md,
    "The paper's parameters and the defaults"); the gaits and their flags are in docs/gaits.md.
    """

    gait: str = "sinusoid"  # sinusoid | null | strokes | file:PATH
    phase_offset_deg: float = 90.0  # phi_d of the sinusoid; 0 is the null gait
    period: float = PAPER_PERIOD
    amplitude_h: float = PAPER_AMPLITUDE
    amplitude_v: float = PAPER_AMPLITUDE
    centre_v: float = PAPER_AMPLITUDE
    friction: str = "smooth"  # smooth | coulomb | viscous | none
    tau_c: float = 3.4e-3
    v_s: float = 0.01
    eta: float = 0.0  # added to the Coulomb laws when positive
    theta_g: float = 1.2e-4
    gravity_law: str = "small_angle"  # small_angle | full
    method: str = "euler"
    dt: float = 3.1e-4
    t_end: float = 1000.0
    rtol: float = 1e-10  # of the adaptive method
    atol: float = 1e-13
    phi0: float = 0.0
    L0: float = 0.0

    @classmethod
    def from_options(cls, options) -> "Scenario":
        """The fields found on an argparse namespace (flags of the same names)."""
        return cls(**{field.name: getattr(options, field.name) for field in dataclasses.fields(cls)
                      if hasattr(options, field.name)})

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
            kind = (f"the staggered sinusoid of {layout.name} ({len(layout.shape)} shape variables: "
                    f"{', '.join(v.name for v in layout.shape)}; --amplitude-h sets every amplitude)"
                    if self.gait == "sinusoid" else f"the {self.gait} gait")
            raise gaits.GaitError(f"{flags} {'does' if len(ignored) == 1 else 'do'} not apply to {kind}")
        if self.gait.startswith("file:"):
            gait = gaits.load_gait(self.gait[len("file:"):], layout)
        elif self.is_sinusoid and len(layout.shape) != 2:
            gait = self._staggered_sinusoid(layout)
        elif self.is_sinusoid:
            gait = gaits.paper_gait(layout, phase_offset=self.phase_offset, period=self.period,
                                    horizontal_amplitude=self.amplitude_h, vertical_amplitude=self.amplitude_v,
                                    vertical_centre=self.centre_v)
        elif self.gait == "strokes":
            gait = gaits.square_strokes(names=tuple(v.name for v in layout.shape), durations=self.period / 4,
                                        centre=(0.0, self.centre_v), half_width=(self.amplitude_h, self.amplitude_v))
        else:
            raise gaits.GaitError(f"the gait must be sinusoid, null, strokes or file:PATH, not {self.gait!r}")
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
            raise GaitError(f"only the sinusoid's parameters can be swept; {', '.join(sorted(gait_symbols))} "
                            f"of the gait {self.gait!r} cannot")
        value = {name: symbols.get(name, getattr(self, name)) for name in SWEEPABLE_GAIT}
        phase_offset = 0.0 if self.gait == "null" else value["phase_offset_deg"] * (math.pi / 180)
        gait = paper_gait(layout, phase_offset, value["period"], horizontal_amplitude=value["amplitude_h"],
                          vertical_amplitude=value["amplitude_v"], vertical_centre=value["centre_v"])
        return gait.casadi(t)  # in the swept symbol; build_gait checks each value's numeric gait

    def build_environment(self, numeric, symbols: dict | None = None) -> Environment:
        """Friction and the gravity well for the model ``numeric`` (its mass and radius);
        ``symbols`` replaces fields by CasADi symbols (a sweep)."""
        value = {name: (symbols or {}).get(name, getattr(self, name)) for name in ("tau_c", "v_s", "eta", "theta_g")}
        if self.friction not in FRICTIONS:
            raise EnvironmentError(f"the friction must be one of {', '.join(FRICTIONS)}, not {self.friction!r}")
        friction = {
            "smooth": lambda: SmoothCoulomb(value["tau_c"], value["v_s"]),
            "coulomb": lambda: Coulomb(value["tau_c"]),
            "viscous": lambda: Viscous(value["eta"]),
            "none": lambda: None,
        }[self.friction]()
        if self.friction in ("smooth", "coulomb") and (symbols and "eta" in symbols or self.eta):
            friction = friction + Viscous(value["eta"])
        potential = GravityWell(value["theta_g"], numeric.total_mass, numeric.radius, law=self.gravity_law)
        return Environment(friction, potential)
