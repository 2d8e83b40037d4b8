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
    """Body-frame position r_i(s) of one point mass, a 3x1 SymPy Matrix in m: its ``position``
    as given, or its surface's (:meth:`~curvedswim.model.surfaces.Surface.position`) from its
    two coordinates, (rho(u) cos longitude, rho(u) sin longitude, z(u)) at its profile value u:
    on a sphere of radius R, R (cos beta cos lambda, cos beta sin lambda, sin beta) for
    longitude lambda and latitude beta; on a cylinder, (R cos theta, R sin theta, h) for angle
    theta and height h."""
    coordinates = point_mass.coordinates
    if "position" in coordinates:
        return sp.Matrix(coordinates["position"])
    return layout.surface.position(layout, coordinates)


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
