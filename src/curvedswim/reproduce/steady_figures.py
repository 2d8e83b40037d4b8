"""The reproduction's figures of the steady state, from exact periodic orbits.

Fig. 4b (phi_ss against tau_C), Fig. 5b (-phi_ss / L_ss), SI S7 (L_ss) and a map beyond the
paper (phi_ss over tau_C and phi_d with the orbits' stability) are drawn from the periodic
orbits of :mod:`curvedswim.steady`, followed along tau_C by :mod:`curvedswim.continuation`,
not from long simulations: each point is the plateau itself, to about 1e-8 rad.

* The paper's smoothed law -tau_C (2/pi) atan(phi_dot / v_s) is followed at
  :data:`SMOOTH_VALUES` values of tau_C (one compiled period map, a second or two).
* Sharp Coulomb friction (stick-slip located) at fewer values, each its own event-located
  map: above the cutoff tau_C0 = |alpha_ddot| the body stays stuck all period, every phi in
  a band is steady and there is no isolated orbit; the curve stops at its first failure.
* The averaged theories (the paper's Eq. 4 and the averaged law) are drawn only below their
  cutoff, as the paper's caption says.
* -phi_ss / L_ss is masked where |L_ss| is below :data:`MASK_FRACTION` of its largest value
  on the curve (0 / 0 there: a ratio of rounding errors, not a number to plot).

Each figure also writes its numbers as CSV (NaN where no orbit, or masked).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..continuation import SteadyCurve, steady_curve, steady_map
from ..files import new_figure, write_columns_csv
from ..scenario import PAPER_TAU_C, PAPER_V_S
from ..theory import Theory

__all__ = ["FrictionCurve", "fig4b", "fig5b", "masked_ratio", "plateau_map", "s7"]

SMOOTH_VALUES = 200  # tau_C values of the smoothed law's curve (and the paper's tau_C)
SMOOTH_RANGE = (0.005, 2.0)  # tau_C / |alpha_ddot|, smoothed law
SHARP_VALUES = 32  # tau_C values of the sharp law's curve below the cutoff (and the paper's)
SHARP_RANGE = (0.02, 0.98)  # tau_C / |alpha_ddot|, sharp law below the cutoff
SHARP_BEYOND = (1.02, 1.1)  # tau_C / |alpha_ddot|: past the cutoff, where the orbits fail
THEORY_VALUES = 30  # tau_C values of the averaged theories, below their cutoff
MASK_FRACTION = 0.01  # -phi_ss/L_ss is masked where |L_ss| < this fraction of max |L_ss|
MAP_TAU_C = (1e-4, 2e-2, 40)  # kg m^2/s^2: the map's tau_C, geometric (first, last, count)
MAP_PHASE_DEG = (5.0, 175.0, 30)  # deg: the map's phi_d (first, last, count)
CONVERGENCE_LEVELS = (0.9, 0.99)  # largest Floquet moduli drawn when every orbit attracts
LINE_STYLES = {
    "smooth": {"color": "k", "lw": 1.8},
    "coulomb": {"color": "C1", "marker": "o", "ms": 3.5, "lw": 1.0},
}


@dataclass
class FrictionCurve:
    """The orbits of one friction law along tau_C, up to the first value without one.

    law: "smooth" or "coulomb"; curve: the SteadyCurve as computed (every value); end: the
    values kept (before the first failure: past it a sharp law is stuck all period);
    seconds: wall time of the curve (s).
    """

    law: str
    curve: SteadyCurve
    end: int
    seconds: float

    @property
    def tau_c(self) -> np.ndarray:
        return self.curve.values[: self.end]  # kg m^2/s^2

    @property
    def phi_ss(self) -> np.ndarray:
        return self.curve.phi_ss[: self.end]  # rad

    @property
    def L_ss(self) -> np.ndarray:
        return self.curve.L_ss[: self.end]  # kg m^2/s

    @property
    def floquet_max(self) -> np.ndarray:
        return self.curve.floquet_max[: self.end]

    @property
    def failed(self) -> np.ndarray:
        """The values (kg m^2/s^2) from the first failure on: no orbit is plotted there."""
        return self.curve.values[self.end :]

    def at(self, tau_c: float) -> int:
        """The index of ``tau_c`` among the values kept."""
        return int(np.flatnonzero(self.tau_c == tau_c)[0])


def masked_ratio(phi_ss, L_ss, fraction: float = MASK_FRACTION):
    """(-phi_ss / L_ss in rad s/(kg m^2), masked): the ratio is NaN where ``masked``, i.e.
    where |L_ss| (kg m^2/s) is below ``fraction`` of its largest value or NaN (the ratio of
    two vanishing numbers), and where phi_ss (rad) is NaN."""
    phi_ss, L_ss = np.asarray(phi_ss, dtype=float), np.asarray(L_ss, dtype=float)
    masked = ~(np.abs(L_ss) >= fraction * np.nanmax(np.abs(L_ss)))
    ratio = np.full_like(phi_ss, np.nan)
    ratio[~masked] = -phi_ss[~masked] / L_ss[~masked]
    return ratio, masked


def _values(alpha_ddot: float, ratios) -> np.ndarray:
    """tau_C (kg m^2/s^2) at ``ratios`` of |alpha_ddot|, with the paper's tau_C among them."""
    return np.union1d(np.asarray(ratios) * alpha_ddot, [PAPER_TAU_C])


def _friction_curve(r, law: str, values) -> FrictionCurve:
    """The orbits of ``law`` along tau_C, each run of ``values`` a list followed in turn (the
    next run only while the last one found every orbit)."""
    scenario = r.scenario.replace(friction=law, v_s=PAPER_V_S)
    started, parts = time.perf_counter(), []
    for run in values:
        parts.append(steady_curve(r.swimmers["sphere"], scenario, "tau_c", run))
        if any(orbit is None for orbit in parts[-1].orbits):
            break
    curve = SteadyCurve(
        "tau_c",
        np.concatenate([part.values for part in parts]),
        [orbit for part in parts for orbit in part.orbits],
        [note for part in parts for note in part.notes],
        sum(part.solve_s for part in parts),
    )
    end = next((i for i, orbit in enumerate(curve.orbits) if orbit is None), len(curve.orbits))
    return FrictionCurve(law, curve, end, time.perf_counter() - started)


def _theories(r, cutoff: float) -> dict:
    """The averaged theories at THEORY_VALUES values of tau_C below ``cutoff``: the paper's
    plateau (Eq. 4), the averaged law's for either law, the ratio and L_ss."""
    gait, names = r.gait(), ("paper", "sharp", "smooth", "ratio", "L_ss")
    tau_c = np.linspace(0.0, cutoff, THEORY_VALUES + 2)[1:-1]
    rows = []
    for value in tau_c:
        sharp = Theory(r.sphere, gait, r.environment(value, sharp=True), samples=2048)
        smooth = Theory(r.sphere, gait, r.environment(value), samples=2048)
        rows.append(
            (sharp.phi_ss, sharp.phi_ss_general, smooth.phi_ss_general, sharp.ratio, sharp.L_ss)
        )
    return {"tau_c": tau_c, **dict(zip(names, np.array(rows).T))}


def _write_curve(r, curve: FrictionCurve, name: str):
    """The orbits of ``curve`` as NAME.csv: every value computed, NaN past the first failure
    and (ratio) where masked."""
    count = len(curve.curve.values)
    kept = np.arange(count) < curve.end

    def padded(column):
        full = np.full(count, np.nan)
        full[: curve.end] = column
        return full

    ratio, masked = masked_ratio(curve.phi_ss, curve.L_ss)
    path = r.out / f"{name}.csv"
    write_columns_csv(
        path,
        {
            "tau_c": curve.curve.values,
            "phi_ss": padded(curve.phi_ss),
            "L_ss": padded(curve.L_ss),
            "floquet_max": padded(curve.floquet_max),
            "ratio": padded(ratio),
            "ratio_masked": padded(masked.astype(float)),
            "orbit": kept.astype(float),
        },
    )
    r.written.append(path)


@dataclass
class FrictionStudy:
    """The orbits along tau_C of both laws and the averaged theories, shared by Fig. 4b, 5b
    and S7: ``curves`` maps "smoothed law" and "sharp Coulomb" to their FrictionCurve."""

    alpha_ddot: float  # kg m^2/s^2, |alpha_ddot|: the cutoff tau_C0
    curves: dict
    theory: dict
    theory_s: float  # s, the time of the averaged theories


def _friction_study(r) -> FrictionStudy:
    """The orbits of the smoothed law (dense) and of sharp Coulomb friction along tau_C, and
    the averaged theories below the cutoff."""
    alpha_ddot = Theory(r.sphere, r.gait(), r.environment(sharp=True), samples=2048).alpha_ddot
    smooth = _friction_curve(
        r, "smooth", [_values(alpha_ddot, np.linspace(*SMOOTH_RANGE, SMOOTH_VALUES))]
    )
    below = _values(alpha_ddot, np.linspace(*SHARP_RANGE, SHARP_VALUES))
    sharp = _friction_curve(r, "coulomb", [below, np.array(SHARP_BEYOND) * alpha_ddot])
    started = time.perf_counter()
    theory = _theories(r, alpha_ddot)
    curves = {"smoothed law": smooth, "sharp Coulomb": sharp}
    study = FrictionStudy(alpha_ddot, curves, theory, time.perf_counter() - started)
    _write_curve(r, smooth, "steady_vs_friction_smooth")
    _write_curve(r, sharp, "steady_vs_friction_coulomb")
    return study


def fig4b(r):
    """phi_ss against tau_C (Fig. 4b) from the exact orbits of both laws, and the theories."""
    study = r.study("friction", _friction_study)
    _plateau_figure(r, study.curves, study.theory, study.alpha_ddot)
    _plateau_rows(r, study.curves, study.theory_s, study.alpha_ddot)


def fig5b(r):
    """-phi_ss / L_ss against tau_C (Fig. 5b) from the exact orbits, masked where 0 / 0."""
    study = r.study("friction", _friction_study)
    masks = _ratio_figure(r, study.curves, study.theory, study.alpha_ddot)
    for label, curve in study.curves.items():
        r.add(
            f"-phi_ss/L_ss values masked on the {label} curve",
            int(masks[label].sum()),
            "",
            "orbit",
            f"of {len(curve.tau_c)}: |L_ss| < {MASK_FRACTION:.0%} of max |L_ss|",
        )


def s7(r):
    """L_ss against tau_C (SI S7) from the exact orbits, and the theory."""
    study = r.study("friction", _friction_study)
    _momentum_figure(r, study.curves, study.theory, study.alpha_ddot)


def _stuck_region(axis, sharp: FrictionCurve, alpha_ddot: float):
    axis.axvline(alpha_ddot, color="r", lw=1, label=r"cutoff $\tau_{C0} = |\ddot\alpha|$")
    if len(sharp.failed):
        axis.axvspan(
            sharp.failed[0],
            axis.get_xlim()[1],
            color="r",
            alpha=0.06,
            label="sharp law stuck all period: no isolated orbit",
        )


def _plateau_figure(r, curves, theory, alpha_ddot):
    smooth, sharp = curves["smoothed law"], curves["sharp Coulomb"]
    figure, axis = new_figure(figsize=(7, 4.8))
    axis.plot(smooth.tau_c, -smooth.phi_ss, label="orbits, smoothed law", **LINE_STYLES["smooth"])
    axis.plot(sharp.tau_c, -sharp.phi_ss, label="orbits, sharp Coulomb", **LINE_STYLES["coulomb"])
    axis.plot(theory["tau_c"], -theory["paper"], "b--", label="first-order theory (paper Eq. 4)")
    axis.plot(theory["tau_c"], -theory["sharp"], "g:", lw=2, label="averaged law, sharp")
    axis.plot(theory["tau_c"], -theory["smooth"], "-.", color="C4", label="averaged law, smoothed")
    axis.set_xlim(0, smooth.tau_c[-1])
    _stuck_region(axis, sharp, alpha_ddot)
    axis.axvline(PAPER_TAU_C, color="0.6", lw=0.8, ls=":")
    axis.set_xlabel(r"$\tau_C$ (kg m$^2$/s$^2$)")
    axis.set_ylabel(r"$-\phi_{ss}$ (rad)")
    axis.set_ylim(0, 1.5 * np.nanmax(-np.concatenate([smooth.phi_ss, sharp.phi_ss])))
    axis.set_title(
        f"exact periodic orbits: smoothed law {len(smooth.tau_c)} values "
        f"({smooth.seconds:.1f} s), sharp {len(sharp.tau_c)} ({sharp.seconds:.1f} s); "
        r"theories below $\tau_{C0}$",
        fontsize=9,
    )
    axis.legend(fontsize=7, loc="upper right")
    figure.tight_layout()
    r.save(figure, "fig4b_plateau_vs_friction")


def _ratio_figure(r, curves, theory, alpha_ddot) -> dict:
    """Fig. 5b; returns each law's mask (True where the ratio is not drawn)."""
    figure, axis = new_figure(figsize=(7, 4.8))
    masks, shown = {}, []
    for label, curve in curves.items():
        ratio, masks[label] = masked_ratio(curve.phi_ss, curve.L_ss)
        axis.plot(curve.tau_c, ratio, label=f"orbits, {label}", **LINE_STYLES[curve.law])
        shown.append(f"{label} {int(masks[label].sum())} of {len(ratio)}")
    axis.plot(
        theory["tau_c"], theory["ratio"], "b--", label=r"theory $4\tau_C/(T|\ddot\alpha|\tau_g)$"
    )
    axis.set_xlim(0, curves["smoothed law"].tau_c[-1])
    _stuck_region(axis, curves["sharp Coulomb"], alpha_ddot)
    axis.set_xlabel(r"$\tau_C$ (kg m$^2$/s$^2$)")
    axis.set_ylabel(r"$-\phi_{ss}/L_{ss}$ (rad s/(kg m$^2$))")
    axis.set_yscale("log")
    axis.set_title(
        r"$-\phi_{ss}/L_{ss}$ from the orbits, masked where $|L_{ss}|$ < "
        f"{MASK_FRACTION:.0%} of its largest value (0/0):\n{', '.join(shown)} values masked",
        fontsize=9,
    )
    axis.legend(fontsize=7, loc="lower right")
    figure.tight_layout()
    r.save(figure, "fig5b_ratio")
    return masks


def _momentum_figure(r, curves, theory, alpha_ddot):
    figure, axis = new_figure(figsize=(7, 4.8))
    for label, curve in curves.items():
        axis.plot(curve.tau_c, curve.L_ss, label=f"orbits, {label}", **LINE_STYLES[curve.law])
    axis.plot(
        theory["tau_c"],
        theory["L_ss"],
        "b--",
        label=r"theory $L_{ss} = -\langle I^0\rangle\omega_g$",
    )
    largest = np.nanmax(np.abs(curves["smoothed law"].L_ss))
    label = f"{MASK_FRACTION:.0%} of the largest $L_{{ss}}$ (smoothed): Fig. 5b's mask"
    axis.axhline(MASK_FRACTION * largest, color="0.5", lw=0.8, ls=":", label=label)
    axis.set_xlim(0, curves["smoothed law"].tau_c[-1])
    _stuck_region(axis, curves["sharp Coulomb"], alpha_ddot)
    axis.set_xlabel(r"$\tau_C$ (kg m$^2$/s$^2$)")
    axis.set_ylabel(r"$L_{ss}$ (kg m$^2$/s)")
    axis.set_title(r"$L_{ss}$ from exact periodic orbits; theory below $\tau_{C0}$", fontsize=9)
    axis.legend(fontsize=7)
    figure.tight_layout()
    r.save(figure, "s7_momentum_vs_friction")


def _plateau_rows(r, curves, theory_s, alpha_ddot):
    sharp = curves["sharp Coulomb"]
    for label, curve in curves.items():
        orbit = curve.curve.orbits[curve.at(PAPER_TAU_C)]
        r.add(
            f"phi_ss at tau_C = {PAPER_TAU_C:g}, exact orbit ({label})",
            orbit.phi_ss,
            "rad",
            "orbit",
            f"L_ss {orbit.L_ss:.4g} kg m^2/s, largest Floquet modulus {orbit.floquet_max:.4f}",
        )
    for label, curve in curves.items():
        best = int(np.nanargmax(-curve.phi_ss))
        r.add(
            f"largest -phi_ss on the {label} curve",
            -curve.phi_ss[best],
            "rad",
            "orbit",
            f"at tau_C = {curve.tau_c[best]:.4g} = {curve.tau_c[best] / alpha_ddot:.3f} "
            f"|alpha_ddot| (spacing {np.diff(curve.tau_c).max() / alpha_ddot:.3f} |alpha_ddot|)",
        )
        r.add(
            f"orbits on the {label} tau_C curve",
            len(curve.tau_c),
            "",
            "orbit",
            f"tau_C in [{curve.tau_c[0]:.3g}, {curve.tau_c[-1]:.3g}]",
        )
        r.add(f"time of the {label} tau_C curve", curve.seconds, "s", "timing")
    failed = sharp.curve.notes_of("failed")
    r.add(
        "largest tau_C with a sharp-law orbit / |alpha_ddot|",
        sharp.tau_c[-1] / alpha_ddot,
        "",
        "orbit",
        f"none at {', '.join(f'{v / alpha_ddot:.3f}' for v in failed)} (stuck all period)"
        if failed
        else "no failure in the range",
    )
    for ratio in (0.1, 0.2):
        index = int(np.argmin(np.abs(sharp.tau_c - ratio * alpha_ddot)))
        environment = r.environment(sharp.tau_c[index], sharp=True)
        paper = Theory(r.sphere, r.gait(), environment, samples=2048)
        r.add(
            f"paper's Eq. 4 / exact sharp orbit - 1 at tau_C = "
            f"{sharp.tau_c[index] / alpha_ddot:.3f} |alpha_ddot|",
            paper.phi_ss / sharp.phi_ss[index] - 1,
            "",
            "orbit",
        )
    r.add(f"time of the averaged theories, 2 laws x {THEORY_VALUES} tau_C", theory_s, "s", "timing")


def plateau_map(r):
    """A map beyond the paper: phi_ss over (tau_C, phi_d) for the smoothed law, and where
    the orbits stop attracting (or, if all attract, how slowly the slowest converge)."""
    tau_c = np.geomspace(*MAP_TAU_C)
    phases = np.linspace(*MAP_PHASE_DEG)
    scenario = r.scenario.replace(friction="smooth", v_s=PAPER_V_S)
    grid = steady_map(r.swimmers["sphere"], scenario, "tau_c", tau_c, "phase_offset_deg", phases)
    phi_ss, floquet = grid.grid("phi_ss"), grid.grid("floquet_max")
    failed = np.isnan(phi_ss)
    cutoff = Theory(r.sphere, r.gait(), r.environment(sharp=True), samples=2048).tau_c_cutoff
    figure, axis = new_figure(figsize=(7.5, 5.2))
    largest = np.nanmax(np.abs(phi_ss))
    mesh = axis.pcolormesh(
        tau_c, phases, phi_ss, cmap="RdBu_r", vmin=-largest, vmax=largest, shading="nearest",
        rasterized=True,  # a PDF of 1200 vector cells takes seconds to write
    )  # fmt: skip
    figure.colorbar(mesh, ax=axis, label=r"$\phi_{ss}$ (rad)")
    lines = axis.contour(tau_c, phases, phi_ss, levels=9, colors="k", linewidths=0.6)
    axis.clabel(lines, fontsize=6, fmt="%.3f")
    unstable = int(np.sum(failed | (floquet >= 1)))
    if unstable:
        axis.contour(tau_c, phases, np.where(failed, 2.0, floquet), [1.0], colors="m")  # boundary
        rows, columns = np.nonzero(failed)
        axis.plot(tau_c[columns], phases[rows], "mx", ms=4, label="no orbit")
        verdict = f"{unstable} of {phi_ss.size} orbits do not attract (magenta: |mu|max = 1)"
    else:
        levels = axis.contour(
            tau_c,
            phases,
            floquet,
            CONVERGENCE_LEVELS,
            colors="0.3",
            linestyles="--",
            linewidths=1.3,
        )
        top = 0.9 * phases[-1] + 0.1 * phases[0]  # the labels high up, clear of the plateau
        for level, segments in zip(CONVERGENCE_LEVELS, levels.allsegs):
            for segment in segments:
                x, y = segment[np.argmin(np.abs(segment[:, 1] - top))]
                axis.text(
                    x,
                    y,
                    rf"$|\mu|_{{max}}$ = {level:g}",
                    fontsize=7,
                    ha="center",
                    va="center",
                    bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 1},
                )
        verdict = (
            f"every orbit attracts (largest Floquet modulus {np.nanmax(floquet):.4f} < 1): no "
            "loss of stability in the range;\ndashed: the slowest convergence, contours of the "
            "largest Floquet modulus (a transient shrinks by it per cycle)"
        )
    axis.axvline(cutoff, color="r", lw=1, label=r"$\tau_{C0} = |\ddot\alpha|$")
    axis.plot(PAPER_TAU_C, r.scenario.phase_offset_deg, "k*", ms=10, label="Fig. 4a's run")
    axis.set_xscale("log")
    axis.set_xlabel(r"$\tau_C$ (kg m$^2$/s$^2$)")
    axis.set_ylabel(r"$\varphi_d$ (deg)")
    axis.set_title(
        f"exact plateau, smoothed law, {tau_c.size} x {phases.size} orbits "
        f"({grid.solve_s:.1f} s):\n{verdict}",
        fontsize=8,
    )
    axis.legend(fontsize=7, loc="lower left")
    figure.tight_layout()
    r.save(figure, "map_plateau_tau_c_phase")
    columns = np.meshgrid(tau_c, phases)
    path = r.out / "map_plateau_tau_c_phase.csv"
    write_columns_csv(
        path,
        {
            "tau_c": columns[0].ravel(),
            "phase_offset_deg": columns[1].ravel(),
            "phi_ss": phi_ss.ravel(),
            "L_ss": grid.grid("L_ss").ravel(),
            "floquet_max": floquet.ravel(),
        },
    )
    r.written.append(path)
    _map_rows(r, grid, phi_ss, floquet, unstable, verdict)


def _map_rows(r, grid, phi_ss, floquet, unstable, verdict):
    tau_c, phases = grid.values, grid.across_values
    row, column = np.unravel_index(np.nanargmax(np.abs(phi_ss)), phi_ss.shape)
    r.add(
        "largest |phi_ss| over the (tau_C, phi_d) map (smoothed)",
        abs(phi_ss[row, column]),
        "rad",
        "orbit",
        f"phi_ss {phi_ss[row, column]:.4g} at tau_C = {tau_c[column]:.3g}, "
        f"phi_d = {phases[row]:.0f} deg",
    )
    r.add(
        "orbits that do not attract or fail on the map",
        unstable,
        "",
        "orbit",
        f"of {phi_ss.size} ({tau_c.size} tau_C in [{tau_c[0]:g}, {tau_c[-1]:g}] x "
        f"{phases.size} phi_d in [{phases[0]:g}, {phases[-1]:g}] deg); "
        + verdict.replace("\n", " "),
    )
    r.add(
        "largest Floquet modulus on the map",
        np.nanmax(floquet),
        "",
        "orbit",
        f"smallest {np.nanmin(floquet):.4f}; the map took {grid.solve_s:.1f} s",
    )
