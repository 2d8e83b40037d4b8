"""Integrate the body's motion for a gait (``curvedswim simulate``).

Integrate phi_dot = (L - A.s_dot)/I, dL/dt = tau_friction + tau_gravity (for a free layout, R(t) in
SO(3)). The defaults below are the paper's (docs/conventions.md): its sinusoidal gait, smoothed
Coulomb friction and tilt; RK4 with dt = 0.01 s (--method euler alone is the paper's forward Euler).
"""

from __future__ import annotations

import sys
from pathlib import Path

from .common import (
    add_scenario_flags,
    check_outputs,
    print_json,
    scenario_from,
    to_stdout,
    verb_parser,
)


def add_parser(commands):
    parser = verb_parser(commands, __name__, __doc__)
    add_scenario_flags(
        parser, ("gait", "environment", "integrator", "tolerances", "duration", "start")
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--csv",
        type=Path,
        metavar="F",
        help="write the trajectory as CSV (- prints it, and the summary goes to stderr)",
    )
    parser.add_argument("--npz", type=Path, metavar="F", help="write the trajectory as NPZ")
    parser.add_argument("--plot", type=Path, metavar="F", help="plot phi, phi_bar and L against t")
    parser.add_argument(
        "--compare-theory",
        action="store_true",
        help="add the averaged theory's predictions to the JSON and the plot (rotation_z layouts)",
    )
    parser.set_defaults(run=run)


def run(options) -> int:
    from ..swimmer import Swimmer

    check_outputs(options, files=("csv", "npz"), figures=("plot",), printable=("csv",))
    scenario = scenario_from(options)
    swimmer = Swimmer.from_layout(options.layout)
    gait = scenario.build_gait(swimmer.layout)
    theory = (
        swimmer.theory(gait, scenario) if options.compare_theory else None
    )  # refused before the run
    trajectory = swimmer.simulate(gait, scenario)
    result = {
        "layout": swimmer.name,
        **trajectory.summary(),
        "layout_hash": swimmer.layout.content_hash,
        "gait_hash": gait.content_hash,
    }
    plot_lines = {}
    if theory is not None:
        averaged = theory.averaged_trajectory(
            scenario.t_end, theory.averaged_start(scenario.phi0), scenario.L0
        )
        result["theory"] = {
            **theory.summary(),
            "phi_bar_end_averaged_model": float(averaged.phi_bar[-1]),
        }
        plot_lines = theory.comparison_lines(averaged)
    printed = to_stdout(options.csv)
    if options.csv is not None and not printed:
        trajectory.to_csv(options.csv)
    if options.npz is not None:
        trajectory.to_npz(options.npz)
    if options.plot is not None:
        trajectory.plot(options.plot, **plot_lines)
    if options.json:
        print_json(result)
    else:  # with --csv - standard output is the table's alone
        print(trajectory.describe(swimmer.name), file=sys.stderr if printed else sys.stdout)
    if printed:
        from ..files import columns_csv_text

        sys.stdout.write(columns_csv_text(trajectory.columns()))  # a closed pipe: main's 141
    return 0
