"""Grids of sweeps: several parameters at once, run as lines of one-parameter sweeps.

A grid (``sweep --parameter A --values .. --parameter B --values ..``) is the product of
the parameters' values (or, with ``zip``, their values paired in order).  It runs as
*lines*: every parameter but one, the *inner* one, held at one value each, and the inner
one over its values, each line (or part of a line: a *chunk*) one call of
:func:`curvedswim.sweeps.sweep.run_sweep` on ``scenario.replace(**others)``.

The inner parameter is the first one that leaves the gait alone (an environment number,
phi0 or L0) when there is one: then the transient march reads the gait's terms from a
table that is an input of the compiled code, so a line of another gait parameter
(phase_offset_deg, period, amplitudes) reuses the same compiled library (measured: one
compile for every line of tau_c x phase_offset_deg).  A fixed *environment* number is a
constant of the compiled step, so a grid of two environment numbers compiles once per
value of the outer one (each library is kept in the content-keyed compile cache).

Every grid point has a hash (:func:`point_hash`): the SHA-256 of the table's header
(the settings, layout and gait hashes, version; not the grid mode) and the point's
parameter values as repr writes them; the chunk store (:mod:`curvedswim.sweeps.chunks`) keys
its manifest by it.  :class:`PointHasher` gives the same hashes for many points of one
header, ~5x faster.

A grid's point count (the product of its lists' lengths, or the zip's length) is capped
by the limit ``grid_points`` (curvedswim.limits; CURVEDSWIM_MAX_GRID_POINTS lifts it),
checked from the lengths before any point is made; a product's points and chunks are
made as they are iterated, never held as one list.

The grid table (two or more parameters) has one column per parameter, in the order given,
then the one-parameter table's columns after ``value`` (COLUMNS or STEADY_COLUMNS), rows
in grid order (the last parameter fastest); its header is the one-parameter header with
``parameter`` the list of names and ``grid`` ("product" or "zip").  With one parameter
the table is exactly the one-parameter sweep's.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass

from ..limits import check_size

from ..paper import SWEEPABLE_GAIT
from ..scenario import SWEEPABLE, Scenario
from .sweep import COLUMNS, STEADY_COLUMNS, SweepError, parameter_unit, table_header

__all__ = [
    "Chunk",
    "Grid",
    "PointHasher",
    "grid_header",
    "point_hash",
    "plot_grid",
    "result_columns",
]

CHUNK_POINTS = 256  # points per chunk at most: a chunk's fixed cost < 5 % (docs/scaling.md)


@dataclass(frozen=True)
class Chunk:
    """Points of one line: ``others`` (name -> value) fixed, ``inner`` over ``values``."""

    inner: str
    values: tuple
    others: tuple  # ((name, value), ...) in the grid's parameter order

    def points(self, parameters) -> list[tuple]:
        """The points (values in the order of ``parameters``) of this chunk."""
        fixed = dict(self.others)
        return [
            tuple(value if name == self.inner else fixed[name] for name in parameters)
            for value in self.values
        ]


@dataclass(frozen=True)
class Grid:
    """The parameters (names in order), their values, and ``zip`` (pairs) or the product."""

    parameters: tuple
    values: tuple  # one tuple of floats per parameter
    zip: bool = False

    def __post_init__(self):
        if len(set(self.parameters)) != len(self.parameters):
            raise SweepError(f"a parameter is given twice: {', '.join(self.parameters)}")
        for name in self.parameters:
            if name not in SWEEPABLE:
                raise SweepError(
                    f"cannot sweep {name!r}: the sweepable parameters are {', '.join(SWEEPABLE)}"
                )
        for name, values in zip(self.parameters, self.values):
            if len(set(values)) != len(values):
                raise SweepError(f"the values of {name} repeat")
        if self.zip:
            counts = {len(values) for values in self.values}
            if len(counts) != 1:
                shown = ", ".join(f"{n}: {len(v)}" for n, v in zip(self.parameters, self.values))
                raise SweepError(f"--zip pairs lists of equal length, not {shown}")
        shown = " x ".join(f"{len(v)} {n}" for n, v in zip(self.parameters, self.values))
        check_size("grid_points", self.size, f"a grid of {shown} ({self.size} points)")
        if self.zip and len(set(self.points())) != self.size:
            raise SweepError("--zip: a pair of values repeats")

    @property
    def size(self) -> int:
        """The number of points, from the lists' lengths alone."""
        if self.zip:
            return len(self.values[0]) if self.values else 0
        return math.prod(len(values) for values in self.values)

    @property
    def inner(self) -> str:
        """The parameter each line runs over: the first that leaves the gait alone, or the
        first (all of them gait parameters)."""
        for name in self.parameters:
            if name not in SWEEPABLE_GAIT:
                return name
        return self.parameters[0]

    def points(self):
        """Every point (one value per parameter, in order), in grid order, made as iterated."""
        if self.zip:
            return zip(*self.values)
        return itertools.product(*self.values)

    def chunks(self, size: int = CHUNK_POINTS) -> list[Chunk]:
        """The lines of the grid cut into chunks of at most ``size`` points (a product's made
        without its points: a chunk holds the grid's own value objects); the points of all
        chunks are the grid's, each once."""
        return list(self._chunks(size))

    def _chunks(self, size: int):
        inner = self.parameters.index(self.inner)
        names = [n for i, n in enumerate(self.parameters) if i != inner]
        if self.zip:  # a line is the points that share the other values (at most 10^5)
            lines: dict = {}
            for point in self.points():
                others = tuple((n, point[self.parameters.index(n)]) for n in names)
                lines.setdefault(others, []).append(point[inner])
            lines = lines.items()
        else:  # the product of the others' values in grid order, each with every inner value
            held = [v for i, v in enumerate(self.values) if i != inner]
            lines = (
                (tuple(zip(names, others)), self.values[inner])
                for others in itertools.product(*held)
            )
        for others, values in lines:
            for start in range(0, len(values), size):
                yield Chunk(self.inner, tuple(values[start : start + size]), others)


def result_columns(steady: bool) -> tuple:
    """The columns after the parameters: the one-parameter table's after ``value``."""
    return (STEADY_COLUMNS if steady else COLUMNS)[1:]


def grid_header(layout, grid: Grid, scenario: Scenario, steady: bool) -> tuple:
    """(header, steps, t_end) of a grid's table: with one parameter exactly run_sweep's
    header; with more, ``parameter`` the list of names, ``grid`` the mode, the scenario
    without any of them, and no gait hash when one of them is the gait's.  ``steps`` and
    ``t_end`` are what every row must have (None: they vary over the grid)."""
    from ..dynamics.march import uniform_grid
    from ..dynamics.simulate import SimulationError

    header = table_header(layout, grid.parameters[0], scenario)
    if len(grid.parameters) > 1:
        fixed = {k: v for k, v in header["scenario"].items() if k not in grid.parameters}
        gait_hash = None if set(grid.parameters) & set(SWEEPABLE_GAIT) else header["gait_hash"]
        header = {
            **header,
            "parameter": list(grid.parameters),
            "scenario": fixed,
            "gait_hash": gait_hash,
            "grid": "zip" if grid.zip else "product",
        }
    if len(grid.parameters) > 1:  # the grid itself, so a resume with other values is refused
        header["values"] = {name: list(v) for name, v in zip(grid.parameters, grid.values)}
    if steady:
        from . import steady as sweep_steady

        for name in grid.parameters:
            sweep_steady.check_steady_sweep(name)
        header, steps, t_end = sweep_steady.prepared(header, grid.parameters[0], scenario, layout)
        if "period" in grid.parameters:
            steps, t_end = None, None
        return header, steps, t_end
    steps = uniform_grid(scenario.t_end, scenario.dt, error=SimulationError).steps
    return header, steps, scenario.t_end


def point_hash(header: dict, parameters, point) -> str:
    """SHA-256 (hex) of the header's settings (all but the grid's mode and values) and the
    point's values (repr of each float): the same point of the same settings and parameters
    has the same hash whatever else the grid holds."""
    settings = {key: value for key, value in header.items() if key not in ("grid", "values")}
    values = {name: repr(float(value)) for name, value in zip(parameters, point)}
    text = json.dumps({"header": settings, "point": values}, sort_keys=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


class PointHasher:
    """``point_hash(header, parameters, point)`` for many points: the header's JSON and its
    part of the SHA-256 made once (the text hashed is the same, byte for byte)."""

    def __init__(self, header: dict, parameters):
        settings = {key: value for key, value in header.items() if key not in ("grid", "values")}
        # json.dumps of {"header": .., "point": ..} with sorted keys: "header" comes first
        prefix = '{"header": ' + json.dumps(settings, sort_keys=True) + ', "point": '
        self.start = hashlib.sha256(prefix.encode("utf-8"))
        self.order = sorted(range(len(parameters)), key=lambda i: parameters[i])
        self.names = [json.dumps(parameters[i]) for i in self.order]

    def __call__(self, point) -> str:
        cells = ", ".join(
            f"{name}: {json.dumps(repr(float(point[i])))}"
            for name, i in zip(self.names, self.order)
        )
        digest = self.start.copy()
        digest.update(("{" + cells + "}}").encode("utf-8"))
        return digest.hexdigest()


def plot_grid(grid: Grid, rows: list, path, scenario: Scenario | None = None, steady=False):
    """A heat map of phi_ss and L_ss over the first two parameters (the others, if any, at
    their first value), written atomically; a zip grid is drawn as coloured points."""
    import numpy as np

    from matplotlib.ticker import MaxNLocator

    from ..files import new_figure, save_figure

    first, second = grid.parameters[:2]
    held = {name: grid.values[i][0] for i, name in enumerate(grid.parameters[2:], start=2)}
    chosen = [row for row in rows if all(float(row[n]) == v for n, v in held.items())]
    x_values, y_values = (sorted({float(row[name]) for row in chosen}) for name in (first, second))
    figure, axes = new_figure(1, 2, figsize=(11, 4.5))
    for axis, column, label in (
        (axes[0], "phi_ss", r"$\phi_{ss}$ (rad)"),
        (axes[1], "L_ss", r"$L_{ss}$ (kg m$^2$/s)"),
    ):
        if grid.zip:
            x, y, c = (np.array([float(row[n]) for row in chosen]) for n in (first, second, column))
            image = axis.scatter(x, y, c=c, cmap="viridis", s=30)
        else:
            table = np.full((len(y_values), len(x_values)), np.nan)
            for row in chosen:
                i = y_values.index(float(row[second]))
                table[i, x_values.index(float(row[first]))] = float(row[column])
            image = axis.pcolormesh(x_values, y_values, table, shading="nearest", cmap="viridis")
        figure.colorbar(image, ax=axis, label=label)
        axis.set_xlabel(f"{first} ({parameter_unit(first)})")
        axis.set_ylabel(f"{second} ({parameter_unit(second)})")
        for values, scale, side in (
            (x_values, axis.set_xscale, axis.xaxis),
            (y_values, axis.set_yscale, axis.yaxis),
        ):
            if len(values) > 2 and values[0] > 0 and values[-1] / values[0] > 50:
                scale("log")
            else:
                side.set_major_locator(MaxNLocator(5))
    title = "periodic orbits" if steady else "steady state"
    if scenario is not None and not steady:
        title += f" after {scenario.t_end:g} s"
    if held:
        title += "; " + ", ".join(f"{n} = {v:g}" for n, v in held.items())
    axes[0].set_title(title, fontsize=10)
    figure.tight_layout()
    save_figure(figure, path)
