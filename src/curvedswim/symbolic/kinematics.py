"""Where the point masses are: body-frame Cartesian positions on the surface.

The body frame turns with the robot by phi about the surface's symmetry axis
+z; a point mass at body-frame position p(s) is at R_z(phi) p(s) in the lab.
"""

from __future__ import annotations

import sympy as sp

from ..layout import Layout, PointMass

__all__ = ["mass_position", "rotation_z"]


def mass_position(layout: Layout, point_mass: PointMass) -> sp.Matrix:
    """Body-frame position r_i(s) of one point mass, a 3x1 SymPy Matrix in m.

    On a sphere of radius R, longitude lambda and latitude beta place the mass at
    R (cos beta cos lambda, cos beta sin lambda, sin beta); on a cylinder of
    radius R, angle theta and height h at (R cos theta, R sin theta, h).
    """
    coordinates = point_mass.coordinates
    if "position" in coordinates:
        return sp.Matrix(coordinates["position"])
    R = layout.radius
    if layout.surface.kind == "sphere":
        longitude, latitude = coordinates["longitude"], coordinates["latitude"]
        return R * sp.Matrix(
            [
                sp.cos(latitude) * sp.cos(longitude),
                sp.cos(latitude) * sp.sin(longitude),
                sp.sin(latitude),
            ]
        )
    angle, height = coordinates["angle"], coordinates["height"]
    return sp.Matrix([R * sp.cos(angle), R * sp.sin(angle), height])


def rotation_z(phi) -> sp.Matrix:
    """R_z(phi): rotation by phi about +z, counter-clockwise positive."""
    return sp.Matrix(
        [
            [sp.cos(phi), -sp.sin(phi), 0],
            [sp.sin(phi), sp.cos(phi), 0],
            [0, 0, 1],
        ]
    )
