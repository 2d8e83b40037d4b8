"""The averaged (rotating-wave) theory for a gait and environment (``curvedswim theory``).

omega_g, <I0>, |alpha_ddot|, the plateau (the paper's formula and the averaged law itself), L_ss,
the ratio, the cutoff and the envelope period, with the assumptions that hold.
"""

from __future__ import annotations

from .common import add_scenario_flags, print_json, scenario_from, verb_parser

ROWS = [
    ("omega_g", "rad/s", "geometric phase rate, -(1/T) int A.s_dot / I dt"),
    ("I0", "kg m^2", "<I^0> = 1 / mean(1/I)"),
    ("alpha_ddot", "kg m^2/s^2", "|alpha_ddot| at the zeros"),
    ("phi_ss", "rad", "plateau, the paper's formula"),
    ("phi_ss_general", "rad", "plateau of the averaged law"),
    ("L_ss", "kg m^2/s", "-<I^0> omega_g"),
    ("ratio", "rad s/(kg m^2)", "-phi_ss / L_ss"),
    ("tau_c_cutoff", "kg m^2/s^2", "tau_C0 = |alpha_ddot|"),
    ("envelope_period", "s", "2 pi sqrt(<I0>/tau_g)"),
]


def add_parser(commands):
    parser = verb_parser(commands, __name__, __doc__)
    add_scenario_flags(parser, ("gait", "environment"))
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(run=run)


def run(options) -> int:
    import math

    from ..swimmer import Swimmer

    scenario = scenario_from(options)
    swimmer = Swimmer.from_layout(options.layout)
    theory = swimmer.theory(scenario.build_gait(swimmer.layout), scenario)
    summary = {"layout": swimmer.name, **theory.summary()}
    if options.json:
        print_json(summary)
        return 0
    print(f"{swimmer.name}: averaged theory for the {scenario.gait} gait (T = {theory.period:g} s)")
    for key, unit, meaning in ROWS:
        value = summary[key]
        shown = "n/a" if value is None or not math.isfinite(value) else f"{value:.6g}"
        print(f"  {key:16s} = {shown:>12s} {unit:15s} {meaning}")
    for assumption in theory.assumptions():
        print(
            f"  [{'holds' if assumption.holds else 'FAILS'}] {assumption.name}: {assumption.detail}"
        )
    return 0
