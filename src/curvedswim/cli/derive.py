"""``curvedswim derive``: the shape dynamics of a layout, as text, JSON or LaTeX, and its generated files."""

from __future__ import annotations

import sys
from pathlib import Path

from .common import BadInput, layout_argument, print_json

HELP = "derive the shape dynamics of a layout"
DESCRIPTION = ("Derive I(s), the momentum coupling A(s), alpha(s) and the curvature of a layout (for a free "
               "layout, the locked inertia tensor and the momentum map).")


def add_parser(commands):
    parser = commands.add_parser("derive", help=HELP, description=DESCRIPTION)
    layout_argument(parser)
    output = parser.add_mutually_exclusive_group()
    output.add_argument("--latex", action="store_true", help="print the equations in LaTeX")
    output.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--write", action="store_true",
                        help="write the layout's generated files (a NumPy module and LaTeX) into --out DIR, or for "
                        "a shipped layout in a source checkout into its generated/")
    parser.add_argument("--out", metavar="DIR", type=Path,
                        help="with --write: the folder to write into (default: the checkout's generated/)")
    parser.set_defaults(run=run)


def run(options) -> int:
    from ..swimmer import Swimmer

    if options.out is not None and not options.write:
        raise BadInput("--out is used with --write")
    swimmer = Swimmer.from_layout(options.layout)
    if options.json:
        print_json(swimmer.summary())
    elif options.latex:
        print(swimmer.latex(), end="")
    else:
        print(swimmer.describe())
    if options.write:
        for path in swimmer.write_generated(options.out):
            print(f"wrote {path}", file=sys.stderr)
    return 0
