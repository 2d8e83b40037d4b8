"""The transient sweep's compiled march: its values side by side, the gait tabulated once.

A sweep of a parameter that leaves the gait alone (an environment number, phi0, L0) runs
every value on the same gait, so the gait's terms (I, A . s_dot) at the stage times of the
steps are the same numbers for every value and, when a period is a whole number of the
grid's stage spacing (dt / 2 for RK4, dt for Euler: T = 10.73 s is 2146 half-steps of
0.01 s and 1073 of 0.02 s), the same numbers every period.  They are then computed once,
a table over one period, and each step reads its column instead of evaluating sin and cos
(the table at j dt / 2 is the gait at that time; a later period's t = k dt differs from
its reduction by round-off only).  The step advances :data:`LANES` values at once (four
independent chains of the same arithmetic, which the processor overlaps: the atan of the
smoothed Coulomb law is what a step waits on).  A sweep of a gait parameter, or a period
that is no whole number of stage spacings, runs the direct march of
:func:`curvedswim.dynamics.simulate.fixed_step_integrator`, one value per column.

:func:`checked_runs` refuses a value that cannot run, with every value's fastest rate from
one symbolic slope function (not a CasADi graph built per value).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import casadi as ca
import numpy as np

from ..dynamics.body import body_rates, gait_terms
from ..dynamics.march import March, compiled_march, uniform_grid
from ..paper import SWEEPABLE_GAIT
from ..dynamics.schemes import fixed_step, scheme
from ..dynamics.simulate import (
    SimulationError,
    fastest_rates,
    fixed_step_integrator,
    rate_slopes,
    step_warnings,
)

__all__ = ["LANES", "SweepMarch", "checked_runs", "sweep_march"]

LANES = 4  # values per step: 4 overlap the atan chains (8 gain 3 % more, 2 lose 8 %)
PERIODIC = 1e-9  # the table against the gait a whole number of periods later (relative)


@dataclass
class SweepMarch:
    """The compiled march of a sweep, ``lanes`` values per column; ``table`` (2, M): I and
    A . s_dot at j T / M, j < M, read by the steps (None: the gait is evaluated in the step);
    (4, M) with the mass moment M_x, M_y (kg m) for the gravity law "layout"."""

    march: March
    lanes: int = 1
    table: np.ndarray | None = None
    spacing: int = 1  # stage spacings per step (2 for RK4: its stages at t, t + dt/2, t + dt)
    offsets: tuple = ()  # each stage time's spacings after the step's start

    @property
    def steps(self) -> int:
        return self.march.steps

    def columns(self, first: int, count: int) -> np.ndarray:
        """The table's columns of the steps first .. first + count - 1: (rows per stage, count)."""
        index = (
            self.spacing * (first + np.arange(count))[None, :] + np.array(self.offsets)[:, None]
        ) % self.table.shape[1]
        return self.table[:, index].transpose(1, 0, 2).reshape(-1, count)

    def run(self, states: np.ndarray, parameters: np.ndarray, workers: int) -> np.ndarray:
        """Samples (samples, 5, N) of N runs from ``states`` (5, N) with ``parameters`` (n, N)."""
        runs, lanes = states.shape[1], self.lanes
        if lanes == 1:
            return self.march.march(states, parameters, workers)
        groups = -(-runs // lanes)
        padded = [
            np.pad(a, ((0, 0), (0, groups * lanes - runs)), mode="edge")
            for a in (states, parameters)
        ]
        # column g, rows 5 j .. 5 j + 4: run g * lanes + j
        side_by_side = [
            a.reshape(len(a), groups, lanes).transpose(2, 0, 1).reshape(-1, groups) for a in padded
        ]
        samples = self.march.march(*side_by_side, workers, table=self.columns)
        count = len(samples)
        samples = samples.reshape(count, lanes, 5, groups).transpose(0, 2, 3, 1)
        return samples.reshape(count, 5, groups * lanes)[:, :, :runs]


def _stage_offsets(method: str) -> tuple[int, tuple]:
    """(spacing, offsets): the stage times as whole multiples of dt / spacing after the step's
    start, in the order of the scheme's :attr:`~curvedswim.dynamics.schemes.Scheme.fractions`."""
    fractions = scheme(method).fractions
    spacing = math.lcm(*(Fraction(f).limit_denominator(1000).denominator for f in fractions))
    return spacing, tuple(round(f * spacing) for f in fractions)


def _periodic_table(numeric, gait, dt: float, spacing: int, steps: int, environment=None):
    """The gait terms (:func:`~curvedswim.dynamics.body.gait_terms` of ``environment``: with the
    mass moment for the gravity law "layout") on the grid of dt / spacing over one period, or None
    when the period is no whole number of spacings (to the last bits) or the gait does not
    repeat."""
    period = gait.period
    count = round(period * spacing / dt)
    if count < 1 or abs(count * dt / spacing - period) > 4 * np.finfo(float).eps * period:
        return None
    terms = gait_terms(numeric, gait.casadi, ca.SX(0, 1), environment)
    j = np.arange(count)
    table = np.asarray(terms((j / spacing * dt)[None, :], ca.DM(0, 1)))
    last = (steps * spacing // count - 1) * count  # the run's last whole period
    later = np.asarray(terms(((last + j) / spacing * dt)[None, :], ca.DM(0, 1)))
    if last > 0 and not np.allclose(
        later, table, rtol=PERIODIC, atol=PERIODIC * np.abs(table).max()
    ):
        return None
    return table


def _lane_step(rates, dt: float, method: str, lanes: int, parameters: int) -> ca.Function:
    """(X, p, g) -> X_next of ``lanes`` runs: X the runs' (k, phi, L, Phi, Lambda) one after
    the other, p their parameters, g the gait terms (I, a), or (I, a, M_x, M_y) when
    ``rates`` takes four, at each stage time, shared."""
    X, p = ca.SX.sym("X", 5 * lanes), ca.SX.sym("p", parameters * lanes)
    width = rates.size1_in(1)  # gait terms per stage time
    stages = scheme(method).fractions
    g = ca.SX.sym("g", width * len(stages))
    fractions = {f: i for i, f in enumerate(stages)}  # f -> rows of g
    out = []
    for lane in range(lanes):
        state, values = X[5 * lane : 5 * lane + 5], p[parameters * lane : parameters * (lane + 1)]
        out += [
            state[0] + 1,
            fixed_step(
                lambda y, fraction, values=values: rates(
                    y, g[width * fractions[fraction] : width * (fractions[fraction] + 1)], values
                ),
                state[1:],
                dt,
                method,
            ),
        ]
    return ca.Function("step", [X, p, g], [ca.vertcat(*out)], {"cse": True})


def sweep_march(numeric, scenario, parameter: str, gaits: dict, output_dt: float, compile: bool):
    """The one compiled march of a sweep of ``parameter`` (its input p), tabulated in lanes
    when the gait does not depend on it and repeats on the grid, else direct."""
    layout = numeric.layout
    symbol = ca.SX.sym(parameter)
    environment = scenario.build_environment(numeric, {parameter: symbol})
    grid = uniform_grid(scenario.t_end, scenario.dt, output_dt, error=SimulationError)
    spacing, offsets = _stage_offsets(scenario.method)
    table = None
    if parameter not in SWEEPABLE_GAIT and gaits:
        table = _periodic_table(
            numeric, next(iter(gaits.values())), grid.dt, spacing, grid.steps, environment
        )
    if table is None:
        shape_path = lambda t: scenario.gait_casadi(layout, t, {parameter: symbol})  # noqa: E731
        march = fixed_step_integrator(
            numeric,
            shape_path,
            environment,
            symbol,
            grid,
            scenario.method,
            compile,
            name=f"sweep_{parameter}",
        )
        return SweepMarch(march)
    step = _lane_step(body_rates(environment, symbol), grid.dt, scenario.method, LANES, 1)
    name = f"sweep_{parameter}_{layout.name}_{scenario.method}_tabulated"
    march = compiled_march(name, step, grid, compile, fold_rest=True)
    return SweepMarch(march, LANES, table, spacing, offsets)


def checked_runs(scenario, parameter: str, values, layout, numeric) -> list:
    """The numeric gait of every value (GaitError, EnvironmentSettingError or SimulationError for a
    value that cannot run, naming the value); the gait is built once when it does not depend
    on the parameter, and every value's fastest rate comes from one symbolic slope function."""
    symbol = ca.MX.sym(parameter)
    slopes = rate_slopes(scenario.build_environment(numeric, {parameter: symbol}), symbol)
    gaits, shared = [], None
    for value in values:
        try:
            gait = shared or scenario.replace(**{parameter: value}).build_gait(layout)
        except ValueError as problem:
            raise type(problem)(f"{parameter} = {value:g}: {problem}") from None
        shared = None if parameter in SWEEPABLE_GAIT else gait
        gaits.append(gait)
    rates = fastest_rates(numeric, gaits, slopes, np.array([values], dtype=float))
    for value, gait, rate in zip(values, gaits, rates):
        run = scenario.replace(**{parameter: value})
        try:
            environment = run.build_environment(numeric)  # checks the value
            step_warnings(numeric, gait, environment, run.dt, run.method, rate)  # refuses
        except ValueError as problem:
            raise type(problem)(f"{parameter} = {value:g}: {problem}") from None
    return gaits
