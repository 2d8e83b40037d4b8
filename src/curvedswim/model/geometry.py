"""Geometry of the shape space: the curvature map and the Stokes bound (two shape variables),
the curvature 2-form and the bounds of its coordinate planes (any number).

For a layout with two shape variables (s1, s2) the force-free body turns, per
cycle of a closed loop in shape space, by the integral of the curvature 2-form
F = F_12 over the region the loop encloses (counter-clockwise in (s1, s2)).  This
module evaluates F on a grid of the layout's box (:func:`curvature_map`), bounds
what any simple loop can reach (:func:`stokes_bound`) and finds where the
curvature of one sign is concentrated (:func:`region_centre`).  Nothing here
solves an optimisation: the optimiser, the reproduction figures and the
animation all read it.

With n > 2 shape variables the displacement of a loop is the integral of the
2-form F = sum_{i<j} F_ij ds_i ^ ds_j over any surface the loop bounds
(:func:`curvature_functions`).  :func:`projection_bounds` bounds each plane's
part: the Stokes bound of the largest (and the most negative) F_ij that the
other variables allow at each point of the box's projection onto the (s_i, s_j)
plane; :func:`curvedswim.optimal.loops.projection_report` says how these bound
a loop's displacement.
"""

from __future__ import annotations

import numpy as np
from ..errors import CurvedswimError

__all__ = [
    "GeometryError",
    "curvature_functions",
    "curvature_map",
    "height_function",
    "pair_name",
    "projection_bounds",
    "region_centre",
    "stokes_bound",
]

# of F's evaluations per plane for projection_bounds: ~0.1 s of NumPy each
PROJECTION_EVALUATIONS = 2_000_000


class GeometryError(CurvedswimError):
    """A shape space these maps are not defined on (not two shape variables)."""


def height_function(numeric):
    """F(s1, s2) of a two-variable layout as a NumPy function (the curvature 2-form F_12).

    Parameters
    ----------
    numeric : NumericModel
        The model of a layout with two shape variables (s1, s2).

    Returns
    -------
    callable
        ``F(s1, s2)`` (rad per unit of s1 s2), NumPy arrays of any broadcastable shapes in, of
        their broadcast shape out.

    Raises
    ------
    GeometryError
        The layout has not two shape variables.
    """
    import sympy as sp

    model = numeric.model
    if len(model.shape) != 2:
        raise GeometryError(
            f"the curvature map and the Stokes bound need two shape variables, not "
            f"{len(model.shape)} ({', '.join(numeric.names)})"
        )
    return sp.lambdify(model.shape, model.evaluate(model.height_function), "numpy")


def curvature_map(numeric, resolution: int = 400) -> tuple:
    r"""The curvature 2-form F on the cell centres of a grid of the layout's box.

    Parameters
    ----------
    numeric : NumericModel
        The model of a layout with two shape variables (s1, s2).
    resolution : int, optional
        R, the number of cells along each side of the box.

    Returns
    -------
    s1, s2 : numpy.ndarray
        Shape (R,) each: the cell centres along each shape variable (its unit: rad or m).
    F : numpy.ndarray
        Shape (R, R): F[j, i] = F_12(s1[i], s2[j]) (rad per unit of s1 s2).

    Raises
    ------
    GeometryError
        The layout has not two shape variables.

    Examples
    --------
    >>> from curvedswim import ShapeDynamics, load_layout
    >>> from curvedswim.model.numeric import NumericModel
    >>> try:
    ...     curvature_map(NumericModel(ShapeDynamics(load_layout("three_arms"))))
    ... except GeometryError as error:
    ...     print(*str(error).split(", not "), sep=",\nnot ")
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
    """The integrals of F's positive and negative parts over the layout's box.

    A simple loop's force-free displacement is the integral of F over what it
    encloses (counter-clockwise in (s1, s2)), so it lies between the second and
    the first of these.

    Parameters
    ----------
    numeric : NumericModel
        The model of a layout with two shape variables (s1, s2).
    resolution : int, optional
        The number of cells of the midpoint rule along each side of the box.

    Returns
    -------
    positive : float
        The integral of max(F, 0) over the box (rad), >= 0.
    negative : float
        The integral of min(F, 0) over the box (rad), <= 0.

    Raises
    ------
    GeometryError
        The layout has not two shape variables.

    Examples
    --------
    >>> from curvedswim import ShapeDynamics, load_layout
    >>> from curvedswim.model.numeric import NumericModel
    >>> positive, negative = stokes_bound(NumericModel(ShapeDynamics(load_layout("paper2022"))))
    >>> round(positive, 4), negative
    (0.0243, 0.0)
    """
    s1, s2, F = curvature_map(numeric, resolution)
    cell = (s1[1] - s1[0]) * (s2[1] - s2[0])
    return float(np.sum(np.clip(F, 0, None)) * cell), float(np.sum(np.clip(F, None, 0)) * cell)


def region_centre(numeric, sign_of_region: int, resolution: int = 200) -> np.ndarray:
    """The centroid of the curvature of the wanted sign, weighted by |F|: the point a loop that
    collects that curvature goes round.

    Parameters
    ----------
    numeric : NumericModel
        The model of a layout with two shape variables (s1, s2).
    sign_of_region : int
        +1 (the positive curvature) or -1 (the negative).
    resolution : int, optional
        The number of grid cells along each side of the box.

    Returns
    -------
    numpy.ndarray
        Shape (2,): the centroid (s1, s2), in the shape variables' units (rad or m).
    """
    s1, s2, F = curvature_map(numeric, resolution)
    weight = np.clip(sign_of_region * F, 0, None)
    grid1, grid2 = np.meshgrid(s1, s2)
    return np.array([np.sum(weight * grid1), np.sum(weight * grid2)]) / np.sum(weight)


def curvature_functions(numeric) -> dict:
    """The components of the curvature 2-form that are not identically zero, as NumPy functions.

    Parameters
    ----------
    numeric : NumericModel
        The model of a layout with any number n of shape variables.

    Returns
    -------
    dict
        (i, j) -> ``F_ij(s_1, ..., s_n)`` (rad per unit of s_i s_j), for i < j (the
        components that are identically zero are left out); the arguments broadcast, the
        value has their broadcast shape.
    """
    import sympy as sp

    model = numeric.model
    n, F = len(model.shape), model.curvature
    return {
        (i, j): sp.lambdify(model.shape, model.evaluate(F[i, j]), "numpy")
        for i in range(n)
        for j in range(i + 1, n)
        if not F[i, j].is_zero
    }


def pair_name(names, i: int, j: int) -> str:
    """The key of the plane (s_i, s_j), as ``derive`` names the curvature form's components.

    Parameters
    ----------
    names : sequence of str
        The shape variables' names, in order.
    i, j : int
        The indices of the plane's two variables.

    Returns
    -------
    str
        ``"name_i,name_j"``.

    Examples
    --------
    >>> pair_name(("theta_h", "theta_v"), 0, 1)
    'theta_h,theta_v'
    """
    return f"{names[i]},{names[j]}"


def projection_bounds(numeric, resolution: int = 120) -> dict:
    """Per coordinate plane, the Stokes bound of F_ij over the box's projection onto it.

    With two shape variables this is :func:`stokes_bound`.

    The in-plane integral is the midpoint rule on ``resolution`` x ``resolution`` cells; the
    other variables are sampled on an even grid, ends included, of as many points each as
    :data:`PROJECTION_EVALUATIONS` allows (at least 3): of a smooth F, a grid maximum can fall
    a little short of the true one.  Planes where F_ij is identically zero give 0 and 0.

    Parameters
    ----------
    numeric : NumericModel
        The model of a layout with n >= 2 shape variables.
    resolution : int, optional
        The number of in-plane cells along each side of a plane's box.

    Returns
    -------
    dict
        ``"s_i,s_j"`` (:func:`pair_name`) -> {``"positive"``: iint max(0, max_rest F_ij)
        ds_i ds_j, ``"negative"``: iint min(0, min_rest F_ij) ds_i ds_j} (rad, floats), where
        max_rest and min_rest range over the other variables in their box.
    """
    layout, names = numeric.layout, numeric.names
    n = len(names)
    if n == 2:
        positive, negative = stokes_bound(numeric)
        return {pair_name(names, 0, 1): {"positive": positive, "negative": negative}}
    functions = curvature_functions(numeric)
    lower, upper = layout.lower, layout.upper
    cells = [lower + (np.arange(resolution)[:, None] + 0.5) * (upper - lower) / resolution]
    rest_points = max(3, int((PROJECTION_EVALUATIONS / resolution**2) ** (1 / (n - 2))))
    bounds = {}
    for i in range(n):
        for j in range(i + 1, n):
            key = pair_name(names, i, j)
            if (i, j) not in functions:
                bounds[key] = {"positive": 0.0, "negative": 0.0}
                continue
            others = [k for k in range(n) if k not in (i, j)]
            rest = np.meshgrid(
                *(np.linspace(lower[k], upper[k], rest_points) for k in others), indexing="ij"
            )
            rest = np.array([axis.ravel() for axis in rest])  # (n - 2, M)
            grid_i, grid_j = np.meshgrid(cells[0][:, i], cells[0][:, j], indexing="ij")
            highest = np.full(grid_i.shape, -np.inf)
            lowest = np.full(grid_i.shape, np.inf)
            chunk = max(1, PROJECTION_EVALUATIONS // (10 * resolution**2))
            for start in range(0, rest.shape[1], chunk):
                arguments = [None] * n
                arguments[i], arguments[j] = grid_i[..., None], grid_j[..., None]
                for row, k in enumerate(others):
                    arguments[k] = rest[row, None, None, start : start + chunk]
                values = np.broadcast_to(
                    functions[(i, j)](*arguments),
                    grid_i.shape + (min(chunk, rest.shape[1] - start),),
                )
                highest = np.maximum(highest, values.max(axis=-1))
                lowest = np.minimum(lowest, values.min(axis=-1))
            cell = (upper[i] - lower[i]) * (upper[j] - lower[j]) / resolution**2
            bounds[key] = {
                "positive": float(np.sum(np.clip(highest, 0, None)) * cell),
                "negative": float(np.sum(np.clip(lowest, None, 0)) * cell),
            }
    return bounds
