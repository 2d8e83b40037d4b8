"""Servo commands of a gait: what the motors are sent.

:func:`servo_commands` samples a gait at the servo rate, maps every shape value to the command
the layout declares for its motor (command = command_offset + command_per_rad * s, the keys of
``[shape.NAME]`` in docs/layouts.md) and checks what is sent against the motor's limits: the
servo's range in commands, the layout's shape box, and the speed and acceleration of the sampled
path (finite differences at the servo rate) against v_max and a_max.  The result,
:class:`ServoCommands`, writes the CSV that ``--gait file:PATH`` replays
(:meth:`~ServoCommands.to_csv`, read by :mod:`curvedswim.gaits.files`) and gives the shape
path recovered from the commands as a periodic gait for re-simulation
(:meth:`~ServoCommands.shape_gait`).

The file is one loop of uniform servo ticks (docs/gaits.md, "Servo commands"):

>>> from curvedswim import load_layout
>>> from curvedswim.gaits import paper_gait
>>> layout = load_layout("paper2022")
>>> commands = servo_commands(paper_gait(layout), layout, rate=200.0)
>>> commands.commands.shape, commands.columns
((2, 2146), ('t', 'theta_h_command', 'theta_v_command'))
"""

from __future__ import annotations

import math
import numbers
import sys
import warnings
from dataclasses import dataclass

import numpy as np

from ..checks import real_number
from ..gaits.base import LIMIT_TOLERANCE, Gait
from ..gaits.sampled import COMMAND_SUFFIX, MINIMUM_SAMPLES, Sampled, command_tolerance
from ..model.layout_schema import Layout
from ..limits import limit as size_limit
from ..errors import CurvedswimError

__all__ = [
    "CommandError",
    "CommandWarning",
    "MAX_TICKS",
    "MOTOR_TOLERANCE",
    "ServoCommands",
    "replayed",
    "servo_commands",
]

# Relative slack of the v_max / a_max checks: the forward difference of the commands over a tick
# is the mean speed over it, and the centred second difference is s_ddot at some time of the
# two ticks (mean value theorem for divided differences), so a path within the limits gives
# differences within them up to rounding, which the checks add on top (a few ulps of the largest
# command times rate, or rate^2).  An optimal gait meets its bounds only to IPOPT's relaxation
# (bound_relax_factor = 1e-8 of the bound), which 1e-6 covers a hundred times over; a real
# excess of 1e-6 of the limit is far below any motor's tolerance.
MOTOR_TOLERANCE = 1e-6
WHOLE_TICKS = 1e-6  # ticks: how far cycles * T * rate may be from a whole number (no stretch)
MAX_TICKS = 2_000_000  # samples per motor: 128 MB of commands for 8 motors, a CSV of ~300 MB
EPSILON = sys.float_info.epsilon


class CommandError(CurvedswimError):
    """Servo commands that cannot be made or sent; the message names the motor, the time and
    the value."""


class CommandWarning(UserWarning):
    """The servo ticks do not fit the gait's period exactly, so the loop is stretched."""


@dataclass(frozen=True, eq=False)
class ServoCommands:
    """One loop of servo commands: uniform ticks of a gait at the servo rate.

    times: (N,) s, t_k = k / rate, k = 0, ..., N - 1 (the tick at the loop's end, N / rate, is
    the first again and is not repeated); commands: (n, N), per motor in the layout's order, in
    the units the layout declares (command_offset + command_per_rad * s); names: the shape
    variables (the motors), in that order; rate: Hz; layout: the Layout of the command map;
    gait_period: the gait's period T (s); cycles: the gait's periods in the loop; stretch: the
    loop's duration N / rate over cycles * T (1 when cycles * T is a whole number of ticks);
    max_speed, max_acceleration: (n,), the largest |finite difference| of each motor's path over
    the loop, in shape units (rad/s, rad/s^2, like v_max and a_max; times |command_per_rad| for
    commands/s and commands/s^2).
    """

    times: np.ndarray
    commands: np.ndarray
    names: tuple
    rate: float
    layout: Layout
    gait_period: float
    cycles: int
    stretch: float
    max_speed: np.ndarray
    max_acceleration: np.ndarray

    @property
    def period(self) -> float:
        """The loop's duration N / rate (s): what the motors play before repeating."""
        return self.times.size / self.rate

    @property
    def columns(self) -> tuple:
        """The CSV's columns: ``t`` and ``NAME_command`` per motor, in the layout's order."""
        return ("t",) + tuple(name + COMMAND_SUFFIX for name in self.names)

    @property
    def shape(self) -> np.ndarray:
        """(n, N): the shape values the commands stand for (``ShapeVariable.shape_of``, rad)."""
        return np.array(
            [variable.shape_of(row) for variable, row in zip(self.layout.shape, self.commands)]
        )

    def shape_gait(self) -> Sampled:
        """The shape path recovered from the commands as a periodic gait for re-simulation: the
        periodic cubic spline through the ticks (:class:`~curvedswim.gaits.Sampled`), period the
        loop's duration; the gait ``--gait file:PATH`` reads back from :meth:`to_csv`'s file
        (the same content_hash)."""
        return Sampled(self.names, self.times, self.shape)

    def to_csv(self, path) -> None:
        """Write the loop as a CSV, atomically: a comment line saying what it is, the header
        ``t,NAME_command,...`` and one row per tick (t in s, the commands in the layout's
        units), every number as the shortest text that reads back exactly."""
        from ..files import write_atomic

        name = self.layout.name.encode("unicode_escape").decode("ascii")  # one line, always
        lines = [
            f"# servo commands of layout {name} at {self.rate:g} Hz: {self.cycles} cycle(s) of "
            f"the {self.gait_period:.10g} s gait in {self.times.size} ticks (a loop of "
            f"{self.period:.10g} s); command = command_offset + command_per_rad * s",
            ",".join(self.columns),
        ]
        rows = np.vstack([self.times, self.commands]).T.tolist()
        lines += [",".join(map(repr, row)) for row in rows]
        write_atomic(path, "\n".join(lines) + "\n")

    def describe(self) -> str:
        """A few lines: the loop, and per motor its command range and largest speed and
        acceleration against v_max and a_max."""
        lines = [
            f"{self.times.size} ticks at {self.rate:g} Hz: {self.cycles} cycle(s) of the "
            f"{self.gait_period:.6g} s gait, a loop of {self.period:.6g} s"
            + (f" (its duration times {self.stretch:.9g})" if self.stretch != 1.0 else "")
        ]
        for j, variable in enumerate(self.layout.shape):
            scale = abs(variable.command_per_rad)
            lines.append(
                f"  {variable.name}: commands {self.commands[j].min():.6g} to "
                f"{self.commands[j].max():.6g}; speed {self.max_speed[j]:.6g}/s "
                f"({self.max_speed[j] * scale:.6g} commands/s, v_max {variable.v_max:g}), "
                f"acceleration {self.max_acceleration[j]:.6g}/s^2 "
                f"({self.max_acceleration[j] * scale:.6g} commands/s^2, a_max {variable.a_max:g})"
            )
        return "\n".join(lines)


def servo_commands(gait, layout: Layout, rate: float, cycles: int = 1) -> ServoCommands:
    """The servo commands of ``gait`` for the motors of ``layout`` at ``rate``, checked.

    Parameters
    ----------
    gait : Gait or OptimalGait
        A periodic gait of the layout's shape variables, in their order; an
        :class:`~curvedswim.optimal.OptimalGait` is sampled on its exact piecewise-quadratic
        path (whose speed and acceleration are the optimiser's), not on the spline of
        ``OptimalGait.gait()``, which rounds its corners and can overshoot a_max.
    layout : Layout
        The command map and the limits: per shape variable command_per_rad, command_offset,
        command_min, command_max, v_max (per s), a_max (per s^2), min and max.
    rate : float
        The servo rate (Hz, positive): one command per motor every 1 / rate s.
    cycles : int
        The gait's periods in the loop (positive).

    Returns
    -------
    ServoCommands
        times (N,) s, t_k = k / rate for k = 0, ..., N - 1 with N = cycles * T * rate ticks;
        commands (n, N) in the layout's units; max_speed, max_acceleration (n,).

    The loop is N uniform ticks, so that a servo that repeats it plays the gait seamlessly.
    When cycles * T * rate is not a whole number (to 1e-6 of a tick), N is the nearest whole
    number and the ticks sample the gait at t = k * cycles * T / N: the same path, played in a
    loop of N / rate s instead of cycles * T (a stretch of at most half a tick per loop), and a
    :class:`CommandWarning` says so; choose the rate or ``cycles`` to avoid it.

    Checked on the ticks (what is sent), every problem of every motor in one
    :class:`CommandError` naming the motor, the time and the value: each command within
    [command_min, command_max] where given (to :func:`command_tolerance`); the shape within the
    layout's box (to LIMIT_TOLERANCE = 1e-9 rad); the speed (c_{k+1} - c_k) * rate and the
    acceleration (c_{k+1} - 2 c_k + c_{k-1}) * rate^2 of each motor, over the whole loop with
    its wrap, divided by |command_per_rad|, within v_max and a_max where given (to a relative
    MOTOR_TOLERANCE = 1e-6 plus the rounding of the differences).
    """
    if not isinstance(layout, Layout):
        raise CommandError(f"layout must be a Layout (from load_layout), not {layout!r}")
    names = tuple(variable.name for variable in layout.shape)
    path, period, gait_names = _path_of(gait)
    if gait_names != names:
        raise CommandError(
            f"the gait's shape variables ({', '.join(gait_names)}) are not the layout "
            f"{layout.name}'s ({', '.join(names)}, in this order)"
        )
    rate = real_number(rate, "rate (Hz)", CommandError, positive=True)
    if isinstance(cycles, bool) or not isinstance(cycles, numbers.Integral) or cycles < 1:
        raise CommandError(f"cycles must be a positive integer, not {cycles!r}")
    cycles = int(cycles)
    exact = cycles * period * rate
    if exact > MAX_TICKS:
        raise CommandError(
            f"{cycles} cycle(s) of {period:g} s at {rate:g} Hz are {exact:.4g} ticks; at most "
            f"{MAX_TICKS} are written: lower the rate or the cycles"
        )
    readable = size_limit("gait_samples")  # what --gait file: (and the replay) reads back
    if exact > readable:
        raise CommandError(
            f"{cycles} cycle(s) of {period:g} s at {rate:g} Hz are {exact:.4g} ticks; a sampled "
            f"gait (the replay, --gait file:) takes at most {readable:.6g}: lower the rate or "
            "the cycles, or set CURVEDSWIM_MAX_GAIT_SAMPLES to allow more"
        )
    count = round(exact)
    if count < MINIMUM_SAMPLES:
        raise CommandError(
            f"{cycles} cycle(s) of {period:g} s at {rate:g} Hz are {exact:.4g} ticks; the "
            f"replayed spline needs at least {MINIMUM_SAMPLES}: raise the rate"
        )
    ticks = np.arange(count)
    times = ticks / rate
    if abs(exact - count) <= WHOLE_TICKS:
        stretch, sample_times = 1.0, times
    else:
        stretch = count / exact
        sample_times = ticks * (cycles * period / count)
        warnings.warn(
            f"{cycles} cycle(s) of the {period:.10g} s gait are {exact:.6f} ticks at {rate:g} Hz, "
            f"not a whole number: the {count} ticks play the same path in a loop of "
            f"{count / rate:.10g} s (its duration times {stretch:.9g}); choose a rate or cycles "
            "that make cycles * period * rate whole to avoid it",
            CommandWarning,
            stacklevel=2,
        )
    shape = path(sample_times)
    commands = np.array([variable.command(row) for variable, row in zip(layout.shape, shape)])
    speed, acceleration = _differences(commands, rate, layout)
    problems = _limit_problems(layout, times, shape, commands, speed, acceleration, rate)
    if problems:
        raise CommandError(
            f"the servo commands at {rate:g} Hz break the limits of layout {layout.name}: "
            + "; ".join(problems)
        )
    return ServoCommands(
        times=times,
        commands=commands,
        names=names,
        rate=rate,
        layout=layout,
        gait_period=period,
        cycles=cycles,
        stretch=stretch,
        max_speed=np.abs(speed).max(axis=1),
        max_acceleration=np.abs(acceleration).max(axis=1),
    )


def _path_of(gait):
    """(t (N,) -> s (n, N), the period (s), the names) of a Gait or an OptimalGait, refused
    unless the path closes after its period (a servo loop would jump where it does not)."""
    if isinstance(gait, Gait):
        if gait.symbolic:
            raise CommandError("the gait has CasADi symbols among its parameters; give numbers")
        period = float(gait.period)
        start, end = gait(0.0)[0], gait(period)[0]
        path = lambda t: gait(t)[0]  # noqa: E731
    elif all(hasattr(gait, key) for key in ("s", "s_dot", "s_ddot", "period", "names")):
        period = float(gait.period)
        start, end = np.asarray(gait.s)[:, 0], np.asarray(gait.s)[:, -1]
        path = _quadratic_path(gait)
    else:
        raise CommandError(f"gait must be a Gait or an OptimalGait, not {gait!r}")
    gap = np.abs(end - start)
    if np.max(gap) > LIMIT_TOLERANCE:
        j = int(np.argmax(gap))
        raise CommandError(
            f"the gait does not return to its start after its period {period:g} s "
            f"({gait.names[j]}: {start[j]:.6g} at t = 0, {end[j]:.6g} at t = {period:g} s), so a "
            "servo loop of it would jump; give a periodic gait"
        )
    return path, period, tuple(gait.names)


def _quadratic_path(best):
    """t -> s (n, N) on the exact piecewise-quadratic path of an OptimalGait: nodes s, s_dot
    (n, M + 1) at t_k = k T / M, s_ddot (n, M) constant on each interval."""
    s, s_dot, s_ddot = (
        np.asarray(getattr(best, key), dtype=float) for key in ("s", "s_dot", "s_ddot")
    )
    intervals, period = s_ddot.shape[1], float(best.period)
    h = period / intervals

    def path(t):
        tau = np.mod(t, period)
        index = np.clip(np.floor(tau / h).astype(int), 0, intervals - 1)
        d = tau - index * h
        return s[:, index] + d * s_dot[:, index] + d**2 / 2 * s_ddot[:, index]

    return path


def _differences(commands, rate, layout) -> tuple:
    """(speed, acceleration) (n, N): the forward and centred second differences of the
    commands over the loop (wrapping), in shape units per s and per s^2."""
    scale = np.array([abs(variable.command_per_rad) for variable in layout.shape])[:, None]
    following = np.roll(commands, -1, axis=1)
    speed = (following - commands) * rate / scale
    acceleration = (following - 2.0 * commands + np.roll(commands, 1, axis=1)) * rate**2 / scale
    return speed, acceleration


def _limit_problems(layout, times, shape, commands, speed, acceleration, rate) -> list:
    """One sentence per motor and limit broken, at its worst tick."""
    problems = []
    for j, variable in enumerate(layout.shape):
        name, row = variable.name, commands[j]
        excess = np.maximum(variable.min - shape[j], shape[j] - variable.max)
        k = int(np.argmax(excess))
        if excess[k] > LIMIT_TOLERANCE:
            below = shape[j, k] < variable.min
            problems.append(
                f"motor {name}: {name} = {shape[j, k]:.6g} at t = {times[k]:.6g} s is "
                + (
                    f"below its minimum {variable.min:g}"
                    if below
                    else f"above its maximum {variable.max:g}"
                )
                + " (the layout's box)"
            )
        tolerance = command_tolerance(variable, row)
        for key, bound, sign in (
            ("command_min", variable.command_min, -1.0),
            ("command_max", variable.command_max, 1.0),
        ):
            if bound is None:
                continue
            beyond = sign * (row - bound)
            k = int(np.argmax(beyond))
            if beyond[k] > tolerance:
                problems.append(
                    f"motor {name}: command {row[k]:.6g} at t = {times[k]:.6g} s ({name} = "
                    f"{shape[j, k]:.6g}) is {'below' if sign < 0 else 'above'} the servo's "
                    f"{key} = {bound:g}"
                )
        # the rounding of the differences: a few ulps of the largest command, times rate^order
        size = float(np.max(np.abs(row))) / abs(variable.command_per_rad)
        for what, values, key, limit, order in (
            ("speed", speed[j], "v_max", variable.v_max, 1),
            ("acceleration", acceleration[j], "a_max", variable.a_max, 2),
        ):
            if not math.isfinite(limit):
                continue
            k = int(np.argmax(np.abs(values)))
            worst, unit = abs(values[k]), "/s" if order == 1 else "/s^2"
            if worst > limit * (1.0 + MOTOR_TOLERANCE) + 4.0 * order * EPSILON * size * rate**order:
                when = (
                    f"from t = {times[k]:.6g} s to {times[k] + 1.0 / rate:.6g} s"
                    if order == 1
                    else f"at t = {times[k]:.6g} s"
                )
                problems.append(
                    f"motor {name}: the sampled {what} {worst:.6g}{unit} "
                    f"({worst * abs(variable.command_per_rad):.6g} commands{unit}) {when} is "
                    f"above {key} = {limit:g}{unit}"
                )
    return problems


def replayed(swimmer, commands: ServoCommands, result) -> dict:
    """The shape recovered from the commands, re-simulated, beside the optimum it came from:
    for a body turning about z the force-free displacement per cycle (rad) against
    ``result.displacement``; for a free (so3) body the rotation vector reached (rad) against
    ``result.target_rotation``.  Returns {"replayed": {...}} with the numbers and their gap."""
    gait = commands.shape_gait()
    steps = max(2000, 8 * commands.times.size)  # RK4 steps per loop: well below the ticks
    if hasattr(result, "target_rotation"):  # a reorientation of a free body
        from .so3 import rotation_vector, simulate_so3

        run = simulate_so3(swimmer.numeric, gait, gait.period, gait.period / steps)
        reached = rotation_vector(run.R[-1] @ run.R[0].T)
        target = np.asarray(result.target_rotation, dtype=float)
        return {
            "replayed": {
                "rotation": [float(value) for value in reached],
                "target_rotation": [float(value) for value in target],
                "mismatch": float(np.linalg.norm(reached - target)),
            }
        }
    from .environment import Environment
    from .simulate import simulate

    run = simulate(
        swimmer.numeric,
        gait,
        Environment(),
        gait.period,
        gait.period / steps,
        "rk4",
        output_dt=gait.period,
        compile=False,
    )  # fmt: skip; one run of a gait of its own: the virtual machine, not a compiler
    displacement = float(run.phi[-1] - run.phi[0])
    return {
        "replayed": {
            "displacement_per_cycle": displacement,
            "optimum": float(result.displacement),
            "relative_gap": abs(displacement - result.displacement)
            / max(abs(result.displacement), 1e-300),
        }
    }
