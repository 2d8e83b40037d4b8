"""The geometric phase without friction: one force-free cycle and its gait diagram (Fig. 1b),
the curvature map with the loops of several phase offsets (Fig. 2c) and the initial velocity
against phi_d (Fig. 3b).

The symmetry behind Fig. 3b's two starts.  The robot is its own mirror image under
theta_h -> -theta_h: the inertia I(s) is even and the internal momentum a(s, s_dot) odd in
theta_h, the friction law is odd in phi_dot and the well's torque -tau_g phi odd in phi, so the
mirror image of a run (theta_h -> -theta_h, phi -> -phi, L -> -L) is again a run.  The mirror
image of the sinusoid of phase offset phi_d,
(-A sin(w t), c + A sin(w t + phi_d)), is the sinusoid of phi_d - 180 deg started half a period
later: (A sin(w t + pi), c + A sin(w t + pi + phi_d - pi)).  So the mirror image of "null gait
(phi_d = 0) for 10 cycles, a blend of T/2, then phi_d + 180 deg", all started with theta_h rising,
is "the null gait of the other diagonal (phi_d = 180 deg) for 10 cycles, the blend, then phi_d",
every gait half a period later (theta_h falling first).  Its omega_i is exactly minus that of
phi_d + 180 deg started the present way; the tilt does not break this (its well is centred on
phi = 0, where every run starts).  The loop of -phi_d is that of +phi_d run backwards, not its
mirror image (the mirror image of the phi_d = 30 deg loop is the -150 deg loop), so only at
phi_d = +-90 deg is the mirrored start of -phi_d the mirror image of +phi_d's present start.
"""

from __future__ import annotations

import math

import numpy as np

from ..dynamics.environment import Environment
from ..files import new_figure
from ..gaits import Blend, Segment, Sequence
from ..gaits.periodic import Sinusoid
from ..paper import PAPER_TAU_C
from ..dynamics.simulate import simulate
from ..theory.averaged import Theory
from .core import PHASES_DEG, Reproduction

__all__ = ["FIG2C_PHASES_DEG", "NULL_CYCLES", "AVERAGED_CYCLES", "fig1b", "fig2c", "fig3b"]

FIG2C_PHASES_DEG = (-120, -60, 30, 90, 150)  # five different ellipses (+-phi_d share one)
HIGHLIGHTED_DEG = 90  # the loop whose enclosed area is hatched
CURVATURE_RESOLUTION = 150  # cells per side of the curvature map drawn and written
NULL_CYCLES = 10  # cycles of the null gait before the swimming gait (Fig. 3b)
AVERAGED_CYCLES = 3  # omega_i is the mean of phi_dot over these cycles after the blend
PRESENT, MIRRORED = "theta_h rising first", "theta_h falling first"


def _laid_out(figure):
    """``figure`` with its constrained layout computed once and then frozen: saving draws a
    figure three times (the clipped-text check, PNG, PDF), and the layout need not be redone."""
    figure.draw_without_rendering()
    figure.set_layout_engine("none")
    return figure


def fig1b(r: Reproduction):
    """phi(t) over one force-free cycle of phi_d = 90 deg, coloured by stroke (quarter of the
    cycle), and the gait diagram theta_v(theta_h) in the same colours, with the direction."""
    T = r.scenario.period  # s, the gait's period
    gait = r.gait()
    samples = 400  # per cycle, 100 per stroke
    run = simulate(r.sphere, gait, Environment(), T, T / 2000, "rk4", output_dt=T / samples)
    phase = Theory(r.sphere, gait, Environment()).omega_g * T  # rad
    theta_h, theta_v = run.shape[0], run.shape[1]
    figure, (upper, lower) = new_figure(
        2, 1, figsize=(6.4, 8.0), gridspec_kw={"height_ratios": [1.0, 1.6]}
    )
    figure.set_layout_engine("constrained")
    columns = {key: [] for key in ("t [s]", "theta_h [rad]", "theta_v [rad]", "phi [rad]")}
    columns["stroke"] = []
    quarter = samples // 4
    for stroke in range(4):
        inside = slice(stroke * quarter, (stroke + 1) * quarter + 1)  # shares its ends
        color = f"C{stroke}"
        label = f"stroke {stroke + 1}"
        upper.plot(run.t[inside], run.phi[inside], lw=2.5, color=color, label=label)
        lower.plot(theta_h[inside], theta_v[inside], lw=2.5, color=color, label=label)
        middle = stroke * quarter + quarter // 2
        lower.annotate(
            "",
            xy=(theta_h[middle + 2], theta_v[middle + 2]),
            xytext=(theta_h[middle - 2], theta_v[middle - 2]),
            arrowprops={"arrowstyle": "-|>", "color": color, "lw": 2, "mutation_scale": 22},
        )
        for key, values in zip(columns, (run.t, theta_h, theta_v, run.phi)):
            columns[key].extend(values[inside])
        columns["stroke"].extend([stroke + 1] * len(run.t[inside]))
    lower.plot(theta_h[0], theta_v[0], "ko", ms=6, label="start, $t = 0$")
    upper.axhline(0, color="0.8", lw=0.8, zorder=0)
    upper.set_xlabel("$t$ (s)")
    upper.set_ylabel(r"$\phi$ (rad)")
    upper.set_title(
        r"one force-free cycle, $\varphi_d = 90^\circ$: $\phi(T) = $"
        + f"{run.phi[-1]:.5f} rad"
        + r" $= \omega_g T$",
        fontsize=10,
    )
    upper.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    lower.set_aspect("equal")
    lower.set_xlabel(r"$\theta_h$ (rad)")
    lower.set_ylabel(r"$\theta_v$ (rad)")
    lower.set_title("gait diagram: the loop in shape space, strokes 1-4", fontsize=10)
    lower.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    r.save(_laid_out(figure), "fig1b_one_cycle")
    r.write_data(
        "fig1b_one_cycle",
        "one force-free cycle: phi(t) and the gait diagram, by stroke (quarter of the cycle; "
        "each stroke's end point is also the next one's first)",
        {"phi_d [deg]": 90.0, "T [s]": T, "method": "rk4", "dt [s]": T / 2000},
        columns,
    )
    r.add(
        "force-free phase per cycle",
        run.phi[-1],
        "rad",
        "simulation",
        f"RK4, T/2000, phi_d = 90 deg; omega_g T by quadrature = {phase:.10f} rad",
    )


def _signed_area(theta_h, theta_v) -> float:
    """The loop's area by the shoelace formula, rad^2: positive counter-clockwise."""
    return 0.5 * float(np.sum(theta_h * np.roll(theta_v, -1) - np.roll(theta_h, -1) * theta_v))


def fig2c(r: Reproduction):
    """The curvature map F(theta_h, theta_v) with the loops of several phi_d, each with its
    direction and omega_g T = the integral of F over what it encloses (counter-clockwise)."""
    from ..model.geometry import curvature_map

    T = r.scenario.period  # s, the gait's period
    s1, s2, F = curvature_map(r.sphere, CURVATURE_RESOLUTION)
    figure, axis = new_figure(figsize=(6.6, 7.0))
    figure.set_layout_engine("constrained")
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap, to_rgb

    light = ListedColormap(colormaps["Reds"](np.linspace(0.0, 0.6, 256)))  # the loops show on it
    (low_h, low_v), (high_h, high_v) = r.sphere.layout.lower, r.sphere.layout.upper
    mesh = axis.imshow(
        F,
        cmap=light,
        vmin=0,
        origin="lower",
        extent=(low_h, high_h, low_v, high_v),  # the cells' edges
        interpolation="bilinear",
    )
    figure.colorbar(mesh, ax=axis, label=r"curvature $F$ (rad$^{-1}$)", shrink=0.75)
    t = np.linspace(0, T, 401)
    loops = {key: [] for key in ("phi_d [deg]", "t [s]", "theta_h [rad]", "theta_v [rad]")}
    loops["omega_g T [rad]"] = []
    for index, degrees in enumerate(FIG2C_PHASES_DEG):
        gait = r.gait(degrees)
        shape = gait(t)[0]
        phase = Theory(r.sphere, gait, Environment(), samples=2048).omega_g * T
        color = f"C{index}"
        way = "counter-clockwise" if _signed_area(*shape[:, :-1]) > 0 else "clockwise"
        if degrees == HIGHLIGHTED_DEG:
            axis.fill(
                shape[0],
                shape[1],
                facecolor="none",
                edgecolor=(*to_rgb(color), 0.5),
                hatch="//",
                hatch_linewidth=0.6,
                lw=0,
            )
        axis.plot(
            shape[0],
            shape[1],
            color=color,
            lw=1.8,
            label=rf"$\varphi_d = {degrees}^\circ$: $\omega_g T = {phase:+.4f}$ rad, {way}",
        )
        # two arrows, at the loop's points farthest from the box's edges (and half a cycle on)
        margin = np.minimum.reduce(
            [shape[0] - low_h, high_h - shape[0], shape[1] - low_v, high_v - shape[1]]
        )
        first = int(np.argmax(margin[:200]))
        for k in (first, first + 200):
            axis.annotate(
                "",
                xy=(shape[0, k + 3], shape[1, k + 3]),
                xytext=(shape[0, k - 3], shape[1, k - 3]),
                arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.8, "mutation_scale": 18},
            )
        for key, values in zip(
            loops, ([degrees] * len(t), t, shape[0], shape[1], [phase] * len(t))
        ):
            loops[key].extend(values)
    pad = 0.04 * (high_h - low_h)  # rad: the loops touch the box; keep their lines whole
    axis.set_xlim(low_h - pad, high_h + pad)
    axis.set_ylim(low_v - pad, high_v + pad)
    axis.set_aspect("equal")
    axis.set_xlabel(r"$\theta_h$ (rad)")
    axis.set_ylabel(r"$\theta_v$ (rad)")
    axis.set_title(
        r"geometric phase $\omega_g T$ = integral of $F$ over the enclosed area"
        "\n"
        rf"(hatched: the $\varphi_d = {HIGHLIGHTED_DEG}^\circ$ loop's), positive counter-clockwise;"
        "\n"
        r"$\varphi_d \to -\varphi_d$ runs the same loop backwards",
        fontsize=10,
    )
    figure.legend(fontsize=8, loc="outside lower center", ncol=1)
    r.save(_laid_out(figure), "fig2c_curvature_map")
    settings = {"T [s]": T, "loop samples": len(t)}
    r.write_data(
        "fig2c_curvature_map",
        "the loops of several phi_d in shape space and their omega_g T (one row per sample)",
        settings,
        loops,
    )
    grid1, grid2 = np.meshgrid(s1, s2)
    r.write_data(
        "fig2c_curvature_map_curvature",
        "the curvature map drawn behind the loops, at the centres of a grid of cells",
        {"grid": f"{CURVATURE_RESOLUTION} x {CURVATURE_RESOLUTION} cells of the layout box"},
        {
            "theta_h [rad]": grid1.ravel(),
            "theta_v [rad]": grid2.ravel(),
            "F [1/rad]": F.ravel(),
        },
    )


def _half_period_later(gait: Sinusoid) -> Sinusoid:
    """The same sinusoid started half a period later: theta_h falling first."""
    return Sinusoid(gait.names, gait.period, gait.amplitude, gait.centre, gait.phase + math.pi)


def _null_gait(r: Reproduction, mirrored: bool) -> Sinusoid:
    """The null gait before the swimming gait: phi_d = 0, or (``mirrored``) its mirror image,
    the other diagonal (phi_d = 180 deg) half a period later."""
    return _half_period_later(r.gait(180.0)) if mirrored else r.gait(0.0)


def _before_switch(r: Reproduction, mirrored: bool) -> tuple[float, float]:
    """(phi (rad), L (kg m^2/s)) after NULL_CYCLES - 1 cycles of the null gait from rest, with
    friction and the well: the null gait is periodic, so every phi_d's run goes on from here
    (its last null cycle, the blend and the swimming gait) instead of repeating them."""
    T = r.scenario.period  # s
    null = _null_gait(r, mirrored)
    run = simulate(
        r.sphere, null, r.environment(), (NULL_CYCLES - 1) * T, T / 500, "rk4", output_dt=T
    )
    return float(run.phi[-1]), float(run.L[-1])


def _after_null(r: Reproduction, degrees: float, mirrored: bool, state) -> float:
    """omega_i (rad/s): phi's mean rate over AVERAGED_CYCLES cycles from the end of the T/2
    blend that follows NULL_CYCLES cycles of the null gait from rest, with friction and the
    well; ``state`` is :func:`_before_switch`'s.  ``mirrored``: the null gait of the other
    diagonal, every gait half a period later (the mirror image of the present start of
    phi_d + 180 deg; see the module's docstring)."""
    T = r.scenario.period  # s
    swim = _half_period_later(r.gait(degrees)) if mirrored else r.gait(degrees)
    switched = Sequence(
        [
            Segment(_null_gait(r, mirrored), cycles=1),  # the last null cycle
            Blend(T / 2),
            Segment(swim, cycles=AVERAGED_CYCLES),
        ]
    )
    start = T + T / 2  # s after the state, the end of the blend
    run = simulate(
        r.sphere,
        switched,
        r.environment(),
        start + AVERAGED_CYCLES * T,
        T / 500,
        "rk4",
        phi0=state[0],
        L0=state[1],
        output_dt=T / 2,
    )
    marks = [int(np.argmin(np.abs(run.t - (start + k * T)))) for k in (0, AVERAGED_CYCLES)]
    return float((run.phi[marks[1]] - run.phi[marks[0]]) / (AVERAGED_CYCLES * T))


def fig3b(r: Reproduction):
    """The initial velocity against phi_d: omega_g, the force-free first cycle, the cycles
    after a null gait with friction and tilt (theta_h rising first, and the mirror image:
    falling first), and the cylinder."""
    T = r.scenario.period  # s, the gait's period
    free_environment = Environment()
    series = {
        "force-free, first cycle": [],
        f"after a null gait, {PRESENT}": [],
        f"after a null gait, {MIRRORED}": [],
        "cylinder, force-free, first cycle": [],
    }
    omega_g = []
    states = {mirrored: _before_switch(r, mirrored) for mirrored in (False, True)}
    for degrees in PHASES_DEG:
        swim = r.gait(degrees)
        omega_g.append(Theory(r.sphere, swim, free_environment, samples=2048).omega_g)
        free = simulate(r.sphere, swim, free_environment, T, T / 500, "rk4", output_dt=T)
        cylinder = simulate(
            r.cylinder, r.gait(degrees, "cylinder"), free_environment, T, T / 500, "rk4",
            output_dt=T,
        )  # fmt: skip
        values = (
            free.phi[-1] / T,
            _after_null(r, degrees, False, states[False]),
            _after_null(r, degrees, True, states[True]),
            cylinder.phi[-1] / T,
        )
        for name, value in zip(series, values):
            series[name].append(value)
    degrees = np.array(PHASES_DEG, dtype=float)
    omega_g = np.array(omega_g)
    series = {name: np.array(values) for name, values in series.items()}
    fine = np.linspace(-170, 170, 69)
    curve = np.array(
        [Theory(r.sphere, r.gait(d), free_environment, samples=1024).omega_g for d in fine]
    )

    figure, axis = new_figure(figsize=(6.6, 6.0))
    figure.set_layout_engine("constrained")
    axis.plot(fine, curve, "k--", label=r"$\omega_g$ (geometric phase)")
    markers = {
        "force-free, first cycle": ("o", 7),
        f"after a null gait, {PRESENT}": ("s", 6),
        f"after a null gait, {MIRRORED}": ("D", 5),
        "cylinder, force-free, first cycle": ("^", 6),
    }
    labels = {
        "force-free, first cycle": "simulation, force-free, first cycle",
        f"after a null gait, {PRESENT}": r"after a null gait, $\theta_h$ rising first",
        f"after a null gait, {MIRRORED}": r"after a null gait, $\theta_h$ falling first "
        r"(mirror image of $\varphi_d \pm 180^\circ$)",
        "cylinder, force-free, first cycle": "cylinder, force-free, first cycle",
    }
    for name, values in series.items():
        marker, size = markers[name]
        axis.plot(degrees, values, marker, ms=size, label=labels[name])
    axis.axhline(0, color="0.8", lw=0.8, zorder=0)
    axis.set_xlabel(r"$\varphi_d$ (deg)")
    axis.set_ylabel(r"initial velocity $\omega_i$ (rad/s)")
    axis.set_title(
        rf"after a null gait: $\tau_C = {PAPER_TAU_C * 1e3:.1f}\times 10^{{-3}}$ "
        r"kg m$^2$/s$^2$ and the tilt well;"
        "\n"
        rf"$\omega_i$ = mean $\dot\phi$ over the first {AVERAGED_CYCLES} cycles of the swimming "
        "gait,\n"
        rf"from the end of the $T/2$ blend that follows {NULL_CYCLES} cycles of the null gait",
        fontsize=9,
    )
    figure.legend(fontsize=8, loc="outside lower center", ncol=2)
    r.save(_laid_out(figure), "fig3b_initial_velocity")

    columns = {"series": [], "phi_d [deg]": [], "omega_i [rad/s]": [], "omega_g [rad/s]": []}
    columns["omega_i / omega_g"] = []
    rows = [("omega_g, formula", fine, curve, curve)]
    rows += [(name, degrees, values, omega_g) for name, values in series.items()]
    for name, phases, values, reference in rows:
        columns["series"].extend([name] * len(phases))
        columns["phi_d [deg]"].extend(phases)
        columns["omega_i [rad/s]"].extend(values)
        columns["omega_g [rad/s]"].extend(reference)
        columns["omega_i / omega_g"].extend(
            np.divide(values, reference, out=np.full(len(values), np.nan), where=reference != 0)
        )
    r.write_data(
        "fig3b_initial_velocity",
        "initial velocity omega_i against phi_d (one row per phi_d and series; omega_g is the "
        "sphere's, also on the cylinder's rows; theta_h rising first: the null gait phi_d = 0 "
        "then phi_d; theta_h falling first: the null gait phi_d = 180 deg then phi_d, every gait "
        "half a period later, the mirror image of phi_d + 180 deg rising first)",
        {
            "T [s]": T,
            "tau_C [kg m^2/s^2]": PAPER_TAU_C,
            "theta_g [rad]": r.scenario.theta_g,
            "null cycles": NULL_CYCLES,
            "blend [s]": T / 2,
            "averaged cycles": AVERAGED_CYCLES,
            "method": "rk4",
            "dt [s]": T / 500,
        },
        columns,
    )
    r.add(
        "max |omega_i - omega_g|, force-free first cycle",
        np.max(np.abs(series["force-free, first cycle"] - omega_g)),
        "rad/s",
        "simulation",
    )
    window = (
        f"mean over {AVERAGED_CYCLES} cycles from the end of the T/2 blend after "
        f"{NULL_CYCLES} null cycles; tau_C and the tilt well"
    )
    for start in (PRESENT, MIRRORED):
        ratios = series[f"after a null gait, {start}"] / omega_g
        for phi_d, ratio in zip(PHASES_DEG, ratios):
            r.add(
                f"omega_i / omega_g after a null gait, phi_d = {phi_d} deg, {start} "
                "(paper: omega_i matches omega_g in both directions)",
                ratio,
                "",
                "simulation",
                window,
            )
    r.add(
        "max |omega_i| on the cylinder (paper: no significant net movement)",
        np.max(np.abs(series["cylinder, force-free, first cycle"])),
        "rad/s",
        "simulation",
    )
