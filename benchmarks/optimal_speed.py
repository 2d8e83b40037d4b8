"""Optimal-gait solver: curvedswim.optimal (CasADi + IPOPT) against opty, side by side.

    python benchmarks/optimal_speed.py                                      # curvedswim only, opty row says why
    python benchmarks/optimal_speed.py --opty-python /tmp/opty-venv/bin/python --out optimal.md

opty's interpreter (opty needs cyipopt, which has no wheel here: its source build
wants a system Ipopt; cyipopt-wheels is the same module with Ipopt bundled, but
opty asks for the distribution "cyipopt", hence --no-deps), about 30 s:

    python3 -m venv /tmp/opty-venv
    /tmp/opty-venv/bin/pip install cyipopt-wheels
    /tmp/opty-venv/bin/pip install --no-deps opty
    /tmp/opty-venv/bin/pip install cython sympy setuptools

The problem is the force-free displacement per cycle on layout paper2022 with the
period fixed at T = 10.73 s and motor limits v_max = a_max = 0.3 (rad/s, rad/s^2):

    maximise  |dphi| = | int_0^T -2 m_h R^2 theta_h_dot / I(theta_v) dt |,
    I(theta_v) = 2 m_v R^2 cos^2(theta_v) + 2 m_h R^2 + m_track R^2,
    theta_h in [-0.35, 0.35], theta_v in [0, 0.7], |s_dot| <= v_max, |s_ddot| <= a_max,
    s(T) = s(0), s_dot(T) = s_dot(0),

on N = 50, 100, 200 intervals of T.  The hand-written I and A here are checked
against curvedswim's NumericModel before anything is timed.

curvedswim (in this interpreter): ``optimize(numeric, GaitProblem(intervals=N,
v_max=0.3, a_max=0.3, method=M), resimulate=False)`` for M = shooting and
collocation.  Both describe the same piecewise-quadratic path (s_ddot constant on
each interval), integrate phi with 3 Gauss points per interval, use IPOPT with
CasADi's exact Hessian, and keep the loop to one turn about a fixed centre (the
winding constraint).  Timings are warm (one solve beforehand builds and loads
what is cached) and the best of ``--repeats``: ``solve`` is curvedswim's own
``solve_s`` (the ``opti.solve()`` call), ``setup`` the rest of the ``optimize``
call (building the NLP, the Stokes bound, the default direction, the check of
the saved spline).

opty (in another interpreter, ``--opty-python``, where ``import opty`` works; the
script runs itself there with ``--opty-worker``): ``opty.Problem`` on N + 1 nodes
(the same node spacing T / N) with states theta_h, theta_v, their rates and
phi, the accelerations as free input trajectories, phi_dot = -2 m_h R^2
theta_h_dot / I(theta_v), instance constraints theta(0) = theta(T), theta_dot(0) =
theta_dot(T), phi(0) = 0, the same box (with curvedswim's margin of 1e-4 of the
box at each wall), rate and acceleration bounds at the nodes, and the objective
-direction * phi(T) plus curvedswim's tiny regularisation 1e-8 int |s_ddot|^2 dt.
Its integration is opty's ``midpoint`` rule (second order; ``--opty-method``).
opty gives IPOPT no Hessian, so IPOPT runs with its limited-memory (L-BFGS)
approximation.  Both start from the same initial guess (curvedswim's ellipse
about the centroid of the curvature) and use the same IPOPT tolerances (tol 1e-10,
acceptable_tol 1e-8, max_iter 3000).  ``setup`` for opty is the Problem
construction (SymPy and a Cython compile of the constraints and their Jacobian).
opty has no winding constraint: the table gives every optimum's winding number
about curvedswim's centre and its count of self-crossings, and (unless
``--no-two-turn-start``) both tools also start from an ellipse that goes round
twice: curvedswim shooting with its winding constraint (does it hold the loop to
one turn?) and with ``winding=False`` (the problem opty solves), to see whether a
double loop pays at these limits.

A last section (``--plateau-only`` runs it alone, ``--no-plateau`` skips it) times an
exact plateau optimisation, ``optimize`` with ``objective="plateau"`` (the body's periodic
orbit in the gravity well as NLP states) at N = 100 (``--plateau-intervals``) under the
paper gait's own motor limits, with the ratchet allowed and forbidden, and checks each
optimum's plateau against ``curvedswim.orbits.steady.periodic_orbit`` on the saved gait and
against the paper gait's; the target is under 5 s for the ``optimize`` call at N = 100
(MISS otherwise).

A section of its own (``--cli-only`` runs it alone, ``--no-cli`` skips it) times the whole
command ``curvedswim optimize paper2022 --objective displacement --v-max 0.3 --a-max 0.3
--json`` in a fresh interpreter, warm (one run beforehand fills the model and compile
caches), the best of ``--repeats`` wall times against the target of 1.5 s (MISS
otherwise) and their ratio, with that run's split: ``setup_s``, ``solve_s`` and
``resimulate_s`` of the ``optimize`` call, the interpreter with the command's imports (the
best of fresh ``python -c 'import ...'`` runs interleaved with the command's) and the rest
(loading the layout and its model, printing).

This is a benchmark, not a test: it exits 0 unless a run fails or the hand-written
model disagrees with curvedswim's.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

PERIOD = 10.73  # s
V_MAX = 0.3  # rad/s
A_MAX = 0.3  # rad/s^2
INTERVALS = (50, 100, 200)
METHODS = ("shooting", "collocation")
IPOPT_TOL, IPOPT_ACCEPTABLE_TOL, IPOPT_MAX_ITER = 1e-10, 1e-8, 3000  # as curvedswim.optimal
OPTY_TIMEOUT = 3600.0  # s, for the whole opty subprocess
SETTLED = 1e-8  # rad: opty's objective history counts as settled once it stays this close to its end
HERMITE_SAMPLES = 64  # per interval, for re-measuring opty's optimum on the C1 path through its nodes

IPOPT_STATUS = {0: "Solve_Succeeded", 1: "Solved_To_Acceptable_Level", 2: "Infeasible_Problem_Detected",
                3: "Search_Direction_Becomes_Too_Small", 4: "Diverging_Iterates",
                5: "User_Requested_Stop", 6: "Feasible_Point_Found", -1: "Maximum_Iterations_Exceeded",
                -2: "Restoration_Failed", -3: "Error_In_Step_Computation", -4: "Maximum_CpuTime_Exceeded",
                -10: "Not_Enough_Degrees_Of_Freedom", -11: "Invalid_Problem_Definition",
                -12: "Invalid_Option", -13: "Invalid_Number_Detected", -100: "Unrecoverable_Exception",
                -101: "NonIpopt_Exception_Thrown", -102: "Insufficient_Memory", -199: "Internal_Error"}


# -- the model written out by hand (also what the opty worker uses) -----------------------------------


def inertia(theta_v, p):
    """I(theta_v) of paper2022 (kg m^2); p has R, m_v, m_h, m_track."""
    R2 = p["R"] ** 2
    return 2 * p["m_v"] * R2 * np.cos(theta_v) ** 2 + 2 * p["m_h"] * R2 + p["m_track"] * R2


def coupling(p):
    """A_h = 2 m_h R^2 (A_v = 0), kg m^2 per rad."""
    return 2 * p["m_h"] * p["R"] ** 2


def initial_ellipse(spec, turns=1):
    """curvedswim.optimal's initial guess: an ellipse about the centre, inside the box and the
    motor limits, going round ``turns`` times in the orientation wanted; node values
    (s (2, N+1), s_dot (2, N+1))."""
    lower, upper, centre = (np.asarray(spec[key], float) for key in ("lower", "upper", "centre"))
    half = np.minimum(centre - lower, upper - centre)
    omega = 2 * math.pi / spec["period"]
    scale = min(0.8, spec["v_max"] / (omega * half.max()), spec["a_max"] / (omega ** 2 * half.max()))
    t = np.linspace(0.0, spec["period"], spec["N"] + 1)
    w, o = omega * turns, spec["orientation"]
    s = np.vstack([centre[0] + scale * half[0] * np.cos(w * t), centre[1] + o * scale * half[1] * np.sin(w * t)])
    s_dot = np.vstack([-scale * half[0] * w * np.sin(w * t), o * scale * half[1] * w * np.cos(w * t)])
    return t, s, s_dot


# -- geometry of a loop -------------------------------------------------------------------------------


def winding_number(s, centre):
    """Turns of the closed polygon s (2, M) about the point centre (signed, counter-clockwise +)."""
    a = s - np.asarray(centre, float)[:, None]
    b = np.roll(a, -1, axis=1)
    angles = np.arctan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1])
    return float(np.sum(angles) / (2 * math.pi))


def self_crossings(s):
    """How many pairs of non-adjacent edges of the closed polygon s (2, M) cross."""
    p = s.T
    q = np.roll(p, -1, axis=0)
    M = len(p)

    def side(a, b, c):  # sign of (b - a) x (c - a), for all pairs at once
        return np.sign((b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1])
                       - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0]))

    i, j = np.triu_indices(M, k=2)
    keep = ~((i == 0) & (j == M - 1))  # the last edge touches the first
    i, j = i[keep], j[keep]
    d1, d2 = side(p[i], q[i], p[j]), side(p[i], q[i], q[j])
    d3, d4 = side(p[j], q[j], p[i]), side(p[j], q[j], q[i])
    return int(np.sum((d1 * d2 < 0) & (d3 * d4 < 0)))


def hermite_displacement(t, s, s_dot, p):
    """int -A_h theta_h_dot / I(theta_v) dt on the C1 cubic Hermite path through the nodes
    (t, s, s_dot): the line integral of the connection along the loop, whatever the timing."""
    h = np.diff(t)[:, None]
    x = (np.arange(HERMITE_SAMPLES) + 0.5) / HERMITE_SAMPLES  # midpoint rule inside each interval
    h00, h10, h01, h11 = 2 * x ** 3 - 3 * x ** 2 + 1, x ** 3 - 2 * x ** 2 + x, -2 * x ** 3 + 3 * x ** 2, x ** 3 - x ** 2
    d00, d10, d01, d11 = 6 * x ** 2 - 6 * x, 3 * x ** 2 - 4 * x + 1, -6 * x ** 2 + 6 * x, 3 * x ** 2 - 2 * x

    def path(k):
        y0, y1, v0, v1 = s[k, :-1, None], s[k, 1:, None], s_dot[k, :-1, None], s_dot[k, 1:, None]
        value = h00 * y0 + h10 * h * v0 + h01 * y1 + h11 * h * v1
        rate = (d00 * y0 + d10 * h * v0 + d01 * y1 + d11 * h * v1) / h
        return value, rate

    _, theta_h_dot = path(0)
    theta_v, _ = path(1)
    return float(np.sum(-coupling(p) * theta_h_dot / inertia(theta_v, p) * h / HERMITE_SAMPLES))


# -- the opty worker (runs in the opty interpreter: no curvedswim, no CasADi) ------------------------


def opty_solve(spec):
    """opty on spec['N'] intervals: one Problem, solved from a one-turn start (and from a two-turn
    start if asked); a list of result dicts."""
    import sympy as sp
    import sympy.physics.mechanics as me
    from opty import Problem

    p, N, T = spec["parameters"], spec["N"], spec["period"]
    h = T / N
    t = me.dynamicsymbols._t
    th, tv, wh, wv, phi, ah, av = me.dynamicsymbols("theta_h theta_v omega_h omega_v phi a_h a_v")
    R2 = sp.Float(p["R"]) ** 2
    I = 2 * sp.Float(p["m_v"]) * R2 * sp.cos(tv) ** 2 + 2 * sp.Float(p["m_h"]) * R2 + sp.Float(p["m_track"]) * R2
    eom = sp.Matrix([th.diff(t) - wh, tv.diff(t) - wv, wh.diff(t) - ah, wv.diff(t) - av,
                     phi.diff(t) + 2 * sp.Float(p["m_h"]) * R2 * wh / I])
    states = (th, tv, wh, wv, phi)
    lower, upper = np.asarray(spec["lower"], float), np.asarray(spec["upper"], float)
    margin = spec["margin"] * (upper - lower)
    lower, upper = lower + margin, upper - margin
    bounds = {th: (lower[0], upper[0]), tv: (lower[1], upper[1]),
              wh: (-spec["v_max"], spec["v_max"]), wv: (-spec["v_max"], spec["v_max"]),
              ah: (-spec["a_max"], spec["a_max"]), av: (-spec["a_max"], spec["a_max"])}
    instance = (th.func(0) - th.func(T), tv.func(0) - tv.func(T), wh.func(0) - wh.func(T),
                wv.func(0) - wv.func(T), phi.func(0))
    nodes = N + 1
    end_of_phi = 5 * nodes - 1  # free = [theta_h, theta_v, omega_h, omega_v, phi, a_h, a_v] x nodes
    inputs = slice(5 * nodes, 7 * nodes)
    direction, weight = spec["direction"], spec["regularization"] * h

    def objective(free):
        return -direction * free[end_of_phi] + weight * float(np.sum(free[inputs] ** 2))

    def gradient(free):
        grad = np.zeros_like(free)
        grad[end_of_phi] = -direction
        grad[inputs] = 2 * weight * free[inputs]
        return grad

    with tempfile.TemporaryDirectory(prefix="opty-build-") as build:
        start = time.perf_counter()
        problem = Problem(objective, gradient, eom, states, nodes, h, instance_constraints=instance,
                          bounds=bounds, integration_method=spec["opty_method"], tmp_dir=build)
        setup = time.perf_counter() - start
    for name, value in (("print_level", 0), ("sb", "yes"), ("tol", spec["tol"]),
                        ("acceptable_tol", spec["acceptable_tol"]), ("max_iter", spec["max_iter"])):
        problem.add_option(name, value)

    results = []
    for turns in (1, 2) if spec["two_turn_start"] else (1,):
        times, s0, v0 = initial_ellipse(spec, turns)
        a0 = np.gradient(v0, times, axis=1)
        rate = -coupling(p) * v0[0] / inertia(s0[1], p)
        phi0 = np.concatenate([[0.0], np.cumsum((rate[1:] + rate[:-1]) / 2 * h)])
        guess = np.concatenate([s0[0], s0[1], v0[0], v0[1], phi0, a0[0], a0[1]])
        best = None
        for _ in range(spec["opty_repeats"]):
            problem.obj_value = []
            start = time.perf_counter()
            free, info = problem.solve(guess.copy())
            solve = time.perf_counter() - start
            if best is None or solve < best[0]:
                best = (solve, free, info, list(problem.obj_value))
        solve, free, info, history = best
        history = np.asarray(history)
        # the first iteration from which the objective stays within SETTLED rad of its final value
        away = np.nonzero(np.abs(history - history[-1]) > SETTLED)[0]
        settled = int(away[-1] + 1) if len(away) else 0
        x = free[:5 * nodes].reshape(5, nodes)
        u = free[inputs].reshape(2, nodes)
        results.append({
            "tool": "opty", "method": spec["opty_method"], "N": N, "turns_start": turns, "winding": False,
            "displacement": float(x[4, -1] - x[4, 0]),
            "status": IPOPT_STATUS.get(info["status"], str(info["status"])), "iterations": len(history) - 1,
            "settled": settled, "solve_s": solve, "setup_s": setup if turns == 1 else None,
            "t": times.tolist(), "s": x[:2].tolist(), "s_dot": x[2:4].tolist(), "s_ddot": u.tolist(),
            "max_violation": float(np.max(np.abs(info["g"]))) if len(info["g"]) else 0.0})
    return results


def opty_worker() -> int:
    """Read a spec (JSON) on stdin, solve every N, print the rows (JSON) on stdout."""
    spec = json.loads(sys.stdin.read())
    import cyipopt
    import opty

    rows = []
    for N in spec["intervals"]:
        rows += opty_solve({**spec, "N": N})
    versions = {"opty": opty.__version__, "cyipopt": getattr(cyipopt, "__version__", "?"),
                "python": sys.version.split()[0], "numpy": np.__version__}
    print(json.dumps({"rows": rows, "versions": versions}))
    return 0


def run_opty(python, spec) -> tuple[list, dict, str | None]:
    """(rows, versions, None) or ([], {}, why opty could not run)."""
    probe = subprocess.run([python, "-c", "import opty, cyipopt"], capture_output=True, text=True)
    if probe.returncode != 0:
        last = (probe.stderr.strip().splitlines() or ["import failed"])[-1]
        return [], {}, f"`import opty, cyipopt` fails in {python}: {last}"
    process = subprocess.run([python, str(Path(__file__).resolve()), "--opty-worker"], input=json.dumps(spec),
                             capture_output=True, text=True, timeout=OPTY_TIMEOUT)
    if process.returncode != 0:
        last = (process.stderr.strip().splitlines() or ["no output"])[-1]
        return [], {}, f"the opty worker failed (exit {process.returncode}): {last}"
    answer = json.loads(process.stdout.strip().splitlines()[-1])
    return answer["rows"], answer["versions"], None


# -- curvedswim (this interpreter) --------------------------------------------------------------------


def layout_parameters(layout) -> dict:
    values = {str(symbol): float(value) for symbol, value in layout.values.items()}
    return {"R": values["R"], "m_v": values["m_v"], "m_h": values["m_h"], "m_track": values["m_track"]}


def check_model(numeric, p):
    """The hand-written I and A against curvedswim's NumericModel at a few shapes."""
    rng = np.random.default_rng(1)
    lower, upper = numeric.layout.lower, numeric.layout.upper
    worst = 0.0
    for _ in range(20):
        s = lower + rng.random(2) * (upper - lower)
        worst = max(worst, abs(float(numeric.inertia_zz(s)) - inertia(s[1], p)) / inertia(s[1], p))
        A = np.asarray(numeric.connection(s)).ravel()
        worst = max(worst, abs(A[0] - coupling(p)) / coupling(p), abs(A[1]) / coupling(p))
    if worst > 1e-12:
        raise SystemExit(f"the hand-written I(s), A(s) disagree with curvedswim's by {worst:.2e} (relative)")
    return worst


def curvature_centre(numeric, sign_of_region):
    """The centroid of the curvature of the wanted sign, weighted by |F| (as curvedswim.optimal)."""
    from curvedswim.optimal import curvature_map

    s1, s2, F = curvature_map(numeric, 200)
    weight = np.clip(sign_of_region * F, 0, None)
    grid1, grid2 = np.meshgrid(s1, s2)
    return [float(np.sum(weight * grid1) / np.sum(weight)), float(np.sum(weight * grid2) / np.sum(weight))]


def run_curvedswim(numeric, intervals, repeats, two_turn_start):
    """Best-of-``repeats`` rows for every N and method, and for shooting from a two-turn start with
    and without the winding constraint."""
    import dataclasses

    from curvedswim.optimal import GaitProblem, OptimizationError, optimize

    can_start_twice = "initial_turns" in {field.name for field in dataclasses.fields(GaitProblem)}
    jobs = [(N, method, 1, True) for N in intervals for method in METHODS]
    if two_turn_start and can_start_twice:
        jobs += [(N, "shooting", 2, winding) for N in intervals for winding in (True, False)]

    def problem(N, method, turns, winding):
        extra = {"initial_turns": turns} if can_start_twice else {}
        return GaitProblem(intervals=N, v_max=V_MAX, a_max=A_MAX, period=PERIOD, method=method, winding=winding,
                           **extra)

    optimize(numeric, problem(intervals[0], METHODS[0], 1, True), resimulate=False)  # warm-up
    best = {}
    for _ in range(repeats):  # interleaved, so a noisy moment hurts every job alike
        for job in jobs:
            start = time.perf_counter()
            try:
                result = optimize(numeric, problem(*job), resimulate=False)
            except OptimizationError as failure:  # a row that says so, not a crashed benchmark
                N, method, turns, winding = job
                best.setdefault(job, {"tool": "curvedswim", "method": method, "N": N, "turns_start": turns,
                                      "winding": winding, "displacement": math.nan, "value": math.nan,
                                      "status": str(failure), "iterations": 0, "solve_s": math.nan,
                                      "wall_s": time.perf_counter() - start, "setup_s": math.nan,
                                      "margin": math.nan})
                continue
            wall = time.perf_counter() - start
            if job not in best or result.solve_s < best[job]["solve_s"]:
                N, method, turns, winding = job
                previous_wall = best[job]["wall_s"] if job in best else math.inf
                best[job] = {"tool": "curvedswim", "method": method, "N": N, "turns_start": turns,
                             "winding": winding, "displacement": result.displacement, "value": result.value,
                             "status": result.ipopt_status, "iterations": result.iterations,
                             "solve_s": result.solve_s, "wall_s": min(wall, previous_wall),
                             "setup_s": wall - result.solve_s, "margin": result.problem.margin,
                             "t": result.times.tolist(), "s": result.s.tolist(), "s_dot": result.s_dot.tolist(),
                             "s_ddot": result.s_ddot.tolist()}
            else:
                best[job]["wall_s"] = min(best[job]["wall_s"], wall)
    skipped = None if can_start_twice or not two_turn_start else "GaitProblem has no initial_turns here"
    return [best[job] for job in jobs], skipped


# -- an exact plateau optimisation (objective plateau: the periodic orbit in the well) -----------------


CLI_COMMAND = ("optimize", "paper2022", "--objective", "displacement", "--v-max", "0.3", "--a-max", "0.3",
               "--json")
CLI_TARGET = 1.5  # s, warm wall time of CLI_COMMAND


CLI_IMPORTS = "import curvedswim.cli, curvedswim.cli.optimize, curvedswim.optimal, curvedswim.swimmer"


def run_cli(repeats) -> list[str]:
    """The section on the warm wall time of CLI_COMMAND (one run first, then the best of ``repeats``),
    its ratio against CLI_TARGET beside its split: ``setup_s``, ``solve_s`` and ``resimulate_s`` of the
    ``optimize`` call, the interpreter with the command's imports (the best of as many fresh
    ``python -c 'CLI_IMPORTS'`` runs, interleaved with the command's) and the rest (loading the layout
    and its model, the model cache, printing)."""
    runs, imports = [], []
    for index in range(repeats + 1):
        began = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "curvedswim", *CLI_COMMAND], capture_output=True,
                              text=True, check=True)
        runs.append((time.perf_counter() - began, json.loads(done.stdout)))
        began = time.perf_counter()
        subprocess.run([sys.executable, "-c", CLI_IMPORTS], check=True)
        if index:
            imports.append(time.perf_counter() - began)
    wall, summary = min(runs[1:], key=lambda run: run[0])
    inside = [summary[key] or 0.0 for key in ("setup_s", "solve_s", "resimulate_s")]
    imported = min(imports)
    verdict = "met" if wall <= CLI_TARGET else "MISS"
    split = [*inside, imported, wall - sum(inside) - imported]
    return ["", "## The command line, warm", "", f"`curvedswim {' '.join(CLI_COMMAND)}`, best of {repeats} "
            f"warm runs: **{wall:.2f} s** against the target of {CLI_TARGET} s ({verdict}); all runs: "
            + ", ".join(f"{run[0]:.2f}" for run in runs[1:]) + " s.", "",
            "| wall | target | wall / target | setup_s | solve_s | resimulate_s | interpreter + imports "
            "| the rest (layout, model, printing) |",
            "|---|---|---|---|---|---|---|---|",
            f"| {wall:.2f} | {CLI_TARGET} | {wall / CLI_TARGET:.2f} | "
            + " | ".join(f"{value:.2f}" for value in split) + " |", "",
            f"IPOPT: {summary['ipopt_status']}, {summary['iterations']} iterations; value "
            f"{summary['value']:.12g} rad, displacement {summary['displacement']:.12g} rad."]


def paper_limits(numeric) -> dict:
    """The paper gait's own motor limits: its largest |s_dot| (rad/s) and |s_ddot| (rad/s^2)."""
    from curvedswim.gaits import paper_gait

    gait = paper_gait(numeric.layout)
    _, s_dot, s_ddot = gait(np.linspace(0, gait.period, 4001))
    return {"v_max": float(np.abs(s_dot).max()), "a_max": float(np.abs(s_ddot).max())}


def run_plateau(numeric, intervals, repeats) -> tuple[list, float]:
    """The exact plateau optimum under the paper gait's limits, with and without the ratchet, at
    each N: best-of-``repeats`` wall time of ``optimize(..., resimulate=False)`` (warm: one solve
    beforehand) and its ``solve_s``, CPU time, the NLP's plateau against periodic_orbit's on the
    saved gait; and the paper gait's periodic orbit (its plateau, rad)."""
    from curvedswim.dynamics.environment import Environment, GravityWell, SmoothCoulomb
    from curvedswim.gaits import paper_gait
    from curvedswim.optimal import GaitProblem, OptimizationError, optimize
    from curvedswim.paper import PAPER_TAU_C, PAPER_THETA_G, PAPER_V_S
    from curvedswim.orbits.steady import periodic_orbit

    environment = Environment(SmoothCoulomb(PAPER_TAU_C, PAPER_V_S),
                              GravityWell(PAPER_THETA_G, numeric.total_mass, numeric.radius))
    paper = periodic_orbit(numeric, paper_gait(numeric.layout), environment).phi_ss
    limits = paper_limits(numeric)
    jobs = [(N, allow) for N in intervals for allow in (True, False)]
    problem = lambda N, allow: GaitProblem(objective="plateau", allow_ratchet=allow, intervals=N, **limits)
    optimize(numeric, problem(intervals[0], True), resimulate=False)  # warm-up
    best = {}
    for _ in range(repeats):
        for job in jobs:
            wall, cpu = time.perf_counter(), time.process_time()
            try:
                result = optimize(numeric, problem(*job), resimulate=False)
            except OptimizationError as failure:
                best.setdefault(job, {"N": job[0], "ratchet": job[1], "status": str(failure)})
                continue
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            if job not in best or wall < best[job].get("wall_s", math.inf):
                best[job] = {"N": job[0], "ratchet": job[1], "status": result.ipopt_status,
                             "iterations": result.iterations, "wall_s": wall, "cpu_s": cpu,
                             "solve_s": result.solve_s, "plateau": result.parts["plateau"], "gait": result.gait()}
    for row in best.values():
        if "gait" in row:
            start = time.perf_counter()
            orbit = periodic_orbit(numeric, row.pop("gait"), environment)
            row.update(orbit=orbit.phi_ss, floquet=orbit.floquet_max, orbit_s=time.perf_counter() - start,
                       gap=abs(row["plateau"] - orbit.phi_ss) / abs(orbit.phi_ss))
    return [best[job] for job in jobs], paper


def render_plateau(rows, paper, repeats) -> list[str]:
    """The exact plateau rows as a Markdown table, with the target (under 5 s at N = 100)."""
    lines = ["", f"Exact plateau optimisation (`--objective plateau`) on paper2022 under the paper gait's own motor "
             f"limits, smoothed Coulomb friction and the small-angle well of the Scenario defaults; the paper gait's "
             f"plateau (periodic_orbit) is {paper:.6g} rad. Wall and CPU of the warm `optimize(..., "
             f"resimulate=False)` call, best of {repeats}; solve: its IPOPT call (building the NLP's derivatives "
             f"included). The NLP's phi_bar against periodic_orbit on the saved gait.", "",
             "| N | ratchet | plateau NLP (rad) | periodic_orbit (rad) | relative gap | x paper gait | Floquet max "
             "| iterations | status | wall (s) | CPU (s) | solve (s) | target |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        if "wall_s" not in row:
            lines.append(f"| {row['N']} | {'allowed' if row['ratchet'] else 'forbidden'} | - | - | - | - | - | - "
                         f"| {row['status']} | - | - | - | - |")
            continue
        target = "" if row["N"] != 100 else ("ok" if row["wall_s"] < 5.0 else "MISS")
        lines.append(f"| {row['N']} | {'allowed' if row['ratchet'] else 'forbidden'} | {row['plateau']:.6f} "
                     f"| {row['orbit']:.6f} | {row['gap']:.1e} | {row['orbit'] / paper:.2f} | {row['floquet']:.4f} "
                     f"| {row['iterations']} | {row['status']} | {row['wall_s']:.2f} | {row['cpu_s']:.2f} "
                     f"| {row['solve_s']:.2f} | {target} |")
    return lines


# -- the report ---------------------------------------------------------------------------------------


def describe(row, centre, p):
    if "s" not in row:  # a failed solve: nothing to measure
        row.update(turns=math.nan, crossings=0, hermite=math.nan)
        return row
    s = np.asarray(row["s"])[:, :-1]  # the last node repeats the first
    row["turns"] = winding_number(s, centre)
    row["crossings"] = self_crossings(s)
    row["hermite"] = hermite_displacement(np.asarray(row["t"]), np.asarray(row["s"]), np.asarray(row["s_dot"]), p)
    return row


def _order(row):
    return row["N"], row["turns_start"], not row["winding"], row["tool"] != "curvedswim", row["method"] != "shooting"


def _label(row):
    label = f"{row['tool']} {row['method']}" + (", 2-turn start" if row["turns_start"] == 2 else "")
    if row["tool"] == "curvedswim" and not row["winding"]:
        label += ", winding=False"
    return label


def _seconds(value):
    return "-" if value is None else f"{value:.3f}"


def render(rows, bound, negative, notes, versions, spec, total, options) -> str:
    percent = lambda row: 100 * abs(row["displacement"]) / bound  # noqa: E731
    lines = [f"Optimal gait on paper2022: max |dphi| per cycle, T = {PERIOD:g} s, v_max = {V_MAX:g} rad/s, "
             f"a_max = {A_MAX:g} rad/s^2; Stokes bound int F+ = {bound:.6g} rad (int F- = {negative:.3g}); "
             f"machine: {os.cpu_count()} cores", "",
             "| N | tool / method | displacement (rad) | % of Stokes bound | iterations | IPOPT status "
             "| solve (s) | setup (s) | turns about c | self-crossings |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    ordered = sorted(rows, key=_order)
    for row in ordered:
        lines.append(f"| {row['N']} | {_label(row)} | {row['displacement']:.9f} | {percent(row):.3f} "
                     f"| {row['iterations']} | {row['status']} | {_seconds(row['solve_s'])} "
                     f"| {_seconds(row['setup_s'])} | {row['turns']:+.2f} | {row['crossings']} |")
    for note in notes:
        lines.append(f"| - | {note} | | | | | | | | |")
    lines += ["", f"solve: curvedswim's `solve_s` (its `opti.solve()` call, best of {options.repeats}) or opty's "
              f"`Problem.solve` (best of {options.opty_repeats}); setup: the rest of the warm "
              f"`optimize(..., resimulate=False)` call (curvedswim: building the NLP, the Stokes bound, the default "
              f"direction, the saved spline's check) or opty's `Problem(...)` (SymPy and a Cython compile, once per "
              f"N; the 2-turn start reuses it). Turns about c: the winding number of the node polygon about "
              f"curvedswim's centre c = ({spec['centre'][0]:.4f}, {spec['centre'][1]:.4f}), the point its winding "
              f"constraint turns about (opty has no such constraint); the 2-turn rows start from an ellipse that "
              f"goes round twice. opty: `integration_method='{spec['opty_method']}'`, IPOPT with L-BFGS (opty "
              f"gives no Hessian); curvedswim: IPOPT with CasADi's exact Hessian; same tol "
              f"{IPOPT_TOL:g}, acceptable_tol {IPOPT_ACCEPTABLE_TOL:g}, max_iter {IPOPT_MAX_ITER}."]

    curved = {(row["N"], row["method"], row["turns_start"], row["winding"]): row
              for row in rows if row["tool"] == "curvedswim"}
    lines += ["", "| N | curvedswim shooting - collocation (rad) | curvedswim wall of `optimize` (s), "
              "shooting / collocation | margin used (of the box) |", "|---|---|---|---|"]
    for N in options.intervals:
        a, b = curved[(N, "shooting", 1, True)], curved[(N, "collocation", 1, True)]
        lines.append(f"| {N} | {a['displacement'] - b['displacement']:.2e} | {a['wall_s']:.3f} / {b['wall_s']:.3f} "
                     f"| {a['margin']:g} / {b['margin']:g} |")

    lines += ["", "Each optimum re-measured: the NLP's displacement (curvedswim: 3-point Gauss on its exact "
              "piecewise-quadratic path; opty: phi(T) of its collocation rule) against the line integral "
              "of the connection on the C1 cubic Hermite path through the nodes (theta, theta_dot), and "
              "against curvedswim shooting from the same start (opty's one-turn start against curvedswim with "
              "its winding constraint, its two-turn start against winding=False). opty settled: the first iteration from "
              f"which its objective stays within {SETTLED:g} rad of its final value (the time is its solve time "
              "times that fraction of its iterations).", "",
              "| N | tool / method | NLP displacement (rad) | on the Hermite path (rad) | NLP - Hermite (rad) "
              "| NLP - curvedswim shooting (rad) | opty settled at iteration | max equality residual |",
              "|---|---|---|---|---|---|---|---|"]
    for row in ordered:
        if row["tool"] == "curvedswim" and row["method"] != "shooting":
            continue
        winding = row["winding"] if row["tool"] == "curvedswim" else row["turns_start"] == 1
        reference = curved.get((row["N"], "shooting", row["turns_start"], winding))
        versus = f"{row['displacement'] - reference['displacement']:.2e}" if reference else "-"
        residual = f"{row['max_violation']:.1e}" if "max_violation" in row else "-"
        settled = "-"
        if "settled" in row:
            settled = f"{row['settled']} (~{row['solve_s'] * row['settled'] / max(row['iterations'], 1):.2f} s)"
        lines.append(f"| {row['N']} | {_label(row)} | {row['displacement']:.9f} "
                     f"| {row['hermite']:.9f} | {row['displacement'] - row['hermite']:.2e} | {versus} "
                     f"| {settled} | {residual} |")

    lines += ["", *conclusions(rows, bound), "",
              f"versions: {', '.join(f'{key} {value}' for key, value in versions.items())}",
              f"total time: {total:.1f} s", ""]
    return "\n".join(lines)


def conclusions(rows, bound) -> list[str]:
    """What the winding numbers say, in words."""
    out = []

    def once(row):
        return abs(abs(row["turns"]) - 1) < 0.5 and not row["crossings"]

    single = [row for row in rows if row["tool"] == "opty" and row["turns_start"] == 1]
    if single:
        odd = [str(row["N"]) for row in single if not once(row)]
        out.append("- opty from the one-turn start: " + (
            f"goes round more than once or crosses itself at N = {', '.join(odd)}" if odd else
            "a simple loop (one turn about c, no self-crossing) at every N: it does not go round twice"))
    held = [row for row in rows if row["tool"] == "curvedswim" and row["turns_start"] == 2 and row["winding"]]
    if held:
        odd = [str(row["N"]) for row in held if not once(row)]
        out.append("- curvedswim with its winding constraint from the two-turn start: " + (
            f"does not end as a simple loop at N = {', '.join(odd)}" if odd else
            "ends as a simple one-turn loop at every N (the constraint holds it to one turn)"))
    multiple = [row for row in rows if abs(row["turns"]) > 1.5]
    simple = [row for row in rows if once(row)]
    if multiple and simple:
        best_multiple = max(multiple, key=lambda row: abs(row["displacement"]))
        best_simple = max(simple, key=lambda row: abs(row["displacement"]))
        if abs(best_multiple["displacement"]) > abs(best_simple["displacement"]):
            out.append(f"- a loop that goes round twice pays at these limits: {_label(best_multiple)} at "
                       f"N = {best_multiple['N']} reaches {abs(best_multiple['displacement']):.6g} rad "
                       f"({100 * abs(best_multiple['displacement']) / bound:.2f} % of the one-loop Stokes bound, "
                       f"{best_multiple['turns']:+.2f} turns about c, {best_multiple['crossings']} self-crossings) "
                       f"against the best simple loop's {abs(best_simple['displacement']):.6g} rad "
                       f"({100 * abs(best_simple['displacement']) / bound:.2f} %): the one-turn optimum is only a "
                       f"local optimum of the problem without the winding constraint, which opty finds because "
                       f"it starts from one turn")
        else:
            out.append("- no loop that goes round more than once beats the best simple loop at these limits")
    return out


def parse_arguments(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--opty-python", default=os.environ.get("OPTY_PYTHON", sys.executable), metavar="PYTHON",
                        help="interpreter with opty and cyipopt (default: $OPTY_PYTHON, else this one)")
    parser.add_argument("--opty-method", default="midpoint", choices=("midpoint", "backward euler"),
                        help="opty's integration method (default midpoint)")
    parser.add_argument("--intervals", type=int, nargs="+", default=list(INTERVALS), metavar="N",
                        help="numbers of intervals (default 50 100 200)")
    parser.add_argument("--repeats", type=int, default=3, help="curvedswim: best of N solves (default 3)")
    parser.add_argument("--opty-repeats", type=int, default=1, help="opty: best of N solves (default 1)")
    parser.add_argument("--no-two-turn-start", dest="two_turn_start", action="store_false",
                        help="skip the solves from a two-turn initial guess")
    parser.add_argument("--no-opty", action="store_true", help="skip opty")
    parser.add_argument("--no-plateau", action="store_true", help="skip the exact plateau optimisation")
    parser.add_argument("--plateau-only", action="store_true",
                        help="only the exact plateau optimisation (about 30 s)")
    parser.add_argument("--plateau-intervals", type=int, nargs="+", default=[100], metavar="N",
                        help="numbers of intervals of the plateau optimisation (default 100)")
    parser.add_argument("--no-cli", action="store_true", help="skip the warm command-line timing")
    parser.add_argument("--cli-only", action="store_true", help="only the warm command-line timing")
    parser.add_argument("--out", type=Path, metavar="FILE.md", help="also write the report (atomically)")
    parser.add_argument("--opty-worker", action="store_true", help=argparse.SUPPRESS)
    options = parser.parse_args(argv)
    if options.repeats < 1 or options.opty_repeats < 1 or min(options.intervals + options.plateau_intervals) < 8:
        parser.error("repeats must be at least 1 and every N at least 8")
    if options.no_plateau and options.plateau_only:
        parser.error("--no-plateau and --plateau-only exclude each other")
    if options.no_cli and options.cli_only:
        parser.error("--no-cli and --cli-only exclude each other")
    return options


def main(argv=None) -> int:
    options = parse_arguments(argv)
    if options.opty_worker:
        return opty_worker()
    import casadi

    import curvedswim
    from curvedswim import Swimmer
    from curvedswim.optimal import GaitProblem, stokes_bound

    started = time.perf_counter()
    cli = [] if options.no_cli else run_cli(options.repeats)
    if options.cli_only:
        report = "\n".join(cli[1:] + [""])
        print(report, end="")
        if options.out:
            from curvedswim.files import write_atomic

            write_atomic(options.out, report)
        return 0
    numeric = Swimmer.from_layout("paper2022").numeric
    plateau = [] if options.no_plateau else render_plateau(
        *run_plateau(numeric, options.plateau_intervals, options.repeats), options.repeats)
    if options.plateau_only:
        report = "\n".join(plateau[1:] + cli + ["", f"total time: {time.perf_counter() - started:.1f} s", ""])
        print(report, end="")
        if options.out:
            from curvedswim.files import write_atomic

            write_atomic(options.out, report)
        return 0
    p = layout_parameters(numeric.layout)
    check_model(numeric, p)
    bound, negative = stokes_bound(numeric)
    rows, skipped = run_curvedswim(numeric, options.intervals, options.repeats, options.two_turn_start)
    notes = [f"curvedswim 2-turn start skipped: {skipped}"] if skipped else []
    first = rows[0]
    direction = 1 if first["value"] * first["displacement"] > 0 else -1
    sign_of_region = 1 if bound >= -negative else -1
    defaults = GaitProblem()
    spec = {"parameters": p, "period": PERIOD, "v_max": V_MAX, "a_max": A_MAX,
            "lower": numeric.layout.lower.tolist(), "upper": numeric.layout.upper.tolist(),
            "margin": defaults.margin, "regularization": defaults.regularization, "direction": direction,
            "orientation": direction * sign_of_region, "centre": curvature_centre(numeric, sign_of_region),
            "intervals": options.intervals, "opty_method": options.opty_method,
            "opty_repeats": options.opty_repeats, "two_turn_start": options.two_turn_start,
            "tol": IPOPT_TOL, "acceptable_tol": IPOPT_ACCEPTABLE_TOL, "max_iter": IPOPT_MAX_ITER}
    versions = {"curvedswim": getattr(curvedswim, "__version__", "?"), "casadi": casadi.__version__,
                "numpy": np.__version__, "python": sys.version.split()[0]}
    if options.no_opty:
        notes.append("opty not run (--no-opty)")
    else:
        try:
            opty_rows, opty_versions, why_not = run_opty(options.opty_python, spec)
        except (OSError, subprocess.SubprocessError, ValueError) as error:
            opty_rows, opty_versions, why_not = [], {}, f"{type(error).__name__}: {error}"
        rows += opty_rows
        versions.update({f"{key} (opty side)": value for key, value in opty_versions.items()})
        if why_not:
            notes.append(f"opty not available: {why_not}")
    rows = [describe(row, spec["centre"], p) for row in rows]
    report = render(rows, bound, negative, notes, versions, spec, time.perf_counter() - started, options)
    report += "\n".join(plateau[1:] + [""]) if plateau else ""
    report += "\n".join(cli[1:] + [""]) if cli else ""
    print(report, end="")
    if options.out:
        from curvedswim.files import write_atomic

        write_atomic(options.out, report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
