"""The averaged (rotating-wave) theory: from phi_dot = (L - alpha_dot)/I to the plateau.

Paper: main text Eqs. (2)-(4), Methods "Calculating Berry phases and applying the
rotating-wave approximation" and "Two diverging friction models", SI S5 and S7
of the paper (Li, Wang, …, Goldman, Rocklin; see the README).

    python derivations/rotating_wave.py            # write generated/rotating_wave.tex
    python derivations/rotating_wave.py --check    # compare with generated/, write nothing

Every step is derived by curvedswim.symbolic.RotatingWave (integrate, solve,
dsolve, series); the package module curvedswim.derivations.rotating_wave
(src/curvedswim/derivations/rotating_wave.py) walks through them in the paper's
order, checks each against what it should be, and gives the results in LaTeX,
which this script writes.
"""

import sys
from pathlib import Path

from curvedswim.derivations import rotating_wave, script
from curvedswim.derivations.rotating_wave import derive
from curvedswim.files import stale_generated, write_generated

GENERATED = Path(__file__).resolve().parent.parent / "generated"


def write(out=GENERATED, files=None) -> list:
    """Write the derived file(s) (default: a fresh derivation) into ``out``; returns the paths."""
    return write_generated(lambda _: files or derive(), [None], out)


def stale(out=GENERATED, files=None) -> list:
    """The file names in ``out`` that are missing or differ from ``files`` (default: a fresh derivation)."""
    return stale_generated(lambda _: files or derive(), [None], out)


if __name__ == "__main__":
    sys.exit(script(rotating_wave, __doc__, generated=GENERATED))
