"""Simulate for many values of one parameter (``curvedswim sweep``).

Run the simulate scenario for each value of one parameter, all values through one compiled
integrator, batched over threads. The table (CSV) is rewritten after every batch, so an interrupted
sweep keeps its finished runs; --resume runs only the missing values. With --steady each value's
steady state is its periodic orbit instead (Newton on the period map, followed from value to
value), for every friction law including sharp Coulomb, and the table adds floquet_max and
drift_per_cycle (docs/conventions.md, "Sweep tables"). Give --parameter and --values more than
once for a grid (their product, or with --zip their values paired): --out DIR keeps one file per
finished chunk under DIR/chunks/ and the table in DIR/table.csv (a grid with --out F.csv: the
table in F.csv, the chunks in F.chunks/); --scheduler local or tcp://HOST:PORT runs the chunks
on dask.distributed (the cluster extra), threads (the default) in this process. A grid has at
most 2e6 points (CURVEDSWIM_MAX_GRID_POINTS lifts it).
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

from .common import (
    BadInput,
    add_scenario_flags,
    check_outputs,
    output_path,
    print_json,
    scenario_from,
    verb_parser,
)


def add_parser(commands):
    from ..scenario import SWEEPABLE

    parser = verb_parser(commands, __name__, __doc__)
    parser.add_argument(
        "--parameter",
        required=True,
        action="append",
        metavar="NAME",
        help="one of: " + ", ".join(SWEEPABLE) + "; again (with its --values) for a grid",
    )
    parser.add_argument(
        "--values",
        required=True,
        action="append",
        metavar="LIST",
        help="a,b,c or start:stop:count or log:start:stop:count, one per --parameter",
    )
    parser.add_argument(
        "--zip", action="store_true", help="pair the parameters' values (equal lengths)"
    )
    parser.add_argument(
        "--scheduler",
        default="threads",
        metavar="S",
        help="threads (default: CasADi threads here), local (a dask LocalCluster of --workers "
        "processes of your own: safe) or tcp://HOST:PORT or tls://HOST:PORT (a dask scheduler; "
        "it and all its workers must be fully trusted: dask sends tasks and results with "
        "pickle, so a worker can run any code here; tls:// takes its certificates from "
        "dask's config distributed.comm.tls.*, see docs/scaling.md)",
    )
    parser.add_argument(
        "--chunk",
        type=int,
        default=None,
        metavar="N",
        help="points per chunk at most (default 256; a chunk is a line of the grid or part of one)",
    )
    add_scenario_flags(parser, ("gait", "environment", "integrator", "duration", "start"))
    parser.add_argument(
        "--out",
        type=output_path,
        metavar="F",
        default=None,
        help="the results table F.csv (default sweep.csv), or a folder DIR for DIR/table.csv "
        "and DIR/chunks/ (default sweep/ for a grid)",
    )
    parser.add_argument("--resume", action="store_true", help="continue the table in --out")
    parser.add_argument(
        "--steady",
        action="store_true",
        help="phi_ss and L_ss from periodic orbits instead of runs to --t-end (which is not "
        "used); any --friction, coulomb too; adds the columns floquet_max and drift_per_cycle",
    )
    parser.add_argument(
        "--workers", type=int, default=None, help="threads or dask workers (default: all cores)"
    )
    parser.add_argument(
        "--plot",
        type=Path,
        metavar="F",
        help="plot phi_ss and L_ss against the parameter (a heat map for two)",
    )
    parser.add_argument("--json", action="store_true", help="print the rows as one JSON object")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(run=run)


def run(options) -> int:
    from ..sweeps.sweep import SweepInterrupted, parse_values, plot_sweep, run_sweep
    from ..swimmer import Swimmer

    _check_counts(options)
    single = len(options.parameter) == 1
    if options.out is None:
        options.out = Path("sweep.csv" if single else "sweep")
    chunked = not single or options.scheduler != "threads" or _is_folder(options.out)
    if chunked:
        return _run_chunked(options)
    check_outputs(options, files=("out",), figures=("plot",))
    scenario = scenario_from(options)
    values = parse_values(options.values[0])
    swimmer = Swimmer.from_layout(options.layout)
    try:
        result = run_sweep(
            swimmer.turning_model("sweep"),
            scenario,
            options.parameter[0],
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
    _print_rows(swimmer.name, result, options)
    return 0


def _check_counts(options) -> None:
    """Refuse non-positive --workers or --chunk and a --values count that does not match the
    --parameter count; a one-parameter sweep whose flags are repeated keeps the last of each,
    as for any flag."""
    if options.workers is not None and options.workers < 1:
        raise BadInput(f"--workers must be at least 1, not {options.workers}")
    if options.chunk is not None and options.chunk < 1:
        raise BadInput(f"--chunk must be at least 1, not {options.chunk}")
    if len(options.parameter) != len(options.values) and 1 in (
        len(options.parameter),
        len(options.values),
    ):
        options.parameter, options.values = options.parameter[-1:], options.values[-1:]
    if len(options.parameter) != len(options.values):
        raise BadInput(
            f"give one --values per --parameter ({len(options.parameter)} --parameter, "
            f"{len(options.values)} --values)"
        )


def _print_rows(name: str, result, options) -> None:
    """The one-parameter sweep as text: a summary line, then phi_ss (rad), L_ss (kg m^2/s) and,
    with --steady, floquet_max per value, and why values have no attracting orbit."""
    what = "orbits solved" if options.steady else "run"
    print(
        f"{name}: {len(result.rows)} values of {result.parameter} "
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


def _print_reasons(result):
    """Why values have no attracting orbit (counted by reason), and the folds, changes of
    stability and jumps that the continuation noted."""
    from ..sweeps.steady import reasons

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


def _is_folder(path: Path) -> bool:
    """--out names a folder: an existing one, or a path without the .csv suffix."""
    return path.is_dir() or path.suffix.lower() != ".csv"


def _run_chunked(options) -> int:
    """A grid, or a sweep kept as chunks (--out DIR, or a dask --scheduler)."""
    from ..sweeps.chunks import ChunkWarning
    from ..sweeps.cluster import GridInterrupted, check_scheduler, run_grid
    from ..files import check_output, distinct_outputs
    from ..sweeps.grid import Grid, plot_grid
    from ..sweeps.sweep import parse_values, plot_sweep, SweepResult
    from ..swimmer import Swimmer

    check_scheduler(options.scheduler)
    out = options.out
    if _is_folder(out):
        table, folder = out / "table.csv", out / "chunks"
    else:
        table, folder = out, out.parent / f"{out.stem}.chunks"
    distinct_outputs({"--out": table, "--plot": options.plot})
    check_output(table, "--out")
    if options.plot is not None:
        check_output(options.plot, "--plot", figure=True)
        if len(options.parameter) > 2:
            raise BadInput(
                f"--plot draws one or two parameters, not {len(options.parameter)}: "
                "plot two of them from the table"
            )
    grid = Grid(
        tuple(options.parameter), tuple(tuple(parse_values(v)) for v in options.values), options.zip
    )
    scenario = scenario_from(options)
    swimmer = Swimmer.from_layout(options.layout)
    try:
        with warnings.catch_warnings():  # each unusable chunk is said once, below
            warnings.simplefilter("ignore", ChunkWarning)
            result = run_grid(
                swimmer.turning_model("sweep"),
                options.layout,
                grid,
                scenario,
                table=table,
                folder=folder,
                resume=options.resume,
                steady=options.steady,
                scheduler=options.scheduler,
                workers=options.workers,
                chunk_points=options.chunk,
                progress=not options.no_progress,
            )
    except GridInterrupted as interrupted:
        again = "; run the same command with --resume to continue" if interrupted.kept else ""
        print(f"curvedswim: {interrupted}{again}", file=sys.stderr)
        return 130 if interrupted.reason == "interrupted" else 1  # Ctrl-C, or a lost scheduler
    for problem in result["warnings"]:
        print(f"curvedswim: warning: {problem}", file=sys.stderr)
    rows = result["rows"]
    if options.plot is not None:
        if len(grid.parameters) == 1:
            plot_sweep(
                SweepResult(grid.parameters[0], rows, 0, table, options.steady),
                options.plot,
                scenario,
            )
        else:
            plot_grid(grid, rows, options.plot, scenario, options.steady)
    if options.json:
        print_json(
            {
                "layout": swimmer.name,
                "parameters": list(grid.parameters),
                "out": str(table),
                "chunks": str(folder),
                "ran": result["ran"],
                "rows": rows,
            }
        )
        return 0
    shape = " x ".join(f"{len(v)} {n}" for n, v in zip(grid.parameters, grid.values))
    shape = f"{shape} paired" if grid.zip else shape
    print(
        f"{swimmer.name}: {len(rows)} points ({shape}; {result['ran']} run now) in {table} "
        f"(chunks in {folder})"
    )
    return 0
