"""How far the averaged model's envelope is from the full simulation's cycle average,
what reduces the gap, and how much faster the averaged model is.

The paper robot, default gait, sharp Coulomb friction (located stick-slip events),
theta_g = 1.2e-4, from rest.  For tau_C / |alpha_ddot| in (0.05, 0.2, 0.58), the full
model (RK4, h = T/1000) gives phi_bar(t), the average of phi over [t - T, t].  The
averaged model (theory.Theory.averaged_trajectory) is compared with it four ways:

    naive        phi_bar_avg(t) from (0, 0)
    shifted      phi_bar_avg(t - T/2): a trailing cycle average is centred half a period back
    + phase      and phi_bar_avg(0) from the initial-phase transform (Theory.averaged_start)
    + T^2        and the paper's T^2 L_ddot / (2 <I^2>) term
    from cycle 1 started from the full model's first cycle average (phi_bar, L_bar at t = T),
                 which leaves out the start-up transient of the first cycle

The deviation is max |phi_bar_full - phi_bar_avg| over t >= T, relative to |phi_ss|
of the full model.  Timings are warm, best of 3: the averaged model (tabulating F
included) against the full model at RK4 h = 0.02 s and at the paper's Euler h = 3.1e-4 s.

Last, the speed target (issue 15: the averaged model >= 100x cheaper than the full simulation of
the same span) on the paper's scenario (``Scenario()``: smoothed Coulomb tau_C = 3.4e-3,
theta_g = 1.2e-4) over SPEED_SPAN = 1500 s: the full simulation is ``simulate`` with RK4 at
dt = 0.01 s, compiled and warm; the averaged model is ``Theory(...).averaged_trajectory(1500)``
from scratch (the gait's averages on 8192 points per period, the table of F, the ODE), and, as
parts of it, the Theory alone, the table of F alone and the ODE given the Theory.  Every job runs
interleaved with the others (best of --repeats, default 5); the ratio is printed against the
target with ok or MISS.

    python benchmarks/averaged_model.py [--plot envelope.png] [--out table.md] [--speed-only]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from curvedswim import Scenario, Swimmer
from curvedswim.dynamics.environment import Environment
from curvedswim.files import write_atomic
from curvedswim.paper import PAPER_EULER_STEP
from curvedswim.dynamics.simulate import simulate
from curvedswim.theory.averaged import Theory

RATIOS = (0.05, 0.2, 0.58)
T_END = 2000.0
SPEED_SPAN = 1500.0  # s, the span of the speed target
SPEED_TARGET = 100.0  # the averaged model at least this many times cheaper than the full one


def best_time(job, repeats=3):
    job()
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        job()
        best = min(best, time.perf_counter() - start)
    return best


def interleaved(jobs: dict, repeats: int) -> dict:
    """name -> the best wall time (s) of ``jobs[name]()``, each run once first (warm), then
    ``repeats`` rounds of all of them in turn: a slow moment of the machine hits every job alike."""
    for job in jobs.values():
        job()
    best = dict.fromkeys(jobs, np.inf)
    for _ in range(repeats):
        for name, job in jobs.items():
            start = time.perf_counter()
            job()
            best[name] = min(best[name], time.perf_counter() - start)
    return best


def speed(repeats: int) -> str:
    """The speed target's table (Markdown): the paper's scenario over SPEED_SPAN."""
    swimmer, scenario = Swimmer.from_layout("paper2022"), Scenario()
    numeric, gait = swimmer.numeric, scenario.build_gait(swimmer.layout)
    environment = swimmer.environment(scenario)
    theory = Theory(numeric, gait, environment)
    reach = 2 * max(abs(theory.L_ss), 1e-3 * np.abs(theory.momentum).max(), 1e-6 * theory.I0)
    levels = np.linspace(-reach, reach, 41)  # as averaged_trajectory tabulates F from rest
    steps = int(round(SPEED_SPAN / scenario.dt))
    seconds = interleaved(
        {
            "full": lambda: simulate(numeric, gait, environment, SPEED_SPAN, scenario.dt, "rk4"),
            "averaged": lambda: Theory(numeric, gait, environment).averaged_trajectory(SPEED_SPAN),
            "theory": lambda: Theory(numeric, gait, environment),
            "table": lambda: theory._tabulated_friction(levels),
            "ode": lambda: theory.averaged_trajectory(SPEED_SPAN),
        },
        repeats,
    )
    ode_steps = theory.averaged_trajectory(SPEED_SPAN).steps
    ratio, ode_ratio = seconds["full"] / seconds["averaged"], seconds["full"] / seconds["ode"]
    verdict = "ok" if ratio >= SPEED_TARGET else "MISS"
    lines = [
        f"Speed: paper2022, Scenario() (smoothed Coulomb, theta_g = 1.2e-4), {SPEED_SPAN:g} s, "
        f"warm, best of {repeats} interleaved",
        "",
        "| model | ms | steps | full / this | target |",
        "| --- | ---: | ---: | ---: | --- |",
        f"| full: simulate, RK4 dt = {scenario.dt:g} s, compiled | {seconds['full'] * 1e3:.1f} "
        f"| {steps} | 1 | |",
        f"| averaged: Theory + averaged_trajectory | {seconds['averaged'] * 1e3:.1f} | {ode_steps} "
        f"| {ratio:.1f}x | >= {SPEED_TARGET:g}x: {verdict} |",
        f"| - of it, Theory (I, a, a_dot on {theory.samples} points) | {seconds['theory'] * 1e3:.1f} "
        f"| | {seconds['full'] / seconds['theory']:.1f}x | |",
        f"| - of it, the table of F (41 levels x {theory.samples} points) | "
        f"{seconds['table'] * 1e3:.1f} | | {seconds['full'] / seconds['table']:.1f}x | |",
        f"| averaged_trajectory alone, Theory given | {seconds['ode'] * 1e3:.1f} | {ode_steps} "
        f"| {ode_ratio:.1f}x | |",
    ]
    return "\n".join(lines) + "\n"


def variants(theory, t_end, run):
    period = theory.period
    start = theory.averaged_start(0.0)
    first = int(np.argmin(np.abs(run.t - period)))  # the first full cycle average, centred at T/2
    matched = {"phi_bar0": float(run.phi_bar[first]), "L0": float(run.L_bar[first])}
    return {
        "naive": (theory.averaged_trajectory(t_end), 0.0),
        "shifted": (theory.averaged_trajectory(t_end), period / 2),
        "+ phase": (theory.averaged_trajectory(t_end, phi_bar0=start), period / 2),
        "+ T^2": (theory.averaged_trajectory(t_end, phi_bar0=start, second_order=True), period / 2),
        "from cycle 1": (theory.averaged_trajectory(t_end, **matched), period),
    }


def compare(numeric, gait, ratio, alpha_ddot, scenario):
    environment = scenario.replace(tau_c=ratio * alpha_ddot).build_environment(numeric)
    theory = Theory(numeric, gait, environment)
    run = simulate(numeric, gait, environment, T_END, gait.period / 1000, "rk4")
    steady = run.steady_state()
    ready = np.isfinite(run.phi_bar)
    deviations = {}
    curves = {}
    for name, (averaged, shift) in variants(theory, T_END, run).items():
        model = np.interp(run.t[ready] - shift, averaged.t, averaged.phi_bar)
        deviations[name] = float(np.max(np.abs(run.phi_bar[ready] - model)) / abs(steady.phi_ss))
        curves[name] = (averaged.t + shift, averaged.phi_bar)
    seconds = {
        "averaged": best_time(lambda: Theory(numeric, gait, environment).averaged_trajectory(T_END)),
        "rk4": best_time(lambda: simulate(numeric, gait, environment, T_END, 0.02, "rk4")),
        "euler": best_time(lambda: simulate(numeric, gait, environment, T_END, PAPER_EULER_STEP, "euler"), repeats=1),
    }
    return {"ratio": ratio, "phi_ss": steady.phi_ss, "theory": theory, "deviations": deviations,
            "seconds": seconds, "run": run, "curves": curves}


def markdown(results) -> str:
    names = list(results[0]["deviations"])
    lines = [f"Averaged model against the full model's cycle average, paper2022, sharp Coulomb, {T_END:g} s", "",
             "| tau_C/|alpha_ddot| | phi_ss full (rad) | " + " | ".join(f"max dev. {n}" for n in names)
             + " | averaged (ms) | full RK4 h=0.02 (ms) | full Euler h=3.1e-4 (ms) | speed-up vs RK4 | vs Euler |",
             "|---" * (len(names) + 7) + "|"]
    for result in results:
        deviations = " | ".join(f"{result['deviations'][n]:.1%}" for n in names)
        s = result["seconds"]
        lines.append(f"| {result['ratio']:g} | {result['phi_ss']:.5f} | {deviations} | {s['averaged'] * 1e3:.1f} "
                     f"| {s['rk4'] * 1e3:.0f} | {s['euler'] * 1e3:.0f} | {s['rk4'] / s['averaged']:.0f}x "
                     f"| {s['euler'] / s['averaged']:.0f}x |")
    lines.append("")
    lines.append("max dev. = max over t >= T of |phi_bar_full - phi_bar_averaged| / |phi_ss full|.")
    return "\n".join(lines) + "\n"


def plot(results, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(len(results), 1, figsize=(8, 3 * len(results)), sharex=True)
    for axis, result in zip(np.atleast_1d(axes), results):
        run = result["run"]
        axis.plot(run.t, run.phi_bar, "k", lw=2, label=r"full model $\bar\phi$")
        for (name, (t, phi_bar)), style in zip(result["curves"].items(), ("--", ":", "-.", "-", "--")):
            axis.plot(t, phi_bar, style, lw=1.2, label=f"averaged, {name}")
        axis.set_ylabel(r"$\bar\phi$ (rad)")
        axis.set_title(rf"$\tau_C/|\ddot\alpha|$ = {result['ratio']:g}", fontsize=10)
        axis.set_xlim(0, 400)
        axis.legend(fontsize=7)
    np.atleast_1d(axes)[-1].set_xlabel("$t$ (s)")
    figure.tight_layout()
    temporary = path.with_name(f".{path.stem}.tmp{path.suffix}")
    figure.savefig(temporary, dpi=120)
    plt.close(figure)
    temporary.replace(path)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="also write the table (Markdown)")
    parser.add_argument("--plot", type=Path, help="draw the envelopes")
    parser.add_argument("--speed-only", action="store_true", help="only the speed target's table")
    parser.add_argument("--repeats", type=int, default=5, help="rounds of the speed table (default 5)")
    options = parser.parse_args(argv)
    if options.speed_only:
        text = speed(options.repeats)
        print(text)
        if options.out:
            write_atomic(options.out, text)
        return 0
    swimmer = Swimmer.from_layout("paper2022")
    scenario = Scenario(friction="coulomb")  # the paper's gait and gravity well, sharp Coulomb friction
    numeric, gait = swimmer.numeric, scenario.build_gait(swimmer.layout)
    alpha_ddot = Theory(numeric, gait, Environment()).alpha_ddot
    results = [compare(numeric, gait, ratio, alpha_ddot, scenario) for ratio in RATIOS]
    text = markdown(results) + "\n" + speed(options.repeats)
    print(text)
    if options.out:
        write_atomic(options.out, text)
    if options.plot:
        plot(results, options.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
