"""Sweep speed: 64 values of tau_C, 1500 s each, on 1 and on 2 cores.

The paper's scenario (paper2022, default gait, smoothed Coulomb, theta_g = 1.2e-4)
with tau_C from 1e-3 to 2e-2 kg m^2/s^2, RK4 at dt = 0.01 s and 0.02 s.  Each
timing is warm (the compiled library is built and loaded once before) and the
best of ``--repeats``, the worker counts interleaved.  The accuracy column is the
largest change of phi_end and phi_ss over the 64 runs against dt = 0.005 s.

    python benchmarks/sweep_speed.py [--repeats 3] [--out FILE.md]

Target (issue 15): under 1 s warm on 2 cores, 1.8x or more over one core.  A miss prints MISS; it is not an error.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

from curvedswim import Scenario, Swimmer
from curvedswim.files import write_atomic
from curvedswim.sweeps.sweep import run_sweep

RUNS = 64
T_END = 1500.0
TAU_C = np.linspace(1e-3, 2e-2, RUNS)
TARGET_SECONDS = 1.0


def timed_sweep(numeric, scenario, workers):
    start = time.perf_counter()
    result = run_sweep(numeric, scenario, "tau_c", TAU_C, workers=workers, progress=False)
    return time.perf_counter() - start, result


def largest_change(result, reference, column):
    return float(np.max(np.abs(result.column(column) - reference.column(column))))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="best of N (default 3)")
    parser.add_argument("--out", type=Path, help="also write the table (Markdown)")
    options = parser.parse_args(argv)
    numeric = Swimmer.from_layout("paper2022").numeric
    base = Scenario(method="rk4", t_end=T_END)
    reference = run_sweep(numeric, base.replace(dt=0.005), "tau_c", TAU_C, progress=False)
    lines = [f"Sweep of {RUNS} tau_C values, {T_END:g} s each, RK4 (machine: {os.cpu_count()} cores)", "",
             "| dt (s) | steps per run | 1 worker (s) | 2 workers (s) | speed-up | ns per step (2 workers) "
             "| max change of phi_end vs dt = 0.005 (rad) | of phi_ss (rad) | under 1 s on 2 cores |",
             "|---|---|---|---|---|---|---|---|---|"]
    for dt in (0.01, 0.02):
        scenario = base.replace(dt=dt)
        timed_sweep(numeric, scenario, 2)  # compile and load once
        best = {1: np.inf, 2: np.inf}
        for _ in range(options.repeats):
            for workers in (1, 2):
                seconds, result = timed_sweep(numeric, scenario, workers)
                best[workers] = min(best[workers], seconds)
        steps = int(result.rows[0]["steps"])
        lines.append(
            f"| {dt:g} | {steps:,} | {best[1]:.3f} | {best[2]:.3f} | {best[1] / best[2]:.2f}x "
            f"| {best[2] / (steps * RUNS) * 1e9:.0f} | {largest_change(result, reference, 'phi_end'):.2g} "
            f"| {largest_change(result, reference, 'phi_ss'):.2g} | {'PASS' if best[2] < TARGET_SECONDS else 'MISS'} |")
    text = "\n".join(lines) + "\n"
    print(text)
    if options.out:
        write_atomic(options.out, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
