"""How fast is curvedswim's compiled RK4 on the paper's scenario, and how accurate?

    python benchmarks/simulation_speed.py                 # the full study, ~20 s (+ ~10 s of compiling, first time)
    python benchmarks/simulation_speed.py --quick         # smoke version, ~10 s, under 30 s with a cold cache
    python benchmarks/simulation_speed.py --out speed.md  # also write the report (.md or .json)
    python benchmarks/simulation_speed.py --plot conv.png # also save the convergence figure

The scenario is the paper's: layout paper2022, the default gait, smoothed Coulomb
friction tau_C = 3.4e-3 kg m^2/s^2 (v_s = 0.01 rad/s), tilt theta_g = 1.2e-4 rad,
from rest to t = 1000 s.  The equations of motion, written out by hand here,

    phi_dot = (L - A(s) . s_dot) / I(s),    dL/dt = -tau_C (2/pi) atan(phi_dot / v_s) - tau_g phi,
    I = 2 R^2 m_v cos^2(theta_v) + 2 R^2 m_h + R^2 m_track,   A = (2 R^2 m_h, 0),

are checked against curvedswim's own I(s), A(s), gait and torques before anything
is timed, so the competitors below solve the same problem (the script stops with an
error if they do not).  Every competitor integrates the same four states as
curvedswim.dynamics.simulate: (phi, L) and the quadratures int phi dt and int L dt.

Competitors, each timed warm (compiled code built once beforehand), best of several
repeats interleaved round-robin so that a noisy machine hurts all of them alike:

    curvedswim.dynamics.simulate(method="rk4")   the public call, with its default output sampling
    ... samples="end", rk4 and rk6       the end state only (one compiled fold per chunk of steps)
    C RK4                               a hand-written loop, cc -O3, called through ctypes
    scipy solve_ivp                     RK45, DOP853, LSODA with a scalar math right-hand side
    pure-Python RK4                     the math module in a Python loop
    curvedswim.dynamics.simulate(method="euler") the paper's forward Euler at h = 3.1e-4 s

Errors are |phi(1000 s) - phi_ref| with phi_ref from curvedswim RK4 at dt = 1e-3 s,
which is checked against RK4 at dt = 5e-4 s, the C RK4 at 1e-3 s and DOP853 at
rtol = 1e-13.  At equal accuracy (error <= 1e-8 rad) rk4 sampled, rk4 end-state-only and
rk6 end-state-only are timed side by side against the best solve_ivp.  A convergence study (SI S6) fits the observed orders of Euler and RK4.

This is a benchmark, not a test: the targets print PASS or MISS and the exit status
is 0 either way; only a disagreement between the models (or a failed run) is an error.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import math
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from curvedswim.paper import PAPER_EULER_STEP, PAPER_TAU_C, PAPER_THETA_G, PAPER_V_S

# -- the scenario ------------------------------------------------------------------------

T_END = 1000.0  # s; the friction, tilt and Euler step are the paper's (curvedswim.scenario.PAPER_*)
STANDARD_GRAVITY = 9.81  # m/s^2

SHORT_T_END = 100.0  # s, the shorter run that the marginal cost per step is measured against

REFERENCE_DT = 1e-3  # s, curvedswim RK4: the reference phi(t_end)
REFERENCE_CHECK_DT = 5e-4  # s, the same at half the step, to show the reference has converged
REFERENCE_DOP853_RTOL = 1e-13

EQUAL_ACCURACY = 1e-8  # rad, |phi(1000 s) - phi_ref| for the "equal accuracy" comparison
SOLVE_IVP_METHODS = ("RK45", "DOP853", "LSODA")
SOLVE_IVP_RTOLS = (1e-8, 1e-9, 1e-10, 1e-11, 1e-12)  # tightened in this order until the error is reached
SOLVE_IVP_ATOL = 1e-12
# dt candidates for the equal-accuracy scan: each divides 1000 s exactly, ratio ~1.25
RK4_SCAN_DTS = (0.2, 0.16, 0.125, 0.1, 0.08, 0.0625, 0.05, 0.04, 0.032, 0.025, 0.02)
RK6_SCAN_DTS = (0.25, 0.2, 0.16, 0.125, 0.1, 0.08, 0.0625, 0.05)
# the variants compared side by side at equal accuracy: (label, method, samples, scanned dts)
EQUAL_ACCURACY_VARIANTS = (
    ("rk4 (sampled)", "rk4", "all", RK4_SCAN_DTS),
    ("rk4 (end state only)", "rk4", "end", RK4_SCAN_DTS),
    ("rk6 (end state only)", "rk6", "end", RK6_SCAN_DTS),
)
STAGES = {"euler": 1, "rk4": 4, "rk6": 7}  # right-hand side evaluations per step

PER_STEP_TARGET = 1.3  # curvedswim RK4 ns/step over C RK4 ns/step, at most
SPEEDUP_TARGET, SPEEDUP_STRETCH = 20.0, 50.0  # over the best solve_ivp at equal accuracy, at least


class BenchmarkError(RuntimeError):
    """The competitors do not solve the same problem, or a run failed."""


@dataclass(frozen=True)
class HandModel:
    """The paper2022 equations as plain floats, read from curvedswim's model and gait.

    theta_h = centre_h + amp_h sin(w t + phase_h), theta_v = centre_v + amp_v sin(w t + phase_v);
    I = inertia_fixed + inertia_vertical cos^2(theta_v); A . s_dot = coupling_h theta_h_dot;
    friction -friction_gain atan(phi_dot / v_s) with friction_gain = tau_C 2/pi; gravity -tau_g phi.
    """

    radius: float
    m_v: float
    m_h: float
    m_track: float
    total_mass: float
    angular_frequency: float
    period: float
    amp_h: float
    centre_h: float
    phase_h: float
    amp_v: float
    centre_v: float
    phase_v: float
    tau_c: float
    v_s: float
    tau_g: float

    @property
    def inertia_fixed(self) -> float:
        return 2 * self.radius**2 * self.m_h + self.radius**2 * self.m_track

    @property
    def inertia_vertical(self) -> float:
        return 2 * self.radius**2 * self.m_v

    @property
    def coupling_h(self) -> float:
        return 2 * self.radius**2 * self.m_h

    @property
    def friction_gain(self) -> float:
        return self.tau_c * 2 / math.pi

    def inertia(self, theta_v: float) -> float:
        return self.inertia_fixed + self.inertia_vertical * math.cos(theta_v) ** 2

    def shape(self, t: float) -> tuple[float, float, float, float]:
        """theta_h, theta_v, theta_h_dot, theta_v_dot at t."""
        w = self.angular_frequency
        angle_h, angle_v = w * t + self.phase_h, w * t + self.phase_v
        return (self.centre_h + self.amp_h * math.sin(angle_h), self.centre_v + self.amp_v * math.sin(angle_v),
                self.amp_h * w * math.cos(angle_h), self.amp_v * w * math.cos(angle_v))

    def python_rhs(self) -> Callable[[float, float, float], tuple[float, float]]:
        """(t, phi, L) -> (phi_dot, L_dot), scalar math with the constants bound locally."""
        w, phase_h, phase_v = self.angular_frequency, self.phase_h, self.phase_v
        coupling_rate = self.coupling_h * self.amp_h * w  # A . s_dot = coupling_rate cos(w t + phase_h)
        centre_v, amp_v = self.centre_v, self.amp_v
        inertia_fixed, inertia_vertical = self.inertia_fixed, self.inertia_vertical
        gain, inverse_v_s, tau_g = self.friction_gain, 1 / self.v_s, self.tau_g
        sin, cos, atan = math.sin, math.cos, math.atan

        def rhs(t, phi, L):
            cos_v = cos(centre_v + amp_v * sin(w * t + phase_v))
            phi_dot = (L - coupling_rate * cos(w * t + phase_h)) / (inertia_fixed + inertia_vertical * cos_v * cos_v)
            return phi_dot, -gain * atan(phi_dot * inverse_v_s) - tau_g * phi

        return rhs


@dataclass
class Setup:
    """curvedswim's objects for the paper's scenario and the same model by hand."""

    numeric: object
    gait: object
    environment: object
    hand: HandModel
    default_output_dt: float  # s, simulate's default sampling (period / 64)


def build_setup() -> Setup:
    """The paper's scenario in curvedswim (its Scenario on the Swimmer of paper2022), and its
    hand-written twin (checked)."""
    from curvedswim import Scenario, Swimmer

    swimmer, paper = Swimmer.from_layout("paper2022"), Scenario()
    numeric = swimmer.numeric
    gait = paper.build_gait(swimmer.layout)
    environment = paper.build_environment(numeric)  # smoothed Coulomb and the gravity well
    parameters = {str(symbol): float(value) for symbol, value in numeric.model.parameters.items()}
    h, v = numeric.names.index("theta_h"), numeric.names.index("theta_v")
    hand = HandModel(
        radius=float(numeric.radius), m_v=parameters["m_v"], m_h=parameters["m_h"], m_track=parameters["m_track"],
        total_mass=float(numeric.total_mass), angular_frequency=2 * math.pi / gait.period, period=gait.period,
        amp_h=float(gait.amplitude[h]), centre_h=float(gait.centre[h]), phase_h=float(gait.phase[h]),
        amp_v=float(gait.amplitude[v]), centre_v=float(gait.centre[v]), phase_v=float(gait.phase[v]),
        tau_c=paper.tau_c, v_s=paper.v_s,
        tau_g=float(numeric.total_mass) * STANDARD_GRAVITY * float(numeric.radius) * math.sin(paper.theta_g))
    setup = Setup(numeric, gait, environment, hand, gait.period / 64)
    check_hand_model(setup)
    return setup


def _close(what: str, ours: float, theirs: float, rtol: float = 1e-13, atol: float = 1e-15):
    if not abs(ours - theirs) <= atol + rtol * abs(theirs):
        raise BenchmarkError(f"the hand-written model disagrees with curvedswim on {what}: "
                             f"{ours!r} (by hand) != {theirs!r} (curvedswim)")


def check_hand_model(setup: Setup):
    """Fail loudly unless the hand formulas match curvedswim's I(s), A(s), gait and torques."""
    hand, numeric, gait, environment = setup.hand, setup.numeric, setup.gait, setup.environment
    h, v = numeric.names.index("theta_h"), numeric.names.index("theta_v")
    _close("the total mass", 2 * hand.m_v + 2 * hand.m_h + hand.m_track, hand.total_mass)
    rng = np.random.default_rng(2022)
    for theta_h, theta_v in [(0.0, 0.0), (0.35, 0.7), (-0.2, 0.35), *rng.uniform([-0.35, 0.0], [0.35, 0.7], (5, 2))]:
        s = [0.0, 0.0]
        s[h], s[v] = theta_h, theta_v
        _close(f"I(theta_h={theta_h:.3g}, theta_v={theta_v:.3g})", hand.inertia(theta_v),
               float(numeric.inertia_zz(s)))
        connection = np.asarray(numeric.connection(s), dtype=float).ravel()
        _close("A_theta_h", hand.coupling_h, connection[h])
        _close("A_theta_v", 0.0, connection[v])
    for t in (0.0, 1.234, 7.5, 999.9):
        s, s_dot, _ = gait(t)
        theta_h, theta_v, theta_h_dot, theta_v_dot = hand.shape(t)
        for what, ours, theirs in (("theta_h", theta_h, s[h]), ("theta_v", theta_v, s[v]),
                                   ("theta_h_dot", theta_h_dot, s_dot[h]), ("theta_v_dot", theta_v_dot, s_dot[v])):
            _close(f"the gait's {what}(t={t})", ours, float(theirs), rtol=1e-12, atol=1e-14)
    _close("tau_g", hand.tau_g, float(environment.potential.tau_g))
    for phi, phi_dot in ((0.0, 0.0), (0.1, 0.003), (-0.15, -0.05), (0.02, 1.0)):
        ours = -hand.friction_gain * math.atan(phi_dot / hand.v_s) - hand.tau_g * phi
        _close(f"the torque at phi={phi}, phi_dot={phi_dot}", ours, float(environment.torque(phi, phi_dot)))


# -- competitors ---------------------------------------------------------------------------

@dataclass
class Run:
    """What a competitor returns: phi at the final time and the work it did."""

    phi_end: float
    steps: int | None = None
    rhs_evaluations: int | None = None
    t_end: float = T_END


def fixed_grid(t_end: float, dt: float) -> tuple[int, float]:
    """simulate's grid: dt shortened to t_end / ceil(t_end / dt)."""
    steps = max(1, math.ceil(t_end / dt - 1e-9))
    return steps, t_end / steps


def curvedswim_run(setup: Setup, dt: float, method: str = "rk4", t_end: float = T_END,
                   samples: str = "all") -> Run:
    """curvedswim.dynamics.simulate as a user calls it (default output sampling, or samples="end")."""
    from curvedswim.dynamics.simulate import simulate

    run = simulate(setup.numeric, setup.gait, setup.environment, t_end=t_end, dt=dt, method=method,
                   samples=samples)
    if not math.isclose(float(run.t[-1]), t_end, rel_tol=1e-14):
        raise BenchmarkError(f"simulate ended at t = {run.t[-1]!r}, not {t_end}")
    return Run(float(run.phi[-1]), int(run.steps), STAGES.get(method, 1) * int(run.steps), t_end)


C_SOURCE = r"""
/* RK4 for the paper2022 swimmer, state x = (phi, L, int phi dt, int L dt); written by simulation_speed.py. */
#include <math.h>

static const double W = %(angular_frequency)r, PHASE_H = %(phase_h)r, PHASE_V = %(phase_v)r;
static const double CENTRE_V = %(centre_v)r, AMP_V = %(amp_v)r;
static const double COUPLING_RATE = %(coupling_rate)r;  /* A . s_dot = COUPLING_RATE cos(w t + phase_h) */
static const double INERTIA_FIXED = %(inertia_fixed)r, INERTIA_VERTICAL = %(inertia_vertical)r;
static const double FRICTION_GAIN = %(friction_gain)r, V_S = %(v_s)r, TAU_G = %(tau_g)r;

/* What the gait sets at time t: the coupling A . s_dot and the inertia I(s). */
static void gait_at(double t, double *coupling, double *inertia)
{
    double cos_v = cos(CENTRE_V + AMP_V * sin(W * t + PHASE_V));
    *coupling = COUPLING_RATE * cos(W * t + PHASE_H);
    *inertia = INERTIA_FIXED + INERTIA_VERTICAL * cos_v * cos_v;
}

static void dynamics(const double *x, double coupling, double inertia, double *x_dot)
{
    double phi_dot = (x[1] - coupling) / inertia;
    x_dot[0] = phi_dot;
    x_dot[1] = -FRICTION_GAIN * atan(phi_dot / V_S) - TAU_G * x[0];
    x_dot[2] = x[0];
    x_dot[3] = x[1];
}

static void store(long k, const double *x, double *samples, long *sample)
{
    long i;
    samples[5 * *sample] = (double)k;
    for (i = 0; i < 4; i++) samples[5 * *sample + 1 + i] = x[i];
    (*sample)++;
}

/* steps RK4 steps of dt from t = 0 (t = k dt); every output_steps steps (k, x) goes into samples.
   share_midpoint = 0: the gait is evaluated at each of the 4 stages (the textbook loop);
   share_midpoint = 1: stages 2 and 3 share it (3 gait evaluations per step, as CasADi's CSE does). */
void rk4_run(double dt, long steps, long output_steps, int share_midpoint, double *x, double *samples)
{
    double k1[4], k2[4], k3[4], k4[4], stage[4], coupling, inertia;
    long k, i, sample = 0;
    for (k = 0; k < steps; k++) {
        double t = (double)k * dt;
        gait_at(t, &coupling, &inertia);
        dynamics(x, coupling, inertia, k1);
        for (i = 0; i < 4; i++) stage[i] = x[i] + 0.5 * dt * k1[i];
        gait_at(t + 0.5 * dt, &coupling, &inertia);
        dynamics(stage, coupling, inertia, k2);
        for (i = 0; i < 4; i++) stage[i] = x[i] + 0.5 * dt * k2[i];
        if (!share_midpoint) gait_at(t + 0.5 * dt, &coupling, &inertia);
        dynamics(stage, coupling, inertia, k3);
        for (i = 0; i < 4; i++) stage[i] = x[i] + dt * k3[i];
        gait_at((double)(k + 1) * dt, &coupling, &inertia);
        dynamics(stage, coupling, inertia, k4);
        for (i = 0; i < 4; i++) x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        if ((k + 1) %% output_steps == 0) store(k + 1, x, samples, &sample);
    }
}
"""


class CIntegrator:
    """The hand-written C RK4, compiled with the same flags as curvedswim (-O3, no fast-math)."""

    FLAGS = ("-O3", "-fPIC", "-shared")

    def __init__(self, hand: HandModel, folder: Path, compiler: str):
        constants = {name: float(getattr(hand, name)) for name in (
            "angular_frequency", "phase_h", "phase_v", "centre_v", "amp_v", "inertia_fixed", "inertia_vertical",
            "friction_gain", "v_s", "tau_g")}
        constants["coupling_rate"] = hand.coupling_h * hand.amp_h * hand.angular_frequency
        source, library = folder / "rk4_paper2022.c", folder / "rk4_paper2022.so"
        source.write_text(C_SOURCE % constants)
        result = subprocess.run([compiler, *self.FLAGS, str(source), "-o", str(library), "-lm"],
                                capture_output=True, text=True)
        if result.returncode != 0:
            raise BenchmarkError(f"compiling the C RK4 failed:\n{result.stderr}")
        self.command = " ".join([Path(compiler).name, *self.FLAGS])
        self._library = ctypes.CDLL(str(library))
        self._run = self._library.rk4_run
        pointer = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
        self._run.argtypes = [ctypes.c_double, ctypes.c_long, ctypes.c_long, ctypes.c_int, pointer, pointer]
        self._run.restype = None

    def run(self, dt: float, output_dt: float, t_end: float = T_END, share_midpoint: bool = False) -> Run:
        """All four states from rest to t_end on simulate's grid, sampled as simulate samples.
        share_midpoint: evaluate the gait once for RK4's two midpoint stages."""
        steps, dt = fixed_grid(t_end, dt)
        output_steps = max(1, min(steps, round(output_dt / dt)))
        state = np.zeros(4)
        samples = np.empty(5 * (steps // output_steps + 1))
        self._run(dt, steps, output_steps, int(share_midpoint), state, samples)
        return Run(float(state[0]), steps, 4 * steps, t_end)


def find_c_compiler() -> str | None:
    return shutil.which("cc") or shutil.which("gcc")


def python_rk4_run(hand: HandModel, dt: float, t_end: float) -> Run:
    """RK4 in a plain Python loop (math module), all four states, t = k dt."""
    rhs = hand.python_rhs()
    steps, dt = fixed_grid(t_end, dt)
    half, sixth = dt / 2, dt / 6
    phi = L = phi_integral = L_integral = 0.0
    for k in range(steps):
        t = k * dt
        phi_1, L_1 = phi, L
        d1, e1 = rhs(t, phi_1, L_1)
        phi_2, L_2 = phi + half * d1, L + half * e1
        d2, e2 = rhs(t + half, phi_2, L_2)
        phi_3, L_3 = phi + half * d2, L + half * e2
        d3, e3 = rhs(t + half, phi_3, L_3)
        phi_4, L_4 = phi + dt * d3, L + dt * e3
        d4, e4 = rhs((k + 1) * dt, phi_4, L_4)
        phi_integral += sixth * (phi_1 + 2 * phi_2 + 2 * phi_3 + phi_4)
        L_integral += sixth * (L_1 + 2 * L_2 + 2 * L_3 + L_4)
        phi += sixth * (d1 + 2 * d2 + 2 * d3 + d4)
        L += sixth * (e1 + 2 * e2 + 2 * e3 + e4)
    return Run(phi, steps, 4 * steps, t_end)


def solve_ivp_run(hand: HandModel, method: str, rtol: float, atol: float = SOLVE_IVP_ATOL,
                  t_end: float = T_END) -> Run:
    """scipy's solve_ivp on the four states with a scalar math right-hand side."""
    from scipy.integrate import solve_ivp

    rhs = hand.python_rhs()

    def fun(t, y):
        phi, L, _, _ = y.tolist()
        phi_dot, L_dot = rhs(t, phi, L)
        return [phi_dot, L_dot, phi, L]

    solution = solve_ivp(fun, (0.0, t_end), [0.0, 0.0, 0.0, 0.0], method=method, rtol=rtol, atol=atol)
    if not solution.success:
        raise BenchmarkError(f"solve_ivp {method} at rtol {rtol:g} failed: {solution.message}")
    return Run(float(solution.y[0, -1]), len(solution.t) - 1, int(solution.nfev), t_end)


# -- timing --------------------------------------------------------------------------------

@dataclass
class Timing:
    """Best wall time of a job (s) over its repeats, and what the job returned."""

    best: float
    repeats: int
    run: Run


def time_interleaved(jobs: dict[str, Callable[[], Run]], repeats: int, warm_up=(), log=None) -> dict[str, Timing]:
    """Run each job ``repeats`` times, round-robin, and keep the best time of each.

    Jobs named in ``warm_up`` are called once first, untimed (compiled code is built then).
    """
    for name in warm_up:
        jobs[name]()
    best = {name: math.inf for name in jobs}
    results = {}
    for round_number in range(repeats):
        for name, job in jobs.items():
            start = time.perf_counter()
            results[name] = job()
            best[name] = min(best[name], time.perf_counter() - start)
        if log:
            log(f"  timing round {round_number + 1}/{repeats} done")
    return {name: Timing(best[name], repeats, results[name]) for name in jobs}


# -- the study -----------------------------------------------------------------------------

@dataclass
class Settings:
    quick: bool
    repeats: int
    slow_repeats: int
    per_step_dts: tuple
    euler_convergence_steps: tuple  # h = PAPER_EULER_STEP * each
    rk4_convergence_dts: tuple
    check_with_dop853: bool

    @classmethod
    def for_mode(cls, quick: bool, per_step_dts=None, repeats=None) -> "Settings":
        if quick:
            settings = cls(True, 1, 1, (0.01,), (1, 4, 16), (0.1, 0.05, 0.025), False)
        else:
            settings = cls(False, 5, 3, (0.01, 0.002), (1, 2, 4, 8, 16, 32, 64),
                           (0.2, 0.1, 0.05, 0.025, 0.0125), True)
        if per_step_dts:
            settings.per_step_dts = tuple(per_step_dts)
        if repeats:
            settings.repeats = settings.slow_repeats = repeats
        return settings


@dataclass
class Row:
    """One line of the competitor table."""

    competitor: str
    settings: str
    t_end: float
    steps: int | None
    rhs_evaluations: int | None
    seconds: float
    repeats: int
    error: float | None  # |phi(t_end) - phi_ref(t_end)|, rad
    note: str = ""

    @property
    def ns_per_step(self) -> float | None:
        return self.seconds / self.steps * 1e9 if self.steps else None


@dataclass
class Report:
    """Everything the study measured; rendered as Markdown or JSON."""

    scenario: dict
    reference: dict
    rows: list = field(default_factory=list)
    per_step: list = field(default_factory=list)
    equal_accuracy: dict = field(default_factory=dict)
    convergence: dict = field(default_factory=dict)
    targets: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    total_seconds: float = math.nan


class Study:
    """Runs the benchmark; ``log`` gets progress lines (stderr by default)."""

    def __init__(self, settings: Settings, log=None):
        self.settings = settings
        self.log = log or (lambda line: print(line, file=sys.stderr, flush=True))
        self.setup: Setup | None = None  # set by run()
        self.c_integrator: CIntegrator | None = None  # None without a C compiler
        self.rows: list[Row] = []
        self.notes: list[str] = []
        self._references: dict[float, float] = {}  # t_end -> phi_ref(t_end)

    # -- reference -------------------------------------------------------------------------

    def reference(self, t_end: float) -> float:
        """phi(t_end) from curvedswim RK4 at dt = REFERENCE_DT (cached per t_end)."""
        if t_end not in self._references:
            self._references[t_end] = curvedswim_run(self.setup, REFERENCE_DT, "rk4", t_end).phi_end
        return self._references[t_end]

    def error(self, run: Run) -> float:
        return abs(run.phi_end - self.reference(run.t_end))

    def check_reference(self) -> dict:
        """How far the reference is from RK4 at half its step, the C RK4 and a tight DOP853."""
        phi_ref = self.reference(T_END)
        checks = {"phi_ref": phi_ref, "method": f"curvedswim rk4, dt = {REFERENCE_DT:g} s"}
        half_step = curvedswim_run(self.setup, REFERENCE_CHECK_DT).phi_end
        checks[f"curvedswim rk4 dt = {REFERENCE_CHECK_DT:g} s"] = abs(half_step - phi_ref)
        if self.c_integrator:
            c_run = self.c_integrator.run(REFERENCE_DT, self.setup.default_output_dt)
            checks[f"C rk4 dt = {REFERENCE_DT:g} s"] = abs(c_run.phi_end - phi_ref)
        if self.settings.check_with_dop853:
            self.log(f"checking the reference against DOP853 at rtol {REFERENCE_DOP853_RTOL:g}")
            dop853 = solve_ivp_run(self.setup.hand, "DOP853", REFERENCE_DOP853_RTOL, atol=1e-16)
            checks[f"solve_ivp DOP853 rtol = {REFERENCE_DOP853_RTOL:g}, atol = 1e-16"] = abs(dop853.phi_end - phi_ref)
        worst = max(value for key, value in checks.items() if key not in ("phi_ref", "method"))
        if worst > 1e-10:
            raise BenchmarkError(f"the reference phi(1000 s) = {phi_ref!r} is not converged: {checks}")
        return checks

    # -- the parts ---------------------------------------------------------------------------

    def per_step_comparison(self) -> list[dict]:
        """curvedswim RK4 against the C RK4 at the same dt and sampling, interleaved.

        For each dt: ns per step of the whole 1000 s run, and the marginal ns per step,
        (time(1000 s) - time(100 s)) / (steps(1000 s) - steps(100 s)), which removes what
        does not grow with the run (for curvedswim: building the CasADi graph, generating and
        hashing the C source, loading the cached library, assembling the Trajectory; both
        runs use the same compiled library, as dt is the same).
        """
        output_dt = self.setup.default_output_dt
        competitors = {"curvedswim": lambda dt, t_end: curvedswim_run(self.setup, dt, "rk4", t_end)}
        if self.c_integrator:
            competitors["C"] = lambda dt, t_end: self.c_integrator.run(dt, output_dt, t_end)
            competitors["C shared"] = lambda dt, t_end: self.c_integrator.run(dt, output_dt, t_end, share_midpoint=True)
        jobs = {(name, dt, t_end): (lambda run=run, dt=dt, t_end=t_end: run(dt, t_end))
                for dt in self.settings.per_step_dts for t_end in (T_END, SHORT_T_END)
                for name, run in competitors.items()}
        self.log(f"per-step timing: dt = {', '.join(f'{dt:g}' for dt in self.settings.per_step_dts)} s, "
                 f"{T_END:g} s and {SHORT_T_END:g} s runs, best of {self.settings.repeats}")
        timings = time_interleaved(jobs, self.settings.repeats, warm_up=list(jobs), log=self.log)
        labels = {"curvedswim": ("curvedswim simulate rk4", "the public call; samples every period/64"),
                  "C": ("C RK4 (ctypes)", "textbook loop: gait at all 4 stages; same sampling"),
                  "C shared": ("C RK4 (ctypes), shared midpoint", "gait at 3 points per step, as CasADi's CSE")}
        comparison = []
        for dt in self.settings.per_step_dts:
            entry = {"dt": dt}
            for name in competitors:
                long, short = timings[(name, dt, T_END)], timings[(name, dt, SHORT_T_END)]
                marginal = (long.best - short.best) / (long.run.steps - short.run.steps)
                entry[name] = {"steps": long.run.steps, "seconds": long.best, "phi_end": long.run.phi_end,
                               "ns_per_step": long.best / long.run.steps * 1e9, "marginal_ns_per_step": marginal * 1e9,
                               "fixed_seconds": long.best - marginal * long.run.steps}
                label, note = labels[name]
                self.rows.append(Row(label, f"dt = {dt:g} s", T_END, long.run.steps, long.run.rhs_evaluations,
                                     long.best, long.repeats, self.error(long.run), note))
            if self.c_integrator:
                ours = entry["curvedswim"]
                agreement = max(abs(ours["phi_end"] - entry[name]["phi_end"]) for name in ("C", "C shared"))
                if agreement > 1e-10:
                    raise BenchmarkError(f"C and curvedswim RK4 at dt = {dt} disagree on phi(1000 s) by {agreement:.3g}")
                entry.update(phi_agreement=agreement, ratio=ours["ns_per_step"] / entry["C"]["ns_per_step"],
                             marginal_ratio=ours["marginal_ns_per_step"] / entry["C"]["marginal_ns_per_step"],
                             marginal_ratio_shared=ours["marginal_ns_per_step"] / entry["C shared"]["marginal_ns_per_step"])
            comparison.append(entry)
        return comparison

    def other_competitors(self):
        """solve_ivp at rtol 1e-8, pure-Python RK4 and the paper's Euler, interleaved."""
        hand, settings = self.setup.hand, self.settings
        jobs = {f"solve_ivp {method}": (lambda method=method: solve_ivp_run(hand, method, SOLVE_IVP_RTOLS[0]))
                for method in SOLVE_IVP_METHODS}
        jobs["pure-Python RK4"] = lambda: python_rk4_run(hand, 0.01, T_END)
        jobs["curvedswim simulate euler"] = lambda: curvedswim_run(self.setup, PAPER_EULER_STEP, "euler")
        jobs["curvedswim simulate adaptive"] = lambda: curvedswim_run(self.setup, 0.01, "adaptive")
        self.log(f"solve_ivp, pure-Python RK4 and Euler: best of {settings.slow_repeats}")
        timings = time_interleaved(jobs, settings.slow_repeats, warm_up=["curvedswim simulate euler", "curvedswim simulate adaptive"], log=self.log)
        for method in SOLVE_IVP_METHODS:
            timing = timings[f"solve_ivp {method}"]
            self.rows.append(Row(f"solve_ivp {method}", f"rtol = {SOLVE_IVP_RTOLS[0]:g}, atol = {SOLVE_IVP_ATOL:g}",
                                 T_END, timing.run.steps, timing.run.rhs_evaluations, timing.best, timing.repeats,
                                 self.error(timing.run), "Python rhs (math module); steps = accepted steps"))
        timing = timings["pure-Python RK4"]
        agreement = self.python_rk4_agreement(timing.run)
        self.rows.append(Row("pure-Python RK4", "dt = 0.01 s", T_END, timing.run.steps, timing.run.rhs_evaluations,
                             timing.best, timing.repeats, self.error(timing.run), "a plain loop, math module"))
        timing = timings["curvedswim simulate euler"]
        _, h = fixed_grid(T_END, PAPER_EULER_STEP)
        self.rows.append(Row("curvedswim simulate euler", f"h = {h:.6g} s (paper)", T_END, timing.run.steps,
                             timing.run.rhs_evaluations, timing.best, timing.repeats, self.error(timing.run),
                             "the paper's forward Euler"))
        timing = timings["curvedswim simulate adaptive"]
        self.rows.append(Row("curvedswim simulate adaptive", "CVODES (Adams), rtol = 1e-10, atol = 1e-13", T_END,
                             timing.run.steps, None, timing.best, timing.repeats, self.error(timing.run),
                             "steps = CVODES internal steps"))
        self.notes.append(f"pure-Python RK4 and curvedswim RK4 at dt = 0.01 s agree on phi(1000 s) "
                          f"to {agreement:.2g} rad (same scheme, same grid).")

    def python_rk4_agreement(self, python_run: Run) -> float:
        ours = curvedswim_run(self.setup, 0.01, "rk4", python_run.t_end).phi_end
        agreement = abs(ours - python_run.phi_end)
        if agreement > 1e-10:
            raise BenchmarkError(f"pure-Python and curvedswim RK4 disagree on phi(1000 s) by {agreement:.3g}")
        return agreement

    def equal_accuracy_comparison(self) -> dict:
        """The largest scanned RK4 dt with error <= EQUAL_ACCURACY, against the fastest
        solve_ivp method that reaches it (rtol tightened until it does)."""
        self.log(f"equal accuracy: scanning curvedswim rk4/rk6 dt and solve_ivp rtol for error <= {EQUAL_ACCURACY:g}")
        scans, chosen = {}, {}
        for label, method, samples, dts in EQUAL_ACCURACY_VARIANTS:
            scan = []
            for dt in sorted(dts):  # smallest first: the chosen dt must have every smaller dt passing too
                error = self.error(curvedswim_run(self.setup, dt, method, samples=samples))
                scan.append({"dt": dt, "error": error})
            for entry in scan:
                if entry["error"] > EQUAL_ACCURACY:
                    break
                chosen[label] = entry["dt"]
            if label not in chosen:
                raise BenchmarkError(f"no scanned {method} dt reaches an error of {EQUAL_ACCURACY:g}: {scan}")
            scans[label] = scan
        scan, chosen_dt = scans["rk4 (sampled)"], chosen["rk4 (sampled)"]
        needed = {}
        for method in SOLVE_IVP_METHODS:
            for rtol in SOLVE_IVP_RTOLS:
                error = self.error(solve_ivp_run(self.setup.hand, method, rtol))
                if error <= EQUAL_ACCURACY:
                    needed[method] = {"rtol": rtol, "error": error}
                    break
            else:
                needed[method] = None
        jobs = {"curvedswim": lambda: curvedswim_run(self.setup, chosen_dt)}
        for label, method, samples, _ in EQUAL_ACCURACY_VARIANTS[1:]:
            jobs[label] = (lambda dt=chosen[label], method=method, samples=samples:
                           curvedswim_run(self.setup, dt, method, samples=samples))
        if self.c_integrator:  # for scale: the same steps without simulate's fixed costs
            jobs["C"] = lambda: self.c_integrator.run(chosen_dt, self.setup.default_output_dt)
        jobs["pure-Python RK4"] = lambda: python_rk4_run(self.setup.hand, chosen_dt, T_END)  # for scale
        for method, found in needed.items():
            if found:
                jobs[method] = lambda method=method, rtol=found["rtol"]: solve_ivp_run(self.setup.hand, method, rtol)
        timings = time_interleaved(jobs, self.settings.repeats,
                                   warm_up=["curvedswim", *(v[0] for v in EQUAL_ACCURACY_VARIANTS[1:])], log=self.log)
        ours = timings["curvedswim"]
        _, dt = fixed_grid(T_END, chosen_dt)
        self.rows.append(Row("curvedswim simulate rk4", f"dt = {dt:g} s (largest scanned with error <= {EQUAL_ACCURACY:g})",
                             T_END, ours.run.steps, ours.run.rhs_evaluations, ours.best, ours.repeats,
                             self.error(ours.run), "equal accuracy"))
        methods = {}
        for method, found in needed.items():
            if found:
                timing = timings[method]
                methods[method] = {"rtol": found["rtol"], "error": self.error(timing.run), "seconds": timing.best,
                                   "nfev": timing.run.rhs_evaluations, "speedup": timing.best / ours.best}
                if found["rtol"] != SOLVE_IVP_RTOLS[0]:
                    self.rows.append(Row(f"solve_ivp {method}", f"rtol = {found['rtol']:g}, atol = {SOLVE_IVP_ATOL:g}",
                                         T_END, timing.run.steps, timing.run.rhs_evaluations, timing.best,
                                         timing.repeats, self.error(timing.run), "rtol tightened to reach equal accuracy"))
            else:
                methods[method] = {"rtol": None, "note": f"no rtol in {SOLVE_IVP_RTOLS} reaches {EQUAL_ACCURACY:g}"}
        reached = {method: entry for method, entry in methods.items() if entry.get("rtol")}
        fastest = min(reached, key=lambda method: reached[method]["seconds"]) if reached else None
        result = {"scan": scan, "dt": dt, "seconds": ours.best, "error": self.error(ours.run), "solve_ivp": methods,
                  "fastest_solve_ivp": fastest, "speedup": reached[fastest]["speedup"] if fastest else math.nan}
        variants = {}
        for label, method, samples, _ in EQUAL_ACCURACY_VARIANTS:
            timing = timings["curvedswim" if label == "rk4 (sampled)" else label]
            variants[label] = {"method": method, "samples": samples, "dt": fixed_grid(T_END, chosen[label])[1],
                               "scan": scans[label], "steps": timing.run.steps, "seconds": timing.best,
                               "error": self.error(timing.run),
                               "speedup": reached[fastest]["seconds"] / timing.best if fastest else math.nan}
            if label != "rk4 (sampled)":
                self.rows.append(Row(f"curvedswim simulate {label}", f"dt = {variants[label]['dt']:g} s "
                                     f"(largest scanned with error <= {EQUAL_ACCURACY:g})", T_END, timing.run.steps,
                                     timing.run.rhs_evaluations, timing.best, timing.repeats,
                                     self.error(timing.run), f"equal accuracy, samples={samples!r}"))
        result["variants"] = variants
        result.update(python_seconds=timings["pure-Python RK4"].best, python_error=self.error(timings["pure-Python RK4"].run))
        if self.c_integrator:
            c_seconds = timings["C"].best
            result.update(c_seconds=c_seconds, c_error=self.error(timings["C"].run),
                          c_speedup=reached[fastest]["seconds"] / c_seconds if fastest else math.nan)
        return result

    def convergence_study(self) -> dict:
        """Global error of phi at 3 periods and at 1000 s for Euler and RK4; fitted orders."""
        self.log("convergence study (SI S6)")
        period = self.setup.hand.period
        study = {}
        for label, t_end in (("3 periods", 3 * period), ("1000 s", T_END)):
            by_method = {}
            for method, dts in (("euler", [PAPER_EULER_STEP * factor for factor in self.settings.euler_convergence_steps]),
                                ("rk4", list(self.settings.rk4_convergence_dts))):
                points = []
                for dt in dts:
                    run = curvedswim_run(self.setup, dt, method, t_end)
                    points.append({"h": fixed_grid(t_end, dt)[1], "error": self.error(run)})
                by_method[method] = {"points": points, "order": fitted_order(points)}
            study[label] = {"t_end": t_end, **by_method}
        return study

    # -- all of it ---------------------------------------------------------------------------

    def run(self) -> Report:
        start = time.perf_counter()
        self.log("building the scenario and checking the hand-written model against curvedswim")
        self.setup = build_setup()
        compiler = find_c_compiler()
        with tempfile.TemporaryDirectory(prefix="curvedswim_bench_") as folder:
            if compiler:
                self.c_integrator = CIntegrator(self.setup.hand, Path(folder), compiler)
            else:
                self.notes.append("no C compiler (cc or gcc) on PATH: the C RK4 competitor was skipped.")
            self.log("reference phi(1000 s)")
            reference = self.check_reference()
            per_step = self.per_step_comparison()
            self.other_competitors()
            equal_accuracy = self.equal_accuracy_comparison()
            convergence = self.convergence_study()
        hand = self.setup.hand
        report = Report(
            scenario={"layout": "paper2022", "gait": "paper_gait (default)", "period_s": hand.period,
                      "tau_C": PAPER_TAU_C, "v_s": PAPER_V_S, "theta_g": PAPER_THETA_G, "tau_g": hand.tau_g,
                      "t_end_s": T_END, "R": hand.radius, "m_v": hand.m_v, "m_h": hand.m_h, "m_track": hand.m_track,
                      "total_mass": hand.total_mass, "quick": self.settings.quick},
            reference=reference, rows=self.rows, per_step=per_step, equal_accuracy=equal_accuracy,
            convergence=convergence, notes=self.notes)
        report.targets = targets(report)
        report.total_seconds = time.perf_counter() - start
        return report


def fitted_order(points: list[dict], floor: float = 1e-13) -> float:
    """The least-squares slope of log(error) against log(h), over errors above the round-off floor."""
    usable = [(p["h"], p["error"]) for p in points if p["error"] > floor]
    if len(usable) < 2:
        return math.nan
    h, error = np.log([u[0] for u in usable]), np.log([u[1] for u in usable])
    return float(np.polyfit(h, error, 1)[0])


def targets(report: Report) -> list[dict]:
    """The PASS/MISS lines."""
    lines = []
    measured = [entry for entry in report.per_step if "ratio" in entry]
    if measured:
        smallest = min(measured, key=lambda entry: entry["dt"])
        for what, key in (("whole simulate() call", "ratio"), ("marginal cost, fixed costs removed", "marginal_ratio")):
            ratio = smallest[key]
            lines.append({"target": f"RK4 per step within {PER_STEP_TARGET}x of C (dt = {smallest['dt']:g} s, {what})",
                          "value": f"{ratio:.2f}x", "status": "PASS" if ratio <= PER_STEP_TARGET else "MISS"})
    else:
        lines.append({"target": f"RK4 per step within {PER_STEP_TARGET}x of C", "value": "n/a (no C compiler)",
                      "status": "SKIP"})
    equal = report.equal_accuracy
    speedup = equal.get("speedup", math.nan)
    status = "MISS" if not speedup >= SPEEDUP_TARGET else ("PASS (stretch too)" if speedup >= SPEEDUP_STRETCH else "PASS")
    lines.append({"target": f">= {SPEEDUP_TARGET:g}x faster than the best solve_ivp at error <= {EQUAL_ACCURACY:g} "
                            f"(stretch {SPEEDUP_STRETCH:g}x)",
                  "value": f"{speedup:.1f}x over {equal.get('fastest_solve_ivp')}", "status": status})
    for label, entry in equal.get("variants", {}).items():
        if label == "rk4 (sampled)":
            continue  # the line above
        ratio = entry["speedup"]
        status = "MISS" if not ratio >= SPEEDUP_TARGET else ("PASS (stretch too)" if ratio >= SPEEDUP_STRETCH else "PASS")
        lines.append({"target": f"  the same, curvedswim {label} at dt = {entry['dt']:g} s",
                      "value": f"{ratio:.1f}x over {equal.get('fastest_solve_ivp')}", "status": status})
    return lines


# -- rendering -----------------------------------------------------------------------------

def _seconds(value: float) -> str:
    if value >= 1:
        return f"{value:.2f} s"
    if value >= 1e-3:
        return f"{value * 1e3:.1f} ms"
    return f"{value * 1e6:.0f} us"


def _maybe(value, template: str) -> str:
    return "-" if value is None or (isinstance(value, float) and not math.isfinite(value)) else template.format(value)


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    widths = [max(len(header[i]), *(len(row[i]) for row in rows)) for i in range(len(header))]
    line = lambda cells: "| " + " | ".join(cell.ljust(width) for cell, width in zip(cells, widths)) + " |"
    return [line(header), "|" + "|".join("-" * (width + 2) for width in widths) + "|", *(line(row) for row in rows)]


def render_markdown(report: Report) -> str:
    scenario = report.scenario
    out = ["# curvedswim simulation speed" + (" (quick)" if scenario["quick"] else ""), "",
           f"paper2022, default gait (T = {scenario['period_s']:g} s), smoothed Coulomb tau_C = {scenario['tau_C']:g} "
           f"(v_s = {scenario['v_s']:g} rad/s), theta_g = {scenario['theta_g']:g} rad, from rest to "
           f"{scenario['t_end_s']:g} s. Every competitor integrates the 4 states (phi, L, int phi dt, int L dt). "
           f"Times are the best of the stated repeats, run interleaved, warm (compiled code built beforehand). "
           f"error = |phi(1000 s) - phi_ref|, phi_ref = {report.reference['phi_ref']:.15g} rad "
           f"({report.reference['method']}).", "",
           "## Competitors", ""]
    rows = [[row.competitor, row.settings, _maybe(row.steps, "{:,}"), _maybe(row.rhs_evaluations, "{:,}"),
             _seconds(row.seconds), str(row.repeats), _maybe(row.ns_per_step, "{:,.0f}"), _maybe(row.error, "{:.2e}"),
             row.note] for row in report.rows]
    out += _table(["competitor", "settings", "steps", "rhs evals", "wall time", "best of", "ns/step",
                   "error (rad)", "note"], rows)
    if report.per_step and "ratio" in report.per_step[0]:
        out += ["", "## Per step: curvedswim RK4 vs hand-written C RK4 (same dt, same sampling, 4 states)", ""]
        rows = []
        for entry in report.per_step:
            ours, c, shared = entry["curvedswim"], entry["C"], entry["C shared"]
            rows.append([f"{entry['dt']:g}", f"{ours['steps']:,}", f"{ours['ns_per_step']:.0f}",
                         f"{ours['marginal_ns_per_step']:.0f}", _seconds(ours["fixed_seconds"]),
                         f"{c['ns_per_step']:.0f}", f"{c['marginal_ns_per_step']:.0f}",
                         f"{shared['marginal_ns_per_step']:.0f}", f"{entry['ratio']:.2f}x",
                         f"{entry['marginal_ratio']:.2f}x", f"{entry['marginal_ratio_shared']:.2f}x"])
        out += _table(["dt (s)", "steps", "curvedswim ns/step", "curvedswim marginal", "curvedswim fixed cost",
                       "C ns/step", "C marginal", "C shared-midpoint marginal", "ratio (whole run)",
                       "ratio (marginal)", "ratio (marginal, vs shared C)"], rows)
        out += ["", f"ns/step = wall time of the {T_END:g} s run / steps. marginal = (time({T_END:g} s) - "
                f"time({SHORT_T_END:g} s)) / (steps difference), which removes the cost that does not grow with "
                "the run; fixed cost = wall time - steps x marginal (for curvedswim: the CasADi graph, the C source "
                "and its hash, loading the cached library, the Trajectory)."]
    equal = report.equal_accuracy
    out += ["", f"## At equal accuracy (error <= {EQUAL_ACCURACY:g} rad at 1000 s)", "",
            "curvedswim rk4 dt scan: " + ", ".join(f"{entry['dt']:g} s -> {entry['error']:.1e}" for entry in equal["scan"]),
            ""]
    rows = [["curvedswim simulate rk4", f"dt = {equal['dt']:g} s", _seconds(equal["seconds"]), f"{equal['error']:.2e}",
             "1.0x"]]
    if "c_seconds" in equal:
        rows.append(["C RK4 (for scale)", f"dt = {equal['dt']:g} s", _seconds(equal["c_seconds"]),
                     f"{equal['c_error']:.2e}", f"{equal['c_seconds'] / equal['seconds']:.2f}x"])
    rows.append(["pure-Python RK4 (for scale)", f"dt = {equal['dt']:g} s", _seconds(equal["python_seconds"]),
                 f"{equal['python_error']:.2e}", f"{equal['python_seconds'] / equal['seconds']:.2f}x"])
    for method, entry in equal["solve_ivp"].items():
        if entry.get("rtol"):
            rows.append([f"solve_ivp {method}", f"rtol = {entry['rtol']:g} (needed)", _seconds(entry["seconds"]),
                         f"{entry['error']:.2e}", f"{entry['speedup']:.1f}x"])
        else:
            rows.append([f"solve_ivp {method}", entry["note"], "-", "-", "-"])
    out += _table(["competitor", "settings", "wall time", "error (rad)", "its time / curvedswim's"], rows)
    if equal.get("variants"):
        fastest = equal.get("fastest_solve_ivp")
        out += ["", f"Side by side, each at its largest scanned dt with error <= {EQUAL_ACCURACY:g} rad, against "
                f"the best solve_ivp ({fastest}; target {SPEEDUP_TARGET:g}x, stretch {SPEEDUP_STRETCH:g}x):", ""]
        vrows = [[label, f"dt = {entry['dt']:g} s", str(entry["steps"]), _seconds(entry["seconds"]),
                  f"{entry['error']:.2e}", f"{entry['speedup']:.1f}x",
                  "MISS" if not entry["speedup"] >= SPEEDUP_TARGET else "PASS"]
                 for label, entry in equal["variants"].items()]
        out += _table(["curvedswim simulate", "step", "steps", "wall time", "error (rad)",
                       f"{fastest} time / its", f">= {SPEEDUP_TARGET:g}x"], vrows)
        for label, entry in equal["variants"].items():
            if label != "rk4 (sampled)":
                out.append(f"{label} dt scan: " + ", ".join(f"{e['dt']:g} s -> {e['error']:.1e}" for e in entry["scan"]))
    out += ["", "## Convergence (SI S6): global error of phi against the reference", ""]
    rows = []
    for label, entry in report.convergence.items():
        for method in ("euler", "rk4"):
            points = entry[method]["points"]
            rows.append([label, method, f"{entry[method]['order']:.2f}",
                         ", ".join(f"{p['h']:.3g} -> {p['error']:.1e}" for p in points)])
    out += _table(["final time", "method", "fitted order", "h (s) -> error (rad)"], rows)
    out += ["", f"Euler at the paper's h = {PAPER_EULER_STEP:g} s: error " + ", ".join(
        f"{entry['euler']['points'][0]['error']:.2e} rad at {label} (t = {entry['t_end']:.5g} s)"
        for label, entry in report.convergence.items()) + "."]
    out += ["", "## Reference check", ""]
    out += _table(["against", "abs. difference (rad)"],
                  [[key, f"{value:.1e}"] for key, value in report.reference.items() if key not in ("phi_ref", "method")])
    out += ["", "## Targets", ""]
    out += _table(["target", "measured", "status"], [[t["target"], t["value"], t["status"]] for t in report.targets])
    if report.notes:
        out += ["", "Notes:", *(f"- {note}" for note in report.notes)]
    out += ["", f"Total run time: {report.total_seconds:.1f} s."]
    return "\n".join(out) + "\n"


def render_json(report: Report) -> str:
    def plain(value):
        if isinstance(value, Row):
            return {**{key: plain(item) for key, item in vars(value).items()}, "ns_per_step": value.ns_per_step}
        if isinstance(value, dict):
            return {str(key): plain(item) for key, item in value.items()}
        if isinstance(value, (list, tuple)):
            return [plain(item) for item in value]
        if isinstance(value, float) and not math.isfinite(value):
            return None
        return value

    return json.dumps({key: plain(value) for key, value in vars(report).items()}, indent=2) + "\n"


def plot_convergence(report: Report, path: Path):
    """Log-log error against h for Euler and RK4 at both final times, written atomically."""
    from curvedswim.files import new_figure, save_figure

    figure, axes = new_figure(figsize=(6.5, 4.5))
    for (label, entry), style in zip(report.convergence.items(), ("-", "--")):
        for method, color in (("euler", "tab:red"), ("rk4", "tab:blue")):
            points = entry[method]["points"]
            axes.loglog([p["h"] for p in points], [max(p["error"], 1e-17) for p in points], style, marker="o",
                        color=color, label=f"{method} at {label} (order {entry[method]['order']:.2f})")
    axes.axvline(PAPER_EULER_STEP, color="0.6", lw=0.8, ls=":", label="paper's h = 3.1e-4 s")
    axes.axhline(EQUAL_ACCURACY, color="0.6", lw=0.8, ls="-.", label=f"error {EQUAL_ACCURACY:g} rad")
    axes.set_xlabel("step h (s)")
    axes.set_ylabel(r"$|\phi(t) - \phi_{ref}(t)|$ (rad)")
    axes.set_title("paper2022, smoothed Coulomb: global error of phi")
    axes.legend(fontsize=7, loc="best")
    figure.tight_layout()
    save_figure(figure, path, dpi=130)


# -- command line ------------------------------------------------------------------------

def parse_arguments(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true",
                        help="smoke version (< 30 s): one repeat, dt = 0.01 only, pure-Python RK4 over 100 s, "
                             "no DOP853 reference check, fewer convergence points")
    parser.add_argument("--out", type=Path, metavar="FILE",
                        help="also write the report to FILE: JSON if it ends in .json, Markdown otherwise")
    parser.add_argument("--plot", type=Path, metavar="FILE", help="also save the convergence figure (PNG, PDF, ...)")
    parser.add_argument("--repeats", type=int, metavar="N", help="repeats per timing (default 5, 3 for slow jobs)")
    parser.add_argument("--dt", type=float, nargs="+", metavar="DT",
                        help="dt values (s) of the per-step C comparison (default 0.01 0.002)")
    return parser.parse_args(argv)


def main(argv=None) -> int:
    arguments = parse_arguments(argv)
    settings = Settings.for_mode(arguments.quick, arguments.dt, arguments.repeats)
    report = Study(settings).run()
    markdown = render_markdown(report)
    if arguments.out:
        from curvedswim.files import write_atomic

        write_atomic(arguments.out, render_json(report) if arguments.out.suffix.lower() == ".json" else markdown)
    if arguments.plot:
        plot_convergence(report, arguments.plot)
    print(markdown, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
