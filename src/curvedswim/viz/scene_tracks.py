"""Where an animation's masses are, the tracks they can cover and the surface they ride on, as
NumPy from the derived model: r(s) of every mass, polylines over the layout's shape box and a
wireframe of the sphere, cylinder or surface of revolution (body frame, m)."""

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
    """A wireframe of the layout's surface; returns the z range drawn (m)."""
    R = layout.surface.radius
    longitudes = np.linspace(0, 2 * np.pi, 25)
    if layout.surface.kind == "sphere":
        longitude, latitude = np.meshgrid(longitudes, np.linspace(-np.pi / 2, np.pi / 2, 13))
        x, y, z = (
            R * np.cos(latitude) * np.cos(longitude),
            R * np.cos(latitude) * np.sin(longitude),
            R * np.sin(latitude),
        )
        low, high = -R, R
    elif layout.surface.kind == "revolution":
        rho, height = _profile_wireframe(layout)
        x, y = rho[:, None] * np.cos(longitudes), rho[:, None] * np.sin(longitudes)
        z = np.repeat(height[:, None], longitudes.size, axis=1)
        low, high = float(z.min()), float(z.max())
        if high - low < 0.25 * R:  # a flat disc: room above and below for the 3-D box
            low, high = low - 0.25 * R, high + 0.25 * R
    else:
        heights = np.concatenate([curve[2] for curves in tracks.values() for curve in curves])
        low, high = float(heights.min()), float(heights.max())
        pad = max(0.25 * (high - low), 0.25 * R)
        low, high = low - pad, high + pad
        angle, z = np.meshgrid(longitudes, np.linspace(low, high, 7))
        x, y = R * np.cos(angle), R * np.sin(angle)
    axis.plot_wireframe(x, y, z, color="0.78", linewidth=0.4)
    axis.plot([0, 0], [0, 0], [low, high], color="0.55", lw=0.8, ls=":")  # the symmetry axis +z
    axis.plot([R * 1.12], [0], [0], marker="x", color="0.45", ms=5)  # phi = 0 in the lab
    return low, high


def _profile_wireframe(layout, circles: int = 9) -> tuple:
    """(rho, z) (m) of ``circles`` parallels of a surface of revolution, spanning the profile
    values its masses take over the shape box, padded by a quarter of that span."""
    import sympy as sp

    from ..model.layout_box import evaluate_on_box, shape_samples

    u, rho, z = layout.profile_curve
    samples = shape_samples(layout, 5)
    reached = np.concatenate(
        [
            evaluate_on_box(layout, mass.coordinates["profile"], samples).real
            for mass in layout.masses
        ]
    )
    low, high = float(reached.min()), float(reached.max())
    pad = max(0.25 * (high - low), 0.1 * layout.surface.radius)
    profile = np.linspace(low - pad, high + pad, circles)
    curves = [sp.lambdify(u, expr.subs(layout.values), "numpy") for expr in (rho, z)]
    with np.errstate(all="ignore"):
        rho_values, z_values = (np.broadcast_to(f(profile), profile.shape) for f in curves)
    keep = np.isfinite(rho_values) & np.isfinite(z_values) & (rho_values >= 0)
    return rho_values[keep], z_values[keep]
