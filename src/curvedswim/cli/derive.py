"""Derive the shape dynamics of a layout (``curvedswim derive``).

Derive I(s), the momentum coupling A(s), alpha(s) and the curvature of a layout (for a free layout,
the locked inertia tensor and the momentum map).
"""

from __future__ import annotations

import sys

from .common import BadInput, output_path, print_json, verb_parser


def add_parser(commands):
    parser = verb_parser(commands, __name__, __doc__)
    output = parser.add_mutually_exclusive_group()
    output.add_argument("--latex", action="store_true", help="print the equations in LaTeX")
    output.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--write",
        action="store_true",
        help="write the layout's generated files (a NumPy module and LaTeX) into --out DIR, or for "
        "a shipped layout (given by its name) in a source checkout into its generated/",
    )
    parser.add_argument(
        "--out",
        metavar="DIR",
        type=output_path,
        help="with --write: the folder to write into (default, for a shipped layout only: the "
        "checkout's generated/)",
    )
    parser.set_defaults(run=run)


def run(options) -> int:
    from ..swimmer import Swimmer

    if options.out is not None and not options.write:
        raise BadInput("--out is used with --write")
    swimmer = Swimmer.from_layout(options.layout)
    if options.write and options.out is None and swimmer.layout.shipped_name is None:
        # only a shipped layout, chosen by its name, writes into the checkout's generated/
        raise BadInput(
            f"--write of the layout file {options.layout}: give --out DIR to choose where its "
            "files go (without --out, --write is for a shipped layout, given by its name)"
        )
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
