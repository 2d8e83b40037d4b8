"""Optimal periodic gaits (CasADi Opti + IPOPT) (``curvedswim optimize``).

Find the gait that maximises an objective under the layout's limits and the motor limits.
displacement: force-free phi per cycle; speed: per second, with T free; plateau: the exact plateau
in the gravity well (--gravity-law) with the friction (--friction; coulomb is optimised smoothed
and re-evaluated sharp), the average of phi over a period on the body's periodic orbit (its states
are variables of the optimisation; the averaged theory's plateau and its ratchet and geometric parts
are reported beside it); dynamic: a periodic orbit with friction (geometric and friction-driven
parts reported apart); reach: from rest to --target and back to rest
in the same shape, in minimum time. Every optimum is re-simulated (plateau: by the periodic orbit
of the saved gait) in the same environment as simulate and steady build from these flags, and
refused if the two disagree. Any number of shape variables; motor limits per
motor (--v-max theta_h=0.3,theta_v=0.2), by default the layout's own v_max and a_max keys.
The objectives are those registered (curvedswim.optimal.objectives: --objective's help lists
them); --transcription picks how the path's nodes are tied (--method, its old name, is
deprecated).
"""

from __future__ import annotations

import math
from pathlib import Path

from .common import (
    BadInput,
    add_scenario_flags,
    check_outputs,
    finite_float,
    print_json,
    verb_parser,
)


# the transcriptions of curvedswim.optimal.transcriptions.METHODS, named here so that --help
# does not import CasADi (a test holds the two equal)
TRANSCRIPTIONS = ("shooting", "collocation")
# optimize's objective that is not a GaitProblem's: a free body turned in SO(3)
REORIENT = "reorient"
REORIENT_SUMMARY = "a free body (so3 layout) turned to --target-rotation, least time or effort"


class DeprecatedFlagWarning(FutureWarning):
    """A flag kept for one release under its old name (shown by default, as FutureWarning)."""


def objective_help() -> str:
    """--objective's help: every registered objective's name and summary, and reorient's."""
    from ..optimal.objectives import OBJECTIVES

    lines = [f"{name}: {kind.summary}" for name, kind in OBJECTIVES.items()]
    lines.append(f"{REORIENT}: {REORIENT_SUMMARY}")
    return ("; ".join(lines) + " (default displacement)").replace("%", "%%")


def add_parser(commands):
    from ..paper import PAPER_PERIOD

    parser = verb_parser(commands, __name__, __doc__)
    add = parser.add_argument
    # no argparse choices: an unknown name is one line naming the registered ones (run)
    add("--objective", default="displacement", metavar="NAME", help=objective_help())
    add(
        "--target-rotation",
        type=_rotation_vector,
        default=None,
        metavar="X,Y,Z",
        help="reorient: the orientation to reach, a rotation vector, rad",
    )
    add(
        "--cost",
        choices=("time", "effort"),
        default="time",
        help="reorient: minimum time, or minimum int |s_ddot|^2 dt over --period (default time)",
    )
    add("--target", type=finite_float, default=0.05, help="reach: the phi to reach, rad")
    add(
        "--period",
        type=finite_float,
        default=PAPER_PERIOD,
        help="T, s (the initial guess for speed)",
    )
    add("--period-min", type=finite_float, default=1.0, help="s, for speed (default 1)")
    add("--period-max", type=finite_float, default=60.0, help="s, for speed (default 60)")
    add(
        "--v-max",
        default=None,
        metavar="V",
        help="|s_dot| limit, rad/s: one number for every motor or NAME=V,NAME=V per motor "
        "(default: the layout's [shape.NAME] v_max, none where absent)",
    )
    add(
        "--a-max",
        default=None,
        metavar="A",
        help="|s_ddot| limit, rad/s^2: one number or NAME=A,... (default: the layout's a_max)",
    )
    add("--intervals", type=int, default=100, help="N (default 100)")
    add(
        "--transcription",
        choices=TRANSCRIPTIONS,
        default=None,
        help="how the nodes are tied: shooting (the exact flow of the double integrator) or "
        "collocation (Hermite-Simpson) (default shooting)",
    )
    add(
        "--method",
        choices=TRANSCRIPTIONS,
        default=None,
        help="deprecated: the old name of --transcription (elsewhere --method is the "
        "integrator), kept for one release",
    )
    add(
        "--direction",
        choices=("positive", "negative"),
        default=None,
        help="the sign of the displacement (default: that of the paper's gait)",
    )
    add("--no-winding", action="store_true", help="drop the one-turn-per-period constraint")
    add(
        "--saved-limits",
        action="store_true",
        help="hold the saved gait (the spline --save writes), not only the optimiser's nodes, "
        "to --v-max and --a-max (solves again with lower limits where it rings past them)",
    )
    add(
        "--no-ratchet",
        action="store_true",
        help="plateau, dynamic: forbid friction-driven propulsion",
    )
    # the environment's flags are simulate's and steady's (--friction, --tau-c, --v-s, --eta,
    # --theta-g, --gravity-law): the plateau and dynamic objectives solve the same world
    add_scenario_flags(parser, ("environment",))
    add("--json", action="store_true", help="print one JSON object")
    add("--plot", type=Path, metavar="F", help="draw the optimum on the curvature map")
    add("--save", type=Path, metavar="GAIT.csv", help="save the gait (for --gait file:GAIT.csv)")
    add(
        "--save-commands",
        type=Path,
        metavar="FILE.csv",
        help="save the servo commands (t and NAME_command, in the layout's command units)",
    )
    add("--rate", type=finite_float, default=100.0, help="servo rate of --save-commands, Hz")
    parser.set_defaults(run=run)


def _check_objective(name: str) -> None:
    """BadInput (one line, exit 2) naming the objectives for a name none has."""
    from ..optimal.objectives import OBJECTIVES

    if name != REORIENT and name not in OBJECTIVES:
        known = ", ".join((*OBJECTIVES, REORIENT))
        raise BadInput(
            f"--objective: invalid choice {name!r}: the objective must be one of {known}"
        )


def _rotation_vector(text: str) -> tuple:
    """X,Y,Z as three finite floats (rad)."""
    import argparse

    parts = text.split(",")
    try:
        values = tuple(float(part) for part in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(value) for value in values):
        raise argparse.ArgumentTypeError(f"must be three finite numbers X,Y,Z (rad), not {text!r}")
    return values


def run(options) -> int:
    from ..optimal import GaitProblem, optimize, plot_on_curvature_map
    from ..swimmer import Swimmer, SwimmerError

    _check_objective(options.objective)
    check_outputs(options, files=("save", "save_commands"), figures=("plot",))
    swimmer = Swimmer.from_layout(options.layout)
    limits = {name: _limits(options, name, swimmer) for name in ("v_max", "a_max")}
    if options.objective == REORIENT:
        return _reorient(options, swimmer, limits)
    if options.target_rotation is not None:
        raise BadInput("--target-rotation is for --objective reorient")
    try:
        numeric = swimmer.turning_model("optimize")
    except SwimmerError as problem:  # a free body: reorientation is its objective
        raise BadInput(
            f"{problem}; its objective is reorient (--objective reorient --target-rotation X,Y,Z)"
        ) from None
    problem = GaitProblem(
        objective=options.objective,
        period=options.period,
        free_period=False,  # the objective's own class frees T (speed, reach)
        period_bounds=(options.period_min, options.period_max),
        v_max=limits["v_max"],
        a_max=limits["a_max"],
        intervals=options.intervals,
        method=_transcription(options),
        direction=None
        if options.direction is None
        else (1 if options.direction == "positive" else -1),
        winding=not options.no_winding,
        saved_limits=options.saved_limits,
        allow_ratchet=not options.no_ratchet,
        target=options.target,
        **_environment_settings(options),
    )
    result = optimize(numeric, problem)
    if options.save is not None:
        result.to_csv(options.save)
    if options.plot is not None:
        plot_on_curvature_map(
            numeric, result, options.plot, _paper_gait_beside(swimmer.layout, result.period)
        )
    summary = {"layout": swimmer.name, **result.summary()}
    if options.save_commands is not None:
        summary["commands"] = _save_commands(options, swimmer, result)
    if options.json:
        print_json(summary)
    else:
        print(
            f"{swimmer.name}: {problem.objective} optimum {result.value:.6g} "
            f"({result.ipopt_status}, {result.iterations} iterations, {result.solve_s:.2f} s; "
            f"setup {result.setup_s:.2f} s, re-simulation {result.resimulate_s or 0.0:.2f} s)"
        )
        print(
            f"  T = {result.period:.6g} s, displacement per cycle {result.displacement:.6g} rad"
            + (f", Stokes bound {result.stokes_bound:.6g} rad" if result.stokes_bound else "")
        )
        if len(numeric.names) > 2 and result.projection_bounds:
            report = result.projection_bounds
            print(
                f"  the coordinate planes' bound {report['bound']:.6g} rad"
                + ("" if report["holds"] else " (not a bound of this loop: see docs/optimize.md)")
            )
        print(
            f"  motor limits: v_max {_per_motor(summary['v_max_per_motor'])} rad/s, "
            f"a_max {_per_motor(summary['a_max_per_motor'])} rad/s^2"
        )
        if summary["environment"] is not None:
            print(f"  environment: {_environment_text(summary['environment'])}")
        print(f"  re-simulated: {result.resimulated}")
        for warning in result.warnings:
            print(f"  warning: {warning}")
        _print_commands(summary)
    return 0


ENVIRONMENT_FLAGS = {"friction": "--friction", "gravity_law": "--gravity-law"}


def _transcription(options) -> str:
    """--transcription, or the deprecated --method with a warning (one line on stderr);
    BadInput when the two are given and differ."""
    import warnings

    chosen = options.transcription
    if options.method is not None:
        warnings.warn(
            f"--method {options.method} is deprecated in optimize: it is --transcription "
            f"{options.method} (--method is the integrator elsewhere)",
            DeprecatedFlagWarning,
            stacklevel=2,
        )
        if chosen is not None and chosen != options.method:
            raise BadInput(
                f"--transcription {chosen} and --method {options.method} disagree: give "
                "--transcription alone"
            )
        chosen = options.method
    return chosen or TRANSCRIPTIONS[0]


def _environment_settings(options) -> dict:
    """The GaitProblem's environment fields from the Scenario's flags; BadInput for
    --friction or --gravity-law set away from its default where the objective does not use
    it (displacement, speed and reach are force-free; dynamic has no well)."""
    from ..optimal.objectives import OBJECTIVES
    from ..scenario import Scenario, later_law_parameters

    used = OBJECTIVES[options.objective].environment_settings
    default = Scenario()
    for name, flag in ENVIRONMENT_FLAGS.items():
        if name not in used and getattr(options, name) != getattr(default, name):
            users = [c.name for c in OBJECTIVES.values() if name in c.environment_settings]
            raise BadInput(
                f"{flag} {getattr(options, name)} does not apply to the {options.objective} "
                f"objective: it is for {' and '.join(users)}"
            )
    names = ("friction", "tau_c", "v_s", "eta", "theta_g", "gravity_law")
    settings = {name: getattr(options, name) for name in names}
    # the numbers of a law registered after the Scenario was made (--tau-s), as its flags give
    later = {
        name: getattr(options, name) for name in later_law_parameters() if hasattr(options, name)
    }
    return {**settings, "law_parameters": later}


def _environment_text(environment: dict) -> str:
    """The summary's environment in words, for the text output."""
    solved = (
        f" (optimised smoothed, v_s = {environment['v_s']:g} rad/s; re-evaluated sharp)"
        if environment["solved_with"] != environment["friction"]
        else ""
    )
    well = (
        f", {environment['gravity_law']} well, theta_g = {environment['theta_g']:g} rad"
        if "gravity_law" in environment
        else ""
    )
    return f"{environment['friction']} friction{solved}{well}, {environment['scheme']} steps"


def _reorient(options, swimmer, limits) -> int:
    """--objective reorient: a free swimmer turned to --target-rotation (so3 layouts)."""
    from ..optimal.reorient import reorient

    if options.target_rotation is None:
        raise BadInput("--objective reorient needs --target-rotation X,Y,Z (rad)")
    result = reorient(
        swimmer,
        options.target_rotation,
        cost=options.cost,
        intervals=options.intervals,
        v_max=limits["v_max"],
        a_max=limits["a_max"],
        period=options.period if options.cost == "effort" else None,
    )
    if options.save is not None:
        result.to_csv(options.save)
    summary = {"layout": swimmer.name, **result.summary()}
    if options.save_commands is not None:
        summary["commands"] = _save_commands(options, swimmer, result)
    if options.json:
        print_json(summary)
        return 0
    target, reached = summary["target_rotation"], summary["resimulated_rotation"]
    print(
        f"{swimmer.name}: reorient to ({', '.join(f'{v:.6g}' for v in target)}) rad in "
        f"{result.period:.6g} s ({options.cost}; {result.ipopt_status}, {result.iterations} "
        f"iterations, {result.solve_s:.2f} s)"
    )
    print(
        f"  re-simulated: ({', '.join(f'{v:.6g}' for v in reached)}) rad, "
        f"{result.mismatch:.2g} rad from the target"
    )
    _print_commands(summary)
    return 0


def _save_commands(options, swimmer, result) -> dict:
    """Write the servo commands of ``result`` at --rate and re-simulate the shape they give:
    the displacement per cycle (rotation_z) or the rotation reached (so3), beside the
    optimum's.  CommandError (exit 2) where a command breaks a servo's limits."""
    import warnings

    from ..dynamics.commands import CommandWarning, replayed, servo_commands

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", CommandWarning)
        commands = servo_commands(result, swimmer.layout, options.rate)
    commands.to_csv(options.save_commands)
    report = {
        "path": str(options.save_commands),
        "rate": commands.rate,
        "ticks": int(commands.times.size),
        "period": commands.period,
        "max_speed": [float(value) for value in commands.max_speed],
        "max_acceleration": [float(value) for value in commands.max_acceleration],
        "warnings": [str(warning.message) for warning in caught],
    }
    report.update(replayed(swimmer, commands, result))
    return report


def _print_commands(summary: dict):
    report = summary.get("commands")
    if report is None:
        return
    print(
        f"  servo commands: {report['ticks']} ticks at {report['rate']:g} Hz written to "
        f"{report['path']}; replayed: {report['replayed']}"
    )
    for warning in report["warnings"]:
        print(f"  warning: {warning}")


def _limits(options, name: str, swimmer):
    """--v-max / --a-max as GaitProblem takes it: None (the layout's), a number or a dict
    name -> number; BadInput for a value that is not positive or a name the layout lacks."""
    from ..optimal.motors import parse_limits

    flag, text = f"--{name.replace('_', '-')}", getattr(options, name)
    if text is None:
        return None
    try:
        value = parse_limits(text)
    except ValueError as problem:
        raise BadInput(
            f"{flag} must be a number or NAME=VALUE pairs separated by commas "
            f"(e.g. {swimmer.names[0]}=0.3), not {text!r}: {problem}"
        ) from None
    for variable, limit in value.items() if isinstance(value, dict) else [(None, value)]:
        if variable is not None and variable not in swimmer.names:
            raise BadInput(
                f"{flag}: {variable!r} is not a shape variable of {swimmer.name} "
                f"(its variables: {', '.join(swimmer.names)})"
            )
        if math.isnan(limit) or limit <= 0:
            where = "" if variable is None else f" {variable}"
            raise BadInput(f"{flag}{where} must be positive, not {limit}")
    return value


def _per_motor(limits: dict) -> str:
    values = set(limits.values())
    if len(values) == 1:
        (value,) = values
        return "none" if value is None else f"{value:g}"
    return ", ".join(f"{name}={'none' if v is None else f'{v:g}'}" for name, v in limits.items())


def _paper_gait_beside(layout, period) -> list:
    """The paper's gait at the optimum's period, to draw beside it, where it fits the layout."""
    from ..gaits import paper_gait

    try:
        gait = paper_gait(layout, period=period)
        gait.check_limits(layout)
    except ValueError:
        return []  # a layout the paper's gait does not fit
    return [(f"paper's gait (phi_d = 90 deg, T = {period:.4g} s)", gait)]
