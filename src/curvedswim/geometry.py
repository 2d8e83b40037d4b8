"""Geometry of a two-variable shape space: the curvature map and the Stokes bound.

For a layout with two shape variables (s1, s2) the force-free body turns, per
cycle of a closed loop in shape space, by the integral of the curvature 2-form
F = F_12 over the region the loop encloses (counter-clockwise in (s1, s2)).  This
module evaluates F on a grid of the layout's box (:func:`curvature_map`), bounds
what any simple loop can reach (:func:`stokes_bound`) and finds where the
curvature of one sign is concentrated (:func:`region_centre`).  Nothing here
solves an optimisation: the optimiser, the reproduction figures and the
animation all read it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["GeometryError", "curvature_map", "height_function", "region_centre", "stokes_bound"]


class GeometryError(ValueError):
    """A shape space these maps are not defined on (not two shape variables)."""


def height_function(numeric):
    """F(s1, s2) of a two-variable layout as a NumPy function (the curvature 2-form F_12)."""
    import sympy as sp

    model = numeric.model
    if len(model.shape) != 2:
        raise GeometryError(
            f"the curvature map and the Stokes bound need two shape variables, not "
            f"{len(model.shape)} ({', '.join(numeric.names)})"
        )
    return sp.lambdify(model.shape, model.evaluate(model.height_function), "numpy")


def curvature_map(numeric, resolution: int = 400) -> tuple:
    """(s1 (R,), s2 (R,), F (R, R)) on cell centres of the layout's box; F[j, i] at (s1_i, s2_j).

    >>> from curvedswim import ShapeDynamics, load_layout
    >>> from curvedswim.numeric import NumericModel
    >>> try:
    ...     curvature_map(NumericModel(ShapeDynamics(load_layout("three_arms"))))
    ... except GeometryError as error:
    ...     print(*str(error).split(", not "), sep=",\\nnot ")
    the curvature map and the Stokes bound need two shape variables,
    not 4 (theta_h, theta_1, theta_2, theta_3)
    """
    function = height_function(numeric)  # first: it refuses a layout without two shape variables
    layout = numeric.layout
    (low1, low2), (high1, high2) = layout.lower, layout.upper
    s1 = low1 + (np.arange(resolution) + 0.5) * (high1 - low1) / resolution
    s2 = low2 + (np.arange(resolution) + 0.5) * (high2 - low2) / resolution
    grid1, grid2 = np.meshgrid(s1, s2)
    F = np.broadcast_to(function(grid1, grid2), grid1.shape).astype(float)
    return s1, s2, F


def stokes_bound(numeric, resolution: int = 1200) -> tuple[float, float]:
    """(int F+ ds, int F- ds) over the layout's box (rad), by the midpoint rule.

    A simple loop's force-free displacement is the integral of F over what it
    encloses (counter-clockwise in (s1, s2)), so it lies between the second and
    the first of these.

    >>> from curvedswim import ShapeDynamics, load_layout
    >>> from curvedswim.numeric import NumericModel
    >>> positive, negative = stokes_bound(NumericModel(ShapeDynamics(load_layout("paper2022"))))
    >>> round(positive, 4), negative
    (0.0243, 0.0)
    """
    s1, s2, F = curvature_map(numeric, resolution)
    cell = (s1[1] - s1[0]) * (s2[1] - s2[0])
    return float(np.sum(np.clip(F, 0, None)) * cell), float(np.sum(np.clip(F, None, 0)) * cell)


def region_centre(numeric, sign_of_region: int, resolution: int = 200) -> np.ndarray:
    """The centroid of the curvature of the wanted sign (+1 or -1), weighted by |F|: the point
    a loop that collects that curvature goes round."""
    s1, s2, F = curvature_map(numeric, resolution)
    weight = np.clip(sign_of_region * F, 0, None)
    grid1, grid2 = np.meshgrid(s1, s2)
    return np.array([np.sum(weight * grid1), np.sum(weight * grid2)]) / np.sum(weight)
