"""The steady state as a periodic orbit of the period map (``curvedswim steady``).

Newton's method on the map that takes (phi, L) at t = 0 to (phi, L) one gait period T later
gives the orbit the body settles on: phi_ss (rad) and L_ss (kg m^2/s), the exact averages over
a period, and the Floquet moduli, the factors by which a transient shrinks per cycle.
Without a well (--theta-g 0) phi drifts by the same angle every cycle. The map is a
fixed-step scheme: RK4 with dt = 0.01 s by default (phi_ss to about 1e-8 rad), or --method
rk6 or euler; --method adaptive is refused. Rotation_z layouts only (docs/steady.md).
"""

from __future__ import annotations

from ..dynamics.schemes import fixed_step_schemes
from .common import BadInput, add_scenario_flags, print_json, scenario_from, verb_parser


def add_parser(commands):
    parser = verb_parser(commands, __name__, __doc__)
    add_scenario_flags(parser, ("gait", "environment", "integrator"))
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(run=run)


def run(options) -> int:
    from ..swimmer import Swimmer

    scenario = scenario_from(options)
    fixed_step = fixed_step_schemes()  # the schemes a period map is a fold of
    if scenario.method not in fixed_step:
        raise BadInput(
            f"--method {scenario.method}: the periodic orbit is found on a fixed-step scheme "
            f"(the period map is a fold of its steps); use --method {' or '.join(fixed_step)}"
        )
    swimmer = Swimmer.from_layout(options.layout)
    orbit = swimmer.steady(scenario.build_gait(swimmer.layout), scenario)
    if options.json:
        print_json({"layout": swimmer.name, **orbit.summary()})
    else:
        print(orbit.describe(swimmer.name))
    return 0
