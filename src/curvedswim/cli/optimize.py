"""Optimal periodic gaits (CasADi Opti + IPOPT) (``curvedswim optimize``).

Find the gait that maximises an objective under the layout's limits and the motor limits.
displacement: force-free phi per cycle; speed: per second, with T free; plateau: the exact plateau
in the gravity well with smoothed Coulomb friction, the average of phi over a period on the body's
periodic orbit (its states are variables of the optimisation; the averaged theory's plateau and its
ratchet and geometric parts are reported beside it); dynamic: a periodic orbit with friction
(geometric and friction-driven parts reported apart); reach: from rest to --target and back to rest
in the same shape, in minimum time. Every optimum is re-simulated (plateau: by the periodic orbit
of the saved gait) and refused if the two disagree.
"""

from __future__ import annotations

import math
from pathlib import Path

from .common import BadInput, check_outputs, finite_float, print_json, verb_parser


def add_parser(commands):
    from ..scenario import PAPER_PERIOD, PAPER_TAU_C, PAPER_THETA_G, PAPER_V_S

    parser = verb_parser(commands, __name__, __doc__)
    add = parser.add_argument
    add(
        "--objective",
        choices=("displacement", "speed", "plateau", "dynamic", "reach"),
        default="displacement",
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
    add("--v-max", type=float, default=math.inf, help="|s_dot| limit, rad/s (default none)")
    add("--a-max", type=float, default=math.inf, help="|s_ddot| limit, rad/s^2 (default none)")
    add("--intervals", type=int, default=100, help="N (default 100)")
    add("--method", choices=("shooting", "collocation"), default="shooting")
    add(
        "--direction",
        choices=("positive", "negative"),
        default=None,
        help="the sign of the displacement (default: that of the paper's gait)",
    )
    add("--no-winding", action="store_true", help="drop the one-turn-per-period constraint")
    add(
        "--no-ratchet",
        action="store_true",
        help="plateau, dynamic: forbid friction-driven propulsion",
    )
    add("--tau-c", type=finite_float, default=PAPER_TAU_C, help="plateau, dynamic: kg m^2/s^2")
    add("--v-s", type=finite_float, default=PAPER_V_S, help="plateau, dynamic: rad/s")
    add("--theta-g", type=finite_float, default=PAPER_THETA_G, help="for plateau, rad")
    add("--json", action="store_true", help="print one JSON object")
    add("--plot", type=Path, metavar="F", help="draw the optimum on the curvature map")
    add("--save", type=Path, metavar="GAIT.csv", help="save the gait (for --gait file:GAIT.csv)")
    parser.set_defaults(run=run)


def run(options) -> int:
    from ..optimal import GaitProblem, optimize, plot_on_curvature_map
    from ..swimmer import Swimmer

    for name in ("v_max", "a_max"):
        value = getattr(options, name)
        if math.isnan(value) or value <= 0:
            raise BadInput(f"--{name.replace('_', '-')} must be positive, not {value}")
    check_outputs(options, files=("save",), figures=("plot",))
    swimmer = Swimmer.from_layout(options.layout)
    numeric = swimmer.turning_model("optimize")
    problem = GaitProblem(
        objective=options.objective,
        period=options.period,
        free_period=options.objective == "speed",
        period_bounds=(options.period_min, options.period_max),
        v_max=options.v_max,
        a_max=options.a_max,
        intervals=options.intervals,
        method=options.method,
        direction=None
        if options.direction is None
        else (1 if options.direction == "positive" else -1),
        winding=not options.no_winding,
        allow_ratchet=not options.no_ratchet,
        target=options.target,
        tau_c=options.tau_c,
        v_s=options.v_s,
        theta_g=options.theta_g,
    )
    result = optimize(numeric, problem)
    if options.save is not None:
        result.to_csv(options.save)
    if options.plot is not None:
        plot_on_curvature_map(
            numeric, result, options.plot, _paper_gait_beside(swimmer.layout, result.period)
        )
    summary = {"layout": swimmer.name, **result.summary()}
    if options.json:
        print_json(summary)
    else:
        print(
            f"{swimmer.name}: {problem.objective} optimum {result.value:.6g} "
            f"({result.ipopt_status}, {result.iterations} iterations, {result.solve_s:.2f} s)"
        )
        print(
            f"  T = {result.period:.6g} s, displacement per cycle {result.displacement:.6g} rad"
            + (f", Stokes bound {result.stokes_bound:.6g} rad" if result.stokes_bound else "")
        )
        print(f"  re-simulated: {result.resimulated}")
    return 0


def _paper_gait_beside(layout, period) -> list:
    """The paper's gait at the optimum's period, to draw beside it, where it fits the layout."""
    from ..gaits import paper_gait

    try:
        gait = paper_gait(layout, period=period)
        gait.check_limits(layout)
    except ValueError:
        return []  # a layout the paper's gait does not fit
    return [(f"paper's gait (phi_d = 90 deg, T = {period:.4g} s)", gait)]
