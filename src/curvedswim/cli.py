"""The ``curvedswim`` command.

    curvedswim derive LAYOUT [--latex] [--json] [--write [--out DIR]]

Bad input (a layout file, a flag) prints one message to stderr and exits with
status 2.
"""

from __future__ import annotations

import argparse
import json
import runpy
import sys
from pathlib import Path

import sympy as sp

from .layout import LayoutError, load_layout, shipped_layouts

EXIT_BAD_INPUT = 2
CHECKOUT = Path(__file__).resolve().parents[2]  # the source tree, for an editable install


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        raise _BadInput(message)


class _BadInput(Exception):
    pass


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="curvedswim", description="Robots that swim on curved surfaces by changing shape.")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    derive = commands.add_parser(
        "derive", help="derive the shape dynamics of a layout",
        description="Derive I(s), the momentum coupling A(s), alpha(s) and the curvature of a layout. "
        f"LAYOUT is a shipped name ({', '.join(shipped_layouts())}) or a path to a .toml file.")
    derive.add_argument("layout", metavar="LAYOUT")
    output = derive.add_mutually_exclusive_group()
    output.add_argument("--latex", action="store_true", help="print the equations in LaTeX")
    output.add_argument("--json", action="store_true", help="print one JSON object")
    derive.add_argument("--write", action="store_true",
                        help="regenerate the layout's files in generated/ (runs derivations/shape_dynamics.py)")
    derive.add_argument("--out", metavar="DIR", type=Path,
                        help="with --write: the folder to write into (default: the checkout's generated/)")
    derive.set_defaults(run=run_derive)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    try:
        options = parser.parse_args(argv)
        return options.run(options)
    except (_BadInput, LayoutError) as problem:
        print(f"curvedswim: error: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT


# -- derive ---------------------------------------------------------------------


def _model(layout_argument):
    from .symbolic import ShapeDynamics  # SymPy work only for the commands that need it

    return ShapeDynamics(load_layout(layout_argument))


def derive_summary(model) -> dict:
    """What ``derive --json`` prints: symbolic results as SymPy-parsable strings."""
    shape = [symbol.name for symbol in model.shape]
    n = len(shape)
    evaluate = model.evaluate
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]

    def strings(substitute):
        text = (lambda expr: str(evaluate(expr))) if substitute else (lambda expr: str(expr))
        return {
            "inertia": text(model.inertia_zz),
            "connection": {name: text(A_j) for name, A_j in zip(shape, model.connection)},
            "local_connection": {name: text(w_j) for name, w_j in zip(shape, model.local_connection)},
            "alpha": None if model.alpha is None else text(model.alpha),
            "curvature": text(model.curvature[0, 1]) if n == 2 else None,
            "curvature_form": {f"{shape[i]},{shape[j]}": text(model.curvature[i, j]) for i, j in pairs},
            "total_mass": text(model.total_mass),
        }

    layout = model.layout
    summary = {"layout": layout.name, "source": layout.source, "motion": layout.motion,
               "surface": {"kind": layout.surface.kind, "radius": layout.surface.radius},
               "shape": shape,
               "limits": {v.name: [v.min, v.max] for v in layout.shape}}
    summary.update(strings(substitute=True))
    summary["parameters"] = {symbol.name: value for symbol, value in model.parameters.items()}
    summary["symbolic"] = strings(substitute=False)
    return summary


def _plain(model) -> str:
    layout = model.layout
    shape = ", ".join(symbol.name for symbol in model.shape)
    lines = [f"{layout.name}: {layout.surface.kind} of radius R = {layout.surface.radius} m, shape ({shape})",
             f"  I({shape}) = {sp.sstr(model.inertia_zz)}"]
    lines += [f"  A_{s_j} = {A_j}" for s_j, A_j in zip(model.shape, model.connection)]
    lines.append(f"  alpha = {model.alpha}" if model.alpha is not None else "  alpha: none (A is not exact)")
    n = len(model.shape)
    if n == 2:
        lines.append(f"  F = {model.height_function}")
    for i in range(n):
        for j in range(i + 1, n):
            if n != 2:
                lines.append(f"  F_{model.shape[i]},{model.shape[j]} = {model.curvature[i, j]}")
    values = ", ".join(f"{symbol} = {value:g}" for symbol, value in model.parameters.items())
    lines.append(f"  parameters (SI): {values}")
    return "\n".join(lines)


def run_derive(options) -> int:
    if options.out is not None and not options.write:
        raise _BadInput("--out is used with --write")
    model = _model(options.layout)
    if options.json:
        print(json.dumps(derive_summary(model), indent=2))
    elif options.latex:
        from .codegen import latex_equations

        print(latex_equations(model, "curvedswim derive --latex"), end="")
    else:
        print(_plain(model))
    if options.write:
        _write_generated(options)
    return 0


def _write_generated(options):
    script = CHECKOUT / "derivations" / "shape_dynamics.py"
    if not script.is_file():
        raise _BadInput(f"--write runs {script}, which this installation does not have; "
                        "install from a source checkout (pip install -e .)")
    is_shipped = options.layout in shipped_layouts()
    if options.out is None and not is_shipped:
        raise _BadInput(f"{options.layout} is not a shipped layout: give --out DIR to choose where its files go")
    out = options.out if options.out is not None else CHECKOUT / "generated"
    derivation = runpy.run_path(str(script), run_name="curvedswim_derivation")
    for path in derivation["write"]([options.layout], out):
        print(f"wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
