"""Sharp Coulomb friction with stick and slip, every event located (SI S3).

With a = A(s) . s_dot the momentum of the masses (alpha_dot) and I = I(s),

    slip, direction m = sgn(phi_dot) = +-1:   phi_dot = (L - a) / I,
                                              dL/dt = -tau_C m + f(phi, phi_dot),
    stick:                                    phi_dot = 0, so L = a and dL/dt = a_dot,

where f holds the smooth laws and the potential.  Sticking needs a Coulomb torque

    c(t, phi) = a_dot(t) - f(phi, 0)        with |c| <= tau_C.

Events: a slip ends when m (L - a) reaches 0 (phi_dot crosses 0); a stick ends
when |c| reaches tau_C.  At a slip end the body sticks if |c| <= tau_C and
otherwise slips on in the direction m = -sgn(c); a stick always ends in slip
m = -sgn(c).

The fixed-step scheme (any of dynamics.schemes) runs in compiled folds that stop at the
first step whose end leaves the current mode.  That step is redone in Python:
the event time is found by bisection (compiled) on the scheme's own step of
variable length, the mode is switched, and the rest of the step is taken in the new mode,
so every sample stays on the grid t = k h and the scheme keeps its order between
events.  (CasADi's integrator events are not used: casadi issues #4393, #2669.)

A sign change of the switching function inside one step that returns before
the step's end (two events closer than h) is not seen; h well below the gait's
period avoids it.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .body import body_rates
from .march import OnGrid, TimeGrid
from ..store.compile_cache import compiled_once
from .schemes import fixed_step
from ..errors import CurvedswimError

__all__ = ["STICK", "StickSlipError", "StickSlipIntegrator", "stick_slip_integrator"]

STICK = 0
MAX_EVENTS_PER_STEP = 50  # beyond this the modes chatter: refuse rather than loop
TIME_RESOLUTION = 1e-13  # a fraction of a step: how far to step off an event the rounding hides
BISECTIONS = 60  # halvings of the step that locate an event: 2^-60 of it, below the rounding of t
EVENT_BLOCK = 16  # output intervals per call between events


def _scheme(rhs, t, x, length, method):
    """A step of ``length`` from time t of x' = rhs(time, x)."""
    return fixed_step(lambda state, fraction: rhs(t + fraction * length, state), x, length, method)


@dataclass
class StickSlipIntegrator(OnGrid):
    """Compiled pieces of the stick-slip scheme for one scenario and grid (see module doc)."""

    functions: dict
    tau_c: float
    grid: TimeGrid

    def _next_mode(self, t, x, coming_from):
        """The mode after an event at time t in state x = (phi, L, Phi, Lambda)."""
        holding = float(self.functions["holding"](t, x))
        if coming_from != STICK and abs(holding) <= self.tau_c:
            return STICK
        return -1 if holding > 0 else 1

    def _try(self, mode, t, x, length):
        """(x after a step of ``length`` from t in ``mode``, the switching function there)."""
        end, switching = self.functions["try_step"](t, x, length, mode)
        return np.asarray(end).ravel(), float(switching)

    def _initial_mode(self, x):
        phi_dot = float(self.functions["phi_dot"](0.0, x))
        if phi_dot != 0.0:
            return 1 if phi_dot > 0 else -1
        return self._next_mode(0.0, x, coming_from=1)

    def _event_step(self, k, x, mode, events):
        """Take grid step k -> k + 1 from x in ``mode``, stopping at every event on the way."""
        t, t_next = k * self.dt, (k + 1) * self.dt
        for _ in range(MAX_EVENTS_PER_STEP):
            length = t_next - t
            end, switching = self._try(mode, t, x, length)
            if switching >= 0:
                return end, mode
            start = (
                0.0  # rounding right after an event can leave the switching function just below 0
            )
            while self._try(mode, t, x, start * length)[1] < 0 and start < 1:
                start = max(2 * start, TIME_RESOLUTION)
            # the first fraction of the step past the event, to the last bit (compiled bisection)
            fraction = (
                float(self.functions["locate"](t, x, length, mode, min(start, 1.0)))
                if start < 1
                else 0.0
            )
            x = self._try(mode, t, x, fraction * length)[0]
            t = t + fraction * length
            new_mode = self._next_mode(t, x, mode)
            if new_mode == STICK:
                x[1] = float(self.functions["internal_momentum"](t))  # L = a: phi_dot = 0 exactly
            events.append((t, mode, new_mode))
            mode = new_mode
        raise StickSlipError(
            f"stick-slip events pile up at t = {t:.9g} s (more than {MAX_EVENTS_PER_STEP} "
            "in one step): the modes chatter; use a smoothed law or a shorter step"
        )

    def march(self, x0, progress=None):
        """Integrate from t = 0; x0 = (phi, L, 0, 0).  Returns (samples (M, 4) at the grid
        samples, their step numbers k (M,), their modes (M,), events [(t, mode before,
        mode after)])."""
        x = np.asarray(x0, dtype=float)
        mode = self._initial_mode(x)
        k, events = 0, []
        samples, ks, modes = [x.copy()], [0], [mode]
        boundaries = list(range(self.output_steps, self.steps + 1, self.output_steps))
        if boundaries[-1] != self.steps:
            boundaries.append(self.steps)
        next_boundary = 0
        while next_boundary < len(boundaries):
            # as many output intervals as are left, up to EVENT_BLOCK, in one call; the fold
            # stops at the step whose end leaves the mode, and so do all intervals after it
            count = EVENT_BLOCK if len(boundaries) - next_boundary >= EVENT_BLOCK else 1
            limits = np.array([boundaries[next_boundary : next_boundary + count]], dtype=float)
            block = self.functions[f"{'stick' if mode == STICK else 'slip'}{count}"]
            X = np.concatenate([[k], x, [0.0]])
            ends = np.asarray(
                block(X, limits) if mode == STICK else block(X, limits, mode)
            ).reshape(6, count)
            for column in range(count):
                k, x = int(round(ends[0, column])), ends[1:5, column]
                if k == limits[0, column]:  # reached its sample
                    samples.append(x.copy())
                    ks.append(k)
                    modes.append(mode)
                    next_boundary += 1
                    if progress:
                        progress(ks[-1] - ks[-2])
                    continue
                x, mode = self._event_step(k, x, mode, events)  # stopped before step k -> k + 1
                k += 1
                if k == limits[0, column]:
                    samples.append(x.copy())
                    ks.append(k)
                    modes.append(mode)
                    next_boundary += 1
                break
        return np.array(samples), np.array(ks), np.array(modes), events


class StickSlipError(CurvedswimError, RuntimeError):
    """Events that cannot be resolved (chattering between modes)."""


def stick_slip_integrator(
    numeric,
    shape_path,
    environment,
    grid: TimeGrid,
    method: str,
    compile: bool = True,
) -> StickSlipIntegrator:
    """Build (and compile) the stick-slip functions on the grid t = k dt, k <= steps, sampled
    every output_steps steps (the run's one :class:`~curvedswim.dynamics.march.TimeGrid`)."""
    dt, output_steps = grid.dt, grid.output_steps
    tau_c, smooth = environment.split()
    t, length, mode, limit = (
        ca.SX.sym("t"),
        ca.SX.sym("length"),
        ca.SX.sym("mode"),
        ca.SX.sym("k_limit"),
    )
    x = ca.SX.sym("x", 4)

    layout_well = smooth.needs_mass_moment  # the gravity law "layout": terms with M(s)
    mass_moment = numeric.require_mass_moment() if layout_well else None

    def gait_terms(time):
        s, s_dot, s_ddot = shape_path(time)
        return (
            numeric.inertia_zz(s),
            numeric.internal_momentum(s, s_dot),
            numeric.internal_momentum_rate(s, s_dot, s_ddot),
        )

    def moment(time):  # (M_x, M_y) at s(time), kg m, for the gravity law "layout"; else None
        return mass_moment(shape_path(time)[0]) if layout_well else None

    smooth_rates = body_rates(smooth, ca.SX(0, 1))

    def slip_rhs(
        time, state
    ):  # the smooth laws and the well, plus the Coulomb torque in direction m
        inertia, momentum, _ = gait_terms(time)
        terms = ca.vertcat(inertia, momentum, *([moment(time)] if layout_well else []))
        return smooth_rates(state, terms, []) + ca.vertcat(0, -tau_c * mode, 0, 0)

    def stick_rhs(time, state):
        return ca.vertcat(0, gait_terms(time)[2], state[0], state[1])

    def stick_end(time, state, step):
        end = _scheme(stick_rhs, time, state, step, method)
        return ca.vertcat(end[0], gait_terms(time + step)[1], end[2], end[3])  # L = a exactly

    def holding(time, state):
        return gait_terms(time)[2] - smooth.torque(state[0], 0, moment(time))

    def slip_switching(time, state):
        return mode * (state[1] - gait_terms(time)[1])

    def stick_switching(time, state):
        return tau_c - ca.fabs(holding(time, state))

    def either(time, state, step):  # (end, switching at the end) in the mode of the input
        slip_end, stick_end_state = (
            _scheme(slip_rhs, time, state, step, method),
            stick_end(time, state, step),
        )
        end = ca.if_else(mode == STICK, stick_end_state, slip_end)
        switching = ca.if_else(
            mode == STICK, stick_switching(time + step, end), slip_switching(time + step, end)
        )
        return end, switching

    try_end, try_switching = either(t, x, length)
    try_step = ca.Function("try_step", [t, x, length, mode], [try_end, try_switching])

    def build():
        # Bisection on [lo, hi] for the first fraction of the step at which the switching
        # function is < 0
        bracket = ca.SX.sym("bracket", 2)
        middle = (bracket[0] + bracket[1]) / 2
        below = either(t, x, middle * length)[1] < 0
        halve = ca.Function(
            "halve",
            [bracket, t, x, length, mode],
            [
                ca.vertcat(
                    ca.if_else(below, bracket[0], middle), ca.if_else(below, middle, bracket[1])
                )
            ],
        )
        symbols = [ca.MX.sym("t"), ca.MX.sym("x", 4), ca.MX.sym("length"), ca.MX.sym("mode")]
        lo = ca.MX.sym("lo")
        locate = ca.Function(
            "locate", [*symbols, lo], [halve.fold(BISECTIONS)(ca.vertcat(lo, 1.0), *symbols)[1]]
        )
        functions = [
            try_step,
            locate,
            ca.Function("holding", [t, x], [holding(t, x)]),
            ca.Function("internal_momentum", [t], [gait_terms(t)[1]]),
            ca.Function("phi_dot", [t, x], [(x[1] - gait_terms(t)[1]) / gait_terms(t)[0]]),
        ]
        # Guarded grid steps on X = (k, phi, L, Phi, Lambda, stopped): nothing happens once stopped
        # or at k_limit; a step whose end leaves the mode is not taken and sets stopped.
        X = ca.SX.sym("X", 6)
        k, state, stopped = X[0], X[1:5], X[5]
        active = ca.logic_and(stopped == 0, k < limit)
        for name, end, switching, inputs in (
            ("slip", _scheme(slip_rhs, k * dt, state, dt, method), slip_switching, [limit, mode]),
            ("stick", stick_end(k * dt, state, dt), stick_switching, [limit]),
        ):
            leaves = switching((k + 1) * dt, end) < 0
            take = ca.logic_and(active, ca.logic_not(leaves))
            stop = ca.logic_or(stopped, ca.logic_and(active, leaves))
            step = ca.Function(
                f"step_{name}",
                [X, *inputs],
                [ca.vertcat(ca.if_else(take, k + 1, k), ca.if_else(take, end, state), stop)],
            )
            X_block, one_limit, limits = (
                ca.MX.sym("X", 6),
                ca.MX.sym("limit"),
                ca.MX.sym("limits", 1, EVENT_BLOCK),
            )
            rest = [ca.MX.sym("mode")] if name == "slip" else []
            chunk = ca.Function(
                f"{name}1",
                [X_block, one_limit, *rest],
                [step.fold(output_steps)(X_block, one_limit, *rest)],
            )
            functions.append(chunk)
            functions.append(
                ca.Function(
                    f"{name}{EVENT_BLOCK}",
                    [X_block, limits, *rest],
                    [chunk.mapaccum(EVENT_BLOCK)(X_block, limits, *rest)],
                )
            )
        return functions

    key = f"{try_step.serialize()}|{dt!r}|{output_steps}"
    named = compiled_once(f"stick_slip_{numeric.layout.name}_{method}", key, build, compile)
    return StickSlipIntegrator(named, float(tau_c), grid)
