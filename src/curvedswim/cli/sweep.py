"""Simulate for many values of one parameter (``curvedswim sweep``).

Run the simulate scenario for each value of one parameter, all values through one compiled
integrator, batched over threads. The table (CSV) is rewritten after every batch, so an interrupted
sweep keeps its finished runs; --resume runs only the missing values. With --steady each value's
steady state is its periodic orbit instead (Newton on the period map, followed from value to
value), for every friction law including sharp Coulomb, and the table adds floquet_max and
drift_per_cycle (docs/conventions.md, "Sweep tables").
"""

from __future__ import annotations

import sys
from pathlib import Path

from .common import (
    BadInput,
    add_scenario_flags,
    check_outputs,
    print_json,
    scenario_from,
    verb_parser,
)


def add_parser(commands):
    from ..scenario import SWEEPABLE

    parser = verb_parser(commands, __name__, __doc__)
    parser.add_argument(
        "--parameter", required=True, metavar="NAME", help="one of: " + ", ".join(SWEEPABLE)
    )
    parser.add_argument(
        "--values",
        required=True,
        metavar="LIST",
        help="a,b,c or start:stop:count or log:start:stop:count",
    )
    add_scenario_flags(parser, ("gait", "environment", "integrator", "duration", "start"))
    parser.add_argument(
        "--out",
        type=Path,
        metavar="F",
        default=Path("sweep.csv"),
        help="the results table (default sweep.csv)",
    )
    parser.add_argument("--resume", action="store_true", help="continue the table in --out")
    parser.add_argument(
        "--steady",
        action="store_true",
        help="phi_ss and L_ss from periodic orbits instead of runs to --t-end (which is not "
        "used); any --friction, coulomb too; adds the columns floquet_max and drift_per_cycle",
    )
    parser.add_argument("--workers", type=int, default=None, help="threads (default: all cores)")
    parser.add_argument(
        "--plot", type=Path, metavar="F", help="plot phi_ss and L_ss against the parameter"
    )
    parser.add_argument("--json", action="store_true", help="print the rows as one JSON object")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(run=run)


def run(options) -> int:
    from ..swimmer import Swimmer
    from ..sweep import SweepInterrupted, parse_values, plot_sweep, run_sweep

    if options.workers is not None and options.workers < 1:
        raise BadInput(f"--workers must be at least 1, not {options.workers}")
    check_outputs(options, files=("out",), figures=("plot",))
    scenario = scenario_from(options)
    values = parse_values(options.values)
    swimmer = Swimmer.from_layout(options.layout)
    try:
        result = run_sweep(
            swimmer.turning_model("sweep"),
            scenario,
            options.parameter,
            values,
            out=options.out,
            resume=options.resume,
            workers=options.workers,
            progress=not options.no_progress,
            steady=options.steady,
        )
    except (
        SweepInterrupted
    ) as interrupted:  # it says how many runs the table keeps, or that none finished
        advice = (
            "; run the same command with --resume to continue"
            if interrupted.path is not None
            else ""
        )
        print(f"curvedswim: {interrupted}{advice}", file=sys.stderr)
        return 130
    if options.plot is not None:
        plot_sweep(result, options.plot, scenario)
    steady = {"steady": True, "notes": result.notes} if options.steady else {}
    if options.json:
        print_json(
            {
                "layout": swimmer.name,
                "parameter": result.parameter,
                "out": str(options.out),
                "ran": result.ran,
                **steady,
                "rows": result.rows,
            }
        )
        return 0
    what = "orbits solved" if options.steady else "run"
    print(
        f"{swimmer.name}: {len(result.rows)} values of {result.parameter} "
        f"({result.ran} {what} now) in {options.out}"
    )
    for row in result.rows:
        shown = f"  {result.parameter} = {float(row['value']):.6g}:"
        if options.steady and row["steady_converged"] != "True":
            print(f"{shown} no attracting orbit")
            continue
        floquet = f", floquet_max = {float(row['floquet_max']):.6g}" if options.steady else ""
        print(
            f"{shown} phi_ss = {float(row['phi_ss']):.6g} rad, L_ss = "
            f"{float(row['L_ss']):.6g} kg m^2/s{floquet}"
        )
    if options.steady:
        _print_reasons(result)
    return 0


def _print_reasons(result):
    """Why values have no attracting orbit (counted by reason), and the folds, changes of
    stability and jumps that the continuation noted."""
    from ..sweep_steady import reasons

    missing = sum(row["steady_converged"] != "True" for row in result.rows)
    if missing:
        print(f"{missing} value(s) without an attracting orbit (phi_ss, L_ss nan):")
        counted = reasons(result.notes)
        for count, reason in counted:
            print(f"  {count} x {reason}")
        earlier = missing - sum(count for count, _ in counted)
        if earlier > 0:
            print(f"  {earlier} from the table resumed (their reasons are not recorded)")
    for value, kind, sentence in result.notes:
        if kind in ("fold", "stability", "jump"):
            print(f"  note at {result.parameter} = {value:.6g}: {sentence}")
