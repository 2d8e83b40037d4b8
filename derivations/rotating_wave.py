"""The averaged (rotating-wave) theory: from phi_dot = (L - alpha_dot)/I to the plateau.

Paper: main text Eqs. (2)-(4), Methods "Calculating Berry phases and applying the
rotating-wave approximation" and "Two diverging friction models", SI S5 and S7
of the paper (Li, Wang, …, Goldman, Rocklin; see the README).

    python derivations/rotating_wave.py            # write generated/rotating_wave.{tex,py}
    python derivations/rotating_wave.py --check    # compare with generated/, write nothing

Every step is derived by curvedswim.model.symbolic.RotatingWave (integrate, solve,
dsolve, series); the package module curvedswim.model.derivations.rotating_wave
(src/curvedswim/derivations/rotating_wave.py) walks through them in the paper's
order, checks each against what it should be, and gives the results in LaTeX and
the closed forms as a NumPy module, which this script writes into generated/.  The
module is written a second time into the package, src/curvedswim/theory/generated_rotating_wave.py,
the copy curvedswim.theory imports (an installed wheel has no generated/); --check compares
that copy too.
"""

import sys
from pathlib import Path
from types import SimpleNamespace

from curvedswim.model.derivations import rotating_wave, script
from curvedswim.model.derivations.rotating_wave import MODULE_NAME, PACKAGE_MODULE, derive
from curvedswim.files import stale_generated, write_atomic, write_generated

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"
PACKAGE_COPY = ROOT / "src" / "curvedswim" / PACKAGE_MODULE


def write(out=GENERATED, files=None) -> list:
    """Write the derived file(s) (default: a fresh derivation) into ``out``; returns the paths."""
    return write_generated(lambda _: files or derive(), [None], out)


def stale(out=GENERATED, files=None) -> list:
    """The file names in ``out`` that are missing or differ from ``files`` (default: a fresh derivation)."""
    return stale_generated(lambda _: files or derive(), [None], out)


def package_copy_is_stale(files=None, copy=PACKAGE_COPY) -> bool:
    """Whether the package's copy of the closed-form module is missing or differs from
    ``files`` (default: a fresh derivation)."""
    text = (files or derive())[MODULE_NAME]
    return not copy.is_file() or copy.read_text(encoding="utf-8") != text


def main(argv=None) -> int:
    """script()'s command line, deriving once, then the package copy: written, or with --check
    compared (status 1 when it differs)."""
    files = {}

    def derived(name=None):
        if not files:
            files.update(derive(name))
        return files

    module = SimpleNamespace(derive=derived, default_names=rotating_wave.default_names)
    status = script(module, __doc__, argv, generated=GENERATED)
    if "--check" in (sys.argv[1:] if argv is None else argv):
        if package_copy_is_stale(derived()):
            print(
                f"{PACKAGE_COPY.relative_to(ROOT)} differs from a fresh derivation", file=sys.stderr
            )
            return 1
        return status
    write_atomic(PACKAGE_COPY, derived()[MODULE_NAME])
    print(f"wrote {PACKAGE_COPY}")
    return status


if __name__ == "__main__":
    sys.exit(main())
