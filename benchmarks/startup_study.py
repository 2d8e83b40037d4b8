"""Fig. 3b study: the initial velocity over the first cycles against omega_g.

The paper reads omega_i = d(phi_bar)/dt over the first strokes and compares it with
the geometric phase rate omega_g.  Here each first cycle's displacement per period,
(phi(t_k + T) - phi(t_k)) / T, is measured in converged simulations (sharp Coulomb
with located stick-slip events, RK4 h = T/1000) for several phi_d, in four
environments that separate the causes (none, friction only, tilt only, both), and
for two starts:

* from rest: the gait starts at t = 0 with L(0) = 0 (the masses start moving);
* from a null gait: 20 periods of the null gait (phi_d = 0, which keeps the masses
  moving), a C2 blend of T/2, then the swimming gait; cycles are counted from the
  blend's end.

    python benchmarks/startup_study.py [--out table.md] [--plot fig3b.png]

Prints a Markdown table (cycle 1, 2, 3 as multiples of omega_g T) and draws omega_i
of the first cycle against phi_d next to the omega_g curve.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from curvedswim import Scenario, Swimmer
from curvedswim.dynamics.environment import Coulomb, Environment
from curvedswim.files import write_atomic
from curvedswim.gaits import Blend, Segment, Sequence
from curvedswim.dynamics.simulate import simulate
from curvedswim.theory.averaged import Theory

SCENARIO = Scenario(friction="coulomb")  # the paper's gait, tau_C and theta_g; sharp Coulomb
PERIOD = SCENARIO.period  # s
NULL_CYCLES = 20
CYCLES = 3
PHASES_DEG = (-150, -120, -90, -60, -30, 30, 60, 90, 120, 150)


def environments(numeric):
    """None, the friction alone, the gravity well alone and both (the scenario's)."""
    return {"none": Environment(), "friction": Environment(Coulomb(SCENARIO.tau_c)),
            "tilt": SCENARIO.replace(friction="none").build_environment(numeric),
            "friction + tilt": SCENARIO.build_environment(numeric)}


def cycle_velocities(numeric, gait, environment, start: float) -> np.ndarray:
    """(phi(start + (k+1) T) - phi(start + k T)) / T for the first CYCLES cycles after start (rad/s)."""
    t_end = start + CYCLES * PERIOD
    run = simulate(numeric, gait, environment, t_end, PERIOD / 1000, "rk4", output_dt=PERIOD / 1000)
    marks = [int(np.argmin(np.abs(run.t - (start + k * PERIOD)))) for k in range(CYCLES + 1)]
    assert np.allclose(run.t[marks], start + PERIOD * np.arange(CYCLES + 1), atol=1e-9)
    return np.diff(run.phi[marks]) / PERIOD


def study(numeric):
    layout = numeric.layout
    null = SCENARIO.replace(gait="null").build_gait(layout)
    rows = []
    for degrees in PHASES_DEG:
        swim = SCENARIO.replace(phase_offset_deg=degrees).build_gait(layout)
        omega_g = Theory(numeric, swim, Environment()).omega_g
        switched = Sequence([Segment(null, cycles=NULL_CYCLES), Blend(PERIOD / 2), Segment(swim, cycles=CYCLES + 1)])
        switch_end = NULL_CYCLES * PERIOD + PERIOD / 2
        for name, environment in environments(numeric).items():
            for start_name, gait, start in (("rest", swim, 0.0), ("null gait", switched, switch_end)):
                velocities = cycle_velocities(numeric, gait, environment, start)
                rows.append({"phi_d_deg": degrees, "environment": name, "start": start_name, "omega_g": omega_g,
                             "cycles": velocities / omega_g})
    return rows


def markdown(rows) -> str:
    lines = [f"First-cycle velocities (phi(t + T) - phi(t)) / T as multiples of omega_g; sharp Coulomb tau_C = "
             f"{SCENARIO.tau_c:g}, theta_g = {SCENARIO.theta_g:g} rad, T = {PERIOD:g} s", "",
             "| phi_d (deg) | omega_g (rad/s) | environment | start | cycle 1 | cycle 2 | cycle 3 |",
             "|---|---|---|---|---|---|---|"]
    for row in rows:
        cycles = " | ".join(f"{value:.3f}" for value in row["cycles"])
        lines.append(f"| {row['phi_d_deg']} | {row['omega_g']:.4g} | {row['environment']} | {row['start']} | {cycles} |")
    return "\n".join(lines) + "\n"


def plot(rows, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(7, 4.5))
    degrees = np.array(sorted({row["phi_d_deg"] for row in rows}))
    omega_g = [next(row["omega_g"] for row in rows if row["phi_d_deg"] == d) for d in degrees]
    axis.plot(degrees, omega_g, "k--", label=r"$\omega_g$ (geometric phase)")
    for (environment, start), marker in zip([("friction + tilt", "rest"), ("friction + tilt", "null gait"),
                                             ("friction", "rest"), ("tilt", "rest")], "osv^"):
        chosen = [row for row in rows if row["environment"] == environment and row["start"] == start]
        axis.plot([row["phi_d_deg"] for row in chosen], [row["cycles"][0] * row["omega_g"] for row in chosen],
                  marker, ls="none", label=f"first cycle: {environment}, from {start}")
    axis.axhline(0, color="0.8", lw=0.8)
    axis.set_xlabel(r"$\varphi_d$ (deg)")
    axis.set_ylabel(r"initial velocity $\omega_i$ (rad/s)")
    axis.legend(fontsize=8)
    figure.tight_layout()
    temporary = path.with_name(f".{path.stem}.tmp{path.suffix}")
    figure.savefig(temporary, dpi=120)
    plt.close(figure)
    temporary.replace(path)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="also write the table (Markdown)")
    parser.add_argument("--plot", type=Path, help="draw the first-cycle velocity against phi_d")
    options = parser.parse_args(argv)
    rows = study(Swimmer.from_layout("paper2022").numeric)
    text = markdown(rows)
    print(text)
    if options.out:
        write_atomic(options.out, text)
    if options.plot:
        plot(rows, options.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
