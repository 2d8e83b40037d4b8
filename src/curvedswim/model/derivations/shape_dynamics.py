"""Shape dynamics of a layout turning about the surface's axis.

Paper: Methods "Shape dynamics" and SI S3.  For each layout NAME the derivation gives

    NAME_model.py   the derived functions as a readable NumPy module
    NAME.tex        the equations in LaTeX

(``derivations/shape_dynamics.py`` in a source checkout, or ``curvedswim derive NAME
--write``, writes them into generated/ or another folder.)
"""

import sympy as sp

from ..codegen import latex_equations, python_module
from ...files import safe_file_name
from ..layout import load_layout, shipped_layouts
from ..layout_schema import Layout
from ..symbolic import ShapeDynamics

DERIVATION = "derivations/shape_dynamics.py"


def derive(name_or_path) -> dict:
    """The generated files of one layout: file name -> text."""
    layout = name_or_path if isinstance(name_or_path, Layout) else load_layout(name_or_path)
    model = ShapeDynamics(layout)  # refuses a layout whose I(s) can vanish inside its limits

    # 1. Each point mass m_i sits at r_i(s) in the body frame; the body turns by
    #    phi about +z, so in the lab it is at R_z(phi) r_i(s).
    positions = model.positions

    # 2. L z = sum_i m_i r_i x (phi_dot z x r_i + dr_i/dt): the coefficient of
    #    phi_dot is the locked moment of inertia about the axis,
    #        inertia_zz = I(s) = sum_i m_i (x_i^2 + y_i^2) + sum_b I_b.
    inertia_zz = model.inertia_zz

    # 3. ... and the coefficients of s_dot_j form the momentum coupling 1-form,
    #        connection_j = A_j(s) = sum_i m_i (r_i x d r_i / d s_j) . z,
    #    so that L = I phi_dot + A . s_dot.
    connection = model.connection

    # 4. Where dA = 0 the coupling is a total derivative, A . s_dot = d alpha/dt
    #    (paper: alpha = 2 m_h R^2 theta_h).
    alpha = model.alpha

    # 5. With L = 0 the body turns by d phi = -A . ds / I: the local connection.
    #    Its exterior derivative is the curvature 2-form
    #        F_ij = d_i(-A_j/I) - d_j(-A_i/I),
    #    and for two shape variables the height function F = F_12 turns the
    #    geometric phase of a loop into an area integral (Stokes):
    #        Delta phi_g = -oint A . ds / I = iint F ds_1 ds_2  (counter-clockwise).
    curvature = model.curvature
    assert curvature == -curvature.T

    for result in (inertia_zz, *connection, *positions.values(), curvature):
        assert isinstance(result, (sp.Expr, sp.MatrixBase))
    assert (
        alpha is None
        or sp.simplify(
            sum((sp.diff(alpha, s_j) - A_j) ** 2 for s_j, A_j in zip(model.shape, connection))
        )
        == 0
    )

    return {
        f"{safe_file_name(layout.name)}_model.py": python_module(model, DERIVATION),
        f"{safe_file_name(layout.name)}.tex": latex_equations(model, DERIVATION),
    }


def default_names() -> list:
    """The layouts whose files generated/ holds: every shipped layout with motion = "rotation_z"."""
    return [name for name in shipped_layouts() if load_layout(name).motion == "rotation_z"]
