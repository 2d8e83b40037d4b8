"""What a layout is: the keys of its schema, its error, and the records ShapeVariable, PointMass,
RigidBody and Layout, whose surface is one of the registered kinds of
:mod:`curvedswim.model.surfaces` (no reading and no checks: :mod:`curvedswim.model.layout` reads
a file, :mod:`curvedswim.model.layout_parser` turns its table into these records).

A layout says where the point masses sit on the surface as SymPy expressions in the shape
variables, which rigid parts move with the body, and the numbers (SI units) of every parameter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..errors import CurvedswimError
from .shipped import shipped_layouts
from .surfaces import SURFACES, Surface

if TYPE_CHECKING:  # SymPy is imported where an expression is parsed, not with this module
    import sympy as sp

__all__ = [
    "Layout",
    "LayoutError",
    "PointMass",
    "RigidBody",
    "SURFACES",
    "ShapeVariable",
    "Surface",
    "mass_keys",
    "surface_keys",
]

MOTIONS = ("rotation_z", "so3")

TOP_KEYS = ("name", "description", "motion", "surface", "parameters", "shape", "mass", "body")
SHAPE_KEYS = ("min", "max")  # required
MOTOR_KEYS = ("v_max", "a_max", "command_per_rad", "command_offset", "command_min", "command_max")
BODY_KEYS = ("name", "mass", "inertia_zz", "inertia", "centre")


def surface_keys() -> tuple:
    """The keys a [surface] table may hold: kind, radius and every registered kind's own."""
    return ("kind", "radius", *SURFACES.surface_keys())


def mass_keys() -> tuple:
    """The keys a [[mass]] may hold: name, mass, every registered kind's coordinates (a mass
    gives its surface's pair) and position (a Cartesian point, where the surface takes one)."""
    return ("name", "mass", *SURFACES.mass_coordinates(), "position")


# The functions an expression may call: the elementary ones a track shape needs;
# with the constants pi and E, the names a layout may not take for its own.
FUNCTION_NAMES = (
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
    "asinh",
    "acosh",
    "atanh",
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
RADIUS_NAME = "R"
SHIPPED = " (shipped layout)"  # how a shipped layout's source is named
# Beyond these the derivation takes minutes (200 masses: 73 s) or the check of the
# shape box exhausts memory (20 shape variables: 26 GiB), with no feedback.
MAX_POINT_MASSES = 64
MAX_SHAPE_VARIABLES = 8
# The fields of a Layout that hold SymPy objects: a layout whose content was checked before (its
# record is in the model cache) is read without SymPy, and these are parsed when first used.
SYMPY_FIELDS = ("radius", "masses", "bodies", "values", "profile_curve")



class LayoutError(CurvedswimError):
    """A layout file that cannot be used, with the file, key and problem."""

    def __init__(self, source: str, key: str, problem: str):
        self.source, self.key, self.problem = source, key, problem
        where = f"{source}: {key}" if key else source
        super().__init__(f"{where}: {problem}")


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

    def __post_init__(self):
        if self.symbol is None:  # made from the name when first used (see __getattr__)
            object.__delattr__(self, "symbol")

    def __getattr__(self, name):
        """``symbol`` of a variable given None for it: ``Symbol(name)``, made (and SymPy imported)
        when first used, so a layout read from its checked record costs no SymPy."""
        if name != "symbol" or "name" not in self.__dict__:
            raise AttributeError(f"'ShapeVariable' object has no attribute {name!r}")
        import sympy as sp

        symbol = sp.Symbol(self.__dict__["name"])
        object.__setattr__(self, "symbol", symbol)
        return symbol

    def command(self, s):
        """The servo command of the shape value s (a number or an array)."""
        return self.command_offset + self.command_per_rad * s

    def shape_of(self, command):
        """The shape value of the servo command (a number or an array)."""
        return (command - self.command_offset) / self.command_per_rad


@dataclass(frozen=True)
class PointMass:
    """A point mass on the surface.

    ``coordinates`` maps the coordinate names of the surface (its kind's ``coordinates``:
    ``longitude`` and ``latitude`` in rad on a sphere; ``angle`` in rad and ``height`` in m on
    a cylinder; ``longitude`` in rad and ``profile``, the value of the profile coordinate u,
    on a surface of revolution) or ``position`` (a 3-vector, m, body frame) to SymPy
    expressions in the shape variables and parameters.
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
    centre: sp.Matrix | None = None  # m, 3x1 body frame: its centre of mass (the gravity well)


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
    # (u, rho(u), z(u)) of a surface of revolution as its text gives it, SymPy (u the profile
    # coordinate's Symbol, rho and z in m, in u, the parameters and R), None on a kind whose
    # profile is its formula (surface.curve(layout) gives every kind's); a factory, not a
    # class default, so that a deferred layout has no such attribute until __getattr__ parses it
    profile_curve: tuple | None = field(default_factory=lambda: None)

    def __getattr__(self, name):
        """The SymPy fields (SYMPY_FIELDS) of a layout whose content was checked before
        (``load_layout`` found its record in the model cache): parsed from its text when
        first used.  The name, motion, surface and shape are there without SymPy."""
        parser = self.__dict__.get("_deferred")
        if name not in SYMPY_FIELDS or parser is None:
            raise AttributeError(f"'{type(self).__name__}' object has no attribute {name!r}")
        parsed = parser.parsed()
        for sympy_field in SYMPY_FIELDS:
            object.__setattr__(self, sympy_field, getattr(parsed, sympy_field))
        object.__delattr__(self, "_deferred")
        return self.__dict__[name]

    @property
    def deferred(self) -> bool:
        """Whether the SymPy fields are still unparsed (the layout was read from its checked
        record, and nothing has used them yet)."""
        return "_deferred" in self.__dict__

    @property
    def shipped_name(self) -> str | None:
        """The name this layout ships under (``load_layout`` found it in the package), or None
        for a layout read from a file.

        >>> from curvedswim.model.layout import load_layout
        >>> load_layout("paper2022").shipped_name
        'paper2022'

        A file's source never has this form (:func:`read_layout_text`), whatever the file's name.
        """
        name = self.source[: -len(SHIPPED)]
        shipped = self.source.endswith(SHIPPED) and "/" not in name and name in shipped_layouts()
        return name if shipped else None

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
