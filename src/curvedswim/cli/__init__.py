"""The ``curvedswim`` command: one module per verb, presentation only.

    curvedswim reproduce [--out DIR] [--only NAME ...]
    curvedswim derive LAYOUT [--latex] [--json] [--write [--out DIR]]
    curvedswim simulate LAYOUT [gait, environment and integrator flags] [--json] [--csv F]
                        [--npz F] [--plot F]
    curvedswim sweep LAYOUT --parameter NAME --values LIST [simulate's flags] [--out F]
                     [--resume] [--plot F]
    curvedswim theory LAYOUT [gait and environment flags] [--json]
    curvedswim steady LAYOUT [gait, environment and integrator flags] [--json]
    curvedswim animate LAYOUT [gait, environment and integrator flags] --out swim.gif|mp4
                       [--cycles N]
    curvedswim identify LAYOUT --decay CSV | --envelope CSV [--period T]
                        | --fit CSV [--parameters LIST] [--json]
    curvedswim optimize LAYOUT --objective displacement|speed|plateau|dynamic|reach
                        [--v-max V] [--a-max A] [--intervals N] [--json] [--plot F]
                        [--save GAIT.csv]

The gait, environment and integrator flags are made from the fields of
:class:`curvedswim.scenario.Scenario` (its defaults are the paper's, with RK4 and
dt = 0.01 s).  Bad input (a layout file, a flag, a CSV: any
:class:`curvedswim.CurvedswimError`) prints one line to stderr and exits with status 2;
Ctrl-C exits with 130.  Each verb's module imports the science
only when it runs, so ``curvedswim --help`` starts fast.
"""

from __future__ import annotations

import os
import sys

from . import animate, derive, identify, optimize, reproduce, simulate, steady, sweep, theory
from ..errors import CurvedswimError
from .common import Parser

__all__ = ["EXIT_BAD_INPUT", "EXIT_INTERRUPTED", "build_parser", "main"]

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130  # as a shell reports SIGINT
EXIT_BROKEN_PIPE = 141  # as a shell reports SIGPIPE
VERBS = (reproduce, derive, simulate, optimize, animate, identify, theory, steady, sweep)


def build_parser() -> Parser:
    """The command's parser: a sub-command per verb module."""
    parser = Parser(
        prog="curvedswim", description="Robots that swim on curved surfaces by changing shape."
    )
    commands = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for verb in VERBS:
        verb.add_parser(commands)
    return parser


def main(argv=None) -> int:
    """Run the command line ``argv`` (default: the process's); returns the exit status.
    Warnings are printed as one line each, ``curvedswim: warning: ...``, without the source
    line Python would show."""
    import warnings

    warnings.formatwarning = _one_line_warning
    try:
        options = build_parser().parse_args(
            _negative_values(sys.argv[1:] if argv is None else list(argv))
        )
        return options.run(options)
    except KeyboardInterrupt:
        print("curvedswim: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # the reader (| head) went away: nothing more to say, as SIGPIPE would
        os.dup2(
            os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno()
        )  # no second error at exit's flush
        return EXIT_BROKEN_PIPE
    except CurvedswimError as problem:  # bad input; anything else keeps its traceback
        print(f"curvedswim: error: {_one_line(problem)}", file=sys.stderr)
        return EXIT_BAD_INPUT


def _one_line_warning(message, category, filename, lineno, line=None) -> str:
    """A warning as the command prints it: its first line, no file name or source line."""
    return f"curvedswim: warning: {_one_line(message)}\n"


def _negative_values(argv: list) -> list:
    """``--values -0.001,0.001`` as ``--values=-0.001,0.001``: argparse takes an argument that
    starts with '-' and is not a plain negative number for a flag."""
    joined = []
    for argument in argv:
        if (
            joined
            and joined[-1] == "--values"
            and argument.startswith("-")
            and argument[1:2] != ""
            and argument[1:2] in "0123456789."
        ):
            joined[-1] = f"--values={argument}"
        else:
            joined.append(argument)
    return joined


def _one_line(problem) -> str:
    """The first line of an error, cut to a readable length (a message may quote an expression),
    with every character that is not printable written as its escape: a message may quote a
    name from a hostile file, and must not drive the terminal."""
    text = str(problem).strip().splitlines()[0] if str(problem).strip() else type(problem).__name__
    text = "".join(c if c.isprintable() else ascii(c)[1:-1] for c in text)
    return text if len(text) <= 600 else text[:597] + "..."
