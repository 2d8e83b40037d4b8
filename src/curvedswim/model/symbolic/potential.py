"""The tilt well derived from the layout: the potential of gravity tilted off the axis.

Gravity tilted by theta_g from the surface's axis -z toward the lab's +x has a horizontal
part g sin(theta_g) along +x, so a body turned by phi about +z has the potential energy

    U(phi, s) = -g sin(theta_g) X(phi, s),    X = sum_i m_i x_i^lab
              = -g sin(theta_g) (cos(phi) M_x(s) - sin(phi) M_y(s))          (J)

with (M_x, M_y)(s) = sum_i m_i (x_i, y_i)(s) + sum_b m_b (x_b, y_b) the horizontal mass
moment in the body frame (kg m): the point masses at their positions r_i(s) and each rigid
body of mass m_b at its centre of mass (its ``centre``).  The vertical part of gravity gives a
z term that does not change with phi and so does not torque the body.  The torque about +z is

    tau(phi, s) = -dU/dphi = -g sin(theta_g) (sin(phi) M_x(s) + cos(phi) M_y(s)),

which for all the mass m_s at (R, 0, 0) is -m_s g R sin(theta_g) sin(phi): the paper's
V = -m_s g R sin(theta_g) cos(phi) and, for small phi, its well -tau_g phi.

One mass m at (R, 0, 0) (a stand-in for a model):

>>> from types import SimpleNamespace
>>> R, m = sp.symbols("R m", positive=True)
>>> layout = SimpleNamespace(masses=(SimpleNamespace(mass=m),), bodies=())
>>> well = LayoutWell(SimpleNamespace(layout=layout, positions={"a": sp.Matrix([R, 0, 0])}))
>>> well.potential, well.torque
(-R*g*m*sin(theta_g)*cos(phi), -R*g*m*sin(phi)*sin(theta_g))
"""

from __future__ import annotations

from functools import cached_property

import sympy as sp

__all__ = ["LayoutWell", "g", "phi", "theta_g"]

phi = sp.Symbol("phi", real=True)  # rad, the body's turn about +z
theta_g = sp.Symbol("theta_g", real=True)  # rad, the tilt of gravity off the axis
g = sp.Symbol("g", positive=True)  # m/s^2


def _centre(layout, index: int, body) -> sp.Matrix:
    """The body-frame centre of mass (3x1, m) of a rigid body that has a mass; a LayoutError
    naming the body and the key ``centre`` when it has none."""
    centre = getattr(body, "centre", None)
    if centre is None:
        raise layout.error(
            f"body[{index}] ({body.name}).centre",
            f"the body {body.name!r} has a mass but no centre of mass: the gravity law "
            '"layout" needs it; add centre = [x, y, z] (m, body frame) to its [[body]]',
        )
    return sp.Matrix(centre)


class LayoutWell:
    """The tilt well of a layout's model (anything with ``layout`` and ``positions``, e.g.
    :class:`~curvedswim.model.symbolic.ShapeDynamics`): SymPy expressions in the shape variables,
    the parameters, ``phi``, ``theta_g`` and ``g`` (this module's symbols).

    - ``mass_moment``: (M_x, M_y), the horizontal mass moment in the body frame, kg m
    - ``potential``: U(phi, s), J
    - ``torque``: -dU/dphi, kg m^2/s^2
    """

    def __init__(self, model):
        self.model = model
        self.layout = model.layout

    @cached_property
    def mass_moment(self) -> tuple:
        layout = self.layout
        moment = sp.zeros(3, 1)
        for mass, position in zip(layout.masses, self.model.positions.values()):
            moment += mass.mass * position
        for index, body in enumerate(layout.bodies):
            if body.mass is not None:
                moment += body.mass * _centre(layout, index, body)
        return (sp.expand_mul(moment[0]), sp.expand_mul(moment[1]))

    @cached_property
    def potential(self) -> sp.Expr:
        M_x, M_y = self.mass_moment
        return -g * sp.sin(theta_g) * (sp.cos(phi) * M_x - sp.sin(phi) * M_y)

    @cached_property
    def torque(self) -> sp.Expr:
        M_x, M_y = self.mass_moment
        return -g * sp.sin(theta_g) * (sp.sin(phi) * M_x + sp.cos(phi) * M_y)
