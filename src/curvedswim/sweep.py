"""Sweeps: one scenario run for many values of one of its parameters.

The swept parameter is an input of one compiled integrator, so every value runs
the same C code; batches of runs go through CasADi ``map`` over threads (all
cores by default).  After each batch the results table is rewritten atomically,
so a sweep stopped with Ctrl-C keeps the runs it finished, and ``resume=True``
runs only the values the table lacks.

The table (CSV) has one row per value, with the columns of :data:`COLUMNS`,
after a first comment line ``# curvedswim sweep {JSON}`` that holds the layout,
the parameter and the fixed settings, so a resumed sweep can check that it
continues the same study.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from .files import new_figure, save_figure, write_atomic
from .scenario import SWEEPABLE, SWEEPABLE_GAIT, Scenario
from .simulate import fixed_step_integrator, steady_state

__all__ = ["COLUMNS", "SweepError", "SweepResult", "parse_values", "plot_sweep", "read_table", "run_sweep"]

COLUMNS = ("value", "phi_end", "L_end", "phi_ss", "L_ss", "steady_converged", "t_end", "steps")
HEADER_TAG = "# curvedswim sweep "
SAMPLES_PER_PERIOD = 16  # enough for the cycle averages (Hermite error ~1e-6 of phi_ss), a quarter of simulate's


class SweepError(ValueError):
    """A sweep that cannot run: a parameter that cannot be swept, bad values, a table
    that belongs to another sweep."""


@dataclass
class SweepResult:
    """The rows of a sweep, in the order of its values, and what was run now."""

    parameter: str
    rows: list  # dicts with the keys of COLUMNS
    ran: int  # runs done by this call (the others came from the table being resumed)
    path: Path | None

    def column(self, name) -> np.ndarray:
        return np.array([float(row[name]) for row in self.rows])


def parse_values(text: str) -> list[float]:
    """``"a,b,c"``, ``"start:stop:count"`` (evenly spaced) or ``"log:start:stop:count"``."""
    try:
        if text.count(":") >= 2:
            parts = text.split(":")
            spacing = parts.pop(0) if parts[0] in ("lin", "log") else "lin"
            if len(parts) != 3:
                raise ValueError
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
            if count < 1:
                raise SweepError(f"a range needs at least one value, not {count} ({text!r})")
            if spacing == "log":
                if start <= 0 or stop <= 0:
                    raise SweepError(f"a log range needs positive ends, not {text!r}")
                values = np.geomspace(start, stop, count)
            else:
                values = np.linspace(start, stop, count)
        else:
            values = [float(part) for part in text.split(",") if part.strip()]
    except SweepError:
        raise
    except ValueError:
        raise SweepError(f"values must be 'a,b,c', 'start:stop:count' or 'log:start:stop:count', not {text!r}") from None
    values = [float(value) for value in values]
    if not values:
        raise SweepError("no values to sweep")
    bad = [value for value in values if not math.isfinite(value)]
    if bad:
        raise SweepError(f"sweep values must be finite, not {bad[0]}")
    return values


def _header(layout_name: str, parameter: str, scenario: Scenario) -> dict:
    fixed = {key: value for key, value in scenario.as_dict().items() if key != parameter}
    return {"layout": layout_name, "parameter": parameter, "scenario": fixed}


def read_table(path) -> tuple[dict, list]:
    """(header, rows) of a sweep table; SweepError naming the line when it is not one."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as problem:
        raise SweepError(f"cannot read the sweep table {path}: {problem.strerror}") from None
    lines = text.splitlines()
    if not lines or not lines[0].startswith(HEADER_TAG):
        raise SweepError(f"{path}: line 1 is not a curvedswim sweep header ({HEADER_TAG.strip()} ...)")
    try:
        header = json.loads(lines[0][len(HEADER_TAG):])
    except json.JSONDecodeError as problem:
        raise SweepError(f"{path}: line 1: the sweep header is not valid JSON ({problem.msg})") from None
    reader = csv.DictReader(lines[1:])
    if reader.fieldnames is None or tuple(reader.fieldnames) != COLUMNS:
        raise SweepError(f"{path}: line 2: the columns must be {','.join(COLUMNS)}")
    rows = []
    for number, row in enumerate(reader, start=3):
        try:
            if None in row or any(value is None for value in row.values()):
                raise ValueError
            float(row["value"])
        except ValueError:
            raise SweepError(f"{path}: line {number} is not a complete row of {len(COLUMNS)} columns") from None
        rows.append(row)
    return header, rows


def _write_table(path: Path, header: dict, rows: list):
    buffer = io.StringIO()
    buffer.write(HEADER_TAG + json.dumps(header, sort_keys=True) + "\n")
    writer = csv.DictWriter(buffer, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(sorted(rows, key=lambda row: float(row["value"])))
    write_atomic(path, buffer.getvalue())


def _checked_runs(scenario: Scenario, parameter: str, values, layout, numeric) -> list:
    """The numeric gait of every value (GaitError, EnvironmentError or SimulationError
    for a value that cannot run, naming the value)."""
    gaits = []
    for value in values:
        run = scenario.replace(**{parameter: value})
        try:
            gaits.append(run.build_gait(layout))
            run.build_environment(numeric)
        except ValueError as problem:
            raise type(problem)(f"{parameter} = {value:g}: {problem}") from None
    return gaits


def run_sweep(numeric, scenario: Scenario, parameter: str, values, *, out=None, resume: bool = False,
              workers: int | None = None, batch: int | None = None, progress: bool = True,
              compile: bool = True) -> SweepResult:
    """Run ``scenario`` for each value of ``parameter`` (one of SWEEPABLE) on the model
    ``numeric``, with its fixed-step method (euler or rk4).

    out: the CSV table, rewritten atomically after each batch of ``batch`` runs
    (default 8 per worker); resume: keep the rows the table already has and run
    the other values.  workers: threads (default: all cores).  Returns the rows
    of all values, in order.  KeyboardInterrupt leaves the finished batches in
    ``out`` and propagates.
    """
    if parameter not in SWEEPABLE:
        raise SweepError(f"cannot sweep {parameter!r}: the sweepable parameters are {', '.join(SWEEPABLE)}")
    if parameter in SWEEPABLE_GAIT and not scenario.is_sinusoid:
        raise SweepError(f"only the sinusoid's parameters can be swept; {parameter} of the gait "
                         f"{scenario.gait!r} cannot")
    if scenario.method not in ("euler", "rk4"):
        raise SweepError(f"a sweep runs a fixed-step method (euler or rk4), not {scenario.method!r}")
    if scenario.friction == "coulomb":
        raise SweepError("a sweep runs smooth laws; sharp Coulomb needs the event-aware simulate")
    values = [float(value) for value in values]
    if len(set(values)) != len(values):
        raise SweepError("the sweep values repeat")
    layout = numeric.layout
    path = None if out is None else Path(out)
    header = _header(layout.name, parameter, scenario)
    done = {}
    if resume and path is not None and path.exists():
        old_header, rows = read_table(path)
        if old_header != header:
            raise SweepError(f"{path} holds another sweep (its header differs from this one's settings); "
                             "choose another --out or drop --resume")
        done = {float(row["value"]): row for row in rows}
    elif path is not None and path.exists() and not resume:
        raise SweepError(f"{path} exists: give --resume to continue it, or another --out")
    todo = [value for value in values if value not in done]
    gaits = dict(zip(todo, _checked_runs(scenario, parameter, todo, layout, numeric)))

    symbol = ca.SX.sym(parameter)
    shape_path = lambda t: scenario.gait_casadi(layout, t, {parameter: symbol})  # noqa: E731
    environment = scenario.build_environment(numeric, {parameter: symbol})
    periods = [gait.period for gait in gaits.values()] or [scenario.period]
    integrator = fixed_step_integrator(numeric, shape_path, environment, symbol, scenario.t_end, scenario.dt,
                                       scenario.method, min(periods) / SAMPLES_PER_PERIOD, compile,
                                       name=f"sweep_{parameter}")
    workers = max(1, workers or os.cpu_count() or 1)
    batch = max(1, batch or 8 * workers)
    rows = dict(done)
    bar = _progress_bar(len(todo) * integrator.steps, parameter, progress)
    try:
        for first in range(0, len(todo), batch):
            chunk = todo[first:first + batch]
            states = np.zeros((5, len(chunk)))
            initial = {"phi0": 1, "L0": 2}
            for name, row in initial.items():
                states[row] = [value if parameter == name else getattr(scenario, name) for value in chunk]
            samples = integrator.march(states, np.array([chunk]), workers, bar.update if bar else None)
            t = samples[:, 0, 0] / integrator.steps * scenario.t_end  # the same grid for every run
            for column, value in enumerate(chunk):
                phi, L, phi_integral, L_integral = samples[:, 1:, column].T
                steady = steady_state(t, phi, phi_integral, L, L_integral, gaits[value].period)
                rows[value] = {"value": repr(value), "phi_end": repr(float(phi[-1])), "L_end": repr(float(L[-1])),
                               "phi_ss": repr(steady.phi_ss), "L_ss": repr(steady.L_ss),
                               "steady_converged": str(steady.converged), "t_end": repr(float(t[-1])),
                               "steps": str(integrator.steps)}
            if path is not None:
                _write_table(path, header, list(rows.values()))
    finally:
        if bar:
            bar.close()
    return SweepResult(parameter, [rows[value] for value in values], len(todo), path)


def _progress_bar(total: int, parameter: str, enabled: bool):
    if not enabled or total == 0:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=f"sweep {parameter}", unit="step", unit_scale=True, leave=False)


def plot_sweep(result: SweepResult, path, scenario: Scenario | None = None):
    """phi_ss and L_ss against the swept parameter, written atomically."""
    values = result.column("value")
    figure, (upper, lower) = new_figure(2, 1, sharex=True, figsize=(7, 6))
    converged = np.array([row["steady_converged"] == "True" for row in result.rows])
    for axis, column, label in ((upper, "phi_ss", r"$\phi_{ss}$ (rad)"), (lower, "L_ss", r"$L_{ss}$ (kg m$^2$/s)")):
        data = result.column(column)
        axis.plot(values, data, "-", color="0.7", lw=1)
        axis.plot(values[converged], data[converged], "o", color="k", ms=4, label="converged")
        if (~converged).any():
            axis.plot(values[~converged], data[~converged], "x", color="tab:red", label="not converged")
        axis.set_ylabel(label)
        axis.axhline(0, color="0.85", lw=0.8)
        axis.legend(loc="best")
    unit = {"tau_c": "kg m$^2$/s$^2$", "v_s": "rad/s", "eta": "kg m$^2$/s", "theta_g": "rad",
            "phase_offset_deg": "deg", "period": "s", "phi0": "rad", "L0": "kg m$^2$/s"}.get(result.parameter, "rad")
    lower.set_xlabel(f"{result.parameter} ({unit})")
    if len(values) > 2 and values.min() > 0 and values.max() / values.min() > 50:
        lower.set_xscale("log")
    if scenario is not None:
        upper.set_title(f"steady state after {scenario.t_end:g} s, {scenario.method} h = {scenario.dt:g} s", fontsize=10)
    figure.tight_layout()
    save_figure(figure, path)

