"""Reading and validating layout files (the TOML schema of docs/layouts.md).

A layout says where the point masses sit on the surface as SymPy expressions
in the shape variables, which rigid parts move with the body, and the numbers
(SI units) of every parameter.  Loading parses every expression once, checks
it, and returns a frozen :class:`Layout`; nothing downstream re-reads the file.
The parser is :mod:`curvedswim.model.layout_parser`.

A text that passed every check once is recorded in the model cache under its SHA-256
(:func:`curvedswim.store.model_cache.store_checks`); loading it again skips SymPy: its name,
motion, surface and shape are read at once and its expressions parsed when first used
(``Layout.deferred``).  A text without a record is checked in full.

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
import hashlib
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..files import read_text
from .layout_box import check_on_surface, describe_point, evaluate_on_box, shape_samples  # noqa: F401
from .shipped import shipped_layouts

if TYPE_CHECKING:  # SymPy is imported where an expression is parsed, not with this module
    import sympy as sp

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
SURFACES = ("sphere", "cylinder", "revolution")
# The coordinates that place a point mass, per surface kind.  Either the
# surface's own pair or a Cartesian `position = ["x", "y", "z"]` (body frame, m; not on a
# surface of revolution, whose points cannot be told from the profile alone).
SURFACE_COORDINATES = {
    "sphere": ("longitude", "latitude"),
    "cylinder": ("angle", "height"),
    "revolution": ("longitude", "profile"),
}

TOP_KEYS = ("name", "description", "motion", "surface", "parameters", "shape", "mass", "body")
SURFACE_KEYS = ("kind", "radius", "coordinate", "rho", "z")
REVOLUTION_KEYS = ("coordinate", "rho", "z")  # required with kind = "revolution", refused otherwise
SHAPE_KEYS = ("min", "max")  # required
MOTOR_KEYS = ("v_max", "a_max", "command_per_rad", "command_offset", "command_min", "command_max")
MASS_KEYS = ("name", "mass", "longitude", "latitude", "angle", "height", "profile", "position")
BODY_KEYS = ("name", "mass", "inertia_zz", "inertia", "centre")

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
SYMPY_FIELDS = ("radius", "masses", "bodies", "values")


def __getattr__(name):
    """FUNCTIONS (name -> SymPy function), made when first asked for: importing this module costs
    no SymPy."""
    if name == "FUNCTIONS":
        from .layout_parser import functions

        return functions()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class LayoutError(ValueError):
    """A layout file that cannot be used, with the file, key and problem."""

    def __init__(self, source: str, key: str, problem: str):
        self.source, self.key, self.problem = source, key, problem
        where = f"{source}: {key}" if key else source
        super().__init__(f"{where}: {problem}")


@dataclass(frozen=True)
class Surface:
    """The surface the masses are confined to; its symmetry axis is +z.

    On a surface of revolution (``kind = "revolution"``) the profile is the curve
    (rho(u), z(u)) of the coordinate named ``coordinate``: ``rho`` the distance from the axis
    and ``z`` the height, both in m, held as the layout's text (a string or a number) so that a
    layout read from its checked record needs no SymPy; :attr:`Layout.profile_curve` parses
    them.  They are None on a sphere or a cylinder.
    """

    kind: str  # "sphere", "cylinder" or "revolution"
    radius: float  # m, the length scale R
    coordinate: str | None = None  # the profile coordinate's name (revolution only)
    rho: str | float | None = None  # rho(u), m, as written in the layout (revolution only)
    z: str | float | None = None  # z(u), m, as written in the layout (revolution only)

    @property
    def noun(self) -> str:
        """The surface in words: "sphere", "cylinder" or "surface of revolution"."""
        return "surface of revolution" if self.kind == "revolution" else self.kind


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

    ``coordinates`` maps the coordinate names of the surface (``longitude`` and
    ``latitude`` in rad on a sphere; ``angle`` in rad and ``height`` in m on a
    cylinder; ``longitude`` in rad and ``profile``, the value of the profile coordinate u,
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

    def __getattr__(self, name):
        """The SymPy fields (SYMPY_FIELDS) of a layout whose content was checked before
        (``load_layout`` found its record in the model cache): parsed from its text when
        first used.  The name, motion, surface and shape are there without SymPy."""
        parser = self.__dict__.get("_deferred")
        if name not in SYMPY_FIELDS or parser is None:
            raise AttributeError(f"'{type(self).__name__}' object has no attribute {name!r}")
        parsed = parser.parsed()
        check_continuous(parsed)
        for field in SYMPY_FIELDS:
            object.__setattr__(self, field, getattr(parsed, field))
        object.__delattr__(self, "_deferred")
        return self.__dict__[name]

    @property
    def deferred(self) -> bool:
        """Whether the SymPy fields are still unparsed (the layout was read from its checked
        record, and nothing has used them yet)."""
        return "_deferred" in self.__dict__

    @property
    def profile_curve(self) -> tuple | None:
        """(u, rho(u), z(u)) of a surface of revolution, SymPy (u the profile coordinate's
        Symbol, rho and z in m, in u, the parameters and R), parsed from ``surface``; None on a
        sphere or a cylinder.

        >>> load_layout("cone2022").profile_curve[1]
        R - u*sin(beta)
        """
        if self.surface.kind != "revolution":
            return None
        curve = self.__dict__.get("_profile_curve")
        if curve is None:
            from .layout_parser import profile_curve

            curve = profile_curve(self.surface, set(self.values), self.source)
            object.__setattr__(self, "_profile_curve", curve)
        return curve

    @property
    def shipped_name(self) -> str | None:
        """The name this layout ships under (``load_layout`` found it in the package), or None
        for a layout read from a file.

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


def load_layout(name_or_path: str | Path) -> Layout:
    """Load a shipped layout by NAME, or any layout file by path.

    A str that is exactly a shipped layout's name (``shipped_layouts()``) is that layout, even
    where a file of that name exists; anything else, and every Path, is a file's path
    (:func:`read_layout_text`).

    A text never loaded before is parsed and checked in full (every key, every expression, and
    :func:`~curvedswim.model.layout_box.check_on_surface` over the shape box); when all of that
    passes, the checks' results are kept in the model cache under the text's SHA-256
    (:func:`curvedswim.store.model_cache.store_checks`).  A text whose record is there was checked
    already: it is read without SymPy, and its expressions are parsed when first used.
    """
    from ..store import model_cache
    from .layout_parser import Parser

    text, source = read_layout_text(name_or_path)
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as problem:
        # tomllib's message is the problem and where; it can quote a key or a character, so it
        # is cut short, never the file's text
        what, at, where = str(problem).rpartition(" (at ")
        what, where = (what, f" at {where[:-1]}") if at else (where, "")
        what = what if len(what) <= 80 else what[:77] + "..."
        raise LayoutError(source, "", f"not a valid TOML file ({what}{where})") from None
    except RecursionError:
        raise LayoutError(source, "", "not a valid TOML file (nested too deeply)") from None
    content_hash = hashlib.sha256(text.encode("utf-8")).hexdigest()
    parser = Parser(table, source)
    if model_cache.checks(content_hash) is not None:
        return parser.outline(content_hash)
    layout = dataclasses.replace(parser.parsed(), content_hash=content_hash)
    check_continuous(layout)
    model_cache.store_checks(content_hash, check_on_surface(layout))
    return layout


def read_layout_text(name_or_path) -> tuple[str, str]:
    """(text, source) of a layout: the shipped one when ``name_or_path`` is a str that is
    exactly a shipped layout's name (source ``NAME (shipped layout)``), else the file at that
    path (source: the path as given; ``./`` in front when it would end like a shipped layout's
    source, so that no file passes for one).

    Only a regular file is read (not a FIFO, a device or a folder), and at most
    ``limit("layout_bytes")`` of it; it must be UTF-8 (a byte-order mark is dropped).  A
    message names the path and the problem, never the file's contents.
    """
    if isinstance(name_or_path, str) and name_or_path in shipped_layouts():
        shipped = resources.files("curvedswim") / "layouts" / f"{name_or_path}.toml"
        return shipped.read_text(encoding="utf-8"), f"{name_or_path}{SHIPPED}"
    path = Path(name_or_path)
    source = str(path)
    if source.endswith(SHIPPED) and "/" not in source:
        source = f"./{source}"
    if isinstance(name_or_path, str) and path.suffix != ".toml" and "/" not in name_or_path:
        if not path.exists():
            raise LayoutError(
                source,
                "",
                f"no such layout; shipped layouts are {', '.join(shipped_layouts())}, "
                "or give a path to a .toml file",
            )

    def refuse(problem):
        raise LayoutError(source, "", problem) from None

    return read_text(path, "layout_bytes", refuse), source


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
    if layout.surface.kind == "revolution":
        u, rho, z = layout.profile_curve
        for key, expr in (("rho", rho), ("z", z)):
            node = first_jump(expr, {u})
            if node is not None:
                refuse(f"surface.{key}", node, "the profile, and a mass moving along it,")
