"""The ``curvedswim`` command.

    curvedswim reproduce [--out DIR] [--only NAME ...]
    curvedswim derive LAYOUT [--latex] [--json] [--write [--out DIR]]
    curvedswim simulate LAYOUT [--t-end S] [gait and environment flags] [--json] [--csv F] [--plot F]
    curvedswim sweep LAYOUT --parameter NAME --values LIST [simulate's flags] [--out F] [--resume] [--plot F]
    curvedswim theory LAYOUT [simulate's flags] [--json]
    curvedswim animate LAYOUT [simulate's flags] --out swim.gif|mp4 [--compare-cylinder] [--cycles N]
    curvedswim identify LAYOUT --decay CSV | --envelope CSV [--period T] | --fit CSV [--parameters LIST] [--json]
    curvedswim optimize LAYOUT --objective displacement|speed|plateau [--period T] [--v-max V] [--a-max A]
                        [--intervals N] [--json] [--plot F] [--save GAIT.csv]

Bad input (a layout file, a flag) prints one message to stderr and exits with
status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

from .layout import LayoutError, load_layout, shipped_layouts

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130  # as a shell reports SIGINT
EXIT_BROKEN_PIPE = 141  # as a shell reports SIGPIPE


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        raise _BadInput(message)


class _BadInput(Exception):
    pass


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="curvedswim", description="Robots that swim on curved surfaces by changing shape.")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    reproduce = commands.add_parser(
        "reproduce", help="the paper's figures and a table of theory against simulation",
        description="Write the paper's simulation figures (Fig. 1b, 2c, 3b, 4a, 4b, 5a, 5b, SI S5, S6, S7) as "
        "PNG and PDF and a summary table (Markdown and CSV) of theory against simulation. The paper's "
        "experimental data are not public: these are its simulations and analyses, with its parameters.")
    reproduce.add_argument("--out", type=Path, default=Path("reproduction"), metavar="DIR",
                           help="the folder to write into (default ./reproduction)")
    reproduce.add_argument("--only", nargs="+", metavar="NAME", help="some of: " + ", ".join(_figure_names()))
    reproduce.add_argument("--no-progress", action="store_true", help="no progress bar")
    reproduce.set_defaults(run=run_reproduce)

    derive = commands.add_parser(
        "derive", help="derive the shape dynamics of a layout",
        description="Derive I(s), the momentum coupling A(s), alpha(s) and the curvature of a layout. "
        f"LAYOUT is a shipped name ({', '.join(shipped_layouts())}) or a path to a .toml file.")
    derive.add_argument("layout", metavar="LAYOUT")
    output = derive.add_mutually_exclusive_group()
    output.add_argument("--latex", action="store_true", help="print the equations in LaTeX")
    output.add_argument("--json", action="store_true", help="print one JSON object")
    derive.add_argument("--write", action="store_true",
                        help="write the layout's generated files (a NumPy module and LaTeX) into --out DIR, or for a shipped layout in a source checkout into its generated/")
    derive.add_argument("--out", metavar="DIR", type=Path,
                        help="with --write: the folder to write into (default: the checkout's generated/)")
    derive.set_defaults(run=run_derive)

    simulate = commands.add_parser(
        "simulate", help="integrate the body's motion for a gait",
        description="Integrate phi_dot = (L - A.s_dot)/I, dL/dt = tau_friction + tau_gravity. Defaults are "
        "the paper's (the period and amplitudes of its gait are assumptions; see docs/conventions.md and "
        "docs/gaits.md): the sinusoidal gait with phi_d = 90 deg and T = 10.73 s, smoothed Coulomb "
        "tau_C = 3.4e-3 with v_s = 0.01, theta_g = 1.2e-4, forward Euler with h = 3.1e-4 s.")
    simulate.add_argument("layout", metavar="LAYOUT")
    _add_scenario_flags(simulate)
    simulate.add_argument("--json", action="store_true", help="print one JSON object")
    simulate.add_argument("--csv", type=Path, metavar="F", help="write the trajectory as CSV")
    simulate.add_argument("--npz", type=Path, metavar="F", help="write the trajectory as NPZ")
    simulate.add_argument("--plot", type=Path, metavar="F", help="plot phi, phi_bar and L against t")
    simulate.add_argument("--compare-theory", action="store_true",
                          help="add the averaged theory's predictions to the JSON and the plot")
    simulate.set_defaults(run=run_simulate)

    optimize = commands.add_parser(
        "optimize", help="optimal periodic gaits (CasADi Opti + IPOPT)",
        description="Find the gait that maximises an objective under the layout's limits and the motor limits. "
        "displacement: force-free phi per cycle; speed: per second, with T free; plateau: the averaged theory's "
        "plateau in the gravity well with smoothed Coulomb friction; dynamic: a periodic orbit with friction "
        "(geometric and friction-driven parts reported apart); reach: from rest to --target and back to rest in "
        "the same shape, in minimum time. Every optimum is re-simulated.")
    optimize.add_argument("layout", metavar="LAYOUT")
    optimize.add_argument("--objective", choices=("displacement", "speed", "plateau", "dynamic", "reach"),
                          default="displacement")
    optimize.add_argument("--target", type=_finite_float, default=0.05, help="reach: the phi to reach, rad")
    optimize.add_argument("--period", type=_finite_float, default=10.73, help="T, s (the initial guess for speed)")
    optimize.add_argument("--period-min", type=_finite_float, default=1.0, help="s, for speed (default 1)")
    optimize.add_argument("--period-max", type=_finite_float, default=60.0, help="s, for speed (default 60)")
    optimize.add_argument("--v-max", type=float, default=math.inf, help="|s_dot| limit, rad/s (default none)")
    optimize.add_argument("--a-max", type=float, default=math.inf, help="|s_ddot| limit, rad/s^2 (default none)")
    optimize.add_argument("--intervals", type=int, default=100, help="N (default 100)")
    optimize.add_argument("--method", choices=("shooting", "collocation"), default="shooting")
    optimize.add_argument("--direction", choices=("positive", "negative"), default=None,
                          help="the sign of the displacement (default: that of the paper's gait)")
    optimize.add_argument("--no-winding", action="store_true", help="drop the one-turn-per-period constraint")
    optimize.add_argument("--no-ratchet", action="store_true",
                          help="plateau, dynamic: forbid friction-driven propulsion")
    optimize.add_argument("--tau-c", type=_finite_float, default=3.4e-3, help="plateau, dynamic: kg m^2/s^2")
    optimize.add_argument("--v-s", type=_finite_float, default=0.01, help="plateau, dynamic: rad/s")
    optimize.add_argument("--theta-g", type=_finite_float, default=1.2e-4, help="for plateau, rad")
    optimize.add_argument("--json", action="store_true", help="print one JSON object")
    optimize.add_argument("--plot", type=Path, metavar="F", help="draw the optimum on the curvature map")
    optimize.add_argument("--save", type=Path, metavar="GAIT.csv", help="save the gait (for --gait file:GAIT.csv)")
    optimize.set_defaults(run=run_optimize)

    animate = commands.add_parser(
        "animate", help="a 3-D animation of the swimmer, with phi(t) and the shape loop",
        description="Draw the surface, the tracks and the moving masses turned by the body's phi(t), with phi(t) "
        "and the shape-space loop beside it. GIF (Pillow) or MP4 (only when ffmpeg is installed).")
    animate.add_argument("layout", metavar="LAYOUT")
    _add_scenario_flags(animate, method_default="rk4", dt_default=0.01)
    animate.add_argument("--out", type=Path, default=Path("swim.gif"), metavar="F", help=".gif or .mp4")
    animate.add_argument("--cycles", type=_finite_float, default=2.0, help="gait periods to show (default 2)")
    animate.add_argument("--fps", type=int, default=10, help="frames per second (default 10)")
    animate.add_argument("--compare-cylinder", action="store_true",
                         help="the cylinder beside the layout, as in the paper's Fig. 2d")
    animate.set_defaults(run=run_animate)

    identify = commands.add_parser(
        "identify", help="fit friction and tilt to recorded trajectories",
        description="From a recording (CSV with a header: t, phi, and the shape columns): --decay, the Coulomb "
        "friction from a free decay with the shape held (SI S4); --envelope, theta_g from the envelope period of "
        "a null-gait run (SI S5); --fit, a joint least-squares fit of tau_C and theta_g (and --parameters) over "
        "the full model, with 95% intervals.")
    identify.add_argument("layout", metavar="LAYOUT")
    mode = identify.add_mutually_exclusive_group(required=True)
    mode.add_argument("--decay", type=Path, metavar="CSV", help="a free decay: t, theta_h, theta_v, phi")
    mode.add_argument("--envelope", type=Path, metavar="CSV", help="a null-gait run: t, theta_h, theta_v, phi")
    mode.add_argument("--fit", type=Path, metavar="CSV", help="any recorded run: t, theta_h, theta_v, phi")
    identify.add_argument("--period", type=_finite_float, default=10.73, help="--envelope: the gait period, s")
    identify.add_argument("--parameters", default="tau_c,theta_g,phi0",
                          help="--fit: what to fit, from tau_c, theta_g, v_s, I_track, phi0, L0, phi_well")
    identify.add_argument("--v-s", type=_finite_float, default=0.01, help="--fit: the smoothing speed, rad/s")
    identify.add_argument("--json", action="store_true", help="print one JSON object")
    identify.set_defaults(run=run_identify)

    theory = commands.add_parser(
        "theory", help="the averaged (rotating-wave) theory for a gait and environment",
        description="omega_g, <I0>, |alpha_ddot|, the plateau (the paper's formula and the averaged law "
        "itself), L_ss, the ratio, the cutoff and the envelope period, with the assumptions that hold.")
    theory.add_argument("layout", metavar="LAYOUT")
    _add_scenario_flags(theory)
    theory.add_argument("--json", action="store_true", help="print one JSON object")
    theory.set_defaults(run=run_theory)

    sweep = commands.add_parser(
        "sweep", help="simulate for many values of one parameter",
        description="Run the simulate scenario for each value of one parameter, all values through one "
        "compiled integrator, batched over threads. The table (CSV) is rewritten after every batch, so an "
        "interrupted sweep keeps its finished runs; --resume runs only the missing values.")
    sweep.add_argument("layout", metavar="LAYOUT")
    sweep.add_argument("--parameter", required=True, metavar="NAME",
                       help="one of: " + ", ".join(_sweepable()))
    sweep.add_argument("--values", required=True, metavar="LIST",
                       help="a,b,c or start:stop:count or log:start:stop:count")
    _add_scenario_flags(sweep, method_default="rk4", dt_default=0.01)
    sweep.add_argument("--out", type=Path, metavar="F", default=Path("sweep.csv"),
                       help="the results table (default sweep.csv)")
    sweep.add_argument("--resume", action="store_true", help="continue the table in --out")
    sweep.add_argument("--workers", type=int, default=None, help="threads (default: all cores)")
    sweep.add_argument("--plot", type=Path, metavar="F", help="plot phi_ss and L_ss against the parameter")
    sweep.add_argument("--json", action="store_true", help="print the rows as one JSON object")
    sweep.add_argument("--no-progress", action="store_true", help="no progress bar")
    sweep.set_defaults(run=run_sweep)
    return parser


def _figure_names():
    from .reproduce import FIGURES

    return tuple(FIGURES)


def run_reproduce(options) -> int:
    from .reproduce import FIGURES, reproduce

    unknown = [name for name in options.only or () if name not in FIGURES]
    if unknown:
        raise _BadInput(f"--only: unknown figure {unknown[0]!r}; choose from {', '.join(FIGURES)}")
    result = reproduce(options.out, options.only, progress=not options.no_progress)
    for path in result.written:
        print(path)
    return 0


def _sweepable():
    from .scenario import SWEEPABLE

    return SWEEPABLE


def _add_scenario_flags(parser, method_default="euler", dt_default=3.1e-4):
    """The flags of a Scenario (gait, environment, integrator, initial state)."""
    add = parser.add_argument
    add("--t-end", type=_finite_float, default=1000.0, help="s (default 1000)")
    add("--gait", default="sinusoid", help="sinusoid | null | strokes | file:PATH (a gait TOML or a CSV of commands)")
    add("--phase-offset-deg", type=_finite_float, default=90.0,
        help="phase offset phi_d of the sinusoidal gait, degrees (default 90; 0 is the null gait)")
    add("--period", type=_finite_float, default=10.73, help="gait period T, s (default 10.73)")
    add("--amplitude-h", type=_finite_float, default=0.35, help="amplitude of theta_h, rad (default 0.35)")
    add("--amplitude-v", type=_finite_float, default=0.35, help="amplitude of theta_v, rad (default 0.35)")
    add("--centre-v", type=_finite_float, default=0.35, help="centre of theta_v, rad (default 0.35)")
    add("--friction", choices=("smooth", "coulomb", "viscous", "none"), default="smooth",
        help="smooth: -tau_C (2/pi) atan(phi_dot/v_s); coulomb: sharp, with stick-slip events (default smooth)")
    add("--tau-c", type=_finite_float, default=3.4e-3, help="Coulomb torque, kg m^2/s^2 (default 3.4e-3)")
    add("--v-s", type=_finite_float, default=0.01, help="smoothing speed of the atan law, rad/s (default 0.01)")
    add("--eta", type=_finite_float, default=0.0, help="viscous coefficient, kg m^2/s (added to Coulomb laws)")
    add("--theta-g", type=_finite_float, default=1.2e-4, help="tilt of the equator, rad (default 1.2e-4)")
    add("--gravity-law", choices=("small_angle", "full"), default="small_angle")
    add("--method", choices=("euler", "rk4", "adaptive"), default=method_default,
        help=f"integrator (default {method_default}); adaptive is CVODES with --rtol/--atol")
    add("--dt", type=_finite_float, default=dt_default, help=f"fixed step, s (default {dt_default:g})")
    add("--rtol", type=_finite_float, default=1e-10, help="relative tolerance of adaptive (default 1e-10)")
    add("--atol", type=_finite_float, default=1e-13, help="absolute tolerance of adaptive (default 1e-13)")
    add("--phi0", type=_finite_float, default=0.0, help="phi(0), rad")
    add("--L0", type=_finite_float, default=0.0, help="L(0), kg m^2/s")


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, not {text!r}")
    return value


def main(argv=None) -> int:
    parser = build_parser()
    try:
        options = parser.parse_args(_negative_values(sys.argv[1:] if argv is None else list(argv)))
        return options.run(options)
    except _bad_input_errors() as problem:
        print(f"curvedswim: error: {_one_line(problem)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("curvedswim: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # the reader (| head) went away: nothing more to say, as SIGPIPE would
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit's flush
        return EXIT_BROKEN_PIPE


def _negative_values(argv: list) -> list:
    """``--values -0.001,0.001`` as ``--values=-0.001,0.001``: argparse takes an argument that
    starts with '-' and is not a plain negative number for a flag."""
    joined = []
    for argument in argv:
        if joined and joined[-1] == "--values" and argument.startswith("-") and argument[1:2] in "0123456789.":
            joined[-1] = f"--values={argument}"
        else:
            joined.append(argument)
    return joined


def _one_line(problem) -> str:
    """The first line of an error, cut to a readable length (a message may quote an expression)."""
    text = str(problem).strip().splitlines()[0] if str(problem).strip() else type(problem).__name__
    return text if len(text) <= 600 else text[:597] + "..."


def _bad_input_errors() -> tuple:
    from .environment import EnvironmentError
    from .gaits import GaitError
    from .simulate import SimulationError
    from .sweep import SweepError
    from .animate import AnimationError
    from .identify import IdentificationError
    from .optimal import OptimizationError
    from .theory import TheoryError
    from .files import OutputError
    from .limits import LimitError

    return (_BadInput, LimitError, OutputError, LayoutError, GaitError, EnvironmentError, SimulationError, SweepError, TheoryError,
            OptimizationError, IdentificationError, AnimationError)


# -- derive ---------------------------------------------------------------------


def run_derive(options) -> int:
    from .swimmer import Swimmer

    if options.out is not None and not options.write:
        raise _BadInput("--out is used with --write")
    swimmer = Swimmer.from_layout(options.layout)
    if options.json:
        _print_json(swimmer.summary())
    elif options.latex:
        print(swimmer.latex(), end="")
    else:
        print(swimmer.describe())
    if options.write:
        _write_generated(options, swimmer)
    return 0


def _write_generated(options, swimmer):
    """The layout's generated files into --out, or for a shipped layout in a source checkout
    into its generated/ folder."""
    from .derivations import checkout_generated, shape_dynamics, so3_dynamics
    from .files import write_generated

    out = options.out
    if out is None and options.layout in shipped_layouts():
        out = checkout_generated()
    if out is None:
        raise _BadInput(f"give --out DIR to choose where the files of {options.layout} go"
                        + ("" if options.layout not in shipped_layouts() else
                           " (this installation has no source checkout with a generated/ folder)"))
    derivation = so3_dynamics if swimmer.motion == "so3" else shape_dynamics
    for path in write_generated(derivation.derive, [swimmer.layout], out):
        print(f"wrote {path}", file=sys.stderr)


# -- simulate -------------------------------------------------------------------


def run_simulate(options) -> int:
    from .numeric import NumericModel
    from .scenario import Scenario
    from .simulate import simulate
    from .symbolic import ShapeDynamics

    _check_outputs(options, files=("csv", "npz"), figures=("plot",))
    scenario = Scenario.from_options(options)
    layout = load_layout(options.layout)
    gait = scenario.build_gait(layout)
    if layout.motion == "so3":
        return _simulate_so3(options, scenario, layout, gait)
    numeric = NumericModel(ShapeDynamics(layout))
    environment = scenario.build_environment(numeric)
    run = simulate(numeric, gait, environment, scenario.t_end, scenario.dt, scenario.method,
                   phi0=scenario.phi0, L0=scenario.L0, rtol=scenario.rtol, atol=scenario.atol)
    steady = run.steady_state()
    warnings = list(run.warnings)
    if not steady.converged:
        warnings.append(f"the steady state is not converged: {steady.how}")
    result = {
        "layout": layout.name, "t_end": float(run.t[-1]), "phi_end": float(run.phi[-1]),
        "L_end": float(run.L[-1]), "phi_ss": steady.phi_ss, "L_ss": steady.L_ss,
        "steady_converged": steady.converged, "steady_how": steady.how, "steps": run.steps,
        "method": run.method, "dt": run.settings["dt"], "period": gait.period, "warnings": warnings,
        "layout_hash": layout.content_hash, "gait_hash": gait.content_hash,
    }
    if run.modes is not None:  # sharp Coulomb: the located stick-slip events
        result["events"] = len(run.events)
        result["stick_time"] = run.stick_time
    phi_lines, L_lines = [], []
    if options.compare_theory:
        from .theory import Theory

        theory = Theory(numeric, gait, environment)
        averaged = theory.averaged_trajectory(scenario.t_end, theory.averaged_start(scenario.phi0), scenario.L0)
        result["theory"] = _json_ready(theory.summary())
        result["theory"]["phi_bar_end_averaged_model"] = float(averaged.phi_bar[-1])
        phi_lines = [(r"averaged model $\bar\phi(t)$", averaged.t, averaged.phi_bar),
                     (r"paper's $\phi_{ss}$", None, theory.phi_ss), (r"general $\phi_{ss}$", None, theory.phi_ss_general)]
        L_lines = [("averaged model $L(t)$", averaged.t, averaged.L), (r"$L_{ss} = -\langle I^0\rangle\omega_g$", None,
                                                                        theory.L_ss)]
        phi_lines = [line for line in phi_lines if np.all(np.isfinite(line[2]))]
    for path, write in ((options.csv, run.to_csv), (options.npz, run.to_npz)):
        if path is not None:
            write(path)
    if options.plot is not None:
        run.plot(options.plot, phi_lines, L_lines)
    if options.json:
        _print_json(result)
    else:
        step = "adaptive steps" if run.method == "adaptive" else f"{run.method} steps of {run.dt:.4g} s"
        print(f"{layout.name}: {run.steps} {step} to t = {run.t[-1]:.6g} s")
        print(f"  phi_end = {run.phi[-1]:.6g} rad, L_end = {run.L[-1]:.6g} kg m^2/s")
        print(f"  phi_ss = {steady.phi_ss:.6g} rad, L_ss = {steady.L_ss:.6g} kg m^2/s "
              f"({'converged' if steady.converged else 'NOT converged'}: {steady.how})")
        for warning in warnings:
            print(f"  warning: {warning}")
    return 0


def _simulate_so3(options, scenario, layout, gait) -> int:
    """A free swimmer: R(t) in SO(3) with no external torque, from rest (L_s = 0)."""
    import numpy as np

    from .so3 import SO3Model, rotation_vector, simulate_so3
    from .symbolic import SO3Dynamics

    if scenario.method == "adaptive":
        raise _BadInput("so3 layouts are integrated with euler or rk4 (Lie-group schemes), not adaptive")
    if options.compare_theory or options.npz or options.csv:
        raise _BadInput("--compare-theory, --csv and --npz are for rotation_z layouts")
    model = SO3Model(SO3Dynamics(layout))
    # whole cycles, so that every t = kT is a sample and the rotation per cycle is measured on each
    cycles = max(1, math.floor(scenario.t_end / gait.period + 1e-9))
    warnings = ["a free swimmer: no friction or gravity (those flags are for rotation_z layouts)"]
    if not math.isclose(cycles * gait.period, scenario.t_end, rel_tol=1e-9):
        warnings.append(f"t_end {scenario.t_end:g} s is run as {cycles} whole cycles ({cycles * gait.period:g} s)")
    run = simulate_so3(model, gait, cycles * gait.period, scenario.dt, method=scenario.method)
    per_cycle = run.rotation_per_cycle
    angle = float(np.linalg.norm(per_cycle))
    end = rotation_vector(run.R[-1])
    result = {
        "layout": layout.name, "motion": "so3", "t_end": float(run.t[-1]),
        "phi_end": float(np.arctan2(run.R[-1][1, 0], run.R[-1][0, 0])),  # the turn about the lab z axis
        "L_end": float(run.L_spatial[-1][2]), "phi_ss": None, "L_ss": None, "steps": run.steps,
        "method": run.method, "dt": run.dt, "period": gait.period,
        "rotation_per_cycle": per_cycle.tolist(), "rotation_angle_per_cycle": angle,
        "rotation_axis": (per_cycle / angle).tolist() if angle > 0 else None,
        "rotation_end": end.tolist(), "orthogonality_error": run.orthogonality_error, "warnings": warnings,
    }
    if options.plot is not None:
        _plot_so3(run, options.plot)
    if options.json:
        _print_json(result)
    else:
        print(f"{layout.name}: {run.steps} {run.method} steps (Munthe-Kaas on SO(3)) to t = {run.t[-1]:.6g} s")
        print(f"  rotation per cycle (body frame) = ({', '.join(f'{v:.6g}' for v in per_cycle)}) rad, "
              f"{angle:.6g} rad about ({', '.join(f'{v:.4f}' for v in result['rotation_axis'] or [0, 0, 0])})")
        print(f"  orthogonality error {run.orthogonality_error:.2g}")
    return 0


def _plot_so3(run, path):
    import numpy as np

    from .files import new_figure, save_figure
    from .so3 import rotation_vector

    vectors = np.array([rotation_vector(R) for R in run.R])
    figure, axis = new_figure(figsize=(8, 4))
    for k, name in enumerate("xyz"):
        axis.plot(run.t, vectors[:, k], label=f"rotation vector, {name} (rad)")
    axis.set_xlabel("$t$ (s)")
    axis.set_ylabel("log R(t) (rad)")
    axis.legend()
    figure.tight_layout()
    save_figure(figure, path)


def run_theory(options) -> int:
    from .numeric import NumericModel
    from .scenario import Scenario
    from .symbolic import ShapeDynamics
    from .theory import Theory

    scenario = Scenario.from_options(options)
    layout = load_layout(options.layout)
    gait = scenario.build_gait(layout)
    numeric = NumericModel(ShapeDynamics(layout))
    theory = Theory(numeric, gait, scenario.build_environment(numeric))
    summary = {"layout": layout.name, **_json_ready(theory.summary())}
    if options.json:
        _print_json(summary)
        return 0
    print(f"{layout.name}: averaged theory for the {scenario.gait} gait (T = {theory.period:g} s)")
    rows = [("omega_g", "rad/s", "geometric phase rate, -(1/T) int A.s_dot / I dt"),
            ("I0", "kg m^2", "<I^0> = 1 / mean(1/I)"), ("alpha_ddot", "kg m^2/s^2", "|alpha_ddot| at the zeros"),
            ("phi_ss", "rad", "plateau, the paper's formula"), ("phi_ss_general", "rad", "plateau of the averaged law"),
            ("L_ss", "kg m^2/s", "-<I^0> omega_g"), ("ratio", "rad s/(kg m^2)", "-phi_ss / L_ss"),
            ("tau_c_cutoff", "kg m^2/s^2", "tau_C0 = |alpha_ddot|"), ("envelope_period", "s", "2 pi sqrt(<I0>/tau_g)")]
    for key, unit, meaning in rows:
        value = summary[key]
        print(f"  {key:16s} = {'n/a' if value is None else f'{value:.6g}':>12s} {unit:15s} {meaning}")
    for assumption in theory.assumptions():
        print(f"  [{'holds' if assumption.holds else 'FAILS'}] {assumption.name}: {assumption.detail}")
    return 0


def run_animate(options) -> int:
    from .animate import animate_scenario
    from .scenario import Scenario

    path = animate_scenario(options.layout, Scenario.from_options(options), options.out, cycles=options.cycles,
                            fps=options.fps, compare_cylinder=options.compare_cylinder,
                            method=options.method, dt=options.dt)
    print(path)
    return 0


def run_identify(options) -> int:
    from . import identify
    from .numeric import NumericModel
    from .symbolic import ShapeDynamics

    numeric = NumericModel(ShapeDynamics(load_layout(options.layout)))
    if options.decay is not None:
        result = identify.decay_from_recording(numeric, identify.read_recording(options.decay))
    elif options.envelope is not None:
        result = identify.envelope_from_recording(numeric, identify.read_recording(options.envelope), options.period)
    else:
        parameters = tuple(name.strip() for name in options.parameters.split(",") if name.strip())
        result = identify.fit_trajectory(numeric, identify.read_recording(options.fit), fit=parameters,
                                         v_s=options.v_s)
    if options.json:
        _print_json(result.summary())
    else:
        print(result)
    return 0


def _check_outputs(options, files=(), figures=()):
    """Before any work: the output flags (attribute names of ``options``) name distinct paths
    that can be written, and figures have a suffix Matplotlib writes (OutputError if not)."""
    from .files import check_output, distinct_outputs

    flags = {name: getattr(options, name) for name in (*files, *figures)}
    distinct_outputs({f"--{name.replace('_', '-')}": path for name, path in flags.items()})
    for name, path in flags.items():
        if path is not None:
            check_output(path, f"--{name.replace('_', '-')}", figure=name in figures)


def _print_json(value):
    """Print ``value`` as strict JSON: NaN and infinities become null, never the invalid NaN."""
    print(json.dumps(_json_ready(value), indent=2, allow_nan=False))


def _json_ready(value):
    """NaN and infinities as null, NumPy numbers and arrays as plain ones, for strict JSON."""
    import numpy as np

    if isinstance(value, dict):
        return {key: _json_ready(item) for key, item in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_json_ready(item) for item in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def run_optimize(options) -> int:
    from .gaits import paper_gait
    from .numeric import NumericModel
    from .optimal import GaitProblem, optimize, plot_on_curvature_map
    from .symbolic import ShapeDynamics

    for name in ("v_max", "a_max"):
        value = getattr(options, name)
        if math.isnan(value) or value <= 0:
            raise _BadInput(f"--{name.replace('_', '-')} must be positive, not {value}")
    _check_outputs(options, files=("save",), figures=("plot",))
    layout = load_layout(options.layout)
    numeric = NumericModel(ShapeDynamics(layout))
    problem = GaitProblem(
        objective=options.objective, period=options.period, free_period=options.objective == "speed",
        period_bounds=(options.period_min, options.period_max), v_max=options.v_max, a_max=options.a_max,
        intervals=options.intervals, method=options.method,
        direction=None if options.direction is None else (1 if options.direction == "positive" else -1),
        winding=not options.no_winding, allow_ratchet=not options.no_ratchet, target=options.target,
        tau_c=options.tau_c, v_s=options.v_s, theta_g=options.theta_g)
    result = optimize(numeric, problem)
    if options.save is not None:
        result.to_csv(options.save)
    if options.plot is not None:
        compare = []
        try:
            default = paper_gait(layout, period=result.period)
            default.check_limits(layout)
            compare.append((f"paper's gait (phi_d = 90 deg, T = {result.period:.4g} s)", default))
        except ValueError:
            pass  # a layout the paper's gait does not fit
        plot_on_curvature_map(numeric, result, options.plot, compare)
    summary = {"layout": layout.name, **_json_ready(result.summary())}
    if options.json:
        _print_json(summary)
    else:
        print(f"{layout.name}: {problem.objective} optimum {result.value:.6g} ({result.ipopt_status}, "
              f"{result.iterations} iterations, {result.solve_s:.2f} s)")
        print(f"  T = {result.period:.6g} s, displacement per cycle {result.displacement:.6g} rad"
              + (f", Stokes bound {result.stokes_bound:.6g} rad" if result.stokes_bound else ""))
        print(f"  re-simulated: {result.resimulated}")
    return 0


def run_sweep(options) -> int:
    from .numeric import NumericModel
    from .scenario import Scenario
    from .sweep import SweepInterrupted, parse_values, plot_sweep, run_sweep as sweep
    from .symbolic import ShapeDynamics

    if options.workers is not None and options.workers < 1:
        raise _BadInput(f"--workers must be at least 1, not {options.workers}")
    _check_outputs(options, files=("out",), figures=("plot",))
    scenario = Scenario.from_options(options)
    values = parse_values(options.values)
    numeric = NumericModel(ShapeDynamics(load_layout(options.layout)))
    try:
        result = sweep(numeric, scenario, options.parameter, values, out=options.out, resume=options.resume,
                       workers=options.workers, progress=not options.no_progress)
    except SweepInterrupted as interrupted:  # it says how many runs the table keeps, or that none finished
        advice = "; run the same command with --resume to continue" if interrupted.path is not None else ""
        print(f"curvedswim: {interrupted}{advice}", file=sys.stderr)
        return 130
    if options.plot is not None:
        plot_sweep(result, options.plot, scenario)
    if options.json:
        _print_json({"layout": numeric.layout.name, "parameter": result.parameter, "out": str(options.out),
                     "ran": result.ran, "rows": result.rows})
    else:
        print(f"{numeric.layout.name}: {len(result.rows)} values of {result.parameter} "
              f"({result.ran} run now) in {options.out}")
        for row in result.rows:
            print(f"  {result.parameter} = {float(row['value']):.6g}: phi_ss = {float(row['phi_ss']):.6g} rad, "
                  f"L_ss = {float(row['L_ss']):.6g} kg m^2/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
