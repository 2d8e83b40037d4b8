"""Reproduce the paper's simulations and analyses: figures and a table of theory against simulation.

The paper's experimental data are not public: every figure here is made from
this package's simulations and theory, with the paper's parameters (see
docs/conventions.md; its gait period and amplitudes are assumptions).  Each
figure is written as PNG and PDF; the summary table as Markdown and CSV, each
number with its source ("formula", "simulation", "averaged law").

    curvedswim reproduce [--out DIR] [--only NAME ...]

Figures (:data:`FIGURES`): fig1b, fig2c, fig3b, fig4a, fig4b, fig5a, fig5b, s5, s6, s7;
``map`` (beyond the paper: phi_ss over tau_C and phi_d, with the orbits' stability) and
``table``.  Simulations use the paper's smoothed Coulomb law (SI S6) with RK4 unless a
figure says otherwise; fig4b, fig5b, s7 and map are drawn from exact periodic orbits
(:mod:`curvedswim.reproduce_steady`).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .environment import Environment
from .files import new_figure, write_atomic
from .gaits import Blend, Segment, Sequence, horizontal_null_gait
from .reproduce_steady import fig4b_5b_s7, plateau_map
from .scenario import PAPER_EULER_STEP, PAPER_TAU_C, Scenario
from .simulate import simulate
from .swimmer import Swimmer
from .theory import Theory

__all__ = ["FIGURES", "Reproduction", "reproduce"]

DT = 0.01  # s, RK4
PHASES_DEG = (-150, -120, -90, -60, -30, 30, 60, 90, 120, 150)


@dataclass
class Reproduction:
    """The two robots, the paper's scenario and the rows of the summary table as figures add them.

    ``swimmers`` holds the sphere (paper2022) and the cylinder (cylinder2022); ``sphere`` and
    ``cylinder`` are their numeric models.  ``scenario`` is the paper's (:class:`Scenario`'s
    defaults): its sinusoid of period PAPER_PERIOD (an assumption: the paper does not publish
    it), smoothed Coulomb friction of PAPER_TAU_C and the gravity well of PAPER_THETA_G.
    """

    out: Path
    rows: list = field(default_factory=list)  # (quantity, value, unit, source, note)
    written: list = field(default_factory=list)
    scenario: Scenario = field(default_factory=Scenario)

    def __post_init__(self):
        self.swimmers = {
            "sphere": Swimmer.from_layout("paper2022"),
            "cylinder": Swimmer.from_layout("cylinder2022"),
        }
        self.sphere = self.swimmers["sphere"].numeric
        self.cylinder = self.swimmers["cylinder"].numeric

    def gait(self, degrees: float = 90.0, robot: str = "sphere"):
        """The scenario's sinusoid with phase offset phi_d = ``degrees`` on the sphere or the
        cylinder."""
        return self.scenario.replace(phase_offset_deg=degrees).build_gait(
            self.swimmers[robot].layout
        )

    def environment(self, tau_c=PAPER_TAU_C, sharp=False):
        """The sphere's gravity well with the smoothed (or, ``sharp``, the sharp) Coulomb law of
        tau_c."""
        friction = "coulomb" if sharp else "smooth"
        return self.scenario.replace(friction=friction, tau_c=tau_c).build_environment(self.sphere)

    def add(self, quantity, value, unit, source, note=""):
        self.rows.append((quantity, float(value), unit, source, note))

    def save(self, figure, name):
        """Write ``figure`` as NAME.png and NAME.pdf, atomically."""
        import io

        for suffix in ("png", "pdf"):
            path = self.out / f"{name}.{suffix}"
            buffer = io.BytesIO()
            figure.savefig(buffer, format=suffix, dpi=130)
            write_atomic(path, buffer.getvalue())
            self.written.append(path)


# -- the figures -----------------------------------------------------------------------------------


def fig1b(r: Reproduction):
    """phi(t) over one force-free cycle, coloured by stroke quarter, and the gait diagram."""
    T = r.scenario.period  # s, the gait's period
    gait = r.gait()
    run = simulate(r.sphere, gait, Environment(), T, T / 2000, "rk4", output_dt=T / 400)
    figure, (upper, lower) = new_figure(2, 1, sharex=True, figsize=(6.5, 5.5))
    for quarter in range(4):
        inside = (run.t >= quarter * T / 4) & (run.t <= (quarter + 1) * T / 4)
        upper.plot(
            run.t[inside],
            run.phi[inside],
            lw=2.5,
            color=f"C{quarter}",
            label=f"stroke {quarter + 1}",
        )
    upper.set_ylabel(r"$\phi$ (rad)")
    upper.set_title(
        r"one force-free cycle, $\varphi_d = 90^\circ$: net $\Delta\phi = $"
        + f"{run.phi[-1]:.4f} rad",
        fontsize=10,
    )
    upper.legend(fontsize=8)
    lower.plot(run.t, run.shape[0], label=r"$\theta_h$")
    lower.plot(run.t, run.shape[1], label=r"$\theta_v$")
    lower.set_xlabel("$t$ (s)")
    lower.set_ylabel("motor angle (rad)")
    lower.legend(fontsize=8)
    figure.tight_layout()
    r.save(figure, "fig1b_one_cycle")
    r.add(
        "force-free phase per cycle",
        run.phi[-1],
        "rad",
        "simulation",
        "RK4, T/2000, phi_d = 90 deg",
    )


def fig2c(r: Reproduction):
    """The curvature (height function) map with the loops of several phi_d and their phases."""
    from .geometry import curvature_map

    T = r.scenario.period  # s, the gait's period

    s1, s2, F = curvature_map(r.sphere, 300)
    figure, axis = new_figure(figsize=(6.2, 5.2))
    # rasterized: a PDF of the mesh's vector cells took 15 s to write
    mesh = axis.pcolormesh(s1, s2, F, cmap="Reds", shading="auto", rasterized=True)
    figure.colorbar(mesh, ax=axis, label=r"curvature $F$ (rad$^{-1}$)")
    t = np.linspace(0, T, 400)
    for index, degrees in enumerate((30, 60, 90, 120, 150)):
        gait = r.gait(degrees)
        shape = gait(t)[0]
        phase = Theory(r.sphere, gait, Environment(), samples=2048).omega_g * T
        axis.plot(
            shape[0],
            shape[1],
            color=f"C{index}",
            lw=1.6,
            label=rf"$\varphi_d$ = {degrees}$^\circ$: $\omega_g T$ = {phase:.4f} rad",
        )
    axis.set_xlabel(r"$\theta_h$ (rad)")
    axis.set_ylabel(r"$\theta_v$ (rad)")
    axis.legend(fontsize=7, loc="lower center")
    axis.set_title("geometric phase = area integral of the curvature", fontsize=10)
    figure.tight_layout()
    r.save(figure, "fig2c_curvature_map")


def fig3b(r: Reproduction):
    """The initial velocity against phi_d: omega_g, the force-free first cycle, the first
    cycle after a null gait with friction and tilt, and the cylinder."""
    T = r.scenario.period  # s, the gait's period
    null = r.gait(0.0)
    environment = r.environment()
    rows = []
    for degrees in PHASES_DEG:
        swim = r.gait(degrees)
        omega_g = Theory(r.sphere, swim, Environment(), samples=2048).omega_g
        free = simulate(r.sphere, swim, Environment(), T, T / 500, "rk4", output_dt=T).phi[-1] / T
        switched = Sequence([Segment(null, cycles=10), Blend(T / 2), Segment(swim, cycles=4)])
        start = 10 * T + T / 2
        run = simulate(
            r.sphere, switched, environment, start + 3 * T, T / 500, "rk4", output_dt=T / 500
        )
        marks = [int(np.argmin(np.abs(run.t - (start + k * T)))) for k in (0, 3)]
        after_null = (run.phi[marks[1]] - run.phi[marks[0]]) / (3 * T)
        cylinder_gait = r.gait(degrees, "cylinder")
        cylinder = (
            simulate(r.cylinder, cylinder_gait, Environment(), T, T / 500, "rk4", output_dt=T).phi[
                -1
            ]
            / T
        )
        rows.append((degrees, omega_g, free, after_null, cylinder))
    degrees, omega_g, free, after_null, cylinder = map(np.array, zip(*rows))
    figure, axis = new_figure(figsize=(6.5, 4.5))
    fine = np.linspace(-170, 170, 69)
    curve = [Theory(r.sphere, r.gait(d), Environment(), samples=1024).omega_g for d in fine]
    axis.plot(fine, curve, "k--", label=r"$\omega_g$ (geometric phase)")
    axis.plot(degrees, free, "o", label="simulation, force-free, first cycle")
    axis.plot(
        degrees,
        after_null,
        "s",
        label=r"simulation, after a null gait, $\tau_C$ = 3.4e-3, first 3 cycles",
    )
    axis.plot(degrees, cylinder, "^", label="cylinder, force-free")
    axis.axhline(0, color="0.8", lw=0.8)
    axis.set_xlabel(r"$\varphi_d$ (deg)")
    axis.set_ylabel(r"initial velocity $\omega_i$ (rad/s)")
    axis.legend(fontsize=7)
    figure.tight_layout()
    r.save(figure, "fig3b_initial_velocity")
    r.add(
        "max |omega_i - omega_g|, force-free",
        np.max(np.abs(free - omega_g)),
        "rad/s",
        "simulation vs formula",
    )
    r.add(
        "omega_i / omega_g after a null gait, phi_d = 90 deg",
        after_null[degrees == 90][0] / omega_g[degrees == 90][0],
        "",
        "simulation",
        "friction and tilt: start-up is not force-free (see the issue-4 note)",
    )
    r.add("max |omega_i| on the cylinder", np.max(np.abs(cylinder)), "rad/s", "simulation")


def fig4a(r: Reproduction):
    """phi(t) and phi_bar for several phi_d at tau_C = 3.4e-3, the cylinder as an inset."""
    figure, axis = new_figure(figsize=(7, 4.5))
    environment = r.environment()
    for index, degrees in enumerate((30, 60, 90, 120)):
        gait = r.gait(degrees)
        run = simulate(r.sphere, gait, environment, 1000.0, DT, "rk4")
        axis.plot(run.t, run.phi, color=f"C{index}", lw=0.3, alpha=0.5)
        axis.plot(
            run.t, run.phi_bar, color=f"C{index}", lw=2, label=rf"$\varphi_d$ = {degrees}$^\circ$"
        )
        if degrees == 90:
            r.add(
                "phi_ss, phi_d = 90 deg, tau_C = 3.4e-3 (smoothed)",
                run.steady_state().phi_ss,
                "rad",
                "simulation",
                "RK4 0.01 s, 1000 s",
            )
    axis.set_xlabel("$t$ (s)")
    axis.set_ylabel(r"$\phi$, $\bar\phi$ (rad)")
    axis.legend(fontsize=8, loc="lower left")
    inset = axis.inset_axes([0.62, 0.55, 0.35, 0.38])
    run = simulate(r.cylinder, r.gait(robot="cylinder"), environment, 1000.0, DT, "rk4")
    inset.plot(run.t, run.phi, lw=0.3, color="0.5")
    inset.plot(run.t, run.phi_bar, lw=1.5, color="k")
    inset.set_title("cylinder", fontsize=8)
    inset.tick_params(labelsize=6)
    axis.set_title(
        r"$\tau_C$ = 3.4e-3 kg m$^2$/s$^2$, $\theta_g$ = 1.2e-4 rad (smoothed Coulomb)", fontsize=10
    )
    figure.tight_layout()
    r.save(figure, "fig4a_plateau")


def fig5a(r: Reproduction):
    """phi and L through null -> swim -> null at tau_C = 2.3e-3 and 8.9e-3."""
    T = r.scenario.period  # s, the gait's period
    null, swim = r.gait(0.0), r.gait()
    sequence = Sequence(
        [
            Segment(null, cycles=5),
            Blend(T / 2),
            Segment(swim, cycles=70),
            Blend(T / 2),
            Segment(null, cycles=40),
        ]
    )
    figure, axes = new_figure(2, 2, sharex=True, figsize=(9, 5.5))
    for column, tau_c in enumerate((2.3e-3, 8.9e-3)):
        run = simulate(r.sphere, sequence, r.environment(tau_c), sequence.period, DT, "rk4")
        swim_end = 5 * T + T / 2 + 70 * T
        window = (run.t > swim_end - 20 * T) & (run.t < swim_end) & np.isfinite(run.phi_bar)
        phi_ss, L_ss = np.mean(run.phi_bar[window]), np.mean(run.L_bar[window])
        axes[0, column].plot(run.t, run.phi, lw=0.3, color="0.6")
        axes[0, column].plot(run.t, run.phi_bar, "k", lw=1.5)
        axes[0, column].set_title(
            rf"$\tau_C$ = {tau_c:g}: $\phi_{{ss}}$ = {phi_ss:.3f} rad, "
            rf"$L_{{ss}}$ = {L_ss:.2e}",
            fontsize=9,
        )
        axes[1, column].plot(run.t, run.L, lw=0.3, color="tab:blue")
        axes[1, column].plot(run.t, run.L_bar, "navy", lw=1.5)
        for axis in axes[:, column]:
            axis.axvspan(5 * T, swim_end, color="0.93")
        axes[1, column].set_xlabel("$t$ (s)")
        r.add(
            f"phi_ss x L_ss < 0 at tau_C = {tau_c:g} (opposite signs)",
            phi_ss * L_ss,
            "rad kg m^2/s",
            "simulation",
            "null -> swim -> null",
        )
        after = run.t > swim_end + 10 * T
        r.add(
            f"swing back after the swim, tau_C = {tau_c:g}: max |phi_bar| then / |phi_ss|",
            np.nanmax(np.abs(run.phi_bar[after] - phi_ss)) / abs(phi_ss),
            "",
            "simulation",
        )
    axes[0, 0].set_ylabel(r"$\phi$ (rad)")
    axes[1, 0].set_ylabel(r"$L$ (kg m$^2$/s)")
    figure.tight_layout()
    r.save(figure, "fig5a_negative_momentum")


def s5(r: Reproduction):
    """theta_g inferred from the envelope period of a long null-gait run (SI S5).

    The friction is 3e-4, not the paper's 0.003: with the assumed gait (|alpha_ddot| =
    5.9e-3) the averaged damping 4 tau_C / (T |alpha_ddot|) at 0.003 exceeds the well's
    frequency, so the envelope would not oscillate at all (see the issue-4 note)."""
    from .identify import tilt_from_envelope

    T = r.scenario.period  # s, the gait's period

    gait = horizontal_null_gait(T, r.sphere.layout)
    environment = r.environment(3e-4)
    run = simulate(r.sphere, gait, environment, 1200.0, DT, "rk4", phi0=0.02)
    theory = Theory(r.sphere, gait, environment, samples=2048)
    fit = tilt_from_envelope(run.t, run.phi, T, theory.I0, r.sphere.total_mass, r.sphere.radius)
    figure, axis = new_figure(figsize=(7, 4))
    axis.plot(run.t, run.phi, lw=0.3, color="0.6", label=r"$\phi$")
    axis.plot(run.t, run.phi_bar, "k", lw=1.5, label=r"$\bar\phi$")
    axis.set_xlabel("$t$ (s)")
    axis.set_ylabel(r"$\phi$ (rad)")
    axis.set_title(
        f"null gait: T_env = {fit.envelope_period:.1f} s -> theta_g = {fit.theta_g:.3g} rad "
        f"(true {r.scenario.theta_g:g}; the paper's (R/g)(2pi/T_env)^2 = {fit.theta_g_paper:.3g})",
        fontsize=9,
    )
    axis.legend(fontsize=8)
    figure.tight_layout()
    r.save(figure, "s5_tilt_from_envelope")
    r.add(
        "envelope period of the null gait",
        fit.envelope_period,
        "s",
        "simulation",
        f"formula 2 pi sqrt(<I0>/tau_g) = {theory.envelope_period:.1f} s",
    )
    r.add(
        "theta_g inferred from the envelope",
        fit.theta_g,
        "rad",
        "simulation + fit",
        f"true {r.scenario.theta_g:g}, 95% [{fit.interval[0]:.6g}, {fit.interval[1]:.6g}]",
    )
    r.add(
        "theta_g by the paper's (R/g)(2 pi/T_env)^2",
        fit.theta_g_paper,
        "rad",
        "simulation + formula",
        "I0 = m_s R^2",
    )


def s6(r: Reproduction):
    """Forward Euler's convergence with h (SI S6) against a converged RK4 reference."""
    gait, environment = r.gait(), r.environment()
    t_end = 200.0
    from scipy.interpolate import CubicHermiteSpline

    reference = simulate(r.sphere, gait, environment, t_end, 0.002, "rk4")
    exact = CubicHermiteSpline(
        reference.t, reference.phi, reference.phi_dot
    )  # converged, between samples too
    steps = np.array([PAPER_EULER_STEP * 2**k for k in range(5)])
    errors = []
    for h in steps:
        run = simulate(r.sphere, gait, environment, t_end, h, "euler", output_dt=1.0)
        reference_phi = exact(run.t)
        errors.append(
            np.mean(np.abs(run.phi[1:] - reference_phi[1:])) / np.mean(np.abs(reference_phi[1:]))
        )
    errors = np.array(errors)
    order = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    figure, axis = new_figure(figsize=(5.5, 4))
    axis.loglog(steps, errors, "o-", label=f"forward Euler (order {order:.2f})")
    axis.loglog(steps, errors[0] * steps / steps[0], "k--", lw=0.8, label="$O(h)$")
    axis.set_xlabel("$h$ (s)")
    axis.set_ylabel("mean relative error of $\\phi$")
    axis.legend(fontsize=8)
    figure.tight_layout()
    r.save(figure, "s6_euler_convergence")
    r.add(
        "Euler mean relative error at h = 3.1e-4 s",
        errors[0],
        "",
        "simulation",
        "200 s; the paper reports 1.8 % for its square gait at tau_C = 8.6e-3",
    )
    r.add("Euler convergence order", order, "", "simulation")


def table(r: Reproduction):
    """The theory's numbers (formula) next to the figures' simulation rows."""
    theory = Theory(r.sphere, r.gait(), r.environment(sharp=True))
    smooth = Theory(r.sphere, r.gait(), r.environment())
    r.add(
        "omega_g, phi_d = 90 deg", theory.omega_g, "rad/s", "formula", "-(1/T) int A.s_dot / I dt"
    )
    r.add("<I0>", theory.I0, "kg m^2", "formula")
    r.add(
        "|alpha_ddot| = tau_C0 (cutoff)",
        theory.alpha_ddot,
        "kg m^2/s^2",
        "formula",
        "2 m_h R^2 |theta_h_ddot|",
    )
    r.add(
        "phi_ss at tau_C = 3.4e-3, paper's first-order formula",
        theory.phi_ss,
        "rad",
        "formula",
        "Eq. 4",
    )
    r.add(
        "phi_ss at tau_C = 3.4e-3, averaged smoothed law",
        smooth.phi_ss_general,
        "rad",
        "averaged law",
    )
    r.add("L_ss = -<I0> omega_g", theory.L_ss, "kg m^2/s", "formula")
    r.add("-phi_ss/L_ss at tau_C = 3.4e-3", theory.ratio, "rad s/(kg m^2)", "formula")
    r.add("envelope period 2 pi sqrt(<I0>/tau_g)", theory.envelope_period, "s", "formula")


FIGURES = {
    "fig1b": fig1b,
    "fig2c": fig2c,
    "fig3b": fig3b,
    "fig4a": fig4a,
    "fig4b": fig4b_5b_s7,
    "fig5a": fig5a,
    "fig5b": fig4b_5b_s7,
    "s5": s5,
    "s6": s6,
    "s7": fig4b_5b_s7,
    "map": plateau_map,
    "table": table,
}


def reproduce(out="reproduction", only=None, progress=True) -> Reproduction:
    """Make the figures named in ``only`` (default: all) and the summary table in ``out``."""
    from tqdm import tqdm

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    names = list(FIGURES) if not only else list(only)
    unknown = [name for name in names if name not in FIGURES]
    if unknown:
        raise ValueError(f"unknown figure {unknown[0]!r}: choose from {', '.join(FIGURES)}")
    makers = list(
        dict.fromkeys(FIGURES[name] for name in names)
    )  # fig4b, fig5b and s7 are one study
    r = Reproduction(out)
    for maker in tqdm(makers, desc="reproduce", unit="figure", disable=not progress):
        maker(r)
    _write_table(r)
    return r


def _write_table(r: Reproduction):
    header = ("quantity", "value", "unit", "source", "note")
    lines = [
        "# Theory against simulation (the paper's parameters; its data are not public)",
        "",
        "| " + " | ".join(header) + " |",
        "|---" * len(header) + "|",
    ]
    lines += [f"| {q} | {v:.6g} | {u} | {s} | {n} |" for q, v, u, s, n in r.rows]
    write_atomic(r.out / "summary.md", "\n".join(lines) + "\n")
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows((q, repr(v), u, s, n) for q, v, u, s, n in r.rows)
    write_atomic(r.out / "summary.csv", buffer.getvalue())
    r.written += [r.out / "summary.md", r.out / "summary.csv"]
