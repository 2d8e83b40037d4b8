"""One object per robot: its layout, symbolic model, numeric model and how it moves.

``Swimmer.from_layout(name | path | Layout)`` gives the swimmer of a layout.  Its
``motion`` decides which of two implementations of one protocol it is:

* :class:`PlanarSwimmer` (``motion = "rotation_z"``): the body turns by phi about the
  surface's symmetry axis; :class:`~curvedswim.model.symbolic.ShapeDynamics` and
  :class:`~curvedswim.model.numeric.NumericModel`; friction and a gravity well act on it.
* :class:`FreeSwimmer` (``motion = "so3"``): a free body turning in SO(3) with no
  external torque; :class:`~curvedswim.model.symbolic.SO3Dynamics` and
  :class:`~curvedswim.dynamics.so3.SO3Model`.

Both answer ``symbolic``, ``numeric``, ``summary()`` (what ``derive --json`` prints),
``describe()`` (its plain text), ``latex()`` and ``simulate(gait, scenario)``, so
nothing outside a swimmer asks which motion it has.  The models are built when first
asked for (SymPy work only for what needs it), and a swimmer is kept per layout
content, so building the same layout twice derives it once.  Across processes,
:mod:`curvedswim.store.model_cache` keeps what ``summary()``, ``describe()`` and ``latex()`` return
and the CasADi functions of a rotation_z layout's numeric model, keyed by the layout's
content: a second command on the same layout does not derive it with SymPy.

>>> swimmer = Swimmer.from_layout("paper2022")
>>> swimmer.motion, swimmer.names
('rotation_z', ('theta_h', 'theta_v'))
>>> swimmer.symbolic.alpha
2*R**2*m_h*theta_h
>>> Swimmer.from_layout("paper2022") is swimmer
True
"""

from __future__ import annotations

import copy
import importlib
import json
import math
from functools import cached_property
from pathlib import Path

from .model.layout import load_layout
from .model.layout_schema import Layout
from .errors import CurvedswimError

__all__ = ["FreeSwimmer", "PlanarSwimmer", "Swimmer", "SwimmerError"]

_SWIMMERS: dict = {}  # (class, layout content hash, source) -> Swimmer: one derivation per layout


class SwimmerError(CurvedswimError):
    """A request a swimmer of this kind cannot carry out (e.g. friction on a free swimmer)."""


class Swimmer:
    """A robot built from a layout; see the module docstring for the protocol.

    Parameters
    ----------
    layout : Layout
        The validated layout (``load_layout``).

    Use :meth:`from_layout`, which picks the implementation for the layout's motion.
    """

    motion = ""
    symbolic_model = ("", "")  # (module, class) of the SymPy model, imported when first needed
    numeric_model = ("", "")  # (module, class) of the CasADi model built from it
    derivation = ""  # the module of curvedswim.model.derivations that writes its generated files

    def __init__(self, layout: Layout):
        self.layout = layout

    @cached_property
    def symbolic(self):
        """The SymPy model of the layout (derived on first use)."""
        module, name = self.symbolic_model
        return getattr(importlib.import_module(module), name)(self.layout)

    @cached_property
    def numeric(self):
        """The CasADi functions of the symbolic model, parameters substituted (from the model
        cache where it holds them).
        """
        stored = self._stored_numeric()
        if stored is not None:
            try:
                return self._numeric_from(stored)
            except (ValueError, TypeError, RuntimeError) as problem:  # CasADi refused the stream
                import warnings

                warnings.warn(
                    f"the cached numeric model of {self.name} cannot be read ({problem}): derived "
                    "again",
                    RuntimeWarning,
                    stacklevel=2,
                )
        return self._derive_numeric()

    def _derive_numeric(self):
        module, name = self.numeric_model
        return getattr(importlib.import_module(module), name)(self.symbolic)

    def _stored_numeric(self):
        """The model cache's ``numeric`` (see _numeric_entry), or None: derive it."""
        return None

    def _numeric_entry(self):
        """What the model cache keeps of the numeric model (JSON-able), or None: not kept."""
        return None

    @cached_property
    def _cached(self):
        """The model cache's entry of this layout (curvedswim.store.model_cache), filled here when
        missing; None when the cache is off.
        """
        from .store import model_cache

        if not model_cache.enabled() or not self.layout.content_hash:
            return None
        from .model.source import source_digest

        code = source_digest()
        entry = model_cache.load(self.layout, self.motion, code=code)
        if entry is None:
            entry = {
                "summary": self._derive_summary(),
                "describe": self._derive_describe(),
                "latex": self._derive_latex(),
                "numeric": self._numeric_entry(),
            }
            entry = json.loads(json.dumps(entry))  # what a later process reads back, to the letter
            model_cache.store(self.layout, self.motion, entry, code=code)
        return entry

    def summary(self) -> dict:
        """What ``derive --json`` prints (see the subclass's ``_derive_summary``).

        Returns
        -------
        dict
            JSON-able: the layout's name, motion and shape variables, then the derived
            quantities as SymPy-parsable strings and the parameters (SI); a fresh copy.
        """
        entry = self._cached
        return copy.deepcopy(entry["summary"]) if entry is not None else self._derive_summary()

    def describe(self) -> str:
        """The derived model as plain text (see the subclass's ``_derive_describe``).

        Returns
        -------
        str
            The equations and the parameter values (SI), one per line.
        """
        entry = self._cached
        return entry["describe"] if entry is not None else self._derive_describe()

    def latex(self) -> str:
        """The equations as a LaTeX fragment (see the subclass's ``_derive_latex``).

        Returns
        -------
        str
            An align environment, with the parameter values (SI) as a closing comment.
        """
        entry = self._cached
        return entry["latex"] if entry is not None else self._derive_latex()

    @classmethod
    def from_layout(cls, source: str | Path | Layout) -> "Swimmer":
        """The swimmer of a shipped layout name, a layout file path or a Layout.

        Parameters
        ----------
        source : str, Path or Layout
            A shipped name (``"paper2022"``), a path to a ``.toml`` layout file, or a Layout.

        Returns
        -------
        Swimmer
            A :class:`PlanarSwimmer` or a :class:`FreeSwimmer`, shared by every call for
            the same layout content.
        """
        if isinstance(source, Swimmer):
            return source
        layout = source if isinstance(source, Layout) else load_layout(source)
        kind = {"rotation_z": PlanarSwimmer, "so3": FreeSwimmer}[layout.motion]
        key = (kind, layout.content_hash or id(layout), layout.source)
        if key not in _SWIMMERS:
            _SWIMMERS[key] = kind(layout)
        return _SWIMMERS[key]

    @property
    def name(self) -> str:
        """The layout's name."""
        return self.layout.name

    @property
    def names(self) -> tuple:
        """The shape variables' names, in the layout's order."""
        return tuple(variable.name for variable in self.layout.shape)

    def __repr__(self) -> str:
        """The class, the layout's name and where it was read from."""
        return f"{type(self).__name__}({self.layout.name!r}, source={self.layout.source!r})"

    def write_generated(self, out=None) -> list:
        """Write the layout's generated files (see :mod:`curvedswim.model.derivations`) into
        ``out``, or for a shipped layout in a source checkout into its generated/ folder; returns
        the paths.

        Parameters
        ----------
        out : str or Path, optional
            The folder to write into (made if missing).

        Returns
        -------
        list of Path
        """
        from .model.derivations import checkout_generated
        from .files import write_generated

        shipped = self.layout.shipped_name is not None
        out = out if out is not None else checkout_generated() if shipped else None
        if out is None:
            raise SwimmerError(
                f"give --out DIR to choose where the files of {self.name} go"
                + (
                    " (this installation has no source checkout with a generated/ folder)"
                    if shipped
                    else ""
                )
            )
        module = importlib.import_module(f"curvedswim.model.derivations.{self.derivation}")
        return write_generated(module.derive, [self.layout], out)

    def turning_model(self, what: str):
        """The numeric model of a body turning about z, for ``what`` (e.g. "optimize"), which
        only such a body has; SwimmerError for a free swimmer.

        Parameters
        ----------
        what : str
            The command or study that needs it, named in the error.

        Returns
        -------
        NumericModel
            The CasADi model (inertia_zz(s), connection(s), phi_dot(s, s_dot, L)).
        """
        raise SwimmerError(
            f"{what} works on rotation_z layouts; {self.name} is a free (so3) layout"
        )

    def theory(self, gait, scenario):
        """The averaged theory of ``gait`` in the scenario's environment (rotation_z layouts).

        Parameters
        ----------
        gait : Gait
            A gait of this layout's shape variables.
        scenario : Scenario
            Its friction and gravity settings.

        Returns
        -------
        Theory
            SwimmerError instead for a free (so3) swimmer.
        """
        raise SwimmerError(
            f"the averaged theory is for rotation_z layouts; {self.name} is a free (so3) layout"
        )

    def steady(self, gait, scenario, **options):
        """The periodic orbit of ``gait`` in the scenario's environment (rotation_z layouts).

        Parameters
        ----------
        gait : Gait
            A gait of this layout's shape variables.
        scenario : Scenario
            Its friction, gravity and integrator settings.
        **options
            Passed to :func:`curvedswim.orbits.steady.periodic_orbit`.

        Returns
        -------
        PeriodicOrbit
            SwimmerError instead for a free (so3) swimmer.
        """
        raise SwimmerError(
            f"steady states are for rotation_z layouts; {self.name} is a free (so3) layout"
        )

    def _header(self) -> dict:
        """The keys every ``derive --json`` summary starts with."""
        layout = self.layout
        return {
            "layout": layout.name,
            "source": layout.source,
            "motion": layout.motion,
            "surface": {"kind": layout.surface.kind, "radius": layout.surface.radius},
            "shape": list(self.names),
            "limits": {v.name: [v.min, v.max] for v in layout.shape},
        }


def _well_strings(model, text) -> dict | None:
    """The tilt well of the gravity law "layout" (:class:`~curvedswim.model.symbolic.LayoutWell`) as
    ``text`` gives each expression: M_x, M_y (kg m) and U (J, in phi, theta_g and g); None when
    a body with a mass has no centre.
    """
    from .model.layout_schema import LayoutError

    try:
        M_x, M_y = model.well.mass_moment
    except LayoutError:
        return None
    return {"M_x": text(M_x), "M_y": text(M_y), "U": text(model.well.potential)}


def _well_problem(model) -> str:
    """Why the layout gives no tilt well (the LayoutError's problem)."""
    from .model.layout_schema import LayoutError

    try:
        model.well.mass_moment
    except LayoutError as problem:
        return problem.problem
    return ""


class PlanarSwimmer(Swimmer):
    """A body turning by phi about +z (``motion = "rotation_z"``)."""

    motion = "rotation_z"
    symbolic_model = ("curvedswim.model.symbolic", "ShapeDynamics")
    numeric_model = ("curvedswim.model.numeric", "NumericModel")
    derivation = "shape_dynamics"

    def _derive_summary(self) -> dict:
        """What ``derive --json`` prints: symbolic results as SymPy-parsable strings, with the
        parameters substituted at the top level and kept under ``symbolic``.
        """
        model = self.symbolic
        shape = list(self.names)
        n = len(shape)
        pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]

        def strings(text):
            return {
                "inertia": text(model.inertia_zz),
                "connection": {name: text(A_j) for name, A_j in zip(shape, model.connection)},
                "local_connection": {
                    name: text(w_j) for name, w_j in zip(shape, model.local_connection)
                },
                "alpha": None if model.alpha is None else text(model.alpha),
                "curvature": text(model.curvature[0, 1]) if n == 2 else None,
                "curvature_form": {
                    f"{shape[i]},{shape[j]}": text(model.curvature[i, j]) for i, j in pairs
                },
                "total_mass": text(model.total_mass),
                "well": _well_strings(model, text),
            }

        summary = self._header()
        summary.update(strings(lambda expr: str(model.evaluate(expr))))
        summary["parameters"] = {symbol.name: value for symbol, value in model.parameters.items()}
        summary["symbolic"] = strings(str)
        return summary

    def _derive_describe(self) -> str:
        """The derived model as plain text: I, A, alpha, the curvature and the parameters."""
        import sympy as sp

        model, layout = self.symbolic, self.layout
        shape = ", ".join(self.names)
        lines = [
            f"{layout.name}: {layout.surface.noun}, R = {layout.surface.radius} m, shape ({shape})",
            f"  I({shape}) = {sp.sstr(model.inertia_zz)}",
        ]
        lines += [f"  A_{s_j} = {A_j}" for s_j, A_j in zip(model.shape, model.connection)]
        lines.append(
            f"  alpha = {model.alpha}"
            if model.alpha is not None
            else "  alpha: none (A is not exact)"
        )
        n = len(model.shape)
        if n == 2:
            lines.append(f"  F = {model.height_function}")
        else:
            lines += [
                f"  F_{model.shape[i]},{model.shape[j]} = {model.curvature[i, j]}"
                for i in range(n)
                for j in range(i + 1, n)
            ]
        well = _well_strings(model, sp.sstr)
        if well is None:
            lines.append(f"  tilt well (gravity law layout): none, {_well_problem(model)}")
        else:
            lines.append(
                f"  tilt well (gravity law layout): M_x = {well['M_x']}, M_y = {well['M_y']}, "
                f"U = {well['U']}"
            )
        values = ", ".join(f"{symbol} = {value:g}" for symbol, value in model.parameters.items())
        lines.append(f"  parameters (SI): {values}")
        return "\n".join(lines)

    def _derive_latex(self) -> str:
        """The equations as a LaTeX align fragment, then the tilt well of the gravity law
        "layout" (M_x, M_y and U) as a second one when the layout gives it.
        """
        import sympy as sp

        from .model.codegen import latex_equations

        text = latex_equations(self.symbolic, "curvedswim derive --latex")
        well = _well_strings(self.symbolic, sp.latex)
        if well is None:
            return (
                text + f"% tilt well (gravity law layout): none, {_well_problem(self.symbolic)}\n"
            )
        rows = [
            rf"M_x &= {well['M_x']}",
            rf"M_y &= {well['M_y']}",
            rf"U(\phi) &= {well['U']}",
        ]
        return (
            text
            + "% the tilt well of the gravity law layout: the mass moment (kg m) and U (J)\n"
            + "\n".join([r"\begin{align}", " \\\\\n".join(rows), r"\end{align}"])
            + "\n"
        )

    def _numeric_entry(self) -> dict:
        from .store.model_cache import serialized
        from .model.numeric import FUNCTIONS

        numeric = self._derive_numeric()  # not self.numeric, which reads the entry being made
        return {
            "functions": serialized(
                getattr(numeric, name) for name in FUNCTIONS if getattr(numeric, name) is not None
            ),
            "names": list(numeric.names),
            "total_mass": numeric.total_mass,
            "radius": numeric.radius,
            "mass_moment_problem": numeric.mass_moment_problem,  # why there is none, or None
        }

    def _stored_numeric(self):
        entry = self._cached
        return None if entry is None else entry["numeric"]

    def _numeric_from(self, stored: dict):
        from .store.model_cache import functions
        from .model.numeric import NumericModel

        return NumericModel.from_functions(
            self.layout,
            functions(stored["functions"]),
            stored["names"],
            stored["total_mass"],
            stored["radius"],
            derive=lambda: self.symbolic,
            mass_moment_problem=stored.get("mass_moment_problem"),
        )

    def environment(self, scenario):
        """The scenario's friction and gravity well on this body.

        Parameters
        ----------
        scenario : Scenario
            Its friction law, gravity law and their parameters (SI).

        Returns
        -------
        Environment
            The friction and gravity torques about z of this body's numeric model.
        """
        return scenario.build_environment(self.numeric)

    def turning_model(self, what: str):
        """The numeric model of this body, which turns about z.

        Parameters
        ----------
        what : str
            The command or study that needs it (unused: every rotation_z body has one).

        Returns
        -------
        NumericModel
            The CasADi model (inertia_zz(s), connection(s), phi_dot(s, s_dot, L)).
        """
        return self.numeric

    def theory(self, gait, scenario):
        """The averaged (rotating-wave) :class:`~curvedswim.theory.Theory` of ``gait`` in the
        scenario's environment.

        Parameters
        ----------
        gait : Gait
            A gait of this layout's shape variables.
        scenario : Scenario
            Its friction and gravity settings.

        Returns
        -------
        Theory
            phi_ss (rad), the geometric phase and the assumptions they rest on.
        """
        from .theory.averaged import Theory

        return Theory(self.numeric, gait, self.environment(scenario))

    def steady(self, gait, scenario, **options):
        """The steady state of ``gait`` as a periodic orbit
        (:func:`curvedswim.orbits.steady.periodic_orbit`), in the scenario's environment with its
        fixed-step method (rk4 unless euler) and dt; ``options`` go to periodic_orbit.

        Parameters
        ----------
        gait : Gait
            A gait of this layout's shape variables.
        scenario : Scenario
            Its friction, gravity, method and dt (s).
        **options
            Passed to :func:`curvedswim.orbits.steady.periodic_orbit`.

        Returns
        -------
        PeriodicOrbit
            phi_ss, L_ss, the drift per cycle without a well, the Floquet multipliers.
        """
        from .dynamics.schemes import fixed_step_method
        from .orbits.steady import periodic_orbit

        method = fixed_step_method(scenario.method)
        return periodic_orbit(
            self, gait, self.environment(scenario), method=method, dt=scenario.dt, **options
        )

    def simulate(self, gait, scenario):
        """Integrate phi and L for ``gait`` under the scenario's environment and integrator.

        Parameters
        ----------
        gait : Gait
            A gait of this layout's shape variables.
        scenario : Scenario
            The environment, the integrator (method, dt, rtol, atol), t_end and (phi0, L0).

        Returns
        -------
        Trajectory
            The samples; ``steady_state()`` gives phi_ss and L_ss.
        """
        from .dynamics.simulate import simulate

        return simulate(
            self.numeric,
            gait,
            self.environment(scenario),
            scenario.t_end,
            scenario.dt,
            scenario.method,
            phi0=scenario.phi0,
            L0=scenario.L0,
            rtol=scenario.rtol,
            atol=scenario.atol,
        )


class FreeSwimmer(Swimmer):
    """A free body turning in SO(3) with no external torque (``motion = "so3"``)."""

    motion = "so3"
    symbolic_model = ("curvedswim.model.symbolic", "SO3Dynamics")
    numeric_model = ("curvedswim.dynamics.so3", "SO3Model")
    derivation = "so3_dynamics"

    def _derive_summary(self) -> dict:
        """What ``derive --json`` prints for a free layout: the locked inertia tensor, the
        momentum map and, where the z axis decouples, the local connection about z; the full
        curvature (with its bracket term) as numbers at the centre of the shape box.
        """
        import numpy as np

        model, numeric, layout = self.symbolic, self.numeric, self.layout
        evaluate, shape = model.evaluate, list(self.names)
        centre = (layout.lower + layout.upper) / 2
        curvature = np.asarray(numeric.numbers("curvature", centre))  # (3, pairs)
        summary = self._header()
        summary.update(
            {
                "inertia": [
                    [str(evaluate(model.locked_inertia[a, b])) for b in range(3)] for a in range(3)
                ],
                "momentum_map": {
                    name: [str(evaluate(model.momentum_map[a, j])) for a in range(3)]
                    for j, name in enumerate(shape)
                },
                "connection": (
                    {
                        name: str(evaluate(model.local_connection[2, j]))
                        for j, name in enumerate(shape)
                    }
                    if model.decoupled_z
                    else None
                ),
                "curvature": None,
                "curvature_at_centre": {
                    "s": centre.tolist(),
                    "pairs": {
                        f"{shape[i]},{shape[j]}": curvature[:, k].tolist()
                        for k, (i, j) in enumerate(numeric.pairs)
                    },
                },
                "decoupled_z": bool(model.decoupled_z),
                "parameters": {symbol.name: value for symbol, value in model.parameters.items()},
            }
        )
        return summary

    def _derive_describe(self) -> str:
        """The locked inertia tensor and the curvature at the box centre, as plain text."""
        summary, layout = self._derive_summary(), self.layout
        lines = [
            f"{layout.name}: free rotation in SO(3) on a {layout.surface.kind} of radius R = "
            f"{layout.surface.radius} m, shape ({', '.join(summary['shape'])})"
        ]
        lines += [
            f"  I_{axis}* = [{', '.join(row)}]" for axis, row in zip("xyz", summary["inertia"])
        ]
        lines += [
            f"  F_{pair} at the box centre = ({', '.join(f'{v:.6g}' for v in vector)}) rad per "
            "unit area"
            for pair, vector in summary["curvature_at_centre"]["pairs"].items()
        ]
        return "\n".join(lines)

    def _derive_latex(self) -> str:
        """The SO(3) model's LaTeX fragment (the locked inertia, the momentum map, the
        connection).
        """
        from .model.derivations.so3_dynamics import derive

        return "".join(derive(self.layout).values())

    def simulate(self, gait, scenario):
        """Integrate R(t) on SO(3) from rest (L_s = 0) for whole cycles of ``gait``.

        Parameters
        ----------
        gait : Gait
            A gait of this layout's shape variables.
        scenario : Scenario
            t_end (run as the whole cycles it holds, at least one), the method (euler or
            rk4: Lie-group schemes) and dt.  A free swimmer feels no friction or gravity.

        Returns
        -------
        SO3Trajectory
            With ``warnings``: what of the scenario was not used or was rounded.
        """
        from .dynamics.so3 import SO3METHODS, simulate_so3

        if scenario.method not in SO3METHODS:
            raise SwimmerError(
                f"so3 layouts are integrated with {' or '.join(SO3METHODS)} (Lie-group schemes), "
                f"not {scenario.method}"
            )
        cycles = max(1, math.floor(scenario.t_end / gait.period + 1e-9))  # every t = kT a sample
        warnings = [
            "a free swimmer: no friction or gravity (those flags are for rotation_z layouts)"
        ]
        if not math.isclose(cycles * gait.period, scenario.t_end, rel_tol=1e-9):
            warnings.append(
                f"t_end {scenario.t_end:g} s is run as {cycles} whole cycles "
                f"({cycles * gait.period:g} s)"
            )
        run = simulate_so3(
            self.numeric, gait, cycles * gait.period, scenario.dt, method=scenario.method
        )
        run.warnings = warnings
        return run
