"""The plateau and its momentum in time: phi(t) at the paper's friction for several phase
offsets, with the cylinder beside it (Fig. 4a), and null -> swim -> null at two frictions
(Fig. 5a).

Cycle averages phi_bar, L_bar (rad, kg m^2/s) are over the gait period T ending at each t,
kept only where that window lies inside one gait segment (a window that straddles a switch
mixes two gaits and spikes).  Each simulated plateau is set beside the exact periodic orbit
of the same gait (:func:`curvedswim.orbits.steady.periodic_orbit`), an independent computation.
"""

from __future__ import annotations

import numpy as np
from matplotlib.ticker import MaxNLocator

from ..files import new_figure
from ..gaits import Blend, Segment, Sequence
from ..dynamics.simulate import simulate
from .claims import REPORTED
from .core import DPI, DT, Reproduction


# Each figure's margins are fixed (what tight_layout found, which would draw each figure once
# more); Reproduction.save checks that no text reaches outside.

__all__ = ["FIG4A_OUTPUT_DT", "FIG4A_PHASES_DEG", "FIG5A_CYCLES", "fig4a", "fig5a", "in_one_gait"]

FIG4A_PHASES_DEG = (30, 60, 90, 120)  # phi_d of Fig. 4a, degrees
FIG4A_RAW_DEG = 90  # the phi_d whose raw phi(t) is drawn under the averages
FIG4A_T_END = 1000.0  # s
FIG4A_OUTPUT_DT = 0.1  # s, the samples of each run (phi_bar from them) ...
FIG4A_STRIDE = 5  # ... of which every 5th (0.5 s, 21 per gait period) is drawn and written
FIG5A_STRIDE = 3  # Fig. 5a draws and writes every 3rd sample of T / 64 (0.50 s)
FIG5A_CYCLES = (5, 70, 40)  # gait periods of null, swim, null
SETTLED = 0.01  # phi_bar settled: it moves by less than this fraction of |phi_ss| ...
SETTLED_CYCLES = 10  # ... over the last 10 gait periods of the swim


def _tex(value: float) -> str:
    """value as mathtext a x 10^b, e.g. 2.3e-3 -> 2.3\\times10^{-3}."""
    mantissa, exponent = (
        f"{value:.2g}".split("e") if "e" in f"{value:.2g}" else f"{value:.1e}".split("e")
    )
    return rf"{mantissa}\times10^{{{int(exponent)}}}"


def in_one_gait(sequence, t, period) -> np.ndarray:
    """True where the averaging window [t - T, t] (s) lies inside one gait segment of the
    ``sequence`` (not over a blend or a switch).  t: shape (N,)."""
    inside = np.zeros(np.shape(t), dtype=bool)
    for entry in sequence.timeline:
        if entry[0] == "gait":
            start, end = entry[2], entry[3]
            inside |= (t >= start + period - 1e-9) & (t <= end + 1e-9)
    return inside


def fig4a(r: Reproduction):
    """phi_bar(t) for several phi_d at tau_C = 3.4e-3 (raw phi for phi_d = 90 only, thin), the
    exact orbit's phi_ss for phi_d = 90, and the cylinder (which does not swim) in a panel of
    its own."""
    T = r.scenario.period  # s
    environment = r.environment()
    figure, (axis, cylinder_axis) = new_figure(
        1, 2, figsize=(10, 4.4), gridspec_kw={"width_ratios": [3, 1]}
    )
    figure.set_dpi(DPI)  # lay out and check at the saved dpi: text parsed once
    columns = {name: [] for name in ("robot", "phi_d [deg]", "t [s]", "phi [rad]", "phi_bar [rad]")}

    def keep(robot, degrees, run):
        """(t, phi, phi_bar) of every FIG4A_STRIDE-th sample, also into the CSV's columns."""
        t, phi, phi_bar = (values[::FIG4A_STRIDE] for values in (run.t, run.phi, run.phi_bar))
        columns["robot"] += [robot] * len(t)
        columns["phi_d [deg]"] += [degrees] * len(t)
        columns["t [s]"] += list(t)
        columns["phi [rad]"] += list(phi)
        columns["phi_bar [rad]"] += list(phi_bar)
        return t, phi, phi_bar

    for index, degrees in enumerate(FIG4A_PHASES_DEG):
        gait = r.gait(degrees)
        run = simulate(
            r.sphere, gait, environment, FIG4A_T_END, DT, "rk4", output_dt=FIG4A_OUTPUT_DT
        )
        t, phi, phi_bar = keep("sphere", degrees, run)
        if degrees == FIG4A_RAW_DEG:
            axis.plot(
                t,
                phi,
                color=f"C{index}",
                lw=0.4,
                alpha=0.5,
                zorder=1,
                label=rf"$\phi$, $\varphi_d$ = {degrees}$^\circ$",
            )
            orbit = r.swimmers["sphere"].steady(gait, r.scenario)
            steady = run.steady_state()
            r.add(
                "phi_ss, phi_d = 90 deg, tau_C = 3.4e-3 (smoothed)",
                steady.phi_ss,
                "rad",
                "simulation",
                f"RK4 {DT:g} s, {FIG4A_T_END:g} s, mean of phi_bar over the last 20 %",
            )
            r.add(
                "phi_ss, phi_d = 90 deg, tau_C = 3.4e-3 (smoothed), exact orbit",
                orbit.phi_ss,
                "rad",
                "orbit",
                f"L_ss = {orbit.L_ss:.3g} kg m^2/s; simulation - orbit "
                f"{steady.phi_ss - orbit.phi_ss:.2g} rad",
            )
        axis.plot(
            t,
            phi_bar,
            color=f"C{index}",
            lw=2,
            zorder=3,
            label=rf"$\bar\phi$, $\varphi_d$ = {degrees}$^\circ$",
        )
    axis.plot(
        [1.015 * FIG4A_T_END],
        [orbit.phi_ss],
        "k<",
        ms=7,
        zorder=4,
        label=r"exact orbit's $\phi_{ss}$, $\varphi_d$ = 90$^\circ$",
    )
    axis.set_xlabel("$t$ (s)")
    axis.set_ylabel(r"$\phi$, $\bar\phi$ (rad)")
    axis.set_title(
        rf"sphere: $\tau_C = {_tex(r.scenario.tau_c)}$ kg m$^2$/s$^2$ (smoothed Coulomb), "
        rf"$\theta_g = {_tex(r.scenario.theta_g)}$ rad",
        fontsize=10,
    )
    handles, labels = axis.get_legend_handles_labels()
    order = sorted(range(len(labels)), key=lambda k: not labels[k].startswith(r"$\bar"))
    axis.legend(
        [handles[k] for k in order],
        [labels[k] for k in order],
        fontsize=8,
        loc="upper left",
        bbox_to_anchor=(0.0, -0.15),
        ncol=3,
        frameon=False,
    )

    run = simulate(
        r.cylinder,
        r.gait(robot="cylinder"),
        environment,
        FIG4A_T_END,
        DT,
        "rk4",
        output_dt=FIG4A_OUTPUT_DT,
    )
    t, phi, phi_bar = keep("cylinder", 90, run)
    cylinder_axis.plot(t, phi, lw=0.4, color="0.55", alpha=0.6, label=r"$\phi$")
    cylinder_axis.plot(t, phi_bar, lw=2, color="k", label=r"$\bar\phi$")
    cylinder_axis.set_title("cylinder, $\\varphi_d$ = 90$^\\circ$:\nno plateau", fontsize=10)
    cylinder_axis.set_xlabel("$t$ (s)")
    cylinder_axis.set_ylabel(r"$\phi$, $\bar\phi$ (rad)")
    cylinder_axis.xaxis.set_major_locator(MaxNLocator(3))
    cylinder_axis.yaxis.set_major_locator(MaxNLocator(4))
    cylinder_axis.legend(
        fontsize=8, loc="upper left", bbox_to_anchor=(0.0, -0.15), ncol=2, frameon=False
    )
    r.add(
        "cylinder phi_bar at the end, phi_d = 90 deg",
        phi_bar[-1],
        "rad",
        "simulation",
        "the cylinder encloses no curvature: no plateau",
    )
    figure.subplots_adjust(left=0.09, right=0.985, bottom=0.26, top=0.88, wspace=0.22)
    r.save(figure, "fig4a_plateau")
    r.write_data(
        "fig4a_plateau",
        "phi(t) and its cycle average phi_bar (over the period T ending at t) for several phi_d; "
        f"phi and phi_bar every {FIG4A_OUTPUT_DT * FIG4A_STRIDE:g} s (phi drawn for phi_d = "
        f"{FIG4A_RAW_DEG} and the cylinder only)",
        {
            "tau_C [kg m^2/s^2]": r.scenario.tau_c,
            "theta_g [rad]": r.scenario.theta_g,
            "T [s]": T,
            "method": "rk4",
            "dt [s]": DT,
            "spacing [s]": FIG4A_OUTPUT_DT * FIG4A_STRIDE,
            "orbit phi_ss phi_d=90 [rad]": orbit.phi_ss,
        },
        columns,
    )


def _fig5a_sequence(r: Reproduction):
    T = r.scenario.period  # s
    null, swim = r.gait(0.0), r.gait()
    before, swimming, after = FIG5A_CYCLES
    sequence = Sequence(
        [
            Segment(null, cycles=before),
            Blend(T / 2),
            Segment(swim, cycles=swimming),
            Blend(T / 2),
            Segment(null, cycles=after),
        ]
    )
    swim_start = before * T + T / 2
    return sequence, swim, swim_start, swim_start + swimming * T


def _stage(sequence, swim, t) -> np.ndarray:
    """'null', 'blend' or 'swim' (the segments of the gait ``swim``) at each t (s)."""
    stage = np.full(np.shape(t), "blend", dtype=object)
    for entry in sequence.timeline:
        if entry[0] == "gait":
            name = "swim" if entry[1] is swim else "null"
            stage[(t >= entry[2]) & (t < entry[3])] = name
    stage[t >= sequence.timeline[-1][3]] = "null"
    return stage


def _levels(axis, times, levels, labels):
    """The window's mean (dashed, from the window's start to the swim's end) and the exact
    orbit's value (dotted, over the whole swim) of one quantity: ``times`` = (window start,
    swim start, swim end) in s, ``levels`` = (mean, orbit's)."""
    window_start, swim_start, swim_end = times
    mean, exact = levels
    axis.plot([window_start, swim_end], [mean] * 2, color="tab:red", lw=1.2, ls="--",
              label=labels[0])  # fmt: skip
    axis.plot([swim_start, swim_end], [exact] * 2, color="tab:green", lw=1.2, ls=":",
              label=labels[1])  # fmt: skip


def fig5a(r: Reproduction):
    """phi and L through null -> swim -> null at tau_C = 2.3e-3 and 8.9e-3: raw phi and L
    thin, the cycle averages bold (within each gait only), L_bar on its own scale with
    L_ss and the zero line, phi_ss and L_ss from the paper's window (the last 80 % of the
    swim) beside the exact orbit's."""
    T = r.scenario.period  # s
    sequence, swim, swim_start, swim_end = _fig5a_sequence(r)
    window_start = swim_end - REPORTED["steady_window"] * (swim_end - swim_start)
    figure, axes = new_figure(
        2, 2, sharex=True, figsize=(10, 6.6), gridspec_kw={"height_ratios": [1.3, 1]}
    )
    figure.set_dpi(DPI)  # lay out and check at the saved dpi: text parsed once
    columns = {
        name: []
        for name in (
            "t [s]", "tau_C [kg m^2/s^2]", "phi [rad]", "phi_bar [rad]", "L [kg m^2/s]",
            "L_bar [kg m^2/s]", "stage",
        )
    }  # fmt: skip
    settings = {"T [s]": T, "method": "rk4", "dt [s]": DT, "swim from [s]": swim_start,
                "swim to [s]": swim_end, "window from [s]": window_start}  # fmt: skip
    for column, tau_c in enumerate(REPORTED["fig5a_tau_c"]):
        run = simulate(r.sphere, sequence, r.environment(tau_c), sequence.period, DT, "rk4")
        t, phi, L = run.t[::FIG5A_STRIDE], run.phi[::FIG5A_STRIDE], run.L[::FIG5A_STRIDE]
        valid = in_one_gait(sequence, t, T)
        phi_bar = np.where(valid, run.phi_bar[::FIG5A_STRIDE], np.nan)
        L_bar = np.where(valid, run.L_bar[::FIG5A_STRIDE], np.nan)
        window = (t >= window_start) & (t <= swim_end) & np.isfinite(phi_bar)
        phi_ss, L_ss = float(np.mean(phi_bar[window])), float(np.mean(L_bar[window]))
        last = (t >= swim_end - SETTLED_CYCLES * T) & window
        moved = float(phi_bar[last][-1] - phi_bar[last][0])  # rad, over the swim's last cycles
        settled = abs(moved) < SETTLED * abs(phi_ss)
        orbit = r.swimmers["sphere"].steady(swim, r.scenario.replace(tau_c=tau_c))
        stage = _stage(sequence, swim, t)
        for name, values in (
            ("t [s]", t), ("tau_C [kg m^2/s^2]", np.full(t.size, tau_c)),
            ("phi [rad]", phi), ("phi_bar [rad]", phi_bar), ("L [kg m^2/s]", L),
            ("L_bar [kg m^2/s]", L_bar), ("stage", stage),
        ):  # fmt: skip
            columns[name] += list(values)
        settings[f"orbit phi_ss tau_C={tau_c:g} [rad]"] = orbit.phi_ss
        settings[f"orbit L_ss tau_C={tau_c:g} [kg m^2/s]"] = orbit.L_ss

        top, bottom = axes[:, column]
        for axis in axes[:, column]:
            axis.axvspan(swim_start, swim_end, color="0.92", zorder=0, label="swimming gait")
        top.plot(t, phi, lw=0.3, color="0.55", label=r"$\phi$")
        top.plot(t, phi_bar, "k", lw=1.8, label=r"$\bar\phi$")
        _levels(
            top,
            (window_start, swim_start, swim_end),
            (phi_ss, orbit.phi_ss),
            (
                r"$\phi_{ss}$: mean of $\bar\phi$ over the last 80 % of the swim",
                r"exact periodic orbit's $\phi_{ss}$",
            ),
        )
        state = (
            "settled"
            if settled
            else rf"not settled: $\bar\phi$ still moves {moved:+.3f} rad "
            rf"in the swim's last {SETTLED_CYCLES} $T$"
        )
        top.set_title(
            rf"$\tau_C = {_tex(tau_c)}$ kg m$^2$/s$^2$" "\n"
            rf"$\phi_{{ss}}$ = {phi_ss:.3f} rad (orbit {orbit.phi_ss:.3f} rad)" "\n" + state,
            fontsize=9,
        )  # fmt: skip
        bottom.axhline(0.0, color="k", lw=0.6)
        bottom.plot(t, L_bar, color="navy", lw=1.8, label=r"$\bar L$")
        _levels(
            bottom,
            (window_start, swim_start, swim_end),
            (L_ss, orbit.L_ss),
            (r"$L_{ss}$ (same window)", r"exact periodic orbit's $L_{ss}$"),
        )
        sign = "<" if phi_ss * L_ss < 0 else ">"
        bottom.set_title(
            rf"$L_{{ss}}$ = {L_ss:+.2e} kg m$^2$/s (orbit {orbit.L_ss:+.2e}): "
            rf"$\phi_{{ss}} L_{{ss}} {sign} 0$"
            "\n"
            rf"(raw $L$ swings to $\pm${np.max(np.abs(L)):.1e}, off this scale; in the CSV)",
            fontsize=9,
        )
        shown = [0.0, orbit.L_ss, *L_bar[window]]  # the paper's window, the orbit and zero
        low, high = min(shown), max(shown)
        bottom.set_ylim(low - 0.3 * (high - low), high + 0.3 * (high - low))  # L_ss's scale
        bottom.set_xlabel("$t$ (s)")
        r.add(
            f"phi_ss x L_ss < 0 at tau_C = {tau_c:g} (opposite signs)",
            phi_ss * L_ss,
            "rad kg m^2/s",
            "simulation",
            f"means of phi_bar, L_bar over the last 80 % of the swim; phi_ss = {phi_ss:.4g} rad, "
            f"L_ss = {L_ss:.3g} kg m^2/s; phi_bar moves {moved:+.2g} rad over the swim's last "
            f"{SETTLED_CYCLES} periods" + ("" if settled else " (not settled)"),
        )
        r.add(
            f"phi_ss x L_ss < 0 at tau_C = {tau_c:g}, exact orbit",
            orbit.phi_ss * orbit.L_ss,
            "rad kg m^2/s",
            "orbit",
            f"phi_ss = {orbit.phi_ss:.4g} rad, L_ss = {orbit.L_ss:.3g} kg m^2/s",
        )
        after = (t > swim_end) & np.isfinite(phi_bar)
        r.add(
            f"largest |phi_bar - phi_ss| after the swim / |phi_ss|, tau_C = {tau_c:g}",
            np.max(np.abs(phi_bar[after] - phi_ss)) / abs(phi_ss),
            "",
            "simulation",
            "how far phi_bar swings back from the plateau once the null gait resumes",
        )
    axes[0, 0].set_ylabel(r"$\phi$, $\bar\phi$ (rad)")
    axes[1, 0].set_ylabel(r"$\bar L$ (kg m$^2$/s)")
    for axis in axes[1]:
        axis.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    handles, labels = [], []
    for axis in axes[:, 0]:
        for handle, label in zip(*axis.get_legend_handles_labels()):
            if label not in labels:
                handles.append(handle)
                labels.append(label)
    figure.legend(handles, labels, loc="upper center", ncol=4, fontsize=8, frameon=False)
    figure.subplots_adjust(left=0.09, right=0.985, bottom=0.09, top=0.81, wspace=0.16, hspace=0.36)
    r.save(figure, "fig5a_negative_momentum")
    r.write_data(
        "fig5a_negative_momentum",
        "null -> swim -> null at two frictions: phi, L and their cycle averages over the period "
        f"T ending at t, every {FIG5A_STRIDE} x T/64 s (raw L not drawn; NaN where that window "
        "is not inside one gait); stage: null, blend or swim",
        settings,
        columns,
    )
