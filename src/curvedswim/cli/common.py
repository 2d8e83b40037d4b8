"""What every verb of the command line shares: the parser class, bad input, the Scenario's
flags (made from its fields), the output checks and strict JSON.

Nothing here imports SymPy, CasADi or NumPy at import time: ``curvedswim --help`` stays fast.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path
from ..errors import CurvedswimError

__all__ = [
    "BadInput",
    "Parser",
    "add_scenario_flags",
    "check_outputs",
    "finite_float",
    "json_ready",
    "layout_argument",
    "output_path",
    "print_json",
    "scenario_from",
    "to_stdout",
    "verb_parser",
]


class BadInput(CurvedswimError):
    """A flag or an argument that cannot be used; main prints it as one line and exits 2."""


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are BadInput (one line, exit 2) rather than SystemExit."""

    def error(self, message):
        self.print_usage(sys.stderr)
        raise BadInput(message)


def finite_float(text: str) -> float:
    """argparse type: a finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, not {text!r}")
    return value


def output_path(text: str) -> Path:
    """argparse type: a file or folder to write; ``-`` (standard output to Unix tools) is refused
    here, since this output is a file or a folder of files, not a stream."""
    if text.strip() == "-":
        raise argparse.ArgumentTypeError(
            "'-' (standard output) cannot take this output: name a file or folder"
        )
    return Path(text)


def verb_parser(commands, module: str, doc: str, layout: bool = True):
    """The sub-parser of the verb whose module is ``module`` (its last name is the verb), with
    the module docstring's first line as the help and the rest as the description, and a
    LAYOUT argument unless ``layout`` is False."""
    summary, _, rest = doc.strip().partition("\n")
    verb = module.rsplit(".", 1)[-1]
    help_text = summary.replace(f" (``curvedswim {verb}``)", "").rstrip(".")
    parser = commands.add_parser(
        verb, help=help_text[0].lower() + help_text[1:], description=" ".join(rest.split())
    )
    if layout:
        layout_argument(parser)
    return parser


def layout_argument(parser):
    """The LAYOUT positional argument: a shipped name or a path to a layout file."""
    from ..model.shipped import shipped_layouts

    parser.add_argument(
        "layout",
        metavar="LAYOUT",
        help=f"a shipped layout ({', '.join(shipped_layouts())}) "
        "or a path to a layout .toml file (docs/layouts.md)",
    )


def add_scenario_flags(parser, groups):
    """The flags of the Scenario fields in ``groups`` (of scenario.FLAG_GROUPS), one per field:
    ``--tau-c`` for ``tau_c``, with the field's default, help and choices; with the
    environment group, a flag per parameter of a friction law registered after Scenario was
    made (``--eta2``)."""
    from ..scenario import FLAG_GROUPS, Scenario, later_law_parameters, parameter_help

    unknown = set(groups) - set(FLAG_GROUPS)
    assert not unknown, unknown
    for setting in dataclasses.fields(Scenario):
        metadata = dict(setting.metadata)
        if metadata.pop("group") not in groups:
            continue
        metadata.pop("unit", None)  # in the help already
        help_text = metadata.pop("help")
        help_text = (  # a callable: made from the registries when the parser is built
            help_text(setting.default).replace("%", "%%")
            if callable(help_text)
            else help_text.format(default=setting.default)
        )
        kind = {} if "choices" in metadata or setting.name == "gait" else {"type": finite_float}
        parser.add_argument(
            f"--{setting.name.replace('_', '-')}",
            default=setting.default,
            help=help_text,
            **kind,
            **metadata,
        )
    if "environment" in groups:
        for name, parameter in later_law_parameters().items():
            parser.add_argument(
                f"--{name.replace('_', '-')}",
                default=parameter.default,
                type=finite_float,
                help=parameter_help(parameter).replace("%", "%%"),
            )


def scenario_from(options):
    """The Scenario of the flags on ``options`` (fields it has no flag for keep their defaults)."""
    from ..scenario import Scenario

    return Scenario.from_options(options)


def to_stdout(path) -> bool:
    """Whether an output flag's value is ``-``: standard output, as Unix tools take it."""
    return path is not None and str(path) == "-"


def check_outputs(options, files=(), figures=(), printable=()):
    """Before any work: the output flags (attribute names of ``options``) name distinct paths
    that can be written, and figures have a suffix Matplotlib writes (OutputError if not).

    ``-`` is standard output for the flags in ``printable`` (text outputs the verb can
    print), refused with one line for the others (binary ones, say) and when ``--json``
    prints to standard output too."""
    from ..files import OutputError, check_output, distinct_outputs

    flags = {name: getattr(options, name) for name in (*files, *figures)}
    printed = [name for name in printable if to_stdout(flags.get(name))]
    if printed and getattr(options, "json", False):
        flag = f"--{printed[0].replace('_', '-')}"
        raise OutputError(
            f"{flag} - and --json both print to standard output; name a file for {flag}"
        )
    flags = {name: path for name, path in flags.items() if name not in printed}
    distinct_outputs({f"--{name.replace('_', '-')}": path for name, path in flags.items()})
    for name, path in flags.items():
        if path is not None:
            check_output(path, f"--{name.replace('_', '-')}", figure=name in figures)


def json_ready(value):
    """NaN and infinities as null, NumPy numbers and arrays as plain ones, for strict JSON."""
    if isinstance(value, dict):
        return {key: json_ready(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)) or type(value).__name__ == "ndarray":
        return [json_ready(item) for item in value]
    if hasattr(value, "dtype") and hasattr(value, "item"):  # a NumPy scalar
        value = value.item()
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    return value


def print_json(value):
    """Print ``value`` as strict JSON: NaN and infinities become null, never the invalid NaN."""
    print(json.dumps(json_ready(value), indent=2, allow_nan=False))
