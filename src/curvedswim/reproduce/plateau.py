"""The plateau and its momentum in time: phi(t) at the paper's friction for several phase
offsets (Fig. 4a) and null -> swim -> null at two frictions (Fig. 5a)."""

from __future__ import annotations

import numpy as np

from ..gaits import Blend, Segment, Sequence
from ..files import new_figure
from ..simulate import simulate
from .core import DT, Reproduction

__all__ = ["fig4a", "fig5a"]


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
