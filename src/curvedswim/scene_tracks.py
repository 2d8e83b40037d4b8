"""Where an animation's masses are and the tracks they can cover, as NumPy from the derived
model: r(s) of every mass, and polylines over the layout's shape box (body frame, m)."""

from __future__ import annotations

from itertools import product

import numpy as np

__all__ = ["TRACK_POINTS", "position_function", "track_curves"]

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
