"""One march for every fixed-step integrator: the grid, the compiled blocks, the samples.

A run takes ``steps`` steps of length dt on the grid t = k dt (k is counted in the state,
so time is never summed) and is sampled every ``output_steps`` steps and at its end.  An
integrator supplies only its step, a CasADi Function ``step(X, p) -> X_next`` with X[0] = k
and p the parameters it leaves open (a sweep's values; possibly none).  From it
:func:`compiled_march` builds a chunk (``output_steps`` steps, a fold) and blocks of 256
and 16 chunks (mapaccum, every chunk's end kept), compiled to C by content, and
:meth:`March.march` walks them: few Python calls, memory bounded by the samples.  The
body's motion about z (simulate) and the free rotation in SO(3) share it; the stick-slip
scheme takes the same grid, with event-guarded steps of its own.  A run that keeps only its
end state (``fold_rest``) also folds the steps after the last whole chunk in one call.  A step
may take a third input ``step(X, p, g)``, a column of numbers per step that every run shares
(a sweep's tabulated gait terms): :meth:`March.march` then asks ``table(first, count)`` for
the columns of the steps first .. first + count - 1 and hands them to every run unrepeated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..store.compile_cache import compiled_once
from ..limits import check_size
from ..errors import CurvedswimError

__all__ = [
    "BLOCKS",
    "March",
    "OnGrid",
    "Samples",
    "TimeGrid",
    "compiled_march",
    "cycle_grid",
    "uniform_grid",
    "whole_steps",
]

BLOCKS = (256, 16)  # samples per call of the compiled blocks (bounded memory, few Python calls)


class GridError(CurvedswimError):
    """Times that make no grid (not finite, not positive, longer steps than the run)."""


@dataclass(frozen=True)
class TimeGrid:
    """steps of length dt (s) from t = 0, a sample every output_steps steps and at the end.
    Made once per run (:func:`uniform_grid`, :func:`cycle_grid`) and handed to the march."""

    steps: int
    dt: float
    output_steps: int

    @property
    def outputs(self) -> int:
        """Whole chunks of output_steps steps (the samples after the initial one, but a last
        partial chunk)."""
        return self.steps // self.output_steps


def _positive_times(error, **times):
    for name, value in times.items():
        if not (isinstance(value, (int, float)) and math.isfinite(value)):
            raise error(f"{name} must be finite, not {value!r}")
        if value <= 0:
            raise error(f"{name} must be positive (s), not {value!r}")


def whole_steps(span: float, dt: float) -> int:
    """The fewest whole steps of at most dt (s) that make ``span`` (s), at least one: the one
    rule every grid uses (a step is then span / whole_steps, never longer than dt)."""
    return max(1, math.ceil(span / dt - 1e-9))


def uniform_grid(
    t_end: float, dt: float, output_dt: float | None = None, error=GridError
) -> TimeGrid:
    """The grid from 0 to t_end with dt shortened to t_end / ceil(t_end / dt) so the run ends
    at t_end exactly, sampled every round(output_dt / dt) steps (default: every step).
    ``error`` is the exception class raised for unusable times."""
    _positive_times(error, t_end=t_end, dt=dt)
    if output_dt is not None:  # nan reached round() and a bare ValueError
        _positive_times(error, output_dt=output_dt)
    if dt > t_end:
        raise error(f"dt ({dt} s) is longer than the whole run t_end ({t_end} s)")
    check_size("steps", t_end / dt, f"t_end / dt = {t_end:g} s / {dt:g} s = {t_end / dt:.3g} steps")
    return _uniform(t_end, dt, output_dt)


def _uniform(t_end: float, dt: float, output_dt: float | None) -> TimeGrid:
    steps = whole_steps(t_end, dt)
    h = t_end / steps
    output_steps = 1 if output_dt is None else max(1, min(steps, round(output_dt / h)))
    return TimeGrid(steps, h, output_steps)


def cycle_grid(
    t_end: float, dt: float, period: float, output_dt: float, error=GridError
) -> TimeGrid:
    """A grid on which every t = k T is a sample when it can be: when t_end is a whole number
    K of periods and output_dt divides the period, a period is made a whole number m of
    steps and of samples, h = T / m with m the smallest multiple of the samples per period
    with T / m <= dt.  Otherwise :func:`uniform_grid`."""
    _positive_times(error, t_end=t_end, dt=dt, period=period, output_dt=output_dt)
    check_size("steps", t_end / dt, f"t_end / dt = {t_end:g} s / {dt:g} s = {t_end / dt:.3g} steps")
    cycles, per_period = t_end / period, period / output_dt
    if (
        round(cycles) >= 1
        and abs(cycles - round(cycles)) < 1e-9 * max(1.0, cycles)
        and round(per_period) >= 1
        and abs(per_period - round(per_period)) < 1e-9 * max(1.0, per_period)
    ):
        outputs = int(round(per_period))
        m = outputs * whole_steps(period, outputs * dt)  # samples per period x steps per sample
        return TimeGrid(int(round(cycles)) * m, period / m, m // outputs)
    return _uniform(t_end, dt, output_dt)


@dataclass(kw_only=True)
class Samples:
    """What every run's samples record besides its state: t (N,) s, the shape (n, N) in the
    layout's order and its variables' names, the gait's period (s), the method, the step dt
    (s), the steps taken and the steps between samples, the settings and the warnings."""

    t: np.ndarray
    shape: np.ndarray
    names: tuple
    period: float
    method: str
    dt: float
    steps: int
    output_steps: int
    settings: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)  # about the settings (a coarse step), as sentences


class OnGrid:
    """An integrator on one TimeGrid (its ``grid`` field): its steps, dt (s) and output_steps,
    read from the grid."""

    @property
    def steps(self) -> int:
        return self.grid.steps

    @property
    def dt(self) -> float:
        return self.grid.dt

    @property
    def output_steps(self) -> int:
        return self.grid.output_steps


@dataclass
class March(OnGrid):
    """The compiled ``step``, ``chunk``, ``block256`` and ``block16`` of one integrator on one
    grid."""

    functions: dict
    grid: TimeGrid

    @property
    def parameters(self) -> int:
        """The length of p."""
        return self.functions["step"].size1_in(1)

    @property
    def tabulated(self) -> bool:
        """True when the step takes a third input, one shared column per step."""
        return self.functions["step"].n_in() == 3

    def march(
        self,
        states: np.ndarray,
        parameters: np.ndarray | None = None,
        workers: int = 1,
        progress=None,
        table=None,
    ) -> np.ndarray:
        """Integrate N runs from t = 0 to the grid's end.

        Parameters
        ----------
        states : array (size of X, N)
            The initial states, X[0] = k = 0.
        parameters : array (len p, N), optional
            Each run's parameters (none by default).
        workers : int
            Threads the N runs are spread over.
        progress : callable, optional
            Called with the number of steps done since the last call.
        table : callable, optional
            ``table(first, count)``: the shared columns (array (rows, count)) of the steps
            first .. first + count - 1, for a step with a third input (:attr:`tabulated`).

        Returns
        -------
        array (samples, size of X, N)
            The state every ``output_steps`` steps, and at the end.
        """
        states = np.asarray(states, dtype=float)
        size, runs = states.shape
        parameters = ca.DM(np.zeros((0, runs)) if parameters is None else parameters)
        threads = max(1, min(workers, runs))
        if runs == 1:
            functions = self.functions
        elif self.tabulated:  # input 2, the table, is the same for every run
            functions = {
                name: _shared_table_map(function, runs, threads)
                for name, function in self.functions.items()
            }
        else:
            functions = {
                name: function.map(runs, "thread", threads)
                for name, function in self.functions.items()
            }

        def call(name, state, first, count):
            arguments = [state, parameters]
            if self.tabulated:
                arguments.append(table(first, count))
            return np.asarray(functions[name](*arguments))

        samples = [states]
        outputs, output_steps = self.grid.outputs, self.output_steps
        for name, block in [*((f"block{block}", block) for block in BLOCKS), ("chunk", 1)]:
            while outputs - (len(samples) - 1) >= block:
                first = (len(samples) - 1) * output_steps
                ends = call(name, samples[-1], first, block * output_steps).reshape(
                    size, runs, block
                )
                samples.extend(ends.transpose(2, 0, 1))
                if progress:
                    progress(block * output_steps)
        state = samples[-1]
        done = outputs * output_steps
        remaining = self.steps - done
        if remaining and "rest" in functions:  # the last steps as one compiled fold
            state = call("rest", state, done, remaining).reshape(size, runs)
        for index in range(remaining if "rest" not in functions else 0):  # or step by step
            state = call("step", state, done + index, 1).reshape(size, runs)
        if remaining:
            samples.append(state)
            if progress:
                progress(remaining)
        return np.array(samples)


_SHARED_MAPS: dict = {}  # (id of the function, runs, threads) -> (the function, its map)


def _shared_table_map(function: ca.Function, runs: int, threads: int) -> ca.Function:
    """``function`` (X, p, g) mapped over ``runs`` columns of X and p on ``threads`` threads,
    with one g for all of them (repeated inside, a copy per run, not per Python call); kept,
    as building it costs tens of ms (a sweep's batches and repeated sweeps reuse it)."""
    key = (id(function), runs, threads)
    if key not in _SHARED_MAPS:
        if len(_SHARED_MAPS) >= 64:
            _SHARED_MAPS.pop(next(iter(_SHARED_MAPS)))
        _SHARED_MAPS[key] = (function, _build_shared_map(function, runs, threads))
    return _SHARED_MAPS[key][1]


def _build_shared_map(function: ca.Function, runs: int, threads: int) -> ca.Function:
    X, p = (ca.MX.sym(name, function.size1_in(i), runs) for i, name in enumerate("Xp"))
    g = ca.MX.sym("g", function.sparsity_in(2))
    mapped = function.map(runs, "thread", threads)
    return ca.Function(
        f"{function.name()}_shared", [X, p, g], [mapped(X, p, ca.repmat(g, 1, runs))]
    )


def compiled_march(
    name: str, step: ca.Function, grid: TimeGrid, compile: bool = True, fold_rest: bool = False
) -> March:
    """The march of ``step`` (X, p) -> X_next on ``grid``, compiled to C (cached by the step's
    content and the grid's chunk length) unless ``compile`` is False.  ``fold_rest``: the
    steps after the last whole chunk are one compiled fold ``rest`` (a long chunk's remainder;
    the same steps, the same arithmetic) rather than Python calls of ``step``."""
    output_steps = grid.output_steps
    rest = grid.steps - grid.outputs * output_steps if fold_rest else 0
    # only the blocks the run can use: a block of 256 chunks of a whole period each costs
    # seconds to build for a run of three periods
    sizes = [size for size in BLOCKS if size <= grid.outputs]

    tabulated = step.n_in() == 3

    def build():
        X, p = ca.MX.sym("X", step.size1_in(0)), ca.MX.sym("p", step.size1_in(1))

        def shared(count):  # the tabulated step's columns for ``count`` steps, or nothing
            return [ca.MX.sym("g", step.size1_in(2), count)] if tabulated else []

        def folded(name, count):  # ``count`` steps, the end kept
            g = shared(count)
            return ca.Function(name, [X, p, *g], [step.fold(count)(X, p, *g)])

        def accumulated(name, function, count):  # ``count`` chunks, every chunk's end kept
            g = shared(count * output_steps)
            return ca.Function(
                name, [X, p, *g], [function.mapaccum(count)(X, ca.repmat(p, 1, count), *g)]
            )

        chunk = folded("chunk", output_steps)
        blocks = [accumulated(f"block{size}", chunk, size) for size in sizes]
        last = [folded("rest", rest)] if rest else []
        return [step, chunk, *blocks, *last]

    key = f"{step.serialize()}|{output_steps}|{sizes}" + (f"|rest{rest}" if rest else "")
    return March(compiled_once(name, key, build, compile), grid)
