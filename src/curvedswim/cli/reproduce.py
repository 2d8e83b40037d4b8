"""The paper's figures and a table of theory against simulation (``curvedswim reproduce``).

Write the paper's simulation figures (Fig. 1b, 2c, 3b, 4a, 4b, 5a, 5b, SI S5, S6, S7) and a map
beyond the paper (map: the plateau over tau_C and phi_d) as PNG and PDF, and a summary table
(Markdown and CSV) of theory against simulation. The paper's experimental data
are not public: these are its simulations and analyses, with its parameters.
"""

from __future__ import annotations

import os
from pathlib import Path

from .common import BadInput, output_path, verb_parser

FIGURE_NAMES = (
    "fig1b",
    "fig2c",
    "fig3b",
    "fig4a",
    "fig4b",
    "fig5a",
    "fig5b",
    "s5",
    "s6",
    "s7",
    "map",
    "surfaces",
    "table",
)


def add_parser(commands):
    parser = verb_parser(commands, __name__, __doc__, layout=False)
    parser.add_argument(
        "--out",
        type=output_path,
        default=Path("reproduction"),
        metavar="DIR",
        help="the folder to write into (default ./reproduction)",
    )
    parser.add_argument(
        "--only", nargs="+", metavar="NAME", help="some of: " + ", ".join(FIGURE_NAMES)
    )
    parser.add_argument(
        "--jobs",
        type=int,
        default=None,
        metavar="N",
        help="make the figures in N processes at once (default: one per core)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(run=run)


def run(options) -> int:
    from ..reproduce import FIGURES, reproduce

    unknown = [name for name in options.only or () if name not in FIGURES]
    if unknown:
        raise BadInput(f"--only: unknown figure {unknown[0]!r}; choose from {', '.join(FIGURES)}")
    if options.jobs is not None and options.jobs < 1:
        raise BadInput(f"--jobs: must be at least 1, not {options.jobs}")
    if options.out.exists() and not options.out.is_dir():
        raise BadInput(f"--out {options.out}: is a file, not a folder")
    try:
        options.out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise BadInput(f"--out {options.out}: cannot make the folder ({error.strerror})") from None
    if not os.access(options.out, os.W_OK):
        raise BadInput(f"--out {options.out}: the folder is not writable")
    jobs = options.jobs or len(os.sched_getaffinity(0))
    result = reproduce(options.out, options.only, progress=not options.no_progress, jobs=jobs)
    for path in result.written:
        print(path)
    return 0
