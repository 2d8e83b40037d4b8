"""Shape dynamics of a layout turning about the surface's axis.

Paper (see the README): Methods "Shape dynamics" and SI S3.

    python derivations/shape_dynamics.py             # every shipped layout
    python derivations/shape_dynamics.py paper2022   # one layout (a name or a path)
    python derivations/shape_dynamics.py --check     # compare with generated/, write nothing

writes, for each layout NAME, into generated/:

    NAME_model.py   the derived functions as a readable NumPy module
    NAME.tex        the equations in LaTeX

The derivation, step by step with the paper's symbols, is the package module
curvedswim.model.derivations.shape_dynamics (src/curvedswim/derivations/shape_dynamics.py).
"""

import sys
from pathlib import Path

from curvedswim.model.derivations import script, shape_dynamics
from curvedswim.model.derivations.shape_dynamics import default_names, derive  # noqa: F401 (the drift test's)
from curvedswim.files import write_generated

GENERATED = Path(__file__).resolve().parent.parent / "generated"


def write(names, out=GENERATED) -> list:
    """Derive and write the files of each layout into ``out``; returns the paths."""
    return write_generated(derive, names, out)


if __name__ == "__main__":
    sys.exit(script(shape_dynamics, __doc__, generated=GENERATED))
