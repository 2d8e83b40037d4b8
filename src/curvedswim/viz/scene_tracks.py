"""Where an animation's masses are, the tracks they can cover and the surface they ride on, as
NumPy from the derived model: r(s) of every mass, polylines over the layout's shape box and a
wireframe of the surface they ride on, of whatever kind (body frame, m)."""

from __future__ import annotations

from itertools import product

import numpy as np

__all__ = ["TRACK_POINTS", "draw_surface", "position_function", "track_curves"]

TRACK_POINTS = 48  # samples along each track edge


def position_function(model):
    """r(s) of every mass of a ShapeDynamics model, parameters substituted, as a NumPy
    function: s of shape (n,) or (n, N) -> array (masses, 3) or (masses, 3, N), in m."""
    import sympy as sp

    symbols = model.shape
    components = [
        [sp.lambdify(symbols, model.evaluate(entry), "numpy") for entry in position]
        for position in model.positions.values()
    ]

    def positions(s):
        s = np.asarray(s, dtype=float)
        shape = s.shape[1:]
        return np.array(
            [
                [np.broadcast_to(np.asarray(function(*s), dtype=float), shape) for function in mass]
                for mass in components
            ]
        )

    return positions


def track_curves(model, points: int = TRACK_POINTS) -> dict:
    """The tracks: for each mass (by name) a list of polylines, arrays (3, M) in the body
    frame (m), tracing where the mass can go over the layout's shape box.

    A mass that depends on one shape variable gets one curve (that variable from its
    min to its max); one that depends on k >= 2 variables gets the images of the k-box's
    edges; one that depends on none is a single point.  The other variables sit at the
    centre of their range (the mass does not depend on them).
    """
    layout = model.layout
    lower, upper = layout.lower, layout.upper
    centre = (lower + upper) / 2
    positions = position_function(model)
    curves = {}
    for index, (name, position) in enumerate(model.positions.items()):
        free = [
            j
            for j, symbol in enumerate(model.shape)
            if symbol in model.evaluate(position).free_symbols
        ]
        if not free:
            curves[name] = [positions(centre)[index][:, None]]
            continue
        edges = []
        for j in free:
            others = [k for k in free if k != j]
            for corner in product(*[(lower[k], upper[k]) for k in others]):
                s = np.repeat(centre[:, None], points, axis=1)
                s[j] = np.linspace(lower[j], upper[j], points)
                for k, value in zip(others, corner):
                    s[k] = value
                edges.append(positions(s)[index])
        curves[name] = edges
    return curves


def draw_surface(axis, layout, tracks):
    """A wireframe of the layout's surface: the parallels its kind draws
    (:meth:`~curvedswim.model.surfaces.Surface.drawn_coordinates`) turned about +z; returns the
    z range drawn (m)."""
    surface = layout.surface
    R = surface.radius
    longitudes = np.linspace(0, 2 * np.pi, 25)
    profile = surface.drawn_coordinates(lambda: _reached(layout), lambda: _heights(tracks))
    rho, height = surface.profile_function(layout)(profile)
    keep = np.isfinite(rho) & np.isfinite(height) & (rho >= 0)
    rho, height = rho[keep], height[keep]
    x, y = rho[:, None] * np.cos(longitudes), rho[:, None] * np.sin(longitudes)
    z = np.repeat(height[:, None], longitudes.size, axis=1)
    low, high = float(z.min()), float(z.max())
    if high - low < 0.25 * R:  # a flat disc: room above and below for the 3-D box
        low, high = low - 0.25 * R, high + 0.25 * R
    axis.plot_wireframe(x, y, z, color="0.78", linewidth=0.4)
    axis.plot([0, 0], [0, 0], [low, high], color="0.55", lw=0.8, ls=":")  # the symmetry axis +z
    axis.plot([R * 1.12], [0], [0], marker="x", color="0.45", ms=5)  # phi = 0 in the lab
    return low, high


def _heights(tracks) -> tuple:
    """(low, high) m: the heights the tracks (name -> polylines (3, M)) span."""
    heights = np.concatenate([curve[2] for curves in tracks.values() for curve in curves])
    return float(heights.min()), float(heights.max())


def _reached(layout) -> tuple:
    """(low, high): the profile values the masses take over (5 points a side of) the shape box,
    in the unit of the surface's profile coordinate."""
    from ..model.layout_box import evaluate_on_box, shape_samples

    along = layout.surface.coordinates[1]
    samples = shape_samples(layout, 5)
    reached = np.concatenate(
        [
            evaluate_on_box(layout, mass.coordinates[along], samples).real
            for mass in layout.masses
            if along in mass.coordinates
        ]
    )
    return float(reached.min()), float(reached.max())
