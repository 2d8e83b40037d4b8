"""The supplement's studies: the tilt inferred from a null gait's envelope (SI S5) and forward
Euler's convergence with its step (SI S6).

S5 runs the horizontal null gait at a friction ten times below the paper's (see
:func:`s5`) and fits the envelope phi_bar(t) with :func:`curvedswim.identify.tilt_from_envelope`;
the fitted damped sinusoid is drawn.  S6 integrates the paper's scenario with forward Euler at
the paper's two steps for its 700 s (panel a, with a close-up near 650 s) and at larger steps,
each against a converged RK6 reference (panel b), with the relative error defined two ways:
ours, mean |phi_h - phi_ref| / mean |phi_ref|, and the paper's, the mean over the samples of
|phi_h - phi_ref| / |phi_h|.
"""

from __future__ import annotations

import math

import numpy as np

from ..files import new_figure
from ..gaits import horizontal_null_gait
from ..paper import PAPER_EULER_STEP
from ..dynamics.simulate import simulate
from ..theory.averaged import Theory
from .claims import REPORTED
from .core import DPI, DT, Reproduction


# Each figure's margins are fixed (what tight_layout found, which would draw each figure once
# more); Reproduction.save checks that no text reaches outside.

__all__ = ["S5_TAU_C", "S6_STEPS", "S6_T_END", "relative_errors", "s5", "s6"]

S5_TAU_C = 3e-4  # kg m^2/s^2, the null gait's friction here (the paper's is REPORTED["s5_tau_c"])
S5_T_END = 600.0  # s, about five envelope periods (the envelope has decayed by then)
S5_PHI0 = 0.02  # rad, the start away from the well's bottom
S6_T_END = 700.0  # s, the paper's run (its close-up is near 650 s)
S6_OUTPUT_DT = 0.05  # s, the samples kept of each Euler run (all drawn in the close-up) ...
S6_STRIDE = 4  # ... every 4th (0.2 s) drawn over the whole run
S6_ERROR_DT = 0.5  # s, the spacing of the samples the relative errors average over
S6_REFERENCE = ("rk6", DT, 0.05)  # method, step (s), output spacing (s) of the converged reference
S6_STEPS = (PAPER_EULER_STEP, *(REPORTED["s6_steps"][1] * 2**k for k in range(4)))  # s
S6_CLOSEUP = 10.0  # s, the close-up spans REPORTED["s6_closeup_time"] +- this


def _envelope_curve(fit, times):
    """The fitted damped sinusoid c + exp(-gamma x)(a cos w x + b sin w x), x = t - t_m, at
    ``times`` (s): gamma and w from the fit, c, a, b its linear least squares on the fit's
    window averages (exact: at the fit's optimum they are that least-squares solution)."""
    middle = 0.5 * (fit.t[0] + fit.t[-1])
    omega = 2 * math.pi / fit.envelope_period

    def basis(t):
        x = np.asarray(t) - middle
        decay = np.exp(-fit.decay_rate * x)
        return np.column_stack(
            [np.ones_like(x), decay * np.cos(omega * x), decay * np.sin(omega * x)]
        )

    coefficients = np.linalg.lstsq(basis(fit.t), fit.phi_bar, rcond=None)[0]
    return basis(times) @ coefficients


def s5(r: Reproduction):
    """theta_g inferred from the envelope of a long null-gait run (SI S5).

    The friction is 3e-4, not the paper's 0.003: with the assumed gait (|alpha_ddot| =
    5.9e-3) the averaged damping 4 tau_C / (T |alpha_ddot|) = 2 gamma at 0.003 puts gamma
    above the well's frequency omega_0 = sqrt(tau_g / <I0>), so the envelope would not
    oscillate at all."""
    from ..identify import tilt_from_envelope

    T = r.scenario.period  # s
    gait = horizontal_null_gait(T, r.sphere.layout)
    environment = r.environment(S5_TAU_C)
    run = simulate(r.sphere, gait, environment, S5_T_END, DT, "rk4", phi0=S5_PHI0)
    theory = Theory(r.sphere, gait, environment, samples=2048)
    fit = tilt_from_envelope(run.t, run.phi, T, theory.I0, r.sphere.total_mass, r.sphere.radius)
    dense = np.linspace(fit.t[0], fit.t[-1], 600)
    curve = _envelope_curve(fit, dense)
    omega0 = 2 * math.pi / theory.envelope_period  # rad/s, the well's frequency
    gamma_paper = 2 * REPORTED["s5_tau_c"] / (T * theory.alpha_ddot)  # 1/s at the paper's friction

    figure, (raw, axis) = new_figure(
        2, 1, sharex=True, figsize=(8, 5.6), gridspec_kw={"height_ratios": [1, 2]}
    )
    figure.set_dpi(DPI)  # lay out and check at the saved dpi: text parsed once
    raw.plot(run.t, run.phi, lw=0.3, color="0.5", label=r"$\phi$")
    raw.set_ylabel(r"$\phi$ (rad)")
    raw.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    axis.axhline(0.0, color="k", lw=0.5)
    axis.plot(fit.t, fit.phi_bar, "k.", ms=5, label=r"$\bar\phi$ (one gait period each)")
    axis.plot(dense, curve, color="tab:red", lw=1.3, label="fitted damped sinusoid")
    axis.set_xlabel("$t$ (s)")
    axis.set_ylabel(r"$\bar\phi$ (rad)")
    raw.set_title(r"SI S5: the tilt $\theta_g$ from the null gait's envelope", fontsize=11)
    axis.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    low, high = fit.interval
    axis.text(
        1.03, 0.62,
        rf"$T_{{env}}$ = {fit.envelope_period:.1f} s (fit)" "\n"
        rf"$\theta_g$ = {fit.theta_g:.5e} rad" "\n"
        rf"   95 %: $\pm${(high - low) / 2:.1e} rad" "\n"
        "   (fit scatter only)\n"
        rf"true $\theta_g$ = {r.scenario.theta_g:.5e} rad" "\n"
        rf"paper's $(R/g)(2\pi/T_{{env}})^2$" "\n"
        rf"   = {fit.theta_g_paper:.4e} rad",
        transform=axis.transAxes, fontsize=8, va="top",
    )  # fmt: skip
    figure.text(
        0.01, 0.01,
        rf"Friction lowered to $\tau_C = {S5_TAU_C:g}$ kg m$^2$/s$^2$ (paper: "
        rf"{REPORTED['s5_tau_c']:g}). With this assumed gait $|\ddot\alpha|$ = "
        rf"{theory.alpha_ddot:.2g}: the averaged damping $4\tau_C/(T|\ddot\alpha|) = 2\gamma$" "\n"
        rf"at {REPORTED['s5_tau_c']:g} gives $\gamma$ = {gamma_paper:.3f} s$^{{-1}}$ above "
        rf"the well's $\omega_0 = \sqrt{{\tau_g/\langle I_0\rangle}}$ = {omega0:.3f} rad/s: "
        r"the envelope would not oscillate.",
        fontsize=8, va="bottom",
    )  # fmt: skip
    figure.subplots_adjust(left=0.12, right=0.75, bottom=0.195, top=0.935, hspace=0.1)
    r.save(figure, "s5_tilt_from_envelope")
    r.write_data(
        "s5_tilt_from_envelope",
        "a null-gait run: phi(t), its averages over one gait period (phi_bar) and the fitted "
        "damped sinusoid",
        {
            "tau_C [kg m^2/s^2]": S5_TAU_C,
            "theta_g true [rad]": r.scenario.theta_g,
            "T [s]": T,
            "phi0 [rad]": S5_PHI0,
            "method": "rk4",
            "dt [s]": DT,
            "theta_g fit [rad]": fit.theta_g,
            "theta_g low [rad]": low,
            "theta_g high [rad]": high,
            "T_env fit [s]": fit.envelope_period,
            "decay rate [1/s]": fit.decay_rate,
        },
        {
            "series": ["phi"] * run.t.size + ["phi_bar"] * fit.t.size + ["fit"] * dense.size,
            "t [s]": [*run.t, *fit.t, *dense],
            "phi [rad]": [*run.phi, *fit.phi_bar, *curve],
        },
    )
    r.add(
        "envelope period, null gait at tau_C = 3e-4: damped-sinusoid fit 2 pi / w",
        fit.envelope_period,
        "s",
        "fit",
        f"+- {fit.envelope_period_stderr:.2g} s; the paper's null gait at tau_C = 0.003",
        paper=REPORTED["envelope_period"],
    )
    r.add(
        "envelope period, null gait at tau_C = 3e-4: 2 x the spacing of the zero crossings",
        fit.envelope_period_crossings,
        "s",
        "simulation",
        "model-free",
        paper=REPORTED["envelope_period"],
    )
    r.add(
        "envelope period, null gait: 2 pi sqrt(<I0>/tau_g) (undamped)",
        theory.envelope_period,
        "s",
        "formula",
        f"<I0> = {theory.I0:.5g} kg m^2 of the null gait (the swimming gait's is in the "
        "theory rows)",
        paper=REPORTED["envelope_period"],
    )
    r.add(
        "theta_g inferred from the envelope (null gait, tau_C = 3e-4)",
        fit.theta_g,
        "rad",
        "fit",
        f"true {r.scenario.theta_g:g}; 95 % interval [{low:.7e}, {high:.7e}]: from the "
        f"scatter of a noise-free simulation (rms {fit.residual_rms:.1e} rad), so it omits the "
        f"averaged model's own error (fit - true = {fit.theta_g - r.scenario.theta_g:.1e} rad)",
        paper=REPORTED["theta_g_inferred"],
    )
    r.add(
        "theta_g by the paper's (R/g)(2 pi/T_env)^2 (null gait, tau_C = 3e-4)",
        fit.theta_g_paper,
        "rad",
        "fit",
        "I0 = m_s R^2 and the damped period taken as undamped",
        paper=REPORTED["theta_g_inferred"],
    )


def relative_errors(phi, reference) -> tuple[float, float]:
    """(ours, the paper's) relative error of phi against the reference (arrays (N,), rad):
    mean |phi - reference| / mean |reference|, and the mean of |phi - reference| / |phi|."""
    difference = np.abs(phi - reference)
    return float(np.mean(difference) / np.mean(np.abs(reference))), float(
        np.mean(difference / np.abs(phi))
    )


def s6(r: Reproduction):
    """Forward Euler at the paper's two steps over its 700 s (a: phi(t) and a close-up of the
    error near 650 s) and its convergence with h against a converged RK6 reference (b)."""
    from scipy.interpolate import CubicHermiteSpline

    gait, environment = r.gait(), r.environment()
    method, step, spacing = S6_REFERENCE
    reference = simulate(r.sphere, gait, environment, S6_T_END, step, method, output_dt=spacing)
    exact = CubicHermiteSpline(reference.t, reference.phi, reference.phi_dot)
    drawn = REPORTED["s6_steps"]  # panel (a)'s runs, sampled densely for the close-up
    runs = {
        h: simulate(r.sphere, gait, environment, S6_T_END, h, "euler",
                    output_dt=S6_OUTPUT_DT if h in drawn else S6_ERROR_DT)
        for h in S6_STEPS
    }  # fmt: skip
    errors = []
    for h, run in runs.items():
        stride = round(S6_ERROR_DT / S6_OUTPUT_DT) if h in drawn else 1
        kept = slice(stride, None, stride)  # every run at t = S6_ERROR_DT, 2 S6_ERROR_DT, ...
        errors.append(relative_errors(run.phi[kept], exact(run.t[kept])))
    ours, papers = np.array(errors).T
    steps = np.array(S6_STEPS)
    order, offset = np.polyfit(np.log(steps), np.log(ours), 1)
    order_paper = np.polyfit(np.log(steps), np.log(papers), 1)[0]
    fitted = np.exp(offset) * steps**order

    figure, axes = new_figure(2, 2, figsize=(10, 7.5))
    figure.set_dpi(DPI)  # lay out and check at the saved dpi: text parsed once
    grid = axes[0, 0].get_gridspec()
    for axis in axes[0]:
        axis.remove()
    whole, closeup, convergence = figure.add_subplot(grid[0, :]), axes[1, 0], axes[1, 1]
    centre = REPORTED["s6_closeup_time"]
    columns = {
        name: []
        for name in (
            "panel", "definition", "h [s]", "t [s]", "phi [rad]", "phi - phi_ref [rad]",
            "relative error", "fitted relative error",
        )
    }  # fmt: skip

    def row(panel, definition, h, t, phi, error, relative, line):
        for name, value in zip(columns, (panel, definition, h, t, phi, error, relative, line)):
            columns[name].append(value)

    for (h, style), colour in zip(zip(REPORTED["s6_steps"], ("-", "--")), ("C0", "C1")):
        run = runs[h]
        error = run.phi - exact(run.t)
        label = rf"Euler, $h = {h * 1e4:.1f}\times10^{{-4}}$ s"
        whole.plot(run.t[::S6_STRIDE], run.phi[::S6_STRIDE], style, color=colour, lw=0.6,
                   label=label)  # fmt: skip
        near = np.abs(run.t - centre) <= S6_CLOSEUP
        closeup.plot(run.t[near], error[near], style, color=colour, lw=1.2, label=label)
        for panel, kept in (("a", slice(None, None, S6_STRIDE)), ("a close-up", near)):
            for t, phi, value in zip(run.t[kept], run.phi[kept], error[kept]):
                row(panel, "", h, t, phi, value, math.nan, math.nan)
    whole.axvspan(centre - S6_CLOSEUP, centre + S6_CLOSEUP, color="0.9", zorder=0,
                  label="close-up below")  # fmt: skip
    whole.set_xlabel("$t$ (s)")
    whole.set_ylabel(r"$\phi$ (rad)")
    whole.set_title(
        rf"(a) forward Euler at the paper's two steps, $\tau_C = {r.scenario.tau_c:g}$ kg "
        r"m$^2$/s$^2$ (this gait): the curves coincide at this scale",
        fontsize=10,
    )
    whole.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    closeup.axhline(0.0, color="k", lw=0.5)
    closeup.set_xlabel("$t$ (s)")
    closeup.set_ylabel(r"$\phi_h - \phi_{ref}$ (rad)")
    closeup.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    closeup.set_title(rf"(a) close-up near {centre:g} s: the error doubles with $h$", fontsize=10)
    closeup.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.18), frameon=False)

    convergence.loglog(steps, ours, "o", color="C0", label=f"ours (order {order:.3f})")
    convergence.loglog(steps, fitted, "-", color="C0", lw=1, label="least-squares line")
    convergence.loglog(steps, papers, "s", color="C3", mfc="none",
                       label=f"the paper's definition (order {order_paper:.2f})")  # fmt: skip
    convergence.loglog(steps, fitted[0] / 2 * steps / steps[0], "k--", lw=0.8,
                       label=r"$O(h)$ (offset $\times 1/2$, below the data)")  # fmt: skip
    convergence.set_xlabel("$h$ (s)")
    convergence.set_ylabel(r"relative error of $\phi$")
    convergence.set_title("(b) convergence against RK6", fontsize=10)
    convergence.set_xticks([3e-4, 1e-3, 3e-3])
    convergence.set_xticklabels([r"$3\times10^{-4}$", r"$10^{-3}$", r"$3\times10^{-3}$"])
    convergence.minorticks_off()
    convergence.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.18), frameon=False)
    for h, value, paper, line in zip(steps, ours, papers, fitted):
        row("b", "ours", h, math.nan, math.nan, math.nan, value, line)
        row("b", "paper", h, math.nan, math.nan, math.nan, paper, math.nan)
    figure.subplots_adjust(left=0.086, right=0.81, bottom=0.18, top=0.95, wspace=0.24, hspace=0.38)
    r.save(figure, "s6_euler_convergence")
    r.write_data(
        "s6_euler_convergence",
        "forward Euler: (a) phi(t) at the paper's two steps (every 0.2 s; the close-up every "
        "0.05 s) and its error against the reference; "
        "(b) relative error against h, definition ours = mean|phi_h - phi_ref| / mean|phi_ref|, "
        "paper = mean of |phi_h - phi_ref| / |phi_h|",
        {
            "tau_C [kg m^2/s^2]": r.scenario.tau_c,
            "t_end [s]": S6_T_END,
            "output_dt [s]": S6_OUTPUT_DT,
            "reference": f"{method} dt={step:g} s, Hermite between samples {spacing:g} s apart",
            "order": order,
        },
        columns,
    )
    note = (
        f"{S6_T_END:g} s, against {method} at {step:g} s; this gait (sinusoid, tau_C = "
        f"{r.scenario.tau_c:g}), not the paper's square gait at tau_C = "
        f"{REPORTED['s6_tau_c']:g}"
    )
    r.add(
        "Euler mean relative error at h = 3.1e-4 s, ours: mean|error| / mean|phi_ref|",
        100 * ours[0],
        "%",
        "simulation",
        note,
        paper=REPORTED["euler_relative_error"],
    )
    r.add(
        "Euler mean relative error at h = 3.1e-4 s, the paper's: mean of |error| / |phi_h|",
        100 * papers[0],
        "%",
        "simulation",
        note + f"; against the converged reference, not Euler at {REPORTED['s6_reference_step']:g}"
        " s (whose own O(h) error would lower it by a quarter)",
        paper=REPORTED["euler_relative_error"],
    )
    r.add("Euler convergence order", order, "", "fit", note, paper=REPORTED["euler_order"])
