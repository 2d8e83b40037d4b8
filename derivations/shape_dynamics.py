"""Shape dynamics of a layout turning about the surface's axis.

Paper: Methods "Shape dynamics" and SI S3 of curved-space-swimmer.tex.

    python derivations/shape_dynamics.py             # every shipped layout
    python derivations/shape_dynamics.py paper2022   # one layout (a name or a path)
    python derivations/shape_dynamics.py --check     # compare with generated/, write nothing

writes, for each layout NAME, into generated/:

    NAME_model.py   the derived functions as a readable NumPy module
    NAME.tex        the equations in LaTeX
"""

import argparse
import sys
from pathlib import Path

import sympy as sp

from curvedswim.codegen import latex_equations, python_module
from curvedswim.files import safe_file_name, stale_generated, write_generated
from curvedswim.layout import load_layout, shipped_layouts
from curvedswim.symbolic import ShapeDynamics

DERIVATION = "derivations/shape_dynamics.py"
GENERATED = Path(__file__).resolve().parent.parent / "generated"


def derive(name_or_path) -> dict:
    """The generated files of one layout: file name -> text."""
    layout = load_layout(name_or_path)
    model = ShapeDynamics(layout)   # refuses a layout whose I(s) can vanish inside its limits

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
    assert alpha is None or sp.simplify(sum(
        (sp.diff(alpha, s_j) - A_j) ** 2 for s_j, A_j in zip(model.shape, connection))) == 0

    return {
        f"{safe_file_name(layout.name)}_model.py": python_module(model, DERIVATION),
        f"{safe_file_name(layout.name)}.tex": latex_equations(model, DERIVATION),
    }


def write(names, out=GENERATED) -> list:
    """Derive and write the files of each layout into ``out``; returns the paths."""
    return write_generated(derive, names, out)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("layouts", nargs="*", help="layout names or paths (default: every shipped layout)")
    parser.add_argument("--check", action="store_true", help="compare with generated/ and write nothing")
    options = parser.parse_args(argv)
    names = options.layouts or [name for name in shipped_layouts() if load_layout(name).motion == "rotation_z"]
    if options.check:
        stale = stale_generated(derive, names, GENERATED)
        for file_name in stale:
            print(f"generated/{file_name} differs from a fresh derivation", file=sys.stderr)
        return 1 if stale else 0
    for path in write(names):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
