"""The parser of layout files: one TOML table into a
:class:`~curvedswim.model.layout_schema.Layout`, raising a
:class:`~curvedswim.model.layout_schema.LayoutError` on the first problem (see docs/layouts.md).

:func:`curvedswim.model.layout.load_layout` uses it: ``Parser.parsed()`` parses and checks every key
and expression (load_layout then runs :func:`~curvedswim.model.layout_box.check_on_surface`), and
``outline()`` builds the layout of a text checked before without SymPy, whose SymPy fields
``parsed()`` gives when first used.  SymPy is imported where an expression is parsed.

Names are compared as Python's parser sees them: it reads the identifiers of an expression in
NFKC form (a fullwidth ``ｍ_h`` is ``m_h``), so every declared name is kept in that form, and two
declared names that read alike are refused, naming both.  Names, the description and every key
quoted in a message are free of control and format characters: a name that holds one is
refused, showing it as an escape, and a message shows such characters escaped, never raw.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import unicodedata
from functools import cache
from typing import TYPE_CHECKING

import numpy as np

from .layout_schema import (
    BODY_KEYS,
    FUNCTION_NAMES,
    MAX_POINT_MASSES,
    MAX_SHAPE_VARIABLES,
    MOTIONS,
    MOTOR_KEYS,
    RADIUS_NAME,
    SHAPE_KEYS,
    SURFACES,
    TOP_KEYS,
    Layout,
    LayoutError,
    PointMass,
    RigidBody,
    ShapeVariable,
    Surface,
    mass_keys,
    surface_keys,
)

if TYPE_CHECKING:
    import sympy as sp

__all__ = ["Parser", "callable_functions", "functions", "printable"]

# Characters a description may hold that are control characters (Unicode category Cc).
DESCRIPTION_CONTROLS = "\n\t"
COORDINATE_HINT = "a coordinate may use the shape variables, the parameters and R"


def printable(text: str) -> str:
    """TEXT with every character that is not printable (control and format characters, line
    breaks) written as its escape, so that a message about a file shows it and cannot drive the
    terminal."""
    return "".join(c if c.isprintable() else ascii(c)[1:-1] for c in text)


def _shown(value, limit: int = 60) -> str:
    """repr(VALUE) for a message, cut short (a TOML value can be a long or deep array)."""
    from .expressions import shorten

    try:
        return shorten(repr(value), limit)
    except RecursionError:
        return f"a {type(value).__name__} nested too deeply"


def _unprintable(text: str, allowed: str = "") -> str | None:
    """The first control or format character of TEXT (Unicode category Cc or Cf) that is not in
    ALLOWED, or None."""
    for character in text:
        if unicodedata.category(character) in ("Cc", "Cf") and character not in allowed:
            return character
    return None


@cache
def functions() -> dict:
    """name -> the SymPy function (or constant) of FUNCTION_NAMES (SymPy imported here); Abs,
    sign, Min and Max differentiate as real functions (:mod:`curvedswim.model.real_functions`)."""
    import sympy as sp

    from .real_functions import REAL_FUNCTIONS

    return {name: REAL_FUNCTIONS.get(name) or getattr(sp, name) for name in FUNCTION_NAMES}


@cache
def callable_functions() -> dict:
    """The functions an expression may call (FUNCTIONS without the constants)."""
    from .expressions import CONSTANTS

    return {name: function for name, function in functions().items() if name not in CONSTANTS}


class Parser:
    """Turns one parsed TOML table into a Layout, raising on the first problem."""

    def __init__(self, table: dict, source: str):
        self.table, self.source = table, source
        self.item_names = {}  # NFKC name -> key, of masses and bodies, which must be unique
        self.symbol_names = {}  # NFKC name -> key, of parameters, shape variables, coordinate

    def fail(self, key: str, problem: str):
        raise LayoutError(self.source, printable(key), printable(problem))

    # -- small checks --------------------------------------------------------

    def check_keys(self, table: dict, allowed: tuple, where: str):
        for key in table:
            if key not in allowed:
                close = difflib.get_close_matches(key, allowed, n=1)
                hint = f" (did you mean '{close[0]}'?)" if close else ""
                self.fail(f"{where}{key}", f"unknown key{hint}; allowed here: {', '.join(allowed)}")

    def number(self, value, key: str, positive=False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, f"must be a number, not {_shown(value)}")
        if not math.isfinite(value):
            self.fail(key, f"must be finite, not {value!r}")
        if positive and value <= 0:
            self.fail(key, f"must be positive, not {value!r}")
        return float(value)

    def formula(self, value, key: str) -> str | float:
        """VALUE kept as written, checked to be a finite number or a string (an expression in
        quotes, parsed later with the names it may use)."""
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            self.fail(key, f"must be a number or an expression in quotes, not {_shown(value)}")
        if not isinstance(value, str):
            self.number(value, key)
        return value

    def motor(self, limits: dict, where: str) -> dict:
        """The optional motor keys of a [shape.NAME] table, checked."""
        motor = {}
        for key in ("v_max", "a_max"):
            if key in limits:
                motor[key] = self.number(limits[key], f"{where}.{key}", positive=True)
        if "command_per_rad" in limits:
            motor["command_per_rad"] = self.number(
                limits["command_per_rad"], f"{where}.command_per_rad"
            )
            if motor["command_per_rad"] == 0:
                self.fail(
                    f"{where}.command_per_rad", "must not be 0 (commands must tell shapes apart)"
                )
        for key in ("command_offset", "command_min", "command_max"):
            if key in limits:
                motor[key] = self.number(limits[key], f"{where}.{key}")
        low, high = motor.get("command_min"), motor.get("command_max")
        if low is not None and high is not None and low >= high:
            self.fail(where, f"command_min ({low}) must be less than command_max ({high})")
        return motor

    def identifier(self, value, key: str) -> str:
        """VALUE checked as a name, in NFKC form: the name Python's parser reads in an
        expression (``ｍ_h`` is ``m_h``)."""
        if isinstance(value, str) and _unprintable(value) is not None:
            self.fail(
                key,
                f"the name {value!r} holds the control or format character "
                f"{_unprintable(value)!r}; a name is made of letters, digits and _",
            )
        if not isinstance(value, str) or not value.isidentifier():
            self.fail(key, f"must be a name made of letters, digits and _, not {_shown(value)}")
        name = unicodedata.normalize("NFKC", value)
        if name in FUNCTION_NAMES or name == RADIUS_NAME:
            self.fail(key, f"'{value}' is reserved (a function, a constant or the radius R)")
        return name

    def declare(self, names: dict, value: str, name: str, key: str, what: str):
        """Record NAME (the NFKC form of VALUE) as declared at KEY in NAMES; refuse a name that
        another declaration reads alike."""
        if name in names:
            other_value, other_key = names[name]
            if other_value == value:
                self.fail(key, f"the name '{name}' is used twice (at {other_key}); {what}")
            self.fail(
                key,
                f"{ascii(value)} and {ascii(other_value)} (at {other_key}) both read as "
                f"'{name}' in an expression; {what}",
            )
        names[name] = (value, key)

    def item_name(self, value, key: str) -> str:
        name = self.identifier(value, key)
        self.declare(self.item_names, value, name, key, "masses and bodies need unique names")
        return name

    def symbol_name(self, value, key: str) -> str:
        """A parameter, shape variable or profile coordinate's name, in NFKC form, unique among
        them as Python reads them."""
        name = self.identifier(value, key)
        self.declare(
            self.symbol_names, value, name, key, "parameters and shape variables need unique names"
        )
        return name

    def expression(self, value, key: str, allowed: set, what: str) -> sp.Expr:
        """Parse a number or a string into SymPy, using only ``allowed`` symbols."""
        import sympy as sp

        from .expressions import ExpressionError, UnknownNameError, parse_expression, shorten
        from ..limits import limit

        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            self.fail(key, f"must be a number or an expression in quotes, not {_shown(value)}")
        if not isinstance(value, str):
            self.number(value, key)
            return sp.Float(value) if isinstance(value, float) else sp.Integer(value)
        try:
            return parse_expression(
                value,
                {symbol.name: symbol for symbol in allowed},
                callable_functions(),
                max_degree=int(limit("polynomial_degree")),
                max_terms=int(limit("expansion_terms")),
            )
        except UnknownNameError as problem:
            self.fail(
                key,
                f"expression {shorten(value)!r} uses undeclared symbol(s) "
                f"{', '.join(problem.names)}; {what}",
            )
        except ExpressionError as problem:
            self.fail(key, f"expression {shorten(value)!r} {problem.verdict} ({problem.problem})")

    # -- the sections ----------------------------------------------------------

    def outline(self, content_hash: str) -> Layout:
        """The layout of a text that passed every check before (its record is in the model
        cache), without SymPy: name, description, motion, surface, shape (whose symbols are
        made when first used), source and hash now; SYMPY_FIELDS parsed when first used
        (Layout.__getattr__)."""
        table = self.table
        self.check_text(table["name"], "name")
        self.check_text(table.get("description", ""), "description", DESCRIPTION_CONTROLS)
        fields = {
            "name": table["name"],
            "description": table.get("description", ""),
            "motion": table.get("motion", "rotation_z"),
            "surface": self.surface(table["surface"]),
            "shape": tuple(
                ShapeVariable(
                    unicodedata.normalize("NFKC", name),
                    None,
                    self.number(limits["min"], f"shape.{name}.min"),
                    self.number(limits["max"], f"shape.{name}.max"),
                    **self.motor(limits, f"shape.{name}"),
                )
                for name, limits in table["shape"].items()
            ),
            "source": self.source,
            "content_hash": content_hash,
            "_deferred": self,
        }
        layout = Layout.__new__(Layout)
        for name, value in fields.items():
            object.__setattr__(layout, name, value)
        return layout

    def check_text(self, value, key: str, allowed: str = ""):
        """Refuse a name or description holding a control or format character (one that could
        drive a terminal or reorder what is shown) other than those in ALLOWED."""
        character = _unprintable(value, allowed) if isinstance(value, str) else None
        if character is not None:
            self.fail(
                key,
                f"holds the control or format character {character!r} (at character "
                f"{value.index(character) + 1}); remove it",
            )

    def parsed(self) -> Layout:
        """The layout with every key and expression parsed and checked, but not yet the box
        (check_on_surface).  Each call parses afresh (copies of a deferred layout share it)."""
        try:
            return self._parsed()
        except RecursionError:  # a value nested deeper than anything a layout holds
            raise LayoutError(self.source, "", "a value is nested too deeply") from None

    def _parsed(self) -> Layout:
        import sympy as sp

        self.item_names, self.symbol_names = {}, {}
        table = self.table
        name, description, motion = self.header(table)
        surface = self.surface(table["surface"])
        if motion == "so3" and not surface.free_rotation:
            self.fail(
                "motion",
                f'"so3" (free rotation about the centre) is for a sphere; on a {surface.noun} '
                'the body turns about its axis only: use motion = "rotation_z"',
            )
        radius = sp.Symbol(RADIUS_NAME)
        values = {radius: surface.radius}
        values.update(self.parameters(table.get("parameters", {})))
        shape = self.shape(table["shape"], set(values))
        parameter_symbols = set(values)
        curve = surface.parse_curve(self, parameter_symbols, shape)
        all_symbols = parameter_symbols | {variable.symbol for variable in shape}

        masses = self.items(table["mass"], "mass")
        self.check_mass_count(masses)
        point_masses = [
            self.point_mass(entry, index, surface, parameter_symbols, all_symbols, values)
            for index, entry in enumerate(masses)
        ]
        self.check_derivation_size(point_masses)
        bodies = [
            self.rigid_body(entry, index, motion, parameter_symbols, values)
            for index, entry in enumerate(self.items(table.get("body", []), "body"))
        ]
        # masses and bodies given as numbers add parameters, which a surface's names must avoid
        surface.check_names(self, set(values), shape)

        layout = Layout(
            name=name,
            description=description,
            motion=motion,
            surface=surface,
            radius=radius,
            shape=tuple(shape),
            masses=tuple(point_masses),
            bodies=tuple(bodies),
            values=values,
            source=self.source,
            profile_curve=curve,
        )
        check_continuous(layout)
        return layout

    def header(self, table) -> tuple[str, str, str]:
        """(name, description, motion) of the top level, checked, after its keys and that the
        required sections are there."""
        self.check_keys(table, TOP_KEYS, "")
        for key in ("name", "surface", "shape", "mass"):
            if key not in table:
                self.fail(key, "missing (required)")
        name = table["name"]
        if not isinstance(name, str) or not name:
            self.fail("name", f"must be a non-empty string, not {_shown(name)}")
        self.check_text(name, "name")
        description = table.get("description", "")
        if not isinstance(description, str):
            self.fail("description", "must be a string")
        self.check_text(description, "description", DESCRIPTION_CONTROLS)
        motion = table.get("motion", "rotation_z")
        if motion not in MOTIONS:
            self.fail("motion", f"must be one of {', '.join(MOTIONS)}, not {_shown(motion)}")
        return name, description, motion

    def check_mass_count(self, masses: list):
        if not masses:
            self.fail("mass", "at least one [[mass]] is required")
        if len(masses) > MAX_POINT_MASSES:
            self.fail(
                "mass",
                f"{len(masses)} point masses; at most {MAX_POINT_MASSES} are supported. Masses "
                "that do not move with the shape can be lumped into one [[body]] with their "
                "inertia and mass",
            )

    def check_derivation_size(self, point_masses):
        """Refuse masses whose coordinates, each within the limits of one expression, would
        together make the derivation too large (derivation_terms against the limit
        ``derivation_terms``)."""
        from .expressions import _written_count
        from ..limits import limit

        allowed = limit("derivation_terms")
        total, largest = derivation_terms(point_masses, lambda mass: mass.coordinates)
        if total > allowed:
            self.fail(
                "mass",
                f"the masses' coordinates would make the derivation multiply out about "
                f"{_written_count(total)} products of terms (the most from {largest!r}); at most "
                f"{allowed:.0f} are allowed: write the coordinates with fewer terms (set "
                "CURVEDSWIM_MAX_DERIVATION_TERMS to allow more)",
            )

    def items(self, value, key) -> list:
        if not isinstance(value, list) or not all(isinstance(entry, dict) for entry in value):
            self.fail(key, f"must be an array of tables, written [[{key}]]")
        return value

    def surface(self, table) -> Surface:
        """The [surface] table as its registered kind (:data:`SURFACES`): kind and radius here,
        the kind's own keys (each required, and refused on other kinds) by the kind."""
        if not isinstance(table, dict):
            self.fail("surface", "must be a table, written [surface]")
        kind = table.get("kind")
        if kind not in SURFACES:  # first: an unknown kind's keys are unknown too
            self.fail("surface.kind", f"must be one of {', '.join(SURFACES)}, not {_shown(kind)}")
        self.check_keys(table, surface_keys(), "surface.")
        if "radius" not in table:
            self.fail("surface.radius", "missing (required, in m)")
        radius = self.number(table["radius"], "surface.radius", positive=True)
        surface = SURFACES[kind]
        own = surface.keys()
        for key in SURFACES.surface_keys():
            if key in table and key not in own:
                owners = " or ".join(f'"{k}"' for k, s in SURFACES.items() if key in s.keys())
                self.fail(f"surface.{key}", f"is only for kind = {owners}")
        for entry in dataclasses.fields(surface):
            if entry.name != "radius" and entry.name not in table:
                what = entry.metadata.get("what", "see docs/layouts.md")
                self.fail(
                    f"surface.{entry.name}", f'missing (required with kind = "{kind}", {what})'
                )
        return surface.read(table, radius, self)

    def parameters(self, table) -> dict:
        import sympy as sp

        if not isinstance(table, dict):
            self.fail("parameters", "must be a table of name = number")
        values = {}
        for key, value in table.items():
            name = self.symbol_name(key, f"parameters.{key}")
            values[sp.Symbol(name)] = self.number(value, f"parameters.{key}")
        return values

    def shape(self, table, parameter_symbols) -> list[ShapeVariable]:
        import sympy as sp

        if not isinstance(table, dict) or not table:
            self.fail("shape", "must hold one table per shape variable, written [shape.NAME]")
        if len(table) > MAX_SHAPE_VARIABLES:
            self.fail(
                "shape",
                f"{len(table)} shape variables; at most {MAX_SHAPE_VARIABLES} are supported",
            )
        taken = {symbol.name for symbol in parameter_symbols}
        variables = []
        for key, limits in table.items():
            where = f"shape.{key}"
            name = self.identifier(key, where)
            if name in taken and name == key:
                self.fail(where, f"'{name}' is already a parameter")
            self.symbol_name(key, where)  # and refuse one that reads like a parameter
            if not isinstance(limits, dict):
                self.fail(where, "must be a table with min and max")
            self.check_keys(limits, SHAPE_KEYS + MOTOR_KEYS, where + ".")
            for bound in SHAPE_KEYS:
                if bound not in limits:
                    self.fail(f"{where}.{bound}", "missing (required)")
            lower = self.number(limits["min"], f"{where}.min")
            upper = self.number(limits["max"], f"{where}.max")
            if lower >= upper:
                self.fail(where, f"min ({lower}) must be less than max ({upper})")
            variables.append(
                ShapeVariable(name, sp.Symbol(name), lower, upper, **self.motor(limits, where))
            )
        return variables

    def point_mass(
        self, entry, index, surface, parameter_symbols, all_symbols, values
    ) -> PointMass:
        label = _label(entry.get("name"))
        where = f"mass[{index}] ({label})" if "name" in entry else f"mass[{index}]"
        self.check_keys(entry, mass_keys(), where + ".")
        name = self.item_name(entry.get("name", f"mass_{index + 1}"), f"{where}.name")
        mass = self.constant(
            entry, "mass", where, f"m_{name}", parameter_symbols, values, required=True
        )
        self.check_other_coordinates(entry, where, surface)
        if "position" in entry:
            coordinates = {"position": self.position(entry, where, surface, all_symbols)}
        else:
            coordinates = {}
            for key in surface.coordinates:
                if key not in entry:
                    alternative = "" if surface.measured is None else ", or position"
                    self.fail(
                        f"{where}.{key}",
                        f"missing (a mass on a {surface.noun} needs "
                        f"{' and '.join(surface.coordinates)}{alternative})",
                    )
                coordinates[key] = self.expression(
                    entry[key], f"{where}.{key}", all_symbols, COORDINATE_HINT
                )
        return PointMass(name=name, mass=mass, coordinates=coordinates)

    def check_other_coordinates(self, entry: dict, where: str, surface: Surface):
        """Refuse a coordinate of another surface kind in a [[mass]]."""
        own = surface.coordinates
        alternative = "" if surface.measured is None else " (or position)"
        for key in sorted(set(SURFACES.mass_coordinates()) - set(own)):
            if key in entry:
                self.fail(
                    f"{where}.{key}",
                    f"is a {SURFACES.kind_of(key)} coordinate; on a {surface.noun} use "
                    f"{' and '.join(own)}{alternative}",
                )

    def position(self, entry: dict, where: str, surface: Surface, all_symbols: set) -> sp.Matrix:
        """A mass's Cartesian ``position`` (m, body frame), on a surface that takes one and
        given instead of its coordinates."""
        import sympy as sp

        if surface.measured is None:
            self.fail(
                f"{where}.position",
                f"not on a {surface.noun} (a point cannot be checked to lie on its "
                f"profile): give {' and '.join(surface.coordinates)}",
            )
        for key in surface.coordinates:
            if key in entry:
                self.fail(
                    f"{where}.{key}",
                    "give either position or the surface coordinates, not both",
                )
        position = entry["position"]
        if not isinstance(position, list) or len(position) != 3:
            self.fail(f"{where}.position", "must be a list of three expressions [x, y, z] (m)")
        return sp.Matrix(
            [
                self.expression(
                    component, f"{where}.position[{axis}]", all_symbols, COORDINATE_HINT
                )
                for axis, component in enumerate(position)
            ]
        )

    def constant(
        self, entry, key, where, default_name, parameter_symbols, values, required, positive=True
    ):
        """A mass or an inertia: a number (becomes parameter ``default_name``) or an
        expression in the parameters; must be positive (or non-negative)."""
        import sympy as sp

        full_key = f"{where}.{key}"
        if key not in entry:
            if required:
                self.fail(full_key, "missing (required)")
            return None
        raw = entry[key]
        if isinstance(raw, (int, float)) and not isinstance(raw, bool):
            symbol = sp.Symbol(default_name)
            if symbol in values:
                self.fail(
                    full_key,
                    f"the parameter name {default_name} it would get is taken; "
                    "give the value in [parameters] and refer to it by name",
                )
            values[symbol] = self.number(raw, full_key)
            expr = symbol
        else:
            expr = self.expression(
                raw,
                full_key,
                parameter_symbols,
                "a mass or inertia may use only the parameters and R",
            )
        value = float(expr.subs(values)) if expr.free_symbols <= set(values) else math.nan
        if not math.isfinite(value) or (value <= 0 if positive else value < 0):
            self.fail(
                full_key, f"must be {'positive' if positive else 'non-negative'}, but it is {value}"
            )
        return expr

    def rigid_body(self, entry, index, motion, parameter_symbols, values) -> RigidBody:
        label = _label(entry.get("name"))
        where = f"body[{index}] ({label})" if label else f"body[{index}]"
        self.check_keys(entry, BODY_KEYS, where + ".")
        name = self.item_name(entry.get("name", f"body_{index + 1}"), f"{where}.name")
        mass = self.constant(
            entry, "mass", where, f"m_{name}", parameter_symbols, values, required=False
        )
        inertia = None
        if "inertia" in entry:
            inertia = self.inertia_matrix(
                entry["inertia"], f"{where}.inertia", parameter_symbols, values
            )
        elif motion == "so3":
            self.fail(
                f"{where}.inertia", 'missing: with motion = "so3" a body needs its full 3x3 inertia'
            )
        if "inertia_zz" in entry:
            inertia_zz = self.constant(
                entry,
                "inertia_zz",
                where,
                f"I_{name}",
                parameter_symbols,
                values,
                required=True,
                positive=False,
            )
            if inertia is not None:  # the rotation_z and the SO(3) models must see one body
                given, full = float(inertia_zz.subs(values)), float(inertia[2, 2].subs(values))
                if abs(given - full) > 1e-12 * max(1.0, abs(full)):
                    self.fail(
                        f"{where}.inertia_zz",
                        f"is {given:.6g} kg m^2 but inertia[2][2] is {full:.6g}; "
                        "give one of them, or make them agree",
                    )
        elif inertia is not None:
            inertia_zz = inertia[2, 2]
        else:
            self.fail(
                f"{where}.inertia_zz", "missing: a body needs inertia_zz (kg m^2) or a 3x3 inertia"
            )
        centre = None
        if "centre" in entry:
            centre = self.centre(entry["centre"], f"{where}.centre", parameter_symbols, values)
        return RigidBody(
            name=name, inertia_zz=inertia_zz, inertia=inertia, mass=mass, centre=centre
        )

    def centre(self, components, key, parameter_symbols, values) -> sp.Matrix:
        """A body's centre of mass ["x", "y", "z"] (m, body frame), finite numbers."""
        import sympy as sp

        if not isinstance(components, list) or len(components) != 3:
            self.fail(key, "must be a list of three expressions [x, y, z] (m)")
        centre = sp.Matrix(
            [
                self.expression(
                    component,
                    f"{key}[{axis}]",
                    parameter_symbols,
                    "a centre may use only the parameters and R",
                )
                for axis, component in enumerate(components)
            ]
        )
        for axis in range(3):
            value = centre[axis].subs(values).evalf()
            if value.is_real is not True or value.is_finite is not True:
                self.fail(f"{key}[{axis}]", f"must be a finite real number, not {value}")
        return centre

    def inertia_matrix(self, rows, key, parameter_symbols, values) -> sp.Matrix:
        import sympy as sp

        if not (
            isinstance(rows, list)
            and len(rows) == 3
            and all(isinstance(r, list) and len(r) == 3 for r in rows)
        ):
            self.fail(key, "must be a 3x3 array of numbers or expressions (kg m^2)")
        matrix = sp.Matrix(
            [
                [
                    self.expression(
                        rows[i][j],
                        f"{key}[{i}][{j}]",
                        parameter_symbols,
                        "an inertia may use only the parameters and R",
                    )
                    for j in range(3)
                ]
                for i in range(3)
            ]
        )
        numbers = np.array(matrix.subs(values).evalf(), dtype=float)
        if not np.allclose(
            numbers, numbers.T, rtol=0, atol=1e-12 * max(1.0, np.abs(numbers).max())
        ):
            self.fail(key, "must be symmetric")
        if np.linalg.eigvalsh(numbers).min() < -1e-12 * max(1.0, np.abs(numbers).max()):
            self.fail(key, "must be positive semi-definite")
        return matrix


def _label(name) -> str:
    """A mass's or body's NAME as a message shows it in the key (the name itself is checked
    where it is parsed): a string with its unprintable characters escaped, else its repr."""
    if name is None or name == "":
        return ""
    return printable(name) if isinstance(name, str) else _shown(name, 30)


def derivation_terms(masses, coordinates_of) -> tuple[float, str]:
    """An estimate of how many products the derivation multiplies out, and the mass that
    contributes most: the sum over point masses of t**2, t the terms of the mass's position
    expanded (the product of its two surface coordinates' terms, or the sum of its position's
    components'), as I(s) holds x**2 + y**2 and the curvature multiplies I by dA."""
    from .expressions import polynomial_size

    total, worst, worst_name = 0.0, -1.0, ""
    for mass in masses:
        expressions = coordinates_of(mass)
        if "position" in expressions:
            terms = math.fsum(polynomial_size(c)[1] for c in expressions["position"])
        else:
            terms = math.prod(polynomial_size(e)[1] for e in expressions.values())
        total += terms**2
        if terms > worst:
            worst, worst_name = terms, mass.name
    return total, worst_name


def check_continuous(layout: Layout):
    """Refuse a point mass whose position jumps as the shape changes: ``sign`` of an expression in
    the shape variables in its coordinates, or of the profile coordinate in a surface of
    revolution's profile.  A jump has no velocity, so no momentum coupling A(s) exists across
    it; Abs, Min and Max are continuous and are allowed (their kinks are a set of measure zero,
    see :mod:`curvedswim.model.real_functions`).  LayoutError names the mass and the key."""
    import sympy as sp

    from .expressions import shorten

    def first_jump(expr, variables):
        for node in sp.preorder_traversal(expr):
            if isinstance(node, sp.sign) and node.args[0].free_symbols & variables:
                return node
        return None

    def refuse(key, node, what):
        raise layout.error(
            key,
            f"sign({shorten(str(node.args[0]))}) jumps where its argument changes sign, so "
            f"{what} would jump and could have no velocity there: a position must be "
            "continuous in the shape; write it with Abs, Min, Max or a smooth function",
        )

    shape = set(layout.shape_symbols)
    for index, mass in enumerate(layout.masses):
        for key, expr in mass.coordinates.items():
            components = list(expr) if key == "position" else [expr]
            for axis, component in enumerate(components):
                node = first_jump(component, shape)
                if node is not None:
                    where = f"{key}[{axis}]" if key == "position" else key
                    refuse(f"mass[{index}] ({mass.name}).{where}", node, "the mass")
    if layout.profile_curve is not None:  # a profile written in the layout's text
        u, rho, z = layout.profile_curve
        for key, expr in (("rho", rho), ("z", z)):
            node = first_jump(expr, {u})
            if node is not None:
                refuse(f"surface.{key}", node, "the profile, and a mass moving along it,")
