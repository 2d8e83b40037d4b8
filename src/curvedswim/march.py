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
end state (``fold_rest``) also folds the steps after the last whole chunk in one call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .compile_cache import compiled_once
from .limits import check_size

__all__ = ["BLOCKS", "Grid", "March", "Samples", "compiled_march", "cycle_grid", "uniform_grid"]

BLOCKS = (256, 16)  # samples per call of the compiled blocks (bounded memory, few Python calls)


class GridError(ValueError):
    """Times that make no grid (not finite, not positive, longer steps than the run)."""


@dataclass(frozen=True)
class Grid:
    """steps of length dt (s) from t = 0, a sample every output_steps steps and at the end."""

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


def uniform_grid(t_end: float, dt: float, output_dt: float | None = None, error=GridError) -> Grid:
    """The grid from 0 to t_end with dt shortened to t_end / ceil(t_end / dt) so the run ends
    at t_end exactly, sampled every round(output_dt / dt) steps (default: every step).
    ``error`` is the exception class raised for unusable times."""
    _positive_times(error, t_end=t_end, dt=dt)
    if dt > t_end:
        raise error(f"dt ({dt} s) is longer than the whole run t_end ({t_end} s)")
    check_size("steps", t_end / dt, f"t_end / dt = {t_end:g} s / {dt:g} s = {t_end / dt:.3g} steps")
    steps = max(1, math.ceil(t_end / dt - 1e-9))
    dt = t_end / steps
    output_steps = 1 if output_dt is None else max(1, min(steps, round(output_dt / dt)))
    return Grid(steps, dt, output_steps)


def cycle_grid(t_end: float, dt: float, period: float, output_dt: float, error=GridError) -> Grid:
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
        m = outputs * max(1, math.ceil(period / (outputs * dt) - 1e-9))
        return Grid(int(round(cycles)) * m, period / m, m // outputs)
    steps = max(1, math.ceil(t_end / dt - 1e-9))
    h = t_end / steps
    return Grid(steps, h, max(1, min(steps, round(output_dt / h))))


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


@dataclass
class March:
    """The compiled ``step``, ``chunk``, ``block256`` and ``block16`` of one integrator on one
    grid."""

    functions: dict
    grid: Grid

    @property
    def steps(self) -> int:
        return self.grid.steps

    @property
    def dt(self) -> float:
        return self.grid.dt

    @property
    def output_steps(self) -> int:
        return self.grid.output_steps

    @property
    def parameters(self) -> int:
        """The length of p."""
        return self.functions["step"].size1_in(1)

    def march(
        self,
        states: np.ndarray,
        parameters: np.ndarray | None = None,
        workers: int = 1,
        progress=None,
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

        Returns
        -------
        array (samples, size of X, N)
            The state every ``output_steps`` steps, and at the end.
        """
        states = np.asarray(states, dtype=float)
        size, runs = states.shape
        parameters = ca.DM(np.zeros((0, runs)) if parameters is None else parameters)
        functions = (
            self.functions
            if runs == 1
            else {
                name: function.map(runs, "thread", max(1, min(workers, runs)))
                for name, function in self.functions.items()
            }
        )
        samples = [states]
        outputs = self.grid.outputs
        for name, block in [*((f"block{block}", block) for block in BLOCKS), ("chunk", 1)]:
            while outputs - (len(samples) - 1) >= block:
                ends = np.asarray(functions[name](samples[-1], parameters)).reshape(
                    size, runs, block
                )
                samples.extend(ends.transpose(2, 0, 1))
                if progress:
                    progress(block * self.output_steps)
        state = samples[-1]
        remaining = self.steps - outputs * self.output_steps
        if remaining and "rest" in functions:  # the last steps as one compiled fold
            state = np.asarray(functions["rest"](state, parameters)).reshape(size, runs)
        for _ in range(remaining if "rest" not in functions else 0):  # or step by step
            state = np.asarray(functions["step"](state, parameters)).reshape(size, runs)
        if remaining:
            samples.append(state)
            if progress:
                progress(remaining)
        return np.array(samples)


def compiled_march(
    name: str, step: ca.Function, grid: Grid, compile: bool = True, fold_rest: bool = False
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

    def build():
        X, p = ca.MX.sym("X", step.size1_in(0)), ca.MX.sym("p", step.size1_in(1))
        chunk = ca.Function("chunk", [X, p], [step.fold(output_steps)(X, p)])
        blocks = [
            ca.Function(f"block{size}", [X, p], [chunk.mapaccum(size)(X, ca.repmat(p, 1, size))])
            for size in sizes
        ]
        folded = [ca.Function("rest", [X, p], [step.fold(rest)(X, p)])] if rest else []
        return [step, chunk, *blocks, *folded]

    key = f"{step.serialize()}|{output_steps}|{sizes}" + (f"|rest{rest}" if rest else "")
    return March(compiled_once(name, key, build, compile), grid)
