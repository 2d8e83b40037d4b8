"""Shape dynamics about the symmetry axis (paper Methods "Shape dynamics", SI S3).

For point masses m_i at body-frame positions r_i(s) and rigid parts with
moments I_b about +z, a body turning at phi_dot about +z has angular momentum

    L z = [sum_i m_i r_i x (z x r_i)] phi_dot + sum_i m_i r_i x dr_i/dt
        = I(s) phi_dot + sum_j A_j(s) s_dot_j

so the locked moment of inertia and the momentum coupling are

    I(s)   = sum_i m_i (x_i^2 + y_i^2) + sum_b I_b,
    A_j(s) = sum_i m_i (x_i dy_i/ds_j - y_i dx_i/ds_j).

With no torque (L = 0) the body turns by phi_dot = -A.s_dot / I, so a closed
loop of shapes gives the geometric phase  Delta phi = -oint A.ds / I  and, by
Stokes' theorem, the curvature 2-form  F_ij = d_i(-A_j/I) - d_j(-A_i/I).  For
two shape variables the height function F = F_12 gives Delta phi = iint F ds1 ds2
over the region a loop run counter-clockwise in the (s1, s2) plane encloses.

>>> from curvedswim.model.layout import load_layout
>>> model = ShapeDynamics(load_layout("paper2022"))
>>> model.inertia_zz
2*R**2*m_h + R**2*m_track + 2*R**2*m_v*cos(theta_v)**2
>>> model.alpha
2*R**2*m_h*theta_h
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
import sympy as sp

from ..layout_schema import Layout
from ..layout_box import describe_point, evaluate_on_box, shape_samples
from .kinematics import LayoutModel
from .potential import LayoutWell

__all__ = ["ShapeDynamics"]

z_axis = sp.Matrix([0, 0, 1])


def _is_even_power_of_sine(expr) -> bool:
    return (
        expr.is_Pow and isinstance(expr.base, sp.sin) and expr.exp.is_Integer and expr.exp % 2 == 0
    )


def _tidy(expr: sp.Expr) -> sp.Expr:
    """expr with sin^2 u -> 1 - cos^2 u and expanded, so that sin^2 + cos^2 collapses
    to 1 and cross terms cancel.  Cheap and exact (trigsimp is slow on floats)."""
    expanded = sp.expand(expr)
    replaced = expanded.replace(
        _is_even_power_of_sine,
        lambda power: (1 - sp.cos(power.base.args[0]) ** 2) ** (power.exp // 2),
    )
    return sp.expand(replaced)


def _vanishes(expr: sp.Expr, symbols) -> bool:
    """True when expr is identically zero: structurally after _tidy, else by
    simplify once random numbers show it is zero."""
    tidy = _tidy(expr)
    if tidy == 0:
        return True
    rng = np.random.default_rng(0)
    function = sp.lambdify(sorted(tidy.free_symbols, key=str), tidy, "numpy")
    for _ in range(3):
        if abs(complex(function(*rng.uniform(0.1, 0.9, len(tidy.free_symbols))))) > 1e-9:
            return False
    return sp.simplify(tidy) == 0


class ShapeDynamics(LayoutModel):
    """The symbolic model of a layout turning about +z (``motion = "rotation_z"``).

    Every result is a SymPy expression in the shape variables (``shape``) and
    the parameters; ``parameters`` maps each parameter symbol to its SI value
    and :meth:`evaluate` substitutes them.

    Results, each computed once on first use:

    - ``positions``: name -> body-frame position r_i(s), 3x1 Matrix (m)
    - ``inertia_zz``: I(s), kg m^2
    - ``connection``: (A_1, ..., A_n), kg m^2 per unit of s_j, the momentum coupling
    - ``local_connection``: (-A_1/I, ..., -A_n/I), rad per unit of s_j
    - ``alpha``: alpha(s) with d alpha = A.ds where A is exact, else None (kg m^2)
    - ``curvature``: n x n antisymmetric Matrix F_ij (rad per unit of s_i s_j)
    - ``height_function``: F_12, for two shape variables
    - ``total_mass``: m_s, the sum of all masses (kg), for the gravity well
    """

    def __init__(self, layout: Layout, check=True):
        if layout.motion != "rotation_z":
            raise layout.error(
                "motion",
                f"'{layout.motion}': ShapeDynamics models motion = \"rotation_z\" only; "
                "so3 layouts have SO3Dynamics (curvedswim derive and simulate handle them)",
            )
        super().__init__(layout)
        if check:
            self.check_inertia_positive()

    # -- kinematics and momentum map --------------------------------------------

    @cached_property
    def inertia_zz(self) -> sp.Expr:
        point_masses = sum(
            mass.mass * sp.factor_terms(_tidy(position.cross(z_axis.cross(position)).dot(z_axis)))
            for mass, position in zip(self.layout.masses, self.positions.values())
        )
        return point_masses + sum(body.inertia_zz for body in self.layout.bodies)

    @cached_property
    def connection(self) -> tuple:
        return tuple(
            sum(
                mass.mass * sp.factor_terms(_tidy(position.cross(position.diff(s_j)).dot(z_axis)))
                for mass, position in zip(self.layout.masses, self.positions.values())
            )
            for s_j in self.shape
        )

    @cached_property
    def local_connection(self) -> tuple:
        return tuple(-A_j / self.inertia_zz for A_j in self.connection)

    def angular_momentum(self, phi_dot, shape_rates) -> sp.Expr:
        """L = I(s) phi_dot + A(s).s_dot, kg m^2/s; ``shape_rates`` in shape order."""
        return self.inertia_zz * phi_dot + sum(
            A_j * rate for A_j, rate in zip(self.connection, shape_rates)
        )

    # -- exactness and curvature --------------------------------------------------

    @cached_property
    def is_exact(self) -> bool:
        """True when dA = 0, i.e. A.s_dot = d alpha/dt for some alpha(s)."""
        A, s = self.connection, self.shape
        return all(
            _vanishes(sp.diff(A[j], s[i]) - sp.diff(A[i], s[j]), s)
            for i in range(len(A))
            for j in range(i + 1, len(A))
        )

    @cached_property
    def alpha(self) -> sp.Expr | None:
        if not self.is_exact:
            return None
        potential = sp.Integer(0)
        for s_j, A_j in zip(self.shape, self.connection):
            # what d_j alpha still lacks; independent of s_1..s_{j-1} since dA = 0
            remainder = _tidy(A_j - sp.diff(potential, s_j))
            potential += sp.integrate(remainder, s_j)
        return potential

    @cached_property
    def curvature(self) -> sp.Matrix:
        # F_ij = d_i(-A_j/I) - d_j(-A_i/I), written over the common denominator I^2:
        #      = [I (d_j A_i - d_i A_j) + A_j d_i I - A_i d_j I] / I^2
        n, s, A, I = len(self.shape), self.shape, self.connection, self.inertia_zz
        denominator = sp.factor_terms(I) ** 2

        def component(i, j):
            numerator = (
                I * (sp.diff(A[i], s[j]) - sp.diff(A[j], s[i]))
                + A[j] * sp.diff(I, s[i])
                - A[i] * sp.diff(I, s[j])
            )
            return sp.factor_terms(_tidy(numerator)) / denominator

        upper = {(i, j): component(i, j) for i in range(n) for j in range(i + 1, n)}
        return sp.Matrix(
            n, n, lambda i, j: upper[(i, j)] if i < j else (-upper[(j, i)] if i > j else 0)
        )

    @property
    def height_function(self) -> sp.Expr:
        if len(self.shape) != 2:
            raise ValueError(
                f"the height function needs two shape variables; {self.layout.name} has "
                f"{len(self.shape)}: use curvature (the 2-form)"
            )
        return self.curvature[0, 1]

    # -- closed paths ------------------------------------------------------------------

    def geometric_phase(self, path, t: sp.Symbol, t_start, t_end) -> sp.Integral:
        """Delta phi_g = -oint A.ds / I along s(t), t from t_start to t_end, as an
        unevaluated Integral (``.doit()`` or ``.evalf()`` it; parameters stay symbolic).

        ``path`` gives s(t) for each shape variable, in shape order.
        """
        if len(path) != len(self.shape):
            raise ValueError(f"the path needs {len(self.shape)} components, one per shape variable")
        along = dict(zip(self.shape, path))
        integrand = sum(
            omega_j.subs(along) * sp.diff(s_j, t)
            for omega_j, s_j in zip(self.local_connection, path)
        )
        return sp.Integral(integrand, (t, t_start, t_end))

    @cached_property
    def well(self):
        """The tilt well derived from the layout (:class:`~.potential.LayoutWell`)."""
        return LayoutWell(self)

    # -- numbers -------------------------------------------------------------------------

    def evaluate(self, expr):
        """``expr`` with every parameter replaced by its value."""
        return sp.sympify(expr).subs(self.parameters)

    def check_inertia_positive(self):
        """Raise a LayoutError when I(s) can reach zero inside the shape limits."""
        from scipy.optimize import minimize  # here: scipy.optimize takes ~0.3 s to import

        layout = self.layout
        inertia = self.evaluate(self.inertia_zz)
        samples = shape_samples(layout)
        values = evaluate_on_box(layout, inertia, samples).real
        scale = float(
            self.evaluate(
                sum(mass.mass for mass in layout.masses) * layout.radius**2
                + sum(body.inertia_zz for body in layout.bodies)
            )
        )
        best = int(np.argmin(values))
        point, smallest = samples[:, best], values[best]
        if inertia.free_symbols:
            function = sp.lambdify([self.shape], inertia, modules="numpy")
            result = minimize(
                lambda s: float(function(s)),
                point,
                method="L-BFGS-B",
                bounds=list(zip(layout.lower, layout.upper)),
            )
            if result.fun < smallest:
                point, smallest = result.x, float(result.fun)
        if smallest <= 1e-9 * scale:
            raise layout.error(
                "mass",
                f"the moment of inertia about the axis reaches {smallest:.3g} kg m^2 at "
                f"{describe_point(layout, point)}, inside the shape limits: "
                "phi_dot = (L - A.s_dot)/I is undefined there; add a body or narrow the limits",
            )
