"""The geometric phase without friction: one force-free cycle (Fig. 1b), the curvature map
with the loops of several phase offsets (Fig. 2c) and the initial velocity against phi_d
(Fig. 3b)."""

from __future__ import annotations

import numpy as np

from ..environment import Environment
from ..gaits import Blend, Segment, Sequence
from ..files import new_figure
from ..simulate import simulate
from ..theory import Theory
from .core import PHASES_DEG, Reproduction

__all__ = ["fig1b", "fig2c", "fig3b"]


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
    from ..geometry import curvature_map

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
        "simulation",
    )
    r.add(
        "omega_i / omega_g after a null gait, phi_d = 90 deg",
        after_null[degrees == 90][0] / omega_g[degrees == 90][0],
        "",
        "simulation",
        "friction and tilt: start-up is not force-free (see the issue-4 note)",
    )
    r.add("max |omega_i| on the cylinder", np.max(np.abs(cylinder)), "rad/s", "simulation")
