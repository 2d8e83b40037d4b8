"""A layout's expressions evaluated over its shape box: the samples of the box, the values of an
expression there, and the check that every mass stays on the surface for every shape.

Loading a layout (:func:`curvedswim.model.layout.load_layout`) runs :func:`check_on_surface` on
a text it has not checked before and keeps what the check found in the model cache; the symbolic
models sample the box the same way to check their inertia.  SymPy is imported where an expression is
evaluated, not with this module.

Samples alone miss a pole that falls between them (``0.0001/(b - 0.12345)``), so
:func:`singular_point` also reads each expression's own conditions of finiteness: every
denominator (and the cosine under a tangent) must not vanish, the argument of a logarithm must be
positive, of a square root (or any fractional power) non-negative, of asin/acos within [-1, 1].
Each condition is a function of the shape; it is looked for over the whole box: a sign change
between neighbouring samples (then a root by bisection: it cannot be missed), and a local
minimisation from the samples nearest to breaking it (a zero that touches without crossing).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import sympy as sp

    from .layout_schema import Layout

__all__ = [
    "check_on_surface",
    "describe_point",
    "evaluate_on_box",
    "shape_samples",
    "singular_point",
]

# A condition "nonzero" or "positive" is broken where the function comes within this fraction of
# its largest size over the box of zero (the expression grows by 1e10 over its size there)
VANISHING = 1e-10


def shape_samples(layout: Layout, points_per_variable: int | None = None) -> np.ndarray:
    """A grid over the shape box, corners included: array of shape (n, N)."""
    n = len(layout.shape)
    if points_per_variable is None:
        points_per_variable = max(3, min(41, int(round(4000 ** (1.0 / n)))))
    axes = [np.linspace(v.min, v.max, points_per_variable) for v in layout.shape]
    return np.array([grid.ravel() for grid in np.meshgrid(*axes, indexing="ij")])


def evaluate_on_box(layout: Layout, expr: sp.Expr, samples: np.ndarray) -> np.ndarray:
    """Values of ``expr`` (parameters substituted) at the shape samples, shape (N,)."""
    import sympy as sp

    function = sp.lambdify(layout.shape_symbols, expr.subs(layout.values), modules="numpy")
    with np.errstate(all="ignore"):
        values = np.asarray(function(*samples), dtype=complex)
    return np.broadcast_to(values, samples.shape[1:]).copy()


def describe_point(layout: Layout, point) -> str:
    return ", ".join(f"{v.name}={x:.4g}" for v, x in zip(layout.shape, point))


def check_on_surface(layout: Layout) -> dict:
    """Every coordinate must be real and finite over the shape box and within its surface's
    ``ranges`` (latitudes within [-pi/2, pi/2]), Cartesian positions on the surface, and, on a
    kind that ``checks_profile`` (a surface of revolution), the profile at every mass's profile
    value real, finite and rho >= 0 (LayoutError if not).

    Returns what the check found, JSON-able: for every coordinate (``mass[0] (m_h).latitude``,
    ``mass[1] (m).position[2]``, ...), every Cartesian mass's distance from the centre (the
    axis on a cylinder; ``... .position distance``) and on a kind that checks its profile every
    mass's rho and z (``... .profile rho``, ``... .profile z``, m) its [min, max] over the box.
    """
    samples = shape_samples(layout)
    surface = layout.surface
    found = {}
    for index, mass in enumerate(layout.masses):
        where = f"mass[{index}] ({mass.name})"
        for key, expr in mass.coordinates.items():
            values = _coordinate_values(layout, f"{where}.{key}", key, expr, samples, found)
            if key in surface.ranges:
                _check_range(layout, f"{where}.{key}", surface.ranges[key], values[0], samples)
            if key == "position":
                found.update(_check_distance(layout, where, values, samples))
        if surface.checks_profile and surface.coordinates[1] in mass.coordinates:
            found.update(_check_profile(layout, index, mass, samples))
    return found


def _coordinate_values(layout: Layout, label: str, key: str, expr, samples, found) -> list:
    """The values over the box samples (N,) of one coordinate, or of each component of a
    position; LayoutError naming ``label`` where one is not finite and real; their
    [min, max] recorded in ``found``."""
    components = list(expr) if key == "position" else [expr]
    values = []
    for axis, component in enumerate(components):
        name = label + (f"[{axis}]" if key == "position" else "")
        value = evaluate_on_box(layout, component, samples)
        bad = ~np.isfinite(value) | (np.abs(value.imag) > 1e-12)
        if bad.any():
            point = samples[:, np.argmax(bad)]
            raise layout.error(
                name, f"is not a finite real number at {describe_point(layout, point)}"
            )
        _refuse_singular(layout, name, component, samples)
        values.append(value.real)
        found[name] = [float(value.real.min()), float(value.real.max())]
    return values


def _check_range(layout: Layout, label: str, allowed, values: np.ndarray, samples) -> None:
    """LayoutError naming ``label`` where ``values`` leave the Range ``allowed``."""
    centre = 0.5 * (allowed.low + allowed.high)
    worst = np.argmax(np.abs(values - centre))
    if not allowed.low - 1e-12 <= values[worst] <= allowed.high + 1e-12:
        coordinate = label.rpartition(".")[2]
        raise layout.error(
            label,
            f"off the surface: {coordinate} {values[worst]:.4g} {allowed.unit} is beyond "
            f"{allowed.words} at {describe_point(layout, samples[:, worst])}",
        )


def _check_distance(layout: Layout, where: str, values: list, samples) -> dict:
    """A Cartesian position's distance (its surface's ``measured``) must be the radius, to
    1e-9 R; its [min, max] (m)."""
    surface = layout.surface
    radius = surface.radius
    distance = surface.distance(*values)
    found = {f"{where}.position distance": [float(distance.min()), float(distance.max())]}
    worst = np.argmax(np.abs(distance - radius))
    if abs(distance[worst] - radius) > 1e-9 * radius:
        raise layout.error(
            f"{where}.position",
            f"off the surface: {surface.measured} is {distance[worst]:.6g} m, not the "
            f"radius {radius} m, at {describe_point(layout, samples[:, worst])}",
        )
    return found


def _refuse_singular(layout: Layout, label: str, expr, samples: np.ndarray) -> None:
    """LayoutError naming ``label`` and a shape point where ``expr`` is not finite (a pole or a
    domain left between the samples: :func:`singular_point`)."""
    singular = singular_point(layout, expr, samples)
    if singular is not None:
        point, why = singular
        raise layout.error(label, f"is not finite at {describe_point(layout, point)} ({why} there)")


def _check_profile(layout: Layout, index: int, mass, samples: np.ndarray) -> dict:
    """rho and z of one mass at its profile value over the box samples: finite, real and
    rho >= 0 (LayoutError naming its surface's ``profile_key``: surface.rho or surface.z on a
    surface of revolution, and the mass); their [min, max] (m)."""
    surface = layout.surface
    where = f"mass[{index}] ({mass.name})"
    placed = surface.placed(layout, mass.coordinates[surface.coordinates[1]])
    found = {}
    for name, expr in zip(("rho", "z"), placed):
        key, subject = surface.profile_key(where, name)
        value = evaluate_on_box(layout, expr, samples)
        bad = ~np.isfinite(value) | (np.abs(value.imag) > 1e-12)
        if bad.any():
            point = describe_point(layout, samples[:, np.argmax(bad)])
            raise layout.error(
                key,
                f"{subject}is not a finite real number at the profile value of {where} at {point}",
            )
        singular = singular_point(layout, expr, samples)
        if singular is not None:
            point, why = singular
            raise layout.error(
                key,
                f"{subject}is not finite at the profile value of {where} at "
                f"{describe_point(layout, point)} ({why} there)",
            )
        if name == "rho" and value.real.min() < 0:
            worst = np.argmin(value.real)
            raise layout.error(
                key,
                f"{subject}is negative ({value.real[worst]:.4g} m) at the profile value of {where} "
                f"at {describe_point(layout, samples[:, worst])}: rho is a distance from the axis",
            )
        found[f"{where}.profile {name}"] = [float(value.real.min()), float(value.real.max())]
    return found


def _conditions(expr) -> list:
    """The conditions under which ``expr`` (a SymPy expression) is finite and real, innermost
    first: a list of (kind, function, what) with kind "nonzero", "positive" or "nonnegative",
    the function a SymPy expression and what a few words naming it."""
    import sympy as sp

    found = []
    for node in sp.postorder_traversal(expr):
        if isinstance(node, sp.Pow):
            condition = _power_condition(node)
        else:
            condition = next(
                (rule(node) for kind, rule in _function_conditions() if isinstance(node, kind)),
                None,
            )
        if condition is None:
            continue
        kind, function, what = condition
        if function.free_symbols and (kind, function) not in [c[:2] for c in found]:
            found.append((kind, function, what))
    return found


def _power_condition(node):
    """The condition of a power base**exponent (kind, function, what), or None when it holds
    everywhere (a non-negative integer power, or a number's)."""
    base, exponent = node.base, node.exp
    if not base.free_symbols:
        return None
    if not exponent.is_number:
        return "positive", base, "the base of a power"
    if exponent.is_integer:
        return ("nonzero", base, "the denominator") if exponent.is_negative else None
    if exponent.is_negative:
        return "positive", base, "the base of a negative power"
    return "nonnegative", base, "the argument of a root"


def _function_conditions() -> tuple:
    """(SymPy function class, node -> (kind, function, what)) of the functions defined on
    part of the real line only."""
    import sympy as sp

    return (
        (sp.log, lambda node: ("positive", node.args[0], "the argument of log")),
        (sp.tan, lambda node: ("nonzero", sp.cos(node.args[0]), "the cosine under tan")),
        (
            (sp.asin, sp.acos),
            lambda node: (
                "nonnegative",
                1 - node.args[0] ** 2,
                f"1 - (the argument of {node.func})^2",
            ),
        ),
        (
            sp.acosh,
            lambda node: ("nonnegative", node.args[0] - 1, "the argument of acosh minus 1"),
        ),
        (
            sp.atanh,
            lambda node: ("positive", 1 - node.args[0] ** 2, "1 - (the argument of atanh)^2"),
        ),
        (
            sp.atan2,
            lambda node: (
                "positive",
                node.args[0] ** 2 + node.args[1] ** 2,
                "the arguments of atan2",
            ),
        ),
    )


def _holds(kind: str, function) -> bool:
    """Whether SymPy proves the condition for every real value of the shape symbols."""
    proved = function.is_nonnegative if kind == "nonnegative" else function.is_positive
    return bool(proved) or (kind == "nonzero" and bool(function.is_negative))


def _factors(function) -> list:
    """The factors whose zeros are ``function``'s: a product vanishes where a factor does, a
    power or an absolute value where its base does (so a double zero becomes a crossing)."""
    import sympy as sp

    if isinstance(function, sp.Mul):
        return [f for factor in function.args for f in _factors(factor)]
    if isinstance(function, sp.Pow) and function.exp.is_number and function.exp.is_positive:
        return _factors(function.base)
    if isinstance(function, sp.Abs):
        return _factors(function.args[0])
    return [function] if function.free_symbols else []


def singular_point(layout: Layout, expr: sp.Expr, samples: np.ndarray):
    """Where in the shape box ``expr`` (parameters not yet substituted) stops being finite and
    real between or at the samples: (point (n,), a few words why) or None when it is finite and
    real over the whole box.  See the module docstring for how the box is searched."""
    import sympy as sp

    guarded = (sp.log, sp.tan, sp.asin, sp.acos, sp.acosh, sp.atanh, sp.atan2)
    shape = set(layout.shape_symbols)
    if not any(
        node.free_symbols & shape
        and (not isinstance(node, sp.Pow) or not (node.exp.is_integer and node.exp.is_nonnegative))
        for node in expr.atoms(sp.Pow, *guarded)
    ):
        return None  # no denominator, root or guarded function of the shape: nothing to search
    expr = expr.subs(layout.values)
    symbols = layout.shape_symbols
    real = {symbol: sp.Dummy(symbol.name, real=True) for symbol in symbols}
    for kind, function, what in _conditions(expr):
        pieces = _factors(function) if kind == "nonzero" else [function]
        for piece in pieces:
            if _holds(kind, piece.subs(real)):
                continue  # proved for every real shape (R**2 + u**2 > 0): nothing to search
            point = _breaking_point(
                layout, sp.lambdify(symbols, piece, modules="numpy"), kind, samples
            )
            if point is not None:
                text = str(function)
                named = f"{what} {text}" if len(text) <= 60 else what
                verb = {
                    "nonzero": "vanishes",
                    "positive": "is not positive",
                    "nonnegative": "is negative",
                }[kind]
                return point, f"{named} {verb}"
    return None


def _breaking_point(layout: Layout, function, kind: str, samples: np.ndarray):
    """A point of the box (n,) where ``function`` (a NumPy function of the shape) breaks the
    condition ``kind``, or None."""
    with np.errstate(all="ignore"):
        values = np.broadcast_to(
            np.asarray(function(*samples), dtype=complex), samples.shape[1:]
        ).copy()
    if (~np.isfinite(values) | (np.abs(values.imag) > 1e-12)).any():
        return samples[:, np.argmax(~np.isfinite(values) | (np.abs(values.imag) > 1e-12))]
    values = values.real
    scale = max(float(np.max(np.abs(values))), 1e-300)
    if kind == "nonzero":
        sign = 1.0 if np.count_nonzero(values > 0) >= np.count_nonzero(values < 0) else -1.0
    else:
        sign = 1.0
    signed = sign * values
    if kind == "nonnegative":
        broken = signed < -VANISHING * scale
    elif kind == "nonzero":  # a sign change is looked for next
        broken = np.abs(values) <= VANISHING * scale
    else:
        broken = signed <= VANISHING * scale
    if broken.any():  # at a sample: the grid check reports most of these first
        return samples[:, np.argmax(broken)]
    if kind == "nonzero":
        crossing = _sign_change(layout, signed, samples)
        if crossing is not None:  # a root on the segment between two neighbours
            a, b = crossing

            return _bisect(function, a, b)
    # a zero that touches without crossing, or a dip between samples: minimise from the samples
    # nearest to breaking the condition (SciPy imported only here: most layouts never get here)
    from scipy.optimize import minimize

    bounds = list(zip(layout.lower, layout.upper))

    def objective(x):
        with np.errstate(all="ignore"):
            value = sign * float(np.real(function(*x)))
        return value if math.isfinite(value) else -math.inf

    for start in np.argsort(signed)[:STARTS]:
        result = minimize(
            objective,
            samples[:, start],
            method="L-BFGS-B",
            bounds=bounds,
            options={"ftol": 1e-15, "gtol": 1e-14, "maxiter": 200},
        )
        value = objective(result.x)
        limit = -VANISHING * scale if kind == "nonnegative" else VANISHING * scale
        if (value < limit) if kind == "nonnegative" else (value <= limit):
            return np.asarray(result.x, dtype=float)
    return None


def _bisect(function, first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """The point between ``first`` and ``second`` (n,) where ``function`` changes sign, by
    bisection to the last bit."""
    low, high = 0.0, 1.0
    sign_low = np.sign(float(np.real(function(*first))))
    for _ in range(64):
        middle = 0.5 * (low + high)
        with np.errstate(all="ignore"):
            value = float(np.real(function(*(first + middle * (second - first)))))
        if value == 0 or not math.isfinite(value):
            return first + middle * (second - first)
        if np.sign(value) == sign_low:
            low = middle
        else:
            high = middle
    return first + 0.5 * (low + high) * (second - first)


STARTS = 3  # local minimisations per condition, from the samples nearest to breaking it


def _sign_change(layout: Layout, values: np.ndarray, samples: np.ndarray):
    """Two neighbouring samples (points (n,)) of the grid of :func:`shape_samples` between which
    ``values`` (N,) change sign, or None."""
    n = len(layout.shape)
    points = round(values.size ** (1.0 / n))
    if points**n != values.size:
        return None  # not the grid of shape_samples
    grid = values.reshape((points,) * n)
    coordinates = samples.reshape((n,) + (points,) * n)
    for axis in range(n):
        lower = np.take(grid, range(points - 1), axis=axis)
        upper = np.take(grid, range(1, points), axis=axis)
        changed = np.sign(lower) != np.sign(upper)
        if changed.any():
            index = np.unravel_index(np.argmax(changed), changed.shape)
            following = list(index)
            following[axis] += 1
            first = coordinates[(slice(None),) + tuple(index)]
            second = coordinates[(slice(None),) + tuple(following)]
            return first, second
    return None
