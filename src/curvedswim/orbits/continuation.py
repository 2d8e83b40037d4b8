"""Following a periodic orbit along a parameter: continuation of steady states.

:func:`steady_curve` solves the periodic orbit (:mod:`curvedswim.orbits.steady`) at each value of
one of the scenario's numbers in turn, each solve started from a secant predictor through
the last two orbits, so that it follows one branch.  With smooth laws the period map is
built once, the parameter an input of one (compiled) CasADi function; with a sharp law
(the friction law's ``sharp``: stick-slip) each value builds its own event-located map.
Along the way it flags

* ``fold``: det(dP - 1) changes sign between two values, so a real Floquet multiplier
  crossed +1 (the branch turns back, or two orbits meet), or the branch ends with a real
  multiplier near +1 (the orbit meets an unstable one and both vanish);
* ``stability``: the largest Floquet modulus crosses 1 (the orbit stops or starts
  attracting);
* ``jump``: the orbit found is far from the predictor, further than the last step moved
  it (the solve left the branch for another orbit);
* ``failed``: no orbit at a value (the reason is kept; the next value starts afresh).

>>> from curvedswim import Scenario, Swimmer
>>> curve = steady_curve(Swimmer.from_layout("paper2022"), Scenario(), "tau_c",
...                      [1e-3, 2e-3, 3e-3], compile=False)
>>> [round(float(value), 4) for value in curve.phi_ss], curve.notes
([-0.0292, -0.0556, -0.0766], [])
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..dynamics.environment import environment_parameters
from ..dynamics.schemes import fixed_step_method
from ..paper import SWEEPABLE_GAIT
from .period_map import period_map, steps_per_period
from .steady import SteadyStateError, has_well, solve_orbit, turning_model
from ..errors import CurvedswimError

__all__ = [
    "CONTINUABLE",  # noqa: F822 (live, from the module's __getattr__)
    "ContinuationError",
    "continuable",
    "SteadyCurve",
    "SteadyGrid",
    "steady_curve",
    "steady_map",
]


def continuable() -> tuple:
    """The scenario's numbers an orbit can be followed along.

    ``CONTINUABLE`` reads it afresh at each use.

    Returns
    -------
    tuple of str
        The sweepable parameters of the registered friction and gravity laws (a law
        registered later too), then the sinusoid's (phi0 and L0 only pick the start).
    """
    laws = tuple(name for name, p in environment_parameters().items() if p.sweepable)
    return laws + SWEEPABLE_GAIT


def __getattr__(name):
    if name == "CONTINUABLE":  # live: the laws registered so far
        return continuable()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


SEGMENT = 16  # values: the shortest segment of a curve worth a thread of its own
FOLD_NEAR = 0.02  # a branch that ends with a real multiplier this close to +1 ends in a fold
JUMP_FACTOR = 10.0  # a correction this many times the last step's move is a jump off the branch
JUMP_FLOOR = 1e-6  # rad: corrections below this are never jumps (the predictor's own error)


class ContinuationError(CurvedswimError):
    """A parameter an orbit cannot be followed along, or values that cannot be used."""


@dataclass
class SteadyCurve:
    """The orbits along ``parameter`` at ``values`` (arrays of shape (N,), NaN where no orbit
    was found): phi_ss (rad), L_ss (kg m^2/s), drift (rad per cycle; NaN in a well),
    floquet_max, residual (rad), iterations; ``notes`` lists (value, kind, sentence) with
    kind fold, stability, jump or failed; ``orbits`` the PeriodicOrbit of each value (None
    where it failed); solve_s the wall time of the whole curve.
    """

    parameter: str
    values: np.ndarray
    orbits: list
    notes: list = field(default_factory=list)
    solve_s: float = 0.0

    def _column(self, read) -> np.ndarray:
        return np.array([math.nan if orbit is None else read(orbit) for orbit in self.orbits])

    @property
    def phi_ss(self) -> np.ndarray:
        """The plateau phi_ss of each orbit (rad), shape (N,); NaN where none was found."""
        return self._column(lambda orbit: orbit.phi_ss)

    @property
    def L_ss(self) -> np.ndarray:
        """The angular momentum L_ss of each orbit (kg m^2/s), shape (N,); NaN where none."""
        return self._column(lambda orbit: orbit.L_ss)

    @property
    def drift(self) -> np.ndarray:
        """The drift of phi per cycle (rad), shape (N,); NaN in a well or where none."""
        return self._column(
            lambda orbit: math.nan if orbit.drift_per_cycle is None else orbit.drift_per_cycle
        )

    @property
    def floquet_max(self) -> np.ndarray:
        """The largest Floquet modulus of each orbit, shape (N,); NaN where none."""
        return self._column(lambda orbit: orbit.floquet_max)

    @property
    def residual(self) -> np.ndarray:
        """The solve's residual of each orbit (rad), shape (N,); NaN where none."""
        return self._column(lambda orbit: orbit.residual)

    @property
    def iterations(self) -> np.ndarray:
        """The Newton iterations of each orbit's solve, shape (N,); NaN where none."""
        return self._column(lambda orbit: orbit.iterations)

    @property
    def stable(self) -> np.ndarray:
        """Whether each orbit attracts, shape (N,) of bool (False where none was found)."""
        return np.array([orbit is not None and orbit.stable for orbit in self.orbits])

    def notes_of(self, kind: str) -> list:
        """The values flagged with one kind of note.

        Parameters
        ----------
        kind : str
            ``fold``, ``stability``, ``jump`` or ``failed``.

        Returns
        -------
        list of float
            The parameter's values (in its unit) at which that kind was noted, in order.
        """
        return [value for value, flagged, _ in self.notes if flagged == kind]


def _symbolic_map(numeric, scenario, names: tuple, periods, compile: bool):
    """One period map with the parameters ``names`` as its input p, in that order (smooth
    laws); ``periods``: every period (s) it will be used for.
    """
    layout = numeric.layout
    symbols = {name: ca.SX.sym(name) for name in names}
    environment = scenario.build_environment(numeric, symbols)
    period = symbols["period"] if "period" in symbols else float(periods[0])
    steps = steps_per_period(max(periods), scenario.dt)  # dt = T / steps <= scenario.dt
    return period_map(
        numeric,
        lambda t: scenario.gait_casadi(layout, t, symbols),
        environment,
        period,
        scenario.dt,
        _method(scenario),
        ca.vertcat(*symbols.values()),
        compile,
        steps,
    )


def _method(scenario) -> str:
    return fixed_step_method(scenario.method)


def _check_parameter(parameter: str, scenario):
    names = continuable()
    if parameter not in names:
        raise ContinuationError(
            f"cannot follow an orbit along {parameter!r}: the parameters are {', '.join(names)}"
        )
    scenario.check_gait_parameters((parameter,), ContinuationError, "followed")


def _checked_values(values) -> np.ndarray:
    values = np.asarray([float(value) for value in values])
    if not values.size or not np.all(np.isfinite(values)):
        raise ContinuationError("a curve needs finite values")
    return values


def _runs(numeric, scenario, changes: list) -> tuple[list, list]:
    """The gait and environment of each scenario change ({name: value}), checked."""
    gaits, environments, fixed_gait = [], [], None
    for change in changes:
        run = scenario.replace(**change)
        try:
            if fixed_gait is None or set(change) & set(SWEEPABLE_GAIT):
                fixed_gait = run.build_gait(numeric.layout)  # the same gait unless it changes
            gaits.append(fixed_gait)
            environments.append(run.build_environment(numeric))
        except ValueError as problem:
            shown = ", ".join(f"{name} = {value:g}" for name, value in change.items())
            raise type(problem)(f"{shown}: {problem}") from None
    return gaits, environments


def steady_curve(
    swimmer,
    scenario,
    parameter: str,
    values,
    *,
    compile: bool = True,
    progress: bool = False,
    threads: int = 1,
) -> SteadyCurve:
    """The periodic orbit at each of ``values`` of ``parameter``, followed in the given order.

    Parameters
    ----------
    swimmer : Swimmer or NumericModel
        A rotation_z swimmer (or its numeric model).
    scenario : Scenario
        The fixed settings (its method, rk4 or euler, and dt integrate the period map).
    parameter : str
        One of :data:`CONTINUABLE`: tau_c, v_s, eta, theta_g, or (sinusoids) the
        phase_offset_deg, period, amplitude_h, amplitude_v or centre_v.
    values : sequence of float
        The values, in the order to follow them (monotone, for a branch to be followed).
    compile : bool, optional
        Compile the smooth laws' period map to C (cached by content).
    progress : bool, optional
        A bar of the values done.
    threads : int, optional
        With smooth laws and threads > 1 the values are cut into one contiguous segment per
        thread (of at least SEGMENT values), each followed from its own start, their map
        evaluations made together by CasADi's threaded map; a fold or change of stability at
        a join is still noted.  The default is 1: on a busy 2-core machine two threads were
        slower (1.2-1.3 s against 0.93-1.09 s for 200 orbits); benchmarks/steady_speed.py
        times both.

    Returns
    -------
    SteadyCurve
        The orbits at the N values, in order: phi_ss (rad), L_ss (kg m^2/s), drift (rad per
        cycle), floquet_max, residual (rad) and iterations, arrays of shape (N,) (NaN where
        no orbit was found), the notes (fold, stability, jump, failed) and solve_s (s).

    Raises
    ------
    ContinuationError
        A parameter that cannot be followed, or values that are not finite.
    """
    threads = max(1, int(threads))
    _check_parameter(parameter, scenario)
    values = _checked_values(values)
    started = time.perf_counter()
    numeric = turning_model(swimmer, "a steady curve")
    gaits, environments = _runs(numeric, scenario, [{parameter: value} for value in values])
    shared_map = (
        None
        if scenario.sharp_friction  # stick-slip: an event-located map per value
        else _symbolic_map(numeric, scenario, (parameter,), [g.period for g in gaits], compile)
    )
    # smooth laws: the values in one contiguous segment per thread, followed side by side
    segments = 1 if shared_map is None else max(1, min(threads, len(values) // SEGMENT))
    bounds = np.linspace(0, len(values), segments + 1).round().astype(int)
    bar = _progress_bar(len(values), parameter, progress)
    pieces = _side_by_side(
        [
            _branch(
                numeric,
                scenario,
                parameter,
                values[lo:hi],
                gaits[lo:hi],
                environments[lo:hi],
                shared_map,
                (),
                bar,
            )
            for lo, hi in zip(bounds[:-1], bounds[1:])
        ],
        threads,
    )
    if bar:
        bar.close()
    curve = SteadyCurve(parameter, values, [])
    for piece in pieces:
        last = [entry for entry in zip(curve.values, curve.orbits) if entry[1] is not None][-1:]
        if last and piece.orbits[0] is not None:  # the join: a fold or a change of stability
            value, orbit = last[-1]
            _flag(curve, [(value, None, orbit)], piece.orbits[0], piece.values[0], None)
        curve.orbits += piece.orbits
        curve.notes += piece.notes
    curve.solve_s = time.perf_counter() - started
    return curve


def _branch(numeric, scenario, parameter, values, gaits, environments, shared_map, fixed, bar):
    """The SteadyCurve along ``values`` as a generator of period-map requests (see
    :func:`curvedswim.orbits.steady.solve_orbit`); the map's p is (value, *fixed) for smooth
    laws.
    """
    sharp = shared_map is None
    curve = SteadyCurve(parameter, np.asarray(values), [])
    history = []  # (value, z, orbit) of the orbits found on the branch being followed
    well = None
    for value, gait, environment in zip(values, gaits, environments):
        if has_well(environment, numeric, gait) != well:  # phi neutral without one: no start
            well, history = has_well(environment, numeric, gait), []
        start = _predictor(history, value)
        try:
            orbit = yield from solve_orbit(
                numeric,
                gait,
                environment,
                method=_method(scenario),
                dt=scenario.dt,
                start=None if start is None else start[0],
                require_stable=False,
                map_=shared_map,
                parameters=[] if sharp else [value, *fixed],
                jacobian=None if start is None else history[-1][2].jacobian,
            )
        except SteadyStateError as problem:
            if history and _near_fold(history[-1][2]):
                last_value, _, last = history[-1]
                curve.notes.append(
                    (
                        float(value),
                        "fold",
                        f"the branch ends between {parameter} = {last_value:g} and {value:g}: "
                        f"its last orbit's largest multiplier {last.floquet_max:.6g} is real and "
                        "near +1, so the orbit meets another and both vanish (a fold)",
                    )
                )
            curve.orbits.append(None)
            curve.notes.append((float(value), "failed", str(problem)))
            history = []  # the branch is lost: start the next value afresh
        else:
            curve.orbits.append(orbit)
            _flag(curve, history, orbit, value, start)
            history.append((float(value), np.array([orbit.phi0, orbit.L0]), orbit))
        if bar:
            bar.update(1)
    return curve


def _side_by_side(branches: list, threads: int) -> list:
    """Run the generators ``branches`` to their results, up to ``threads`` at a time: in each
    round the pending requests on one map are evaluated in one threaded call (all of them
    with the Jacobian where one asks for it).  Returns the results in order.
    """
    results, pending = [None] * len(branches), {}
    waiting = list(enumerate(branches))[::-1]

    def advance(index, generator, reply):
        try:
            pending[index] = (generator, generator.send(reply))
        except StopIteration as finished:
            results[index] = finished.value

    while waiting or pending:
        while waiting and len(pending) < threads:
            index, generator = waiting.pop()
            advance(index, generator, None)
        groups = {}
        for index, (generator, request) in pending.items():
            groups.setdefault(id(request[0]), []).append(index)
        for indices in groups.values():
            requests = [pending[index][1] for index in indices]
            kind = "full" if any(request[2] == "full" for request in requests) else "end"
            answers = requests[0][0].batch(
                kind, [r[3] for r in requests], [r[1] for r in requests], threads
            )
            for index, request, reply in zip(indices, requests, answers):
                if kind == "full" and request[2] == "end":
                    reply = reply[0]
                advance(index, pending.pop(index)[0], reply)
    return results


def _predictor(history, value):
    """(z, move): the orbit at ``value`` extrapolated through the last orbits of the branch (a
    polynomial through up to three: a quadratic predictor), and its move from the last one;
    None before any orbit.
    """
    if not history:
        return None
    recent = history[-3:]
    last_z = recent[-1][1]
    known = np.array([entry[0] for entry in recent])
    states = np.array([entry[1] for entry in recent])
    # Lagrange weights of the known values at ``value``
    weights = np.array(
        [
            np.prod([(value - other) / (known[i] - other) for other in np.delete(known, i)])
            for i in range(len(known))
        ]
    )
    predicted = weights @ states
    return predicted, predicted - last_z


def _near_fold(orbit) -> bool:
    """Whether the orbit's largest multiplier is real and within FOLD_NEAR of +1."""
    largest = max(orbit.multipliers, key=abs)
    return abs(largest.imag) < 1e-9 and abs(largest.real - 1.0) < FOLD_NEAR


def _determinant(orbit) -> float:
    """det(dP - 1) over the unknowns, from the multipliers: prod(mu - 1)."""
    return float(np.real(np.prod(np.asarray(orbit.multipliers) - 1.0)))


def _flag(curve: SteadyCurve, history, orbit, value, start):
    """Note a fold, a change of stability or a jump between the last orbit and this one."""
    if not history:
        return
    last_value, last_z, last_orbit = history[-1]
    between = f"between {curve.parameter} = {last_value:g} and {value:g}"
    if np.sign(_determinant(orbit)) != np.sign(_determinant(last_orbit)):
        curve.notes.append(
            (float(value), "fold", f"a Floquet multiplier crossed +1 {between}: a fold")
        )
    if orbit.stable != last_orbit.stable:
        change = "stops" if last_orbit.stable else "starts"
        curve.notes.append(
            (
                float(value),
                "stability",
                f"the orbit {change} attracting {between} (largest Floquet modulus "
                f"{last_orbit.floquet_max:.4g} -> {orbit.floquet_max:.4g})",
            )
        )
    if start is not None:
        scale = np.array([1.0, orbit.period / orbit.inertia])
        z = np.array([orbit.phi0, orbit.L0])
        correction = float(np.max(np.abs((z - start[0]) * scale)))
        move = float(np.max(np.abs(start[1] * scale)))
        if correction > max(JUMP_FACTOR * move, JUMP_FLOOR) and len(history) >= 2:
            curve.notes.append(
                (
                    float(value),
                    "jump",
                    f"the orbit at {curve.parameter} = {value:g} is {correction:.3g} rad from "
                    f"the predictor, {correction / max(move, 1e-300):.3g} times its step: it "
                    "may belong to another branch",
                )
            )


@dataclass
class SteadyGrid:
    """Orbits over two parameters: ``curves[j]`` follows ``parameter`` along ``values`` at
    ``across`` = ``across_values[j]``.  The 2-D arrays (len(across_values), len(values)) of
    phi_ss, L_ss and floquet_max come from the curves; solve_s is the wall time.
    """

    parameter: str
    values: np.ndarray
    across: str
    across_values: np.ndarray
    curves: list
    solve_s: float = 0.0

    def grid(self, name: str) -> np.ndarray:
        """The 2-D array of one of SteadyCurve's columns.

        Parameters
        ----------
        name : str
            A column of SteadyCurve: phi_ss, L_ss, drift, floquet_max, residual, iterations
            or stable.

        Returns
        -------
        numpy.ndarray
            Shape (len(across_values), len(values)), in the column's unit.
        """
        return np.array([getattr(curve, name) for curve in self.curves])


def steady_map(
    swimmer,
    scenario,
    parameter: str,
    values,
    across: str,
    across_values,
    *,
    compile: bool = True,
    progress: bool = False,
    threads: int = 1,
) -> SteadyGrid:
    """Orbits over a grid of two parameters: a :func:`steady_curve` along ``parameter`` at
    each of ``across_values`` of ``across``, all from one period map with both as inputs
    (smooth laws; sharp Coulomb builds a map per orbit), up to ``threads`` curves followed
    side by side.

    Parameters
    ----------
    swimmer : Swimmer or NumericModel
        A rotation_z swimmer (or its numeric model).
    scenario : Scenario
        The fixed settings (its method, rk4 or euler, and dt integrate the period map).
    parameter : str
        The parameter each curve follows, one of :data:`CONTINUABLE`.
    values : sequence of float
        N values of ``parameter`` (its unit), in the order to follow them.
    across : str
        The other parameter, one of :data:`CONTINUABLE` (not ``parameter``).
    across_values : sequence of float
        M values of ``across`` (its unit), one curve each.
    compile : bool, optional
        Compile the smooth laws' period map to C (cached by content).
    progress : bool, optional
        A bar of the orbits done.
    threads : int, optional
        The number of curves followed side by side.

    Returns
    -------
    SteadyGrid
        The M curves; ``grid(name)`` gives a column of them as an (M, N) array.

    Raises
    ------
    ContinuationError
        A parameter that cannot be followed, the same one twice, or values that are not
        finite.
    """
    threads = max(1, int(threads))
    _check_parameter(parameter, scenario)
    _check_parameter(across, scenario)
    if parameter == across:
        raise ContinuationError(f"a map needs two different parameters, not {parameter} twice")
    values, across_values = _checked_values(values), _checked_values(across_values)
    started = time.perf_counter()
    numeric = turning_model(swimmer, "a steady map")
    runs = [
        _runs(numeric, scenario.replace(**{across: float(other)}), [{parameter: v} for v in values])
        for other in across_values
    ]
    periods = [gait.period for gaits, _ in runs for gait in gaits]
    shared_map = (
        None
        if scenario.sharp_friction  # stick-slip: an event-located map per value
        else _symbolic_map(numeric, scenario, (parameter, across), periods, compile)
    )
    bar = _progress_bar(len(values) * len(across_values), f"{parameter} x {across}", progress)
    curves = _side_by_side(
        [
            _branch(
                numeric,
                scenario.replace(**{across: float(other)}),
                parameter,
                values,
                gaits,
                environments,
                shared_map,
                (float(other),),
                bar,
            )
            for other, (gaits, environments) in zip(across_values, runs)
        ],
        threads,
    )
    if bar:
        bar.close()
    return SteadyGrid(
        parameter, values, across, across_values, curves, time.perf_counter() - started
    )


def _progress_bar(total: int, parameter: str, enabled: bool):
    if not enabled or total == 0:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=f"steady {parameter}", unit="orbit", leave=False)
