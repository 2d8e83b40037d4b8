"""The surfaces a layout's masses ride on: one registered class per kind.

Every surface is a profile curve (rho(u), z(u)) turned about the body's symmetry axis +z (rho
the distance from the axis and z the height, in m); a point mass is placed by two coordinates,
its longitude about the axis (rad) and its value u on the profile, at

    (rho(u) cos longitude, rho(u) sin longitude, z(u))          (m, body frame).

A kind is a frozen dataclass subclassing :class:`Surface`, whose fields beyond ``radius`` are
its own ``[surface]`` keys (each required; ``metadata={"what": ...}`` says what it is for a
message), and which says, as class attributes:

- ``kind``: the layout's ``kind = "..."``; ``noun``: the surface in words;
- ``coordinates``: the ``[[mass]]`` keys of its two coordinates, around the axis and along the
  profile (``("longitude", "latitude")`` on a sphere);
- ``ranges``: the coordinates' allowed ranges (a latitude within +-pi/2), checked over the box;
- ``measured``: what a Cartesian ``position`` is checked by (``distance`` must equal R), or
  None where no ``position`` is taken;
- ``checks_profile``: whether the box check evaluates rho and z at every mass (rho >= 0);
- ``radius_is``: what R is ("radius" or "length scale"); ``free_rotation``: whether
  ``motion = "so3"`` may ride on it; ``paper_well``: whether the paper's gravity wells
  (small_angle, full: m_s g R sin theta_g, every mass at R) hold on it without a warning;

and, as its one formula, ``profile(R, u, ops)``: (rho, z) written once against ``ops``, the
module ``sympy`` (R the Symbol, u an expression: the derivation) or ``numpy`` (R the radius in
m, u an array: the drawing).  The sphere (rho = R cos u, z = R sin u, u the latitude) and the
cylinder (rho = R, z = u, u the height) are such presets; ``kind = "revolution"`` reads its
profile from the layout's text instead.  :func:`register_surface` puts a kind in
:data:`SURFACES`, from which the parser's keys, the box check, the positions and the drawing
are made; an unknown kind is an error naming the known ones.

>>> import sympy
>>> sphere = SURFACES["sphere"](radius=0.46)
>>> sphere.profile(sympy.Symbol("R"), sympy.Symbol("latitude"), sympy)
(R*cos(latitude), R*sin(latitude))
>>> list(SURFACES)
['sphere', 'cylinder', 'revolution']
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import ClassVar, NamedTuple

import numpy as np

from ..errors import CurvedswimError

__all__ = [
    "Cylinder",
    "Range",
    "Revolution",
    "SURFACES",
    "Sphere",
    "Surface",
    "SurfaceKindError",
    "register_surface",
]

# [[mass]] and [surface] keys a kind may not take for its coordinates or its own keys
_TAKEN_MASS_KEYS = ("name", "mass", "position")
_TAKEN_SURFACE_KEYS = ("kind", "radius")


class SurfaceKindError(CurvedswimError, LookupError):
    """A surface kind that is not registered, or one registered twice."""


class Range(NamedTuple):
    """The values a coordinate may take, for the box check: [low, high] in ``unit``, which a
    message calls ``words`` ("+-pi/2")."""

    low: float
    high: float
    unit: str
    words: str


@dataclass(frozen=True)
class Surface:
    """The surface the masses are confined to; its symmetry axis is +z.  ``radius`` is R (m),
    the length scale every expression may use.  Subclasses are the kinds (module docstring)."""

    radius: float  # m, the length scale R

    kind: ClassVar[str]
    noun: ClassVar[str]
    coordinates: ClassVar[tuple[str, str]]  # (around the axis, along the profile)
    ranges: ClassVar[dict] = {}  # coordinate -> Range
    measured: ClassVar[str | None] = None
    checks_profile: ClassVar[bool] = True
    radius_is: ClassVar[str] = "radius"
    free_rotation: ClassVar[bool] = False
    paper_well: ClassVar[bool] = False

    # -- the formula --------------------------------------------------------------------------

    def profile(self, R, u, ops) -> tuple:
        """(rho(u), z(u)) in m, with ``ops`` sympy or numpy (module docstring)."""
        raise NotImplementedError(f"the surface {self.kind!r} gives no profile formula")

    # -- what the layout's reading asks of a kind ------------------------------------------------

    @classmethod
    def keys(cls) -> tuple:
        """Its own [surface] keys (beyond kind and radius), in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls) if f.name != "radius")

    @classmethod
    def read(cls, table: dict, radius: float, parser) -> Surface:
        """The surface of a [surface] table whose kind and radius are checked: each own key a
        finite number (``parser.number`` refuses anything else, naming the key)."""
        own = {key: parser.number(table[key], f"surface.{key}") for key in cls.keys()}
        return cls(radius, **own)

    def parse_curve(self, parser, parameter_symbols: set, shape) -> tuple | None:
        """The profile parsed from the layout's text, (u, rho(u), z(u)) SymPy, or None for a
        kind whose profile is its formula (every kind but ``revolution``)."""
        return None

    def check_names(self, parser, parameter_symbols: set, shape) -> None:
        """Refuse a name of its own that a parameter or shape variable takes (none here)."""

    # -- the derivation (SymPy) ---------------------------------------------------------------

    def curve(self, layout) -> tuple:
        """(u, rho(u), z(u)): u the Symbol of the profile coordinate, rho and z SymPy in u, the
        parameters and R (m)."""
        import sympy as sp

        u = sp.Symbol(self.coordinates[1])
        return (u, *self.profile(layout.radius, u, sp))

    def placed(self, layout, along) -> tuple:
        """(rho, z) (m, SymPy) at the profile value ``along`` (an expression in the shape)."""
        import sympy as sp

        return self.profile(layout.radius, along, sp)

    def position(self, layout, coordinates: dict):
        """Body-frame position of a mass given by its two coordinates, a 3x1 SymPy Matrix (m)."""
        import sympy as sp

        around, along = (coordinates[key] for key in self.coordinates)
        rho, z = self.placed(layout, along)
        return sp.Matrix([rho * sp.cos(around), rho * sp.sin(around), z])

    # -- the box check (NumPy) ----------------------------------------------------------------

    def distance(self, x, y, z):
        """What a Cartesian position (arrays, m) must hold equal to R (``measured``)."""
        raise NotImplementedError(f"a {self.noun} takes no position")

    def profile_key(self, where: str, name: str) -> tuple[str, str]:
        """(key, subject) a message about rho or z (``name``) at the mass ``where`` names: the
        mass's profile coordinate, and "rho " or "z " before the problem."""
        return f"{where}.{self.coordinates[1]}", f"{name} "

    # -- the drawing (NumPy) ------------------------------------------------------------------

    def profile_function(self, layout):
        """u (array) -> (rho, z) (arrays of u's shape, m), parameters substituted."""

        def rho_z(u):
            u = np.asarray(u, dtype=float)
            return tuple(np.broadcast_to(v, u.shape) for v in self.profile(self.radius, u, np))

        return rho_z

    def drawn_coordinates(self, reached, heights) -> np.ndarray:
        """The profile values of the parallels a wireframe draws: ``reached()`` (low, high) the
        profile values the masses take over the box, padded by a quarter of that span (at
        least 0.1 R), in 9 steps.  ``heights()``, (low, high) m of the tracks, is for kinds
        that draw by height."""
        low, high = reached()
        pad = max(0.25 * (high - low), 0.1 * self.radius)
        return np.linspace(low - pad, high + pad, 9)

    # -- words --------------------------------------------------------------------------------

    @property
    def described(self) -> str:
        """The surface and R in words: "sphere of radius R", "surface of revolution (length
        scale R)"."""
        if self.radius_is == "radius":
            return f"{self.noun} of radius R"
        return f"{self.noun} ({self.radius_is} R)"


class _Registry(Mapping):
    """kind -> Surface subclass, in the order registered (a read-only mapping)."""

    def __init__(self):
        self._kinds = {}

    def register(self, kind: type) -> type:
        """Add a Surface subclass under its ``kind`` (a class decorator: returns it);
        TypeError if it does not describe itself, SurfaceKindError if the kind is taken."""
        _check_kind(kind)
        if kind.kind in self._kinds:
            raise SurfaceKindError(f"the surface kind {kind.kind!r} is registered already")
        self._kinds[kind.kind] = kind
        return kind

    def unregister(self, name: str) -> None:
        """Remove the kind ``name`` (one a test or a plugin registered)."""
        self[name]  # an unknown name: the one-line error
        del self._kinds[name]

    def __getitem__(self, name) -> type:
        if name not in self:
            raise SurfaceKindError(
                f"the surface kind must be one of {', '.join(self._kinds)}, not {name!r}"
            )
        return self._kinds[name]

    def __contains__(self, name) -> bool:
        return isinstance(name, str) and name in self._kinds

    def __iter__(self):
        return iter(tuple(self._kinds))

    def __len__(self) -> int:
        return len(self._kinds)

    def mass_coordinates(self) -> tuple:
        """Every kind's coordinate names, each once, in the order registered."""
        return tuple(dict.fromkeys(key for kind in self.values() for key in kind.coordinates))

    def surface_keys(self) -> tuple:
        """Every kind's own [surface] keys, each once, in the order registered."""
        return tuple(dict.fromkeys(key for kind in self.values() for key in kind.keys()))

    def kind_of(self, coordinate: str) -> str:
        """The first kind whose coordinates hold ``coordinate``."""
        return next(name for name, kind in self.items() if coordinate in kind.coordinates)


def _check_kind(kind) -> None:
    """TypeError naming what a would-be Surface kind lacks."""
    if not (
        isinstance(kind, type) and issubclass(kind, Surface) and dataclasses.is_dataclass(kind)
    ):
        raise TypeError("a surface kind is a dataclass subclassing Surface")
    name = getattr(kind, "kind", None)
    if not isinstance(name, str) or not re.fullmatch(r"[a-z][a-z0-9_]*", name):
        raise TypeError("a surface kind needs a kind of lower-case letters, digits and _")
    coordinates = getattr(kind, "coordinates", None)
    if not (
        isinstance(coordinates, tuple)
        and len(coordinates) == 2
        and all(isinstance(c, str) and c.isidentifier() for c in coordinates)
        and len(set(coordinates)) == 2
        and not set(coordinates) & set(_TAKEN_MASS_KEYS)
    ):
        raise TypeError(
            f"the surface {name!r} needs two coordinate names (not name, mass or position)"
        )
    if not isinstance(getattr(kind, "noun", None), str):
        raise TypeError(f"the surface {name!r} needs a noun")
    if set(kind.keys()) & set(_TAKEN_SURFACE_KEYS):
        raise TypeError(f"the surface {name!r} may not take the keys kind and radius")
    if not set(kind.ranges) <= set(coordinates):
        raise TypeError(f"the surface {name!r} gives ranges for coordinates it does not have")


SURFACES = _Registry()
register_surface = SURFACES.register


@register_surface
@dataclass(frozen=True)
class Sphere(Surface):
    """The sphere of radius R about the origin: rho = R cos(latitude), z = R sin(latitude)."""

    kind: ClassVar[str] = "sphere"
    noun: ClassVar[str] = "sphere"
    coordinates: ClassVar[tuple] = ("longitude", "latitude")
    ranges: ClassVar[dict] = {"latitude": Range(-math.pi / 2, math.pi / 2, "rad", "+-pi/2")}
    measured: ClassVar[str] = "distance from the centre"
    checks_profile: ClassVar[bool] = False  # rho >= 0 is the latitude's range
    free_rotation: ClassVar[bool] = True
    paper_well: ClassVar[bool] = True

    def profile(self, R, u, ops):
        return R * ops.cos(u), R * ops.sin(u)

    def distance(self, x, y, z):
        return np.sqrt(x * x + y * y + z * z)

    def drawn_coordinates(self, reached, heights):
        return np.linspace(-np.pi / 2, np.pi / 2, 13)  # pole to pole


@register_surface
@dataclass(frozen=True)
class Cylinder(Surface):
    """The cylinder of radius R about +z: rho = R, z = height."""

    kind: ClassVar[str] = "cylinder"
    noun: ClassVar[str] = "cylinder"
    coordinates: ClassVar[tuple] = ("angle", "height")
    measured: ClassVar[str] = "distance from the axis"
    checks_profile: ClassVar[bool] = False  # rho = R everywhere
    free_rotation: ClassVar[bool] = True
    paper_well: ClassVar[bool] = True

    def profile(self, R, u, ops):
        return R, u

    def distance(self, x, y, z):
        return np.hypot(x, y)

    def drawn_coordinates(self, reached, heights):
        """The heights the tracks span, padded by a quarter of that span (at least R / 4)."""
        low, high = heights()
        pad = max(0.25 * (high - low), 0.25 * self.radius)
        return np.linspace(low - pad, high + pad, 7)


@register_surface
@dataclass(frozen=True)
class Revolution(Surface):
    """Any surface of revolution, its profile (rho(u), z(u)) written in the layout: ``rho`` and
    ``z`` (m) held as the layout's text (a string or a number), so that a layout read from its
    checked record needs no SymPy; :attr:`Layout.profile_curve` holds them parsed."""

    coordinate: str = field(metadata={"what": "the profile coordinate's name"})
    rho: str | float = field(metadata={"what": "in m"})  # rho(u), m, as written in the layout
    z: str | float = field(metadata={"what": "in m"})  # z(u), m, as written in the layout

    kind: ClassVar[str] = "revolution"
    noun: ClassVar[str] = "surface of revolution"
    coordinates: ClassVar[tuple] = ("longitude", "profile")
    radius_is: ClassVar[str] = "length scale"

    @classmethod
    def read(cls, table, radius, parser):
        """The profile coordinate's name (a name like a parameter's) and rho and z, each a
        number or an expression in quotes, kept as written (parsed with the parameters by
        parse_curve)."""
        coordinate = parser.identifier(table["coordinate"], "surface.coordinate")
        profile = {key: parser.formula(table[key], f"surface.{key}") for key in ("rho", "z")}
        return cls(radius, coordinate, **profile)

    def parse_curve(self, parser, parameter_symbols, shape):
        """(u, rho(u), z(u)) parsed with only u, the parameters (which hold R) and the functions
        allowed; LayoutError naming surface.rho or surface.z on a bad formula, or if neither
        uses u."""
        import sympy as sp

        self.check_names(parser, parameter_symbols, shape)
        u = sp.Symbol(self.coordinate)
        allowed = set(parameter_symbols) | {u}
        hint = f"the profile may use its coordinate {u}, the parameters and R"
        rho = parser.expression(self.rho, "surface.rho", allowed, hint)
        z = parser.expression(self.z, "surface.z", allowed, hint)
        if u not in rho.free_symbols | z.free_symbols:
            parser.fail(
                "surface.rho",
                f"neither rho nor z uses the profile coordinate {u}: the profile must be a curve "
                f"(rho({u}), z({u}))",
            )
        return u, rho, z

    def check_names(self, parser, parameter_symbols, shape):
        """The profile coordinate's name must be neither a parameter nor a shape variable."""
        name = self.coordinate
        if name in {symbol.name for symbol in parameter_symbols}:
            parser.fail("surface.coordinate", f"'{name}' is already a parameter; name it otherwise")
        if name in {variable.name for variable in shape}:
            parser.fail(
                "surface.coordinate", f"'{name}' is already a shape variable; name it otherwise"
            )

    def curve(self, layout):
        return layout.profile_curve

    def placed(self, layout, along):
        u, rho, z = layout.profile_curve
        return rho.subs(u, along), z.subs(u, along)

    def profile_key(self, where, name):
        return f"surface.{name}", ""

    def profile_function(self, layout):
        import sympy as sp

        u, rho, z = layout.profile_curve
        curves = [sp.lambdify(u, expr.subs(layout.values), "numpy") for expr in (rho, z)]

        def rho_z(profile):
            profile = np.asarray(profile, dtype=float)
            with np.errstate(all="ignore"):
                return tuple(np.broadcast_to(f(profile), profile.shape) for f in curves)

        return rho_z
