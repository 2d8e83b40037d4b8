"""How much faster is the steady state found as a periodic orbit than waited for by simulation?

    python benchmarks/steady_speed.py                  # ~10 s (+ a few s of compiling, first time)
    python benchmarks/steady_speed.py --repeats 9      # best of 9 instead of 5
    python benchmarks/steady_speed.py --out steady.md  # also write the table (Markdown)

The scenario is the paper's (Scenario() defaults: paper2022, the default gait of period
T = 10.73 s, smoothed Coulomb tau_C = 3.4e-3 kg m^2/s^2, v_s = 0.01 rad/s, theta_g = 1.2e-4
rad, RK4 at dt = 0.01 s).  The question is phi_ss to 1e-6 rad.

    orbit       Swimmer.steady (curvedswim.orbits.steady.periodic_orbit): Newton on the period map,
                from the averaged theory's start; timed as it is called by default (the map
                run by CasADi's virtual machine, compile=False) and compiled (compile=True,
                warm: the library built once beforehand), and with its compiled period map
                built beforehand (map_=, as a caller solving many orbits would).  Its phi_ss
                is checked against the orbit at dt = 0.0025 s (the RK4 error at 0.01 s is
                ~2e-11 rad).  One evaluation of the compiled map, without and with its
                Jacobian, is timed too: Newton's cost in periods of simulation.
    transient   curvedswim.dynamics.simulate from rest on the orbit's grid (dt = T / m, m steps per
                period), t_end = K T with K the fewest whole periods whose last-period
                average (exact, from the running integrals) is within 1e-6 rad of the
                orbit's phi_ss and stays there; compiled, warm (run once first to fill the
                compile cache), sampled once a period.

Timings are the best of --repeats, the competitors run interleaved round-robin so that a
noisy machine hurts them alike, all measured in this one run.  Target: the orbit >= 50x
faster than the transient.  This is a benchmark, not a test: a missed target prints MISS
and the exit status is 0; only a disagreement (the transient not reaching the orbit's
phi_ss) is an error.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from curvedswim import Scenario, Swimmer
from curvedswim.files import write_atomic
from curvedswim.dynamics.simulate import simulate
from curvedswim.orbits.steady import period_map

ACCURACY = 1e-6  # rad: phi_ss wanted to this
TARGET = 50.0  # the orbit at least this many times faster than the transient
SEARCH_PERIODS = 400  # the long run the shortest transient is looked for in (0.89^400 ~ 1e-20)
FINE_DT = 0.0025  # s: the orbit's own accuracy, against this step
MULTIPLIER_TAU_C = (1e-4, 1e-2)  # kg m^2/s^2: slow approaches (floquet_max ~0.97, ~0.99)
CURVE_POINTS, CURVE_RANGE, CURVE_TARGET = 200, (1e-4, 1e-2), 1.0  # orbits, kg m^2/s^2, s


class BenchmarkError(RuntimeError):
    """The transient does not reach the orbit's phi_ss: the two disagree."""


@dataclass
class Setup:
    swimmer: Swimmer
    scenario: Scenario
    gait: object
    environment: object


@dataclass
class Row:
    """One timed competitor: what it is, its settings, its phi_ss (rad) and its best time (s)."""

    what: str
    settings: str
    phi_ss: float
    seconds: float = math.inf
    note: str = ""


def build_setup(scenario: Scenario | None = None) -> Setup:
    swimmer, scenario = Swimmer.from_layout("paper2022"), scenario or Scenario()
    gait = scenario.build_gait(swimmer.layout)
    return Setup(swimmer, scenario, gait, swimmer.environment(scenario))


def best_of(jobs: dict, repeats: int) -> dict:
    """{name: best wall time (s)} of the callables in ``jobs``, run round-robin ``repeats``
    times."""
    best = {name: math.inf for name in jobs}
    for _ in range(repeats):
        for name, job in jobs.items():
            start = time.perf_counter()
            job()
            best[name] = min(best[name], time.perf_counter() - start)
    return best


# -- 1. the orbit, 2. the transient that reaches the same accuracy -----------------------


def transient(setup: Setup, orbit, periods: int) -> np.ndarray:
    """simulate from rest over ``periods`` whole periods on the orbit's grid, sampled once a
    period; the exact averages of phi over each period (rad)."""
    period = orbit.period
    m = round(period / orbit.dt)
    run = simulate(
        setup.swimmer.numeric,
        setup.gait,
        setup.environment,
        periods * period,
        period / m,
        orbit.method,
        phi0=setup.scenario.phi0,
        L0=setup.scenario.L0,
        output_dt=period,  # every t = k T a sample: exact last-period averages
    )
    return np.diff(run.phi_integral) / period


def shortest_transient(setup: Setup, orbit, search: int = 0) -> tuple[int, np.ndarray]:
    """(K, gaps): the fewest whole periods K whose last-period average is within ACCURACY of
    the orbit's phi_ss and stays within it up to SEARCH_PERIODS, and |average - phi_ss| (rad)
    after each period of that long run."""
    search = search or SEARCH_PERIODS
    gaps = np.abs(transient(setup, orbit, search) - orbit.phi_ss)
    outside = np.flatnonzero(gaps > ACCURACY)
    if gaps[-1] > ACCURACY:
        raise BenchmarkError(
            f"the transient is {gaps[-1]:.3g} rad from the orbit's phi_ss after {search} periods"
        )
    # gaps[j] is the average over period j + 1: the first period inside follows the last out
    return (int(outside[-1]) + 2 if len(outside) else 1), gaps


def timed_rows(setup: Setup, repeats: int) -> tuple[object, list, str]:
    """The orbit (by default, compiled, with its map built beforehand) and the shortest
    transient, all warm, timed round-robin in this run; (the orbit, their rows, a sentence on
    what one period and one map evaluation cost)."""
    swimmer, gait, scenario = setup.swimmer, setup.gait, setup.scenario
    orbit = swimmer.steady(gait, scenario)
    compiled = swimmer.steady(gait, scenario, compile=True)  # builds the library: warm below
    # the map built once beforehand, as a caller solving many orbits of one scenario would:
    # what is left is the averaged theory's start and Newton's evaluations of the map
    built = period_map(
        swimmer.numeric,
        gait.casadi,
        setup.environment,
        gait.period,
        scenario.dt,
        "rk4",
        compile=True,
    )
    fine = swimmer.steady(gait, scenario.replace(dt=FINE_DT))
    periods, gaps = shortest_transient(setup, orbit)
    averages = transient(setup, orbit, periods)  # the grid of K periods compiled: warm below
    gap = abs(averages[-1] - orbit.phi_ss)
    others = {"compiled": compiled.phi_ss, f"dt = {FINE_DT:g} s": fine.phi_ss}
    if gap > ACCURACY or any(abs(value - orbit.phi_ss) > ACCURACY for value in others.values()):
        raise BenchmarkError(
            f"the {periods}-period transient ends {gap:.3g} rad from the orbit's phi_ss "
            f"{orbit.phi_ss!r}; the orbit {others}"
        )
    z = np.array([orbit.phi0, orbit.L0])
    best = best_of(
        {
            "default": lambda: swimmer.steady(gait, scenario),
            "compiled": lambda: swimmer.steady(gait, scenario, compile=True),
            "prebuilt": lambda: swimmer.steady(gait, scenario, map_=built),
            "transient": lambda: transient(setup, orbit, periods),
            "map": lambda: built.end(z),
            "map and Jacobian": lambda: built(z),
        },
        repeats,
    )
    note = (
        f"{orbit.iterations} Newton iterations, residual {orbit.residual:.1e} rad; "
        f"phi_ss moves by {abs(orbit.phi_ss - fine.phi_ss):.1e} rad at dt = {FINE_DT:g} s"
    )
    before = f" ({gaps[periods - 2]:.1e} at {periods - 1} T)" if periods > 1 else ""
    rows = [
        Row(
            "orbit (periodic_orbit)", "default: compile=False", orbit.phi_ss, best["default"], note
        ),
        Row("orbit (periodic_orbit)", "compile=True, warm", compiled.phi_ss, best["compiled"]),
        Row(
            "orbit (periodic_orbit)",
            "compiled map built beforehand (map_=)",
            swimmer.steady(gait, scenario, map_=built).phi_ss,
            best["prebuilt"],
            "the map's building left out of the time",
        ),
        Row(
            "transient (simulate, from rest)",
            f"t_end = {periods} T = {periods * orbit.period:.5g} s, compiled, warm",
            float(averages[-1]),
            best["transient"],
            f"last-period average {gap:.1e} rad from the orbit's{before}",
        ),
    ]
    per_period = best["transient"] / periods
    costs = (
        f"One period of the transient costs {_seconds(per_period)}; one evaluation of the "
        f"compiled period map {_seconds(best['map'])} ({best['map'] / per_period:.1f} periods), "
        f"with its Jacobian by AD {_seconds(best['map and Jacobian'])} "
        f"({best['map and Jacobian'] / per_period:.1f} periods); the compiled orbit costs "
        f"{best['compiled'] / per_period:.0f} periods of the transient, which needs {periods}."
    )
    return orbit, rows, costs


# -- 3 and 5: further measurements ------------------------------------------------------------
# Each is a function (setup, orbit, repeats) -> list of Row, appended to MEASUREMENTS below;
# its rows are printed in the same table, with their time against the transient's.  (4, the
# exact plateau optimisation at N = 100, is timed by optimal_speed.py --plateau-only.)


def continuation_curve(setup: Setup, orbit, repeats: int) -> list:
    """3. A 200-point tau_C curve (curvedswim.orbits.continuation.steady_curve), compiled and warm,
    on every core; target: under CURVE_TARGET s.  Its value at the paper's tau_C is checked
    against the single orbit."""
    from curvedswim.orbits.continuation import steady_curve

    values = np.linspace(CURVE_RANGE[0], CURVE_RANGE[1], CURVE_POINTS)
    values[np.argmin(abs(values - setup.scenario.tau_c))] = setup.scenario.tau_c
    curve = steady_curve(setup.swimmer, setup.scenario, "tau_c", values)  # compiles: warm below
    at_paper = float(curve.phi_ss[np.argmin(abs(values - setup.scenario.tau_c))])
    if abs(at_paper - orbit.phi_ss) > ACCURACY:
        raise BenchmarkError(
            f"the curve gives {at_paper!r} at the paper's tau_C, the orbit {orbit.phi_ss!r}"
        )
    best = best_of(
        {
            threads: lambda threads=threads: steady_curve(
                setup.swimmer, setup.scenario, "tau_c", values, threads=threads
            )
            for threads in (1, 2)
        },
        repeats,
    )
    seconds = best[1]
    status = "PASS" if seconds < CURVE_TARGET else "MISS"
    note = (
        f"tau_C {CURVE_RANGE[0]:g}..{CURVE_RANGE[1]:g} kg m^2/s^2, {int(np.sum(curve.iterations))} "
        f"Newton iterations in all, {len(curve.notes)} notes; target < {CURVE_TARGET:g} s: "
        f"{status}; with threads=2 (segments side by side) {_seconds(best[2])}"
    )
    return [
        Row(
            f"tau_C curve, {CURVE_POINTS} orbits",
            "steady_curve, compiled, warm",
            at_paper,
            seconds,
            note,
        )
    ]


def by_multiplier(setup: Setup, orbit, repeats: int) -> list:
    """5. The same race where the orbit attracts slowly: the transient needs about
    ln(gap) / ln(floquet_max) periods, the orbit a few evaluations of the map whatever the
    multiplier, so the ratio grows as floquet_max -> 1 (small and large tau_C)."""
    rows = []
    for tau_c in MULTIPLIER_TAU_C:
        other = build_setup(setup.scenario.replace(tau_c=tau_c))
        fast = other.swimmer.steady(other.gait, other.scenario, compile=True)
        search = int(math.log(1e-12) / math.log(fast.floquet_max)) + 10
        periods, _ = shortest_transient(other, fast, search)
        transient(other, fast, periods)  # compiled: warm below
        best = best_of(
            {
                "orbit": lambda: other.swimmer.steady(other.gait, other.scenario, compile=True),
                "transient": lambda: transient(other, fast, periods),
            },
            repeats,
        )
        rows.append(
            Row(
                f"tau_C = {tau_c:g}: orbit / transient",
                f"floquet_max {fast.floquet_max:.4f}; transient {periods} T",
                fast.phi_ss,
                best["orbit"],
                f"transient {_seconds(best['transient'])}: "
                f"{best['transient'] / best['orbit']:.1f}x",
            )
        )
    return rows


MEASUREMENTS = [continuation_curve, by_multiplier]


# -- the report -------------------------------------------------------------------------------


def _seconds(value: float) -> str:
    if not math.isfinite(value):
        return "-"
    return f"{value:.3f} s" if value >= 1 else f"{value * 1e3:.1f} ms"


def render(rows: list, transient: Row, orbit, costs: str) -> str:
    period = orbit.period
    lines = [
        "# Steady state: periodic orbit against transient simulation",
        "",
        f"paper2022, Scenario() defaults (T = {period:g} s, smoothed Coulomb tau_C = "
        f"{Scenario().tau_c:g}, theta_g = {Scenario().theta_g:g} rad, RK4 on {round(period / orbit.dt)}"
        f" steps of {orbit.dt:.4g} s per period); phi_ss to {ACCURACY:g} rad; "
        f"machine: {os.cpu_count()} cores; times the best of the repeats, interleaved.",
        "",
        "| competitor | settings | phi_ss (rad) | wall time | transient / this | note |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        ratio = transient.seconds / row.seconds if math.isfinite(row.seconds) else math.nan
        lines.append(
            f"| {row.what} | {row.settings} | "
            f"{'-' if math.isnan(row.phi_ss) else f'{row.phi_ss:.10f}'} | {_seconds(row.seconds)} "
            f"| {'-' if math.isnan(ratio) else f'{ratio:.1f}x'} | {row.note} |"
        )
    lines += ["", "| target | measured | status |", "|---|---|---|"]
    for row in rows[:3]:
        ratio = transient.seconds / row.seconds
        lines.append(
            f"| orbit ({row.settings}) >= {TARGET:g}x faster than the transient | {ratio:.1f}x "
            f"| {'PASS' if ratio >= TARGET else 'MISS'} |"
        )
    lines += ["", costs]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="best of N (default 5)")
    parser.add_argument("--out", type=Path, help="also write the table (Markdown)")
    options = parser.parse_args(argv)
    setup = build_setup()
    orbit, rows, costs = timed_rows(setup, options.repeats)
    transient = next(row for row in rows if row.what.startswith("transient"))
    for measurement in MEASUREMENTS:
        rows.extend(measurement(setup, orbit, options.repeats))
    text = render(rows, transient, orbit, costs)
    print(text, end="")
    if options.out:
        write_atomic(options.out, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
