"""A layout's expressions evaluated over its shape box: the samples of the box, the values of an
expression there, and the check that every mass stays on the surface for every shape.

Loading a layout (:func:`curvedswim.layout.load_layout`) runs :func:`check_on_surface` on a text
it has not checked before and keeps what the check found in the model cache; the symbolic models
sample the box the same way to check their inertia.  SymPy is imported where an expression is
evaluated, not with this module.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import sympy as sp

    from .layout import Layout

__all__ = ["check_on_surface", "describe_point", "evaluate_on_box", "shape_samples"]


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
    """Every coordinate must be real and finite over the shape box, latitudes
    within [-pi/2, pi/2], Cartesian positions on the surface, and on a surface of revolution
    the profile at every mass's profile value real, finite and rho >= 0 (LayoutError if not).

    Returns what the check found, JSON-able: for every coordinate (``mass[0] (m_h).latitude``,
    ``mass[1] (m).position[2]``, ...), every Cartesian mass's distance from the centre (the
    axis on a cylinder; ``... .position distance``) and on a surface of revolution every mass's
    rho and z (``... .profile rho``, ``... .profile z``, m) its [min, max] over the box.
    """
    samples = shape_samples(layout)
    radius = layout.surface.radius
    found = {}
    for index, mass in enumerate(layout.masses):
        where = f"mass[{index}] ({mass.name})"
        for key, expr in mass.coordinates.items():
            components = list(expr) if key == "position" else [expr]
            values = []
            for axis, component in enumerate(components):
                label = f"{where}.{key}" + (f"[{axis}]" if key == "position" else "")
                value = evaluate_on_box(layout, component, samples)
                bad = ~np.isfinite(value) | (np.abs(value.imag) > 1e-12)
                if bad.any():
                    point = samples[:, np.argmax(bad)]
                    raise layout.error(
                        label, f"is not a finite real number at {describe_point(layout, point)}"
                    )
                values.append(value.real)
                found[label] = [float(value.real.min()), float(value.real.max())]
            if key == "latitude":
                worst = np.argmax(np.abs(values[0]))
                if abs(values[0][worst]) > math.pi / 2 + 1e-12:
                    raise layout.error(
                        f"{where}.latitude",
                        f"off the surface: latitude {values[0][worst]:.4g} rad is beyond "
                        f"+-pi/2 at {describe_point(layout, samples[:, worst])}",
                    )
            if key == "position":
                x, y, z = values
                distance = (
                    np.hypot(x, y)
                    if layout.surface.kind == "cylinder"
                    else np.sqrt(x * x + y * y + z * z)
                )
                found[f"{where}.position distance"] = [float(distance.min()), float(distance.max())]
                worst = np.argmax(np.abs(distance - radius))
                if abs(distance[worst] - radius) > 1e-9 * radius:
                    measured = (
                        "distance from the axis"
                        if layout.surface.kind == "cylinder"
                        else "distance from the centre"
                    )
                    raise layout.error(
                        f"{where}.position",
                        f"off the surface: {measured} is {distance[worst]:.6g} m, not the "
                        f"radius {radius} m, at {describe_point(layout, samples[:, worst])}",
                    )
        if layout.surface.kind == "revolution" and "profile" in mass.coordinates:
            found.update(_check_profile(layout, index, mass, samples))
    return found


def _check_profile(layout: Layout, index: int, mass, samples: np.ndarray) -> dict:
    """rho(profile(s)) and z(profile(s)) of one mass over the box samples: finite, real and
    rho >= 0 (LayoutError naming surface.rho or surface.z and the mass if not); their
    [min, max] (m)."""
    u, rho, z = layout.profile_curve
    profile = mass.coordinates["profile"]
    where = f"mass[{index}] ({mass.name})"
    found = {}
    for key, expr in (("rho", rho), ("z", z)):
        value = evaluate_on_box(layout, expr.subs(u, profile), samples)
        bad = ~np.isfinite(value) | (np.abs(value.imag) > 1e-12)
        if bad.any():
            point = describe_point(layout, samples[:, np.argmax(bad)])
            raise layout.error(
                f"surface.{key}",
                f"is not a finite real number at the profile value of {where} at {point}",
            )
        if key == "rho" and value.real.min() < 0:
            worst = np.argmin(value.real)
            raise layout.error(
                "surface.rho",
                f"is negative ({value.real[worst]:.4g} m) at the profile value of {where} at "
                f"{describe_point(layout, samples[:, worst])}: rho is a distance from the axis",
            )
        found[f"{where}.profile {key}"] = [float(value.real.min()), float(value.real.max())]
    return found
