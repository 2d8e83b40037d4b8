"""Where the point masses are: body-frame Cartesian positions on the surface.

The body frame turns with the robot by phi about the surface's symmetry axis
+z; a point mass at body-frame position p(s) is at R_z(phi) p(s) in the lab.
"""

from __future__ import annotations

from functools import cached_property

import sympy as sp

from ..layout_schema import Layout, PointMass

__all__ = ["LayoutModel", "mass_position", "rotation_z"]


def mass_position(layout: Layout, point_mass: PointMass) -> sp.Matrix:
    """Body-frame position r_i(s) of one point mass, a 3x1 SymPy Matrix in m.

    On a sphere of radius R, longitude lambda and latitude beta place the mass at
    R (cos beta cos lambda, cos beta sin lambda, sin beta); on a cylinder of
    radius R, angle theta and height h at (R cos theta, R sin theta, h); on a surface of
    revolution of profile (rho(u), z(u)), longitude lambda and profile value u(s) at
    (rho(u) cos lambda, rho(u) sin lambda, z(u)) with u = u(s) substituted.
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
    if layout.surface.kind == "revolution":
        u, rho, z = layout.profile_curve
        longitude, profile = coordinates["longitude"], coordinates["profile"]
        rho, z = rho.subs(u, profile), z.subs(u, profile)
        return sp.Matrix([rho * sp.cos(longitude), rho * sp.sin(longitude), z])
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


class LayoutModel:
    """What every symbolic model of a layout has: the layout, its shape symbols in order
    (``shape``), its parameters' values (``parameters``, symbol -> SI number), the masses'
    body-frame positions and the total mass m_s (kg, for the gravity well)."""

    def __init__(self, layout: Layout):
        self.layout = layout
        self.shape = layout.shape_symbols
        self.parameters = dict(layout.values)

    @cached_property
    def positions(self) -> dict:
        """name -> the body-frame position r_i(s) of each point mass, a 3x1 Matrix (m)."""
        return {mass.name: mass_position(self.layout, mass) for mass in self.layout.masses}

    @cached_property
    def total_mass(self) -> sp.Expr:
        return sum(mass.mass for mass in self.layout.masses) + sum(
            body.mass for body in self.layout.bodies if body.mass is not None
        )
