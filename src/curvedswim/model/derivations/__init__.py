"""The derivations behind generated/, one topic each, in the paper's order of reasoning.

* :mod:`.shape_dynamics`: I(s), A(s), alpha(s) and the curvature of a layout turning about z;
* :mod:`.so3_dynamics`: the locked inertia tensor and the momentum map of a free layout;
* :mod:`.rotating_wave`: the averaged theory, from phi_dot = (L - alpha_dot)/I to the plateau.

Each module's ``derive(name)`` returns the generated files of a layout (file name -> text)
and ``default_names()`` the layouts generated/ holds them for.  They live in the package so
that ``curvedswim derive --write --out DIR`` works from any installation; the scripts in a
source checkout's ``derivations/`` folder drive them with :func:`script` to write or check
the checkout's generated/.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ...files import stale_generated, write_generated

__all__ = ["checkout_generated", "script"]


def checkout_generated() -> Path | None:
    """The generated/ folder of the source checkout this package runs from, or None (an
    installed wheel has none)."""
    root = Path(__file__).resolve().parents[4]
    folder = root / "generated"
    return folder if folder.is_dir() and (root / "derivations").is_dir() else None


def script(module, description: str, argv=None, generated: Path | None = None) -> int:
    """The command line of a derivation script: write the files of the named layouts (default:
    ``module.default_names()``) into ``generated``, or with --check compare and write nothing
    (status 1 when a file differs)."""
    parser = argparse.ArgumentParser(
        description=description, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    layouts = module.default_names() != [None]
    if layouts:
        parser.add_argument(
            "layouts", nargs="*", help="layout names or paths (default: the shipped ones)"
        )
    parser.add_argument(
        "--check", action="store_true", help="compare with generated/ and write nothing"
    )
    options = parser.parse_args(argv)
    names = (options.layouts if layouts else None) or module.default_names()
    generated = generated or checkout_generated()
    if options.check:
        stale = stale_generated(module.derive, names, generated)
        for file_name in stale:
            print(f"generated/{file_name} differs from a fresh derivation", file=sys.stderr)
        return 1 if stale else 0
    for path in write_generated(module.derive, names, generated):
        print(f"wrote {path}")
    return 0
