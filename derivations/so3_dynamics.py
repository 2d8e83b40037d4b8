"""Full SO(3) shape dynamics of a layout rotating freely about the sphere's centre.

Paper (see the README): Methods "Shape dynamics" (the Lie-algebra
element R^-1 R_dot).

    python derivations/so3_dynamics.py                    # every shipped layout with motion = "so3"
    python derivations/so3_dynamics.py three_tracks_free  # one layout (a name or a path)
    python derivations/so3_dynamics.py --check            # compare with generated/, write nothing

writes, for each layout NAME, into generated/:

    NAME_so3.tex    the locked inertia tensor and the momentum map in LaTeX (and, where
                    the z axis decouples, the local connection and curvature about z)

The derivation, step by step, is the package module curvedswim.model.derivations.so3_dynamics
(src/curvedswim/derivations/so3_dynamics.py).
"""

import sys
from pathlib import Path

from curvedswim.model.derivations import script, so3_dynamics
from curvedswim.model.derivations.so3_dynamics import derive  # noqa: F401 (the drift test's)

GENERATED = Path(__file__).resolve().parent.parent / "generated"
so3_layouts = so3_dynamics.default_names  # the shipped layouts with motion = "so3"


if __name__ == "__main__":
    sys.exit(script(so3_dynamics, __doc__, generated=GENERATED))
