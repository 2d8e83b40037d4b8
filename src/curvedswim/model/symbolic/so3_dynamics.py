"""Full SO(3) shape dynamics of a free swimmer (paper Methods "Shape dynamics").

The sphere (or any layout) turns rigidly about its fixed centre by R(t) in
SO(3): a point mass at body-frame position r_i(s) is at R r_i(s) in the lab.
The centre is held fixed (a frictionless ball joint at the centre, as the
paper's boom pivots about the vertical through it): the angular momentum about
the centre is what no internal motion can change.  (A robot floating free in
space would instead keep its centre of mass still; that is not modelled.)

Conventions (used everywhere in this module and in ``curvedswim.dynamics.so3``):

* R maps body-frame vectors to the lab (spatial) frame, x_lab = R x_body.
* Omega is the *body* angular velocity, R^-1 R_dot = hat(Omega), i.e.
  R_dot = R hat(Omega), with hat(u) v = u x v.
* The spatial angular momentum about the centre is L_s = R L_body with

      L_body = I(s) Omega + J(s) s_dot                        (kg m^2/s)

  I(s) = sum_i m_i (|r_i|^2 1 - r_i r_i^T) + sum_b I_b     locked inertia, 3x3, kg m^2
  J(s)[:, j] = sum_i m_i r_i x dr_i/ds_j                  momentum map, 3 x n, kg m^2 per unit s_j

  (paper: L = R sum_i m_i r_i x (R^-1 R_dot r_i + v_i)).
* With no external torque L_s is constant; at L_s = 0 the body turns with
  Omega = A(s) s_dot, A = -I^-1 J the local connection (3 x n, rad per unit s_j).
* Curvature, for i < j (3-vectors, rad per unit s_i s_j):

      F_ij = d_i A_j - d_j A_i + A_i x A_j

  A small loop of area a run counter-clockwise in the (s_i, s_j) plane, other
  shape variables held, started at R = 1, ends at the body-frame rotation
  log(R(T)) = a F_ij(s0) + O(a^(3/2)).  The sign of the bracket term follows
  from R_dot = R hat(Omega) (second Magnus term, with [hat u, hat v] = hat(u x v));
  tests/test_so3.py checks it against the integrator (error ~ eps^3 with it,
  ~ eps^2 without).

Rigid bodies: a body gives its 3x3 ``inertia`` about the centre.  A body that
only gives ``inertia_zz`` (possible only in a ``motion = "rotation_z"`` layout;
an ``so3`` layout must give ``inertia``) is taken as a thin planar body in the
equatorial plane, symmetric about z (a ring, like the paper's track):
diag(1/2, 1/2, 1) I_zz by the perpendicular-axis theorem.  For a layout
symmetric about the equator the x/y inertia does not change the z motion.
``axial_bodies="error"`` refuses such a body instead.

>>> from curvedswim.model.layout import load_layout
>>> model = SO3Dynamics(load_layout("paper2022_free"))
>>> model.locked_inertia[2, 2]
2*R**2*m_h + R**2*m_track + 2*R**2*m_v*cos(theta_v)**2
>>> list(model.local_connection[:, 0])
[0, 0, -2*R**2*m_h/(2*R**2*m_h + R**2*m_track + 2*R**2*m_v*cos(theta_v)**2)]
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
import sympy as sp

from ..layout_schema import Layout
from ..layout_box import describe_point, evaluate_on_box, shape_samples
from .kinematics import LayoutModel
from .shape_dynamics import _tidy

__all__ = ["AXIAL_BODIES", "SO3Dynamics", "hat"]

AXIAL_BODIES = ("ring", "error")
RING = sp.diag(sp.Rational(1, 2), sp.Rational(1, 2), 1)  # a planar ring about z, per unit I_zz


def hat(u) -> sp.Matrix:
    """The skew matrix hat(u) with hat(u) v = u x v (u a 3-vector)."""
    return sp.Matrix([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])


def _clean(expr) -> sp.Expr:
    return sp.factor_terms(_tidy(expr))


def _zero_if_cancels(expr) -> sp.Expr:
    """0 when the terms of different masses cancel (e.g. mirror images), else expr as it is."""
    return sp.Integer(0) if expr != 0 and _tidy(expr) == 0 else expr


def _blocks(matrix: sp.Matrix) -> list:
    """The index groups of the axes coupled by structurally non-zero off-diagonal entries."""
    groups = [{0}, {1}, {2}]
    for a in range(3):
        for b in range(a + 1, 3):
            if matrix[a, b] != 0 or matrix[b, a] != 0:
                first = next(g for g in groups if a in g)
                second = next(g for g in groups if b in g)
                if first is not second:
                    first |= second
                    groups.remove(second)
    return [sorted(group) for group in groups]


def _adjugate_and_determinant(block: sp.Matrix) -> tuple:
    """adj(M) and det(M) of a 1x1, 2x2 or 3x3 symbolic matrix from explicit cofactors,
    unsimplified: M^-1 = adj(M) / det(M)."""
    size = block.shape[0]
    if size == 1:
        return sp.Matrix([[1]]), block[0, 0]
    if size == 2:
        (a, b), (c, d) = block.tolist()
        return sp.Matrix([[d, -b], [-c, a]]), a * d - b * c
    M = block
    cofactor = [
        [
            M[(i + 1) % 3, (j + 1) % 3] * M[(i + 2) % 3, (j + 2) % 3]
            - M[(i + 1) % 3, (j + 2) % 3] * M[(i + 2) % 3, (j + 1) % 3]
            for j in range(3)
        ]
        for i in range(3)
    ]
    determinant = sum(M[0, k] * cofactor[0][k] for k in range(3))
    return sp.Matrix(3, 3, lambda i, j: cofactor[j][i]), determinant


class SO3Dynamics(LayoutModel):
    """The symbolic model of a layout rotating freely about the centre (``motion = "so3"``;
    a ``rotation_z`` layout is accepted too, to compare with :class:`ShapeDynamics`).

    Every result is SymPy in the shape variables (``shape``) and the parameters;
    :meth:`evaluate` substitutes ``parameters`` (symbol -> SI value).  Computed once on
    first use:

    - ``positions``: name -> body-frame position r_i(s), 3x1 Matrix (m)
    - ``body_inertias``: name -> 3x3 inertia of each rigid body about the centre (kg m^2)
    - ``locked_inertia``: I(s), 3x3 symmetric Matrix (kg m^2)
    - ``momentum_map``: J(s), 3 x n Matrix (kg m^2 per unit s_j); L_body = I Omega + J s_dot
    - ``local_connection``: A(s) = -I^-1 J, 3 x n Matrix (rad per unit s_j), not simplified
      (I^-1 by the adjugate, per decoupled block of I)
    - ``curvature``: dict (i, j) -> 3x1 Matrix F_ij = d_i A_j - d_j A_i + A_i x A_j, i < j
      (rad per unit s_i s_j), written as -I^-1 (d_i J_j - d_j J_i + d_i I A_j - d_j I A_i)
      + A_i x A_j (from d_i A = -I^-1 (d_i J + d_i I A)), unsimplified: long when I couples
      all three axes; ``curvedswim.dynamics.so3.SO3Model.curvature`` evaluates it numerically
    - ``abelian_curvature``: the same without the bracket A_i x A_j
    - ``decoupled_z``: True when the z axis decouples structurally (I_xz = I_yz = 0 and
      J_x = J_y = 0 identically: e.g. a layout symmetric about the equator)
    - ``total_mass``: kg
    """

    def __init__(self, layout: Layout, check: bool = True, axial_bodies: str = "ring"):
        if axial_bodies not in AXIAL_BODIES:
            raise ValueError(
                f"axial_bodies must be one of {', '.join(AXIAL_BODIES)}, not {axial_bodies!r}"
            )
        super().__init__(layout)
        self.axial_bodies = axial_bodies
        self.body_inertias  # noqa: B018 -- refuse an inertia_zz-only body now, not on first use
        if check:
            self.check_inertia_positive()

    # -- kinematics and momentum map ------------------------------------------------

    @cached_property
    def body_inertias(self) -> dict:
        inertias = {}
        for index, body in enumerate(self.layout.bodies):
            if body.inertia is not None:
                inertias[body.name] = sp.Matrix(body.inertia)
            elif self.axial_bodies == "ring":
                inertias[body.name] = RING * body.inertia_zz
            else:
                raise self.layout.error(
                    f"body[{index}] ({body.name}).inertia",
                    "missing: the SO(3) model needs the body's full 3x3 inertia about the centre "
                    "(only inertia_zz is given)",
                )
        return inertias

    @cached_property
    def locked_inertia(self) -> sp.Matrix:
        def entry(r, a, b):
            if (
                a == b
            ):  # m (|r|^2 - r_a^2): the sum of the other two squares, as ShapeDynamics writes I_zz
                return sum(r[c] ** 2 for c in range(3) if c != a)
            return -r[a] * r[b]

        upper = {}
        for a in range(3):
            for b in range(a, 3):
                upper[(a, b)] = sum(
                    mass.mass * _clean(entry(r, a, b))
                    for mass, r in zip(self.layout.masses, self.positions.values())
                )
                upper[(a, b)] += sum(inertia[a, b] for inertia in self.body_inertias.values())
                upper[(a, b)] = _zero_if_cancels(upper[(a, b)])
        return sp.Matrix(3, 3, lambda a, b: upper[(min(a, b), max(a, b))])

    @cached_property
    def momentum_map(self) -> sp.Matrix:
        columns = []
        for s_j in self.shape:
            column = [sp.Integer(0)] * 3
            for mass, r in zip(self.layout.masses, self.positions.values()):
                cross = r.cross(r.diff(s_j))
                for a in range(3):
                    column[a] += mass.mass * _clean(cross[a])
            columns.append(column)
        return sp.Matrix(3, len(self.shape), lambda a, j: _zero_if_cancels(columns[j][a]))

    def angular_momentum(self, omega, shape_rates) -> sp.Matrix:
        """Body-frame L_body = I(s) Omega + J(s) s_dot (3x1, kg m^2/s); Omega a 3-vector in
        rad/s, ``shape_rates`` in shape order.  The spatial one is R L_body."""
        return self.locked_inertia * sp.Matrix(omega) + self.momentum_map * sp.Matrix(shape_rates)

    # -- connection and curvature --------------------------------------------------------

    @cached_property
    def decoupled_z(self) -> bool:
        I, J = self.locked_inertia, self.momentum_map
        return (
            I[0, 2] == 0
            and I[1, 2] == 0
            and all(J[a, j] == 0 for a in (0, 1) for j in range(J.shape[1]))
        )

    @cached_property
    def _inverse_blocks(self) -> list:
        """(axes, adj, det) of each block of I that no structurally non-zero entry couples to
        the other axes: I^-1 restricted to the block is adj / det."""
        I = self.locked_inertia
        return [
            (group, *_adjugate_and_determinant(I.extract(group, group))) for group in _blocks(I)
        ]

    def _solve(self, rhs: sp.Matrix) -> sp.Matrix:
        """I^-1 rhs (rhs 3 x k) block by block, as adj(I) rhs / det(I), unsimplified; a block
        whose rows of rhs are all zero gives exact zeros."""
        k = rhs.shape[1]
        result = sp.zeros(3, k)
        for group, adjugate, determinant in self._inverse_blocks:
            rows = rhs.extract(group, list(range(k)))
            if rows.is_zero_matrix:
                continue
            solved = adjugate * rows
            for position, a in enumerate(group):
                for j in range(k):
                    result[a, j] = (
                        solved[position, j] / determinant if solved[position, j] != 0 else 0
                    )
        return result

    @cached_property
    def local_connection(self) -> sp.Matrix:
        return self._solve(-self.momentum_map)

    def _curvature(self, bracket: bool) -> dict:
        # d_i A = -I^-1 (d_i J + d_i I A)  (from I A = -J), so
        # F_ij = -I^-1 (d_i J_j - d_j J_i + d_i I A_j - d_j I A_i) [+ A_i x A_j]
        A, J, I, s, n = (
            self.local_connection,
            self.momentum_map,
            self.locked_inertia,
            self.shape,
            len(self.shape),
        )
        pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
        if not pairs:
            return {}
        columns = [
            J[:, j].diff(s[i])
            - J[:, i].diff(s[j])
            + I.diff(s[i]) * A[:, j]
            - I.diff(s[j]) * A[:, i]
            for i, j in pairs
        ]
        solved = self._solve(-sp.Matrix.hstack(*columns))
        result = {}
        for k, (i, j) in enumerate(pairs):
            F = solved[:, k]
            if bracket:
                F = F + A[:, i].cross(A[:, j])
            result[(i, j)] = F
        return result

    @cached_property
    def curvature(self) -> dict:
        return self._curvature(bracket=True)

    @cached_property
    def abelian_curvature(self) -> dict:
        return self._curvature(bracket=False)

    # -- numbers -------------------------------------------------------------------------

    def evaluate(self, expr):
        """``expr`` with every parameter replaced by its value (xreplace: fast on the large
        unsimplified connection and curvature)."""
        return sp.sympify(expr).xreplace(
            {symbol: sp.Float(value) for symbol, value in self.parameters.items()}
        )

    def check_inertia_positive(self):
        """Raise a LayoutError when the smallest principal moment of I(s) reaches zero on the
        shape box (sampled on a grid): Omega = I^-1 (L_body - J s_dot) is undefined there."""
        layout = self.layout
        samples = shape_samples(layout)
        inertia = self.evaluate(self.locked_inertia)
        values = np.empty((samples.shape[1], 3, 3))
        for a in range(3):
            for b in range(3):
                values[:, a, b] = evaluate_on_box(layout, inertia[a, b], samples).real
        smallest = np.linalg.eigvalsh(values)[:, 0]
        scale = float(np.max(np.abs(values)))
        worst = int(np.argmin(smallest))
        if smallest[worst] <= 1e-9 * scale:
            raise layout.error(
                "mass",
                f"the locked inertia tensor is singular (smallest principal moment "
                f"{smallest[worst]:.3g} kg m^2) at {describe_point(layout, samples[:, worst])}, "
                "inside the shape limits: add a body with a 3x3 inertia or narrow the limits",
            )
