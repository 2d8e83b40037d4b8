"""The averaged (rotating-wave) theory for a gait and environment (``curvedswim theory``).

omega_g, <I0>, |alpha_ddot|, the plateau (the paper's formula and the averaged law itself), L_ss,
the ratio, the cutoff and the envelope period, with the assumptions that hold; beside them the
exact phi_ss and L_ss of the periodic orbit (``curvedswim steady``, RK4 with dt = 0.01 s).
"""

from __future__ import annotations

from .common import add_scenario_flags, print_json, scenario_from, verb_parser

ROWS = [
    ("omega_g", "rad/s", "geometric phase rate, -(1/T) int A.s_dot / I dt"),
    ("I0", "kg m^2", "<I^0> = 1 / mean(1/I)"),
    ("alpha_ddot", "kg m^2/s^2", "|alpha_ddot| at the zeros"),
    ("phi_ss", "rad", "plateau, the paper's formula"),
    ("phi_ss_general", "rad", "plateau of the averaged law"),
    ("phi_ss_exact", "rad", "plateau of the periodic orbit (steady)"),
    ("L_ss", "kg m^2/s", "-<I^0> omega_g"),
    ("L_ss_exact", "kg m^2/s", "L_ss of the periodic orbit (steady)"),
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
    gait = scenario.build_gait(swimmer.layout)
    theory = swimmer.theory(gait, scenario)
    summary = {"layout": swimmer.name, **theory.summary(), **exact_plateau(swimmer, gait, scenario)}
    if options.json:
        print_json(summary)
        return 0
    print(f"{swimmer.name}: averaged theory for the {scenario.gait} gait (T = {theory.period:g} s)")
    for key, unit, meaning in ROWS:
        value = summary[key]
        shown = "n/a" if value is None or not math.isfinite(value) else f"{value:.6g}"
        print(f"  {key:16s} = {shown:>12s} {unit:15s} {meaning}")
    if "exact_note" in summary:
        print(f"  (exact: {summary['exact_note']})")
    for assumption in theory.assumptions():
        print(
            f"  [{'holds' if assumption.holds else 'FAILS'}] {assumption.name}: {assumption.detail}"
        )
    return 0


def exact_plateau(swimmer, gait, scenario) -> dict:
    """phi_ss_exact (rad) and L_ss_exact (kg m^2/s) of the periodic orbit, found with the
    scenario's integrator (theory takes no integrator flags: RK4, dt = 0.01 s); None where there
    is no orbit, or no plateau (without a well phi drifts), and then ``exact_note`` says why."""
    import math

    from ..dynamics.simulate import SimulationError
    from ..orbits.steady import SteadyStateError

    try:
        orbit = swimmer.steady(gait, scenario)
    except (SteadyStateError, SimulationError) as problem:
        return {"phi_ss_exact": None, "L_ss_exact": None, "exact_note": str(problem)}
    exact = {
        "phi_ss_exact": orbit.phi_ss if math.isfinite(orbit.phi_ss) else None,
        "L_ss_exact": orbit.L_ss,
    }
    if orbit.drift_per_cycle is not None:
        exact["exact_note"] = (
            f"no well: phi has no plateau, it drifts by {orbit.drift_per_cycle:.6g} rad per cycle"
        )
    return exact
