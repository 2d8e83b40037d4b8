"""Reading and validating layout files (the TOML schema of docs/layouts.md).

A layout says where the point masses sit on the surface as SymPy expressions
in the shape variables, which rigid parts move with the body, and the numbers
(SI units) of every parameter.  Loading parses every expression once, checks
it, and returns a frozen :class:`Layout`; nothing downstream re-reads the file.

Every problem is raised as one :class:`LayoutError` naming the file, the key
and what is wrong.

>>> layout = load_layout("paper2022")
>>> [variable.name for variable in layout.shape]
['theta_h', 'theta_v']
>>> layout.values[layout.radius]
0.46
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import sympy as sp

from .expressions import (
    CONSTANTS,
    ExpressionError,
    UnknownNameError,
    parse_expression,
    shorten,
)
from .layout_box import check_on_surface, describe_point, evaluate_on_box, shape_samples  # noqa: F401
from .shipped import shipped_layouts

__all__ = [
    "Layout",
    "LayoutError",
    "PointMass",
    "RigidBody",
    "ShapeVariable",
    "Surface",
    "load_layout",
    "shipped_layouts",
]

MOTIONS = ("rotation_z", "so3")
SURFACES = ("sphere", "cylinder")
# The coordinates that place a point mass, per surface kind.  Either the
# surface's own pair or a Cartesian `position = ["x", "y", "z"]` (body frame, m).
SURFACE_COORDINATES = {"sphere": ("longitude", "latitude"), "cylinder": ("angle", "height")}

TOP_KEYS = ("name", "description", "motion", "surface", "parameters", "shape", "mass", "body")
SURFACE_KEYS = ("kind", "radius")
SHAPE_KEYS = ("min", "max")  # required
MOTOR_KEYS = ("v_max", "a_max", "command_per_rad", "command_offset", "command_min", "command_max")
MASS_KEYS = ("name", "mass", "longitude", "latitude", "angle", "height", "position")
BODY_KEYS = ("name", "mass", "inertia_zz", "inertia")

# The functions an expression may call: the elementary ones a track shape needs;
# with the constants pi and E, the names a layout may not take for its own.
FUNCTIONS = {
    name: getattr(sp, name)
    for name in (
        "sin",
        "cos",
        "tan",
        "asin",
        "acos",
        "atan",
        "atan2",
        "sinh",
        "cosh",
        "tanh",
        "exp",
        "log",
        "sqrt",
        "Abs",
        "sign",
        "Min",
        "Max",
        "pi",
        "E",
    )
}
_CALLABLE = {name: function for name, function in FUNCTIONS.items() if name not in CONSTANTS}
RADIUS_NAME = "R"
SHIPPED = " (shipped layout)"  # how a shipped layout's source is named
# Beyond these the derivation takes minutes (200 masses: 73 s) or the check of the
# shape box exhausts memory (20 shape variables: 26 GiB), with no feedback.
MAX_POINT_MASSES = 64
MAX_SHAPE_VARIABLES = 8


class LayoutError(ValueError):
    """A layout file that cannot be used, with the file, key and problem."""

    def __init__(self, source: str, key: str, problem: str):
        self.source, self.key, self.problem = source, key, problem
        where = f"{source}: {key}" if key else source
        super().__init__(f"{where}: {problem}")


@dataclass(frozen=True)
class Surface:
    """The surface the masses are confined to; its symmetry axis is +z."""

    kind: str  # "sphere" or "cylinder"
    radius: float  # m


@dataclass(frozen=True)
class ShapeVariable:
    """One shape variable s_j with its limits (rad, or m for a length).

    Optional, for the motor that drives it: v_max (per s) and a_max (per s^2), the default
    motor limits of ``optimize`` (inf: none); command_per_rad and command_offset, the linear
    map command = command_offset + command_per_rad * s to what the servo is sent, and
    command_min, command_max, the servo's range in commands (None: unbounded).
    """

    name: str
    symbol: sp.Symbol
    min: float
    max: float
    v_max: float = math.inf
    a_max: float = math.inf
    command_per_rad: float = 1.0
    command_offset: float = 0.0
    command_min: float | None = None
    command_max: float | None = None

    def command(self, s):
        """The servo command of the shape value s (a number or an array)."""
        return self.command_offset + self.command_per_rad * s

    def shape_of(self, command):
        """The shape value of the servo command (a number or an array)."""
        return (command - self.command_offset) / self.command_per_rad


@dataclass(frozen=True)
class PointMass:
    """A point mass on the surface.

    ``coordinates`` maps the coordinate names of the surface (``longitude`` and
    ``latitude`` in rad on a sphere; ``angle`` in rad and ``height`` in m on a
    cylinder) or ``position`` (a 3-vector, m, body frame) to SymPy expressions
    in the shape variables and parameters.
    """

    name: str
    mass: sp.Expr  # kg, in parameters only
    coordinates: dict


@dataclass(frozen=True)
class RigidBody:
    """A rigid part moving with the body frame (no shape dependence)."""

    name: str
    inertia_zz: sp.Expr  # kg m^2, about the symmetry axis
    inertia: sp.Matrix | None  # kg m^2, 3x3 about the surface's centre (motion = "so3")
    mass: sp.Expr | None  # kg, used by the gravity well


@dataclass(frozen=True)
class Layout:
    """A validated layout.  Parameters stay symbolic; ``values`` holds their numbers.

    ``values`` maps every parameter symbol (including the radius ``R``) to its
    value in SI units.
    """

    name: str
    description: str
    motion: str
    surface: Surface
    radius: sp.Symbol
    shape: tuple  # of ShapeVariable, in declaration order
    masses: tuple  # of PointMass
    bodies: tuple  # of RigidBody
    values: dict  # sp.Symbol -> float
    source: str
    content_hash: str = ""  # SHA-256 of the file's text: results are keyed by it, never by the name

    @property
    def shipped_name(self) -> str | None:
        """The name this layout ships under (``load_layout`` found it in the package), or None
        for a layout read from a file.

        >>> load_layout("paper2022").shipped_name
        'paper2022'
        """
        return self.source[: -len(SHIPPED)] if self.source.endswith(SHIPPED) else None

    @property
    def shape_symbols(self) -> tuple:
        return tuple(variable.symbol for variable in self.shape)

    @property
    def lower(self) -> np.ndarray:
        """Lower limits of the shape variables, shape (n,)."""
        return np.array([variable.min for variable in self.shape])

    @property
    def upper(self) -> np.ndarray:
        """Upper limits of the shape variables, shape (n,)."""
        return np.array([variable.max for variable in self.shape])

    def error(self, key: str, problem: str) -> LayoutError:
        """A LayoutError about this layout's file."""
        return LayoutError(self.source, key, problem)


def load_layout(name_or_path: str | Path) -> Layout:
    """Load a shipped layout by NAME, or any layout file by path."""
    text, source = _read(name_or_path)
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as problem:
        raise LayoutError(source, "", f"not a valid TOML file ({problem})") from None
    layout = _Parser(table, source).layout()
    return dataclasses.replace(
        layout, content_hash=hashlib.sha256(text.encode("utf-8")).hexdigest()
    )


def _read(name_or_path) -> tuple[str, str]:
    path = Path(name_or_path)
    looks_like_path = path.suffix == ".toml" or len(path.parts) > 1
    if not looks_like_path:
        shipped = resources.files("curvedswim") / "layouts" / f"{name_or_path}.toml"
        if shipped.is_file():
            return shipped.read_text(encoding="utf-8"), f"{name_or_path}{SHIPPED}"
        if not path.exists():
            raise LayoutError(
                str(name_or_path),
                "",
                f"no such layout; shipped layouts are {', '.join(shipped_layouts())}, "
                "or give a path to a .toml file",
            )
    try:
        return path.read_text(encoding="utf-8"), str(path)
    except FileNotFoundError:
        raise LayoutError(str(path), "", "no such file") from None
    except (OSError, UnicodeDecodeError) as problem:
        raise LayoutError(str(path), "", f"cannot be read ({problem})") from None


class _Parser:
    """Turns one parsed TOML table into a Layout, raising on the first problem."""

    def __init__(self, table: dict, source: str):
        self.table, self.source = table, source
        self.item_names = set()  # of masses and bodies, which must be unique

    def fail(self, key: str, problem: str):
        raise LayoutError(self.source, key, problem)

    # -- small checks --------------------------------------------------------

    def check_keys(self, table: dict, allowed: tuple, where: str):
        for key in table:
            if key not in allowed:
                close = difflib.get_close_matches(key, allowed, n=1)
                hint = f" (did you mean '{close[0]}'?)" if close else ""
                self.fail(f"{where}{key}", f"unknown key{hint}; allowed here: {', '.join(allowed)}")

    def number(self, value, key: str, positive=False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, f"must be a number, not {value!r}")
        if not math.isfinite(value):
            self.fail(key, f"must be finite, not {value!r}")
        if positive and value <= 0:
            self.fail(key, f"must be positive, not {value!r}")
        return float(value)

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
        if not isinstance(value, str) or not value.isidentifier():
            self.fail(key, f"must be a name made of letters, digits and _, not {value!r}")
        if value in FUNCTIONS or value == RADIUS_NAME:
            self.fail(key, f"'{value}' is reserved (a function, a constant or the radius R)")
        return value

    def item_name(self, value, key: str) -> str:
        name = self.identifier(value, key)
        if name in self.item_names:
            self.fail(key, f"the name '{name}' is used twice; masses and bodies need unique names")
        self.item_names.add(name)
        return name

    def expression(self, value, key: str, allowed: set, what: str) -> sp.Expr:
        """Parse a number or a string into SymPy, using only ``allowed`` symbols."""
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            self.fail(key, f"must be a number or an expression in quotes, not {value!r}")
        if not isinstance(value, str):
            self.number(value, key)
            return sp.Float(value) if isinstance(value, float) else sp.Integer(value)
        try:
            return parse_expression(value, {symbol.name: symbol for symbol in allowed}, _CALLABLE)
        except UnknownNameError as problem:
            self.fail(
                key,
                f"expression {shorten(value)!r} uses undeclared symbol(s) "
                f"{', '.join(problem.names)}; {what}",
            )
        except ExpressionError as problem:
            self.fail(key, f"expression {shorten(value)!r} {problem.verdict} ({problem.problem})")

    # -- the sections ----------------------------------------------------------

    def layout(self) -> Layout:
        table = self.table
        self.check_keys(table, TOP_KEYS, "")
        for key in ("name", "surface", "shape", "mass"):
            if key not in table:
                self.fail(key, "missing (required)")
        name = table["name"]
        if not isinstance(name, str) or not name:
            self.fail("name", f"must be a non-empty string, not {name!r}")
        description = table.get("description", "")
        if not isinstance(description, str):
            self.fail("description", "must be a string")
        motion = table.get("motion", "rotation_z")
        if motion not in MOTIONS:
            self.fail("motion", f"must be one of {', '.join(MOTIONS)}, not {motion!r}")

        surface = self.surface(table["surface"])
        radius = sp.Symbol(RADIUS_NAME)
        values = {radius: surface.radius}
        values.update(self.parameters(table.get("parameters", {})))
        shape = self.shape(table["shape"], set(values))
        parameter_symbols = set(values)
        all_symbols = parameter_symbols | {variable.symbol for variable in shape}

        masses = self.items(table["mass"], "mass")
        if not masses:
            self.fail("mass", "at least one [[mass]] is required")
        if len(masses) > MAX_POINT_MASSES:
            self.fail(
                "mass",
                f"{len(masses)} point masses; at most {MAX_POINT_MASSES} are supported. Masses "
                "that do not move with the shape can be lumped into one [[body]] with their "
                "inertia and mass",
            )
        point_masses = []
        for index, entry in enumerate(masses):
            point_masses.append(
                self.point_mass(entry, index, surface, parameter_symbols, all_symbols, values)
            )
        bodies = []
        for index, entry in enumerate(self.items(table.get("body", []), "body")):
            bodies.append(self.rigid_body(entry, index, motion, parameter_symbols, values))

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
        )
        check_on_surface(layout)
        return layout

    def items(self, value, key) -> list:
        if not isinstance(value, list) or not all(isinstance(entry, dict) for entry in value):
            self.fail(key, f"must be an array of tables, written [[{key}]]")
        return value

    def surface(self, table) -> Surface:
        if not isinstance(table, dict):
            self.fail("surface", "must be a table, written [surface]")
        self.check_keys(table, SURFACE_KEYS, "surface.")
        kind = table.get("kind")
        if kind not in SURFACES:
            self.fail("surface.kind", f"must be one of {', '.join(SURFACES)}, not {kind!r}")
        if "radius" not in table:
            self.fail("surface.radius", "missing (required, in m)")
        return Surface(
            kind=kind, radius=self.number(table["radius"], "surface.radius", positive=True)
        )

    def parameters(self, table) -> dict:
        if not isinstance(table, dict):
            self.fail("parameters", "must be a table of name = number")
        values = {}
        for key, value in table.items():
            name = self.identifier(key, f"parameters.{key}")
            values[sp.Symbol(name)] = self.number(value, f"parameters.{key}")
        return values

    def shape(self, table, parameter_symbols) -> list[ShapeVariable]:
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
            if name in taken:
                self.fail(where, f"'{name}' is already a parameter")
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
        label = entry.get("name", f"#{index + 1}")
        where = f"mass[{index}] ({label})" if "name" in entry else f"mass[{index}]"
        self.check_keys(entry, MASS_KEYS, where + ".")
        name = self.item_name(entry.get("name", f"mass_{index + 1}"), f"{where}.name")
        mass = self.constant(
            entry, "mass", where, f"m_{name}", parameter_symbols, values, required=True
        )
        own = SURFACE_COORDINATES[surface.kind]
        other = [key for pair in SURFACE_COORDINATES.values() if pair != own for key in pair]
        for key in other:
            if key in entry:
                self.fail(
                    f"{where}.{key}",
                    f"is a {_kind_of(key)} coordinate; on a {surface.kind} use "
                    f"{' and '.join(own)} (or position)",
                )
        hint = "a coordinate may use the shape variables, the parameters and R"
        if "position" in entry:
            for key in own:
                if key in entry:
                    self.fail(
                        f"{where}.{key}",
                        "give either position or the surface coordinates, not both",
                    )
            position = entry["position"]
            if not isinstance(position, list) or len(position) != 3:
                self.fail(f"{where}.position", "must be a list of three expressions [x, y, z] (m)")
            coordinates = {
                "position": sp.Matrix(
                    [
                        self.expression(component, f"{where}.position[{axis}]", all_symbols, hint)
                        for axis, component in enumerate(position)
                    ]
                )
            }
        else:
            coordinates = {}
            for key in own:
                if key not in entry:
                    self.fail(
                        f"{where}.{key}",
                        f"missing (a mass on a {surface.kind} needs {' and '.join(own)})",
                    )
                coordinates[key] = self.expression(entry[key], f"{where}.{key}", all_symbols, hint)
        return PointMass(name=name, mass=mass, coordinates=coordinates)

    def constant(
        self, entry, key, where, default_name, parameter_symbols, values, required, positive=True
    ):
        """A mass or an inertia: a number (becomes parameter ``default_name``) or an
        expression in the parameters; must be positive (or non-negative)."""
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
        label = entry.get("name")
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
        return RigidBody(name=name, inertia_zz=inertia_zz, inertia=inertia, mass=mass)

    def inertia_matrix(self, rows, key, parameter_symbols, values) -> sp.Matrix:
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


def _kind_of(coordinate: str) -> str:
    return next(kind for kind, pair in SURFACE_COORDINATES.items() if coordinate in pair)
