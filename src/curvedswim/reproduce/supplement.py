"""The supplement's studies: the tilt inferred from a null gait's envelope (SI S5) and forward
Euler's convergence with its step (SI S6)."""

from __future__ import annotations

import numpy as np

from ..gaits import horizontal_null_gait
from ..scenario import PAPER_EULER_STEP
from ..files import new_figure
from ..simulate import simulate
from ..theory import Theory
from .core import DT, Reproduction

__all__ = ["s5", "s6"]


def s5(r: Reproduction):
    """theta_g inferred from the envelope period of a long null-gait run (SI S5).

    The friction is 3e-4, not the paper's 0.003: with the assumed gait (|alpha_ddot| =
    5.9e-3) the averaged damping 4 tau_C / (T |alpha_ddot|) at 0.003 exceeds the well's
    frequency, so the envelope would not oscillate at all (see the issue-4 note)."""
    from ..identify import tilt_from_envelope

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
        "fit",
        f"true {r.scenario.theta_g:g}, 95% [{fit.interval[0]:.6g}, {fit.interval[1]:.6g}]",
    )
    r.add(
        "theta_g by the paper's (R/g)(2 pi/T_env)^2",
        fit.theta_g_paper,
        "rad",
        "fit",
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
