"""The reproduction's figures of the steady state, from exact periodic orbits.

Fig. 4b (phi_ss against tau_C), Fig. 5b (-phi_ss / L_ss), SI S7 (L_ss) and a map beyond the
paper (phi_ss over tau_C and phi_d with the orbits' stability) are drawn from the periodic
orbits of :mod:`curvedswim.orbits.steady`, followed along tau_C by
:mod:`curvedswim.orbits.continuation`, not from long simulations: each point is the plateau itself,
to about 1e-8 rad.

* The paper's smoothed law -tau_C (2/pi) atan(phi_dot / v_s) is followed at
  :data:`SMOOTH_VALUES` values of tau_C on the same compiled period map as the map's (tau_C
  and phi_d its inputs: built once for both).
* Sharp Coulomb friction (stick-slip located) at the fewer values :data:`SHARP_RATIOS` of
  |alpha_ddot|, denser round the peak, each its own event-located map, then one value
  :data:`SHARP_BEYOND` past the cutoff tau_C0 = |alpha_ddot|, where the body stays stuck all
  period, every phi in a band is steady and there is no isolated orbit: the curve stops at
  its first failure, which marks the stuck region.
* The averaged theories (the paper's Eq. 4 and the averaged law) are drawn only below their
  cutoff, as the paper's caption says.
* -phi_ss / L_ss is masked where |L_ss| is below :data:`MASK_FRACTION` of its largest value
  on the curve (the ratio of two vanishing numbers next to the stuck region); the axis is
  scaled to the values drawn.

Each figure writes the numbers it draws as NAME.csv (:meth:`Reproduction.write_data`), tidy:
one row per point, a ``series`` column telling the curves apart.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..orbits.continuation import SteadyCurve, steady_curve, steady_map
from ..files import new_figure
from ..paper import PAPER_TAU_C, PAPER_V_S
from ..theory.averaged import Theory
from .claims import REPORTED

__all__ = ["FrictionCurve", "fig4b", "fig5b", "masked_ratio", "plateau_map", "s7"]

SMOOTH_VALUES = 100  # tau_C values of the smoothed law's curve (and the paper's tau_C)
SMOOTH_RANGE = (0.005, 2.0)  # tau_C / |alpha_ddot|, smoothed law
# tau_C / |alpha_ddot| of the sharp law below the cutoff (and the paper's tau_C): the curve is
# near linear on either side of its peak (about 0.55), so the values are denser round it
SHARP_RATIOS = (0.02, 0.1, 0.2, 0.3, 0.4, 0.5, 0.55, 0.6, 0.7, 0.8, 0.9, 0.98)
SHARP_BEYOND = 1.02  # tau_C / |alpha_ddot|: past the cutoff, where the orbit fails (stuck)
THEORY_VALUES = 30  # tau_C values of the averaged theories, below their cutoff
MASK_FRACTION = 0.01  # -phi_ss/L_ss is masked where |L_ss| < this fraction of max |L_ss|
# The map's grid (20 x 15 = 300 orbits; 40 x 30 drew the same contours, extremum and
# stability, in four times the time)
MAP_TAU_C = (1e-4, 2e-2, 20)  # kg m^2/s^2: the map's tau_C, geometric (first, last, count)
MAP_PHASE_DEG = (5.0, 175.0, 15)  # deg: the map's phi_d (first, last, count)
CONVERGENCE_LEVELS = (0.9, 0.99)  # largest Floquet moduli drawn when every orbit attracts
LINE_STYLES = {
    "smooth": {"color": "k", "lw": 1.8},
    "coulomb": {"color": "C1", "marker": "o", "ms": 3.5, "lw": 1.0},
}
TAU_C = "tau_C [kg m^2/s^2]"  # the CSV columns
PHI_SS, L_SS, RATIO = "phi_ss [rad]", "L_ss [kg m^2/s]", "-phi_ss/L_ss [rad s/(kg m^2)]"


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


def _smooth_scenario(r):
    return r.scenario.replace(friction="smooth", v_s=PAPER_V_S)


def _smooth_grid(r, tau_c, phases):
    """The smoothed law's orbits over tau_C (kg m^2/s^2) x phi_d (deg): one compiled period
    map with both as inputs, shared by Fig. 4b's curve and the map."""
    scenario = _smooth_scenario(r)
    return steady_map(r.swimmers["sphere"], scenario, "tau_c", tau_c, "phase_offset_deg", phases)


def _kept(law: str, curve: SteadyCurve, seconds: float) -> FrictionCurve:
    end = next((i for i, orbit in enumerate(curve.orbits) if orbit is None), len(curve.orbits))
    return FrictionCurve(law, curve, end, seconds)


def _smooth_curve(r, values) -> FrictionCurve:
    """The smoothed law's orbits along tau_C at the scenario's phi_d."""
    started = time.perf_counter()
    curve = _smooth_grid(r, values, [r.scenario.phase_offset_deg]).curves[0]
    return _kept("smooth", curve, time.perf_counter() - started)


def _sharp_curve(r, values) -> FrictionCurve:
    """The sharp law's orbits along tau_C, followed in one run (the value past the cutoff
    starts from the predictor, so its failure is told fast)."""
    scenario = r.scenario.replace(friction="coulomb", v_s=PAPER_V_S)
    started = time.perf_counter()
    curve = steady_curve(r.swimmers["sphere"], scenario, "tau_c", values)
    return _kept("coulomb", curve, time.perf_counter() - started)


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


@dataclass
class FrictionStudy:
    """The orbits along tau_C of both laws and the averaged theories, shared by Fig. 4b, 5b
    and S7: ``curves`` maps "smoothed law" and "sharp Coulomb" to their FrictionCurve."""

    alpha_ddot: float  # kg m^2/s^2, |alpha_ddot|: the cutoff tau_C0
    curves: dict
    theory: dict
    theory_s: float  # s, the time of the averaged theories
    paper: Theory  # the theory at the paper's tau_C (sharp law: Eq. 4's numbers)


def _friction_study(r) -> FrictionStudy:
    """The orbits of the smoothed law (dense) and of sharp Coulomb friction along tau_C, and
    the averaged theories below the cutoff."""
    paper = Theory(r.sphere, r.gait(), r.environment(sharp=True), samples=2048)
    alpha_ddot = paper.alpha_ddot
    smooth = _smooth_curve(r, _values(alpha_ddot, np.linspace(*SMOOTH_RANGE, SMOOTH_VALUES)))
    sharp = _sharp_curve(r, np.r_[_values(alpha_ddot, SHARP_RATIOS), SHARP_BEYOND * alpha_ddot])
    started = time.perf_counter()
    theory = _theories(r, alpha_ddot)
    curves = {"smoothed law": smooth, "sharp Coulomb": sharp}
    return FrictionStudy(alpha_ddot, curves, theory, time.perf_counter() - started, paper)


def _settings(r, study, **more) -> dict:
    return {
        "T [s]": r.gait().period,
        "phi_d [deg]": r.scenario.phase_offset_deg,
        "theta_g [rad]": r.scenario.theta_g,
        "v_s [rad/s]": PAPER_V_S,
        "|alpha_ddot| [kg m^2/s^2]": study.alpha_ddot,
        **more,
    }


def _tidy(parts: list) -> dict:
    """One table of the parts [(series, {column: values})], NaN in the columns a part lacks."""
    names = list(dict.fromkeys(name for _, columns in parts for name in columns))
    table = {"series": []} | {name: [] for name in names}
    for series, columns in parts:
        count = len(next(iter(columns.values())))
        table["series"] += [series] * count
        for name in names:
            table[name] += list(columns.get(name, np.full(count, np.nan)))
    return table


def fig4b(r):
    """phi_ss against tau_C (Fig. 4b) from the exact orbits of both laws, and the theories."""
    study = r.study("friction", _friction_study)
    _plateau_figure(r, study)
    _plateau_rows(r, study)


def fig5b(r):
    """-phi_ss / L_ss against tau_C (Fig. 5b) from the exact orbits, masked where 0 / 0."""
    study = r.study("friction", _friction_study)
    masks = _ratio_figure(r, study)
    for label, curve in study.curves.items():
        ratio = -curve.phi_ss / curve.L_ss
        r.add(
            f"-phi_ss/L_ss values masked on the {label} curve",
            int(masks[label].sum()),
            "",
            "orbit",
            f"of {len(curve.tau_c)}: |L_ss| < {MASK_FRACTION:.0%} of max |L_ss|"
            + (
                f" (ratios {', '.join(f'{v:.3g}' for v in ratio[masks[label]])} rad s/(kg m^2))"
                if masks[label].any()
                else ""
            ),
        )
    _ratio_rows(r, study)


def s7(r):
    """L_ss against tau_C (SI S7) from the exact orbits, and the theory."""
    study = r.study("friction", _friction_study)
    _momentum_figure(r, study)
    for label, curve in study.curves.items():
        index = curve.at(PAPER_TAU_C)
        r.add(
            f"L_ss at tau_C = {PAPER_TAU_C:g}, exact orbit ({label})",
            curve.L_ss[index],
            "kg m^2/s",
            "orbit",
            f"/ (-<I0> omega_g) = {curve.L_ss[index] / study.paper.L_ss:.4f}; at the smallest "
            f"tau_C ({curve.tau_c[0] / study.alpha_ddot:.3f} |alpha_ddot|) "
            f"{curve.L_ss[0] / study.paper.L_ss:.4f}",
        )
    r.add("L_ss = -<I0> omega_g", study.paper.L_ss, "kg m^2/s", "formula", "independent of tau_C")


def _stuck_region(axis, sharp: FrictionCurve, alpha_ddot: float):
    axis.axvline(alpha_ddot, color="r", lw=1, label=r"cutoff $\tau_{C0} = |\ddot\alpha|$")
    if len(sharp.failed):
        axis.axvspan(
            sharp.failed[0],
            axis.get_xlim()[1],
            color="r",
            alpha=0.06,
            label="sharp law stuck all period:\nno isolated orbit",
        )


def _finish(figure, axis, r, name):
    """The axes' labels and a legend outside them, right of the plot, then save (fixed
    margins for the 9 x 4.6 in figure: tight_layout would cost a drawing of its own)."""
    axis.set_xlabel(r"$\tau_C$ (kg m$^2$/s$^2$)")
    axis.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    figure.subplots_adjust(left=0.09, right=0.76, bottom=0.12, top=0.92)
    r.save(figure, name)


def _plateau_figure(r, study):
    smooth, sharp = study.curves["smoothed law"], study.curves["sharp Coulomb"]
    theory = study.theory
    figure, axis = new_figure(figsize=(9, 4.6))
    axis.plot(smooth.tau_c, -smooth.phi_ss, label="orbits, smoothed law", **LINE_STYLES["smooth"])
    axis.plot(sharp.tau_c, -sharp.phi_ss, label="orbits, sharp Coulomb", **LINE_STYLES["coulomb"])
    axis.plot(theory["tau_c"], -theory["paper"], "b--", label="first-order theory (paper Eq. 4)")
    axis.plot(theory["tau_c"], -theory["sharp"], "g:", lw=2, label="averaged law, sharp")
    axis.plot(theory["tau_c"], -theory["smooth"], "-.", color="C4", label="averaged law, smoothed")
    axis.set_xlim(0, smooth.tau_c[-1])
    _stuck_region(axis, sharp, study.alpha_ddot)
    axis.axvline(PAPER_TAU_C, color="0.6", lw=0.8, ls=":", label=r"the paper's $\tau_C$")
    axis.set_ylabel(r"$-\phi_{ss}$ (rad)")
    axis.set_ylim(0, 1.5 * np.nanmax(-np.concatenate([smooth.phi_ss, sharp.phi_ss])))
    axis.set_title(r"Plateau $-\phi_{ss}$ against friction $\tau_C$ (exact periodic orbits)")
    _finish(figure, axis, r, "fig4b_plateau_vs_friction")
    parts = [
        (f"orbit, {label}", {TAU_C: c.tau_c, PHI_SS: c.phi_ss, "floquet_max": c.floquet_max})
        for label, c in study.curves.items()
    ]
    parts.append(("sharp Coulomb, no isolated orbit", {TAU_C: sharp.failed}))
    parts += [
        (name, {TAU_C: theory["tau_c"], PHI_SS: theory[key]})
        for name, key in (
            ("first-order theory (Eq. 4)", "paper"),
            ("averaged law, sharp", "sharp"),
            ("averaged law, smoothed", "smooth"),
        )
    ]
    r.write_data(
        "fig4b_plateau_vs_friction",
        "the plateau phi_ss against tau_C, exact orbits of both laws and the theories "
        "(the figure draws -phi_ss; the stuck region from the first sharp value without orbit)",
        _settings(r, study),
        _tidy(parts),
    )


def _ratio_figure(r, study) -> dict:
    """Fig. 5b; returns each law's mask (True where the ratio is not drawn)."""
    figure, axis = new_figure(figsize=(9, 4.6))
    masks, parts, drawn = {}, [], []
    for label, curve in study.curves.items():
        ratio, masks[label] = masked_ratio(curve.phi_ss, curve.L_ss)
        axis.plot(curve.tau_c, ratio, label=f"orbits, {label}", **LINE_STYLES[curve.law])
        drawn.append(ratio)
        columns = {TAU_C: curve.tau_c, PHI_SS: curve.phi_ss, L_SS: curve.L_ss, RATIO: ratio}
        parts.append((f"orbit, {label}", columns | {"masked": masks[label]}))
    theory = study.theory
    axis.plot(
        theory["tau_c"], theory["ratio"], "b--", label=r"theory $4\tau_C/(T|\ddot\alpha|\tau_g)$"
    )
    drawn.append(theory["ratio"])
    parts.append(
        ("theory 4 tau_C/(T |alpha_ddot| tau_g)", {TAU_C: theory["tau_c"], RATIO: theory["ratio"]})
    )
    axis.set_xlim(0, study.curves["smoothed law"].tau_c[-1])
    _stuck_region(axis, study.curves["sharp Coulomb"], study.alpha_ddot)
    axis.set_ylabel(r"$-\phi_{ss}/L_{ss}$ (rad s/(kg m$^2$))")
    axis.set_yscale("log")
    values = np.concatenate(drawn)
    values = values[np.isfinite(values) & (values > 0)]
    axis.set_ylim(values.min() / 1.5, values.max() * 1.5)  # from the values drawn, no others
    axis.set_title(
        r"$-\phi_{ss}/L_{ss}$ against $\tau_C$ (exact orbits; masked where "
        rf"$|L_{{ss}}| < {100 * MASK_FRACTION:g}\,\%$ of its largest)"
    )
    _finish(figure, axis, r, "fig5b_ratio")
    r.write_data(
        "fig5b_ratio",
        "-phi_ss/L_ss against tau_C, exact orbits of both laws (NaN where masked: |L_ss| "
        "below mask_fraction of its largest on the curve) and the paper's theory",
        _settings(r, study, mask_fraction=MASK_FRACTION),
        _tidy(parts),
    )
    return masks


def _momentum_figure(r, study):
    figure, axis = new_figure(figsize=(9, 4.6))
    parts = []
    for label, curve in study.curves.items():
        axis.plot(curve.tau_c, curve.L_ss, label=f"orbits, {label}", **LINE_STYLES[curve.law])
        parts.append((f"orbit, {label}", {TAU_C: curve.tau_c, L_SS: curve.L_ss}))
    theory = study.theory
    axis.plot(
        theory["tau_c"],
        theory["L_ss"],
        "b--",
        label=r"theory $L_{ss} = -\langle I^0\rangle\omega_g$",
    )
    parts.append(("theory -<I0> omega_g", {TAU_C: theory["tau_c"], L_SS: theory["L_ss"]}))
    largest = np.nanmax(np.abs(study.curves["smoothed law"].L_ss))
    label = f"{MASK_FRACTION:.0%} of the largest $L_{{ss}}$\n(smoothed): Fig. 5b's mask"
    axis.axhline(MASK_FRACTION * largest, color="0.5", lw=0.8, ls=":", label=label)
    axis.set_xlim(0, study.curves["smoothed law"].tau_c[-1])
    _stuck_region(axis, study.curves["sharp Coulomb"], study.alpha_ddot)
    axis.set_ylabel(r"$L_{ss}$ (kg m$^2$/s)")
    axis.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    axis.set_title(r"Body momentum $L_{ss}$ against $\tau_C$ (exact periodic orbits)")
    _finish(figure, axis, r, "s7_momentum_vs_friction")
    r.write_data(
        "s7_momentum_vs_friction",
        "L_ss against tau_C, exact orbits of both laws and the theory -<I0> omega_g",
        _settings(r, study),
        _tidy(parts),
    )


def _plateau_rows(r, study):
    curves, alpha_ddot = study.curves, study.alpha_ddot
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
        spacing = np.diff(curve.tau_c[max(best - 1, 0) : best + 2]).max() / alpha_ddot
        r.add(
            f"tau_C of the largest -phi_ss / |alpha_ddot| ({label})",
            curve.tau_c[best] / alpha_ddot,
            "",
            "orbit",
            f"-phi_ss = {-curve.phi_ss[best]:.4g} rad at tau_C = {curve.tau_c[best]:.4g}, "
            f"then falls (values {spacing:.3f} |alpha_ddot| apart there); the paper: linear, "
            "levelling off at about |alpha_ddot|",
            paper=REPORTED["cutoff_over_alpha_ddot"],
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
    for label, curve in curves.items():  # the first-order slope, from the two smallest tau_C
        slope = -np.diff(curve.phi_ss[:2])[0] / np.diff(curve.tau_c[:2])[0]
        first = Theory(r.sphere, r.gait(), r.environment(curve.tau_c[0], sharp=True))
        r.add(
            f"d(-phi_ss)/d tau_C at small tau_C / the paper's Eq. 4's ({label})",
            slope / (-first.phi_ss / curve.tau_c[0]),
            "",
            "orbit",
            f"secant of the orbits at tau_C = {curve.tau_c[0] / alpha_ddot:.3f} and "
            f"{curve.tau_c[1] / alpha_ddot:.3f} |alpha_ddot|: {slope:.4g} rad/(kg m^2/s^2)",
        )
    for ratio in (0.02, 0.1, 0.2):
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


def _ratio_rows(r, study):
    paper = study.paper
    r.add(
        f"-phi_ss/L_ss = 4 tau_C/(T |alpha_ddot| tau_g) at tau_C = {PAPER_TAU_C:g}",
        paper.ratio,
        "rad s/(kg m^2)",
        "formula",
        f"tau_C = {PAPER_TAU_C / study.alpha_ddot:.3f} |alpha_ddot|",
    )
    for label, curve in study.curves.items():
        index = curve.at(PAPER_TAU_C)
        ratio = -curve.phi_ss[index] / curve.L_ss[index]
        r.add(
            f"-phi_ss/L_ss at tau_C = {PAPER_TAU_C:g}, exact orbit ({label})",
            ratio,
            "rad s/(kg m^2)",
            "orbit",
            f"/ formula = {ratio / paper.ratio:.4f}",
        )


def plateau_map(r):
    """A map beyond the paper: phi_ss over (tau_C, phi_d) for the smoothed law, and where
    the orbits stop attracting (or, if all attract, how slowly the slowest converge)."""
    tau_c = np.geomspace(*MAP_TAU_C)
    phases = np.linspace(*MAP_PHASE_DEG)
    grid = _smooth_grid(r, tau_c, phases)
    phi_ss, floquet = grid.grid("phi_ss"), grid.grid("floquet_max")
    failed = np.isnan(phi_ss)
    cutoff = Theory(r.sphere, r.gait(), r.environment(sharp=True), samples=2048).tau_c_cutoff
    figure, axis = new_figure(figsize=(7.5, 5.0))
    largest = np.nanmax(np.abs(phi_ss))
    mesh = axis.pcolormesh(
        tau_c, phases, phi_ss, cmap="RdBu_r", vmin=-largest, vmax=largest, shading="gouraud",
        rasterized=True,  # a PDF of vector cells takes seconds to write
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
        subtitle = r"magenta: $|\mu|_{max} = 1$"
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
            "loss of stability in the range; dashed: the slowest convergence, contours of the "
            "largest Floquet modulus (a transient shrinks by it per cycle)"
        )
        subtitle = (
            r"every orbit attracts; dashed: largest Floquet modulus $|\mu|_{max}$ "
            "(a transient shrinks by it per cycle)"
        )
    axis.axvline(cutoff, color="r", lw=1, label=r"$\tau_{C0} = |\ddot\alpha|$")
    axis.plot(PAPER_TAU_C, r.scenario.phase_offset_deg, "k*", ms=10, label="Fig. 4a's run")
    axis.set_xscale("log")
    axis.set_xlabel(r"$\tau_C$ (kg m$^2$/s$^2$)")
    axis.set_ylabel(r"$\varphi_d$ (deg)")
    axis.set_title(f"Exact plateau $\\phi_{{ss}}$, smoothed law\n{subtitle}", fontsize=9)
    axis.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.13), ncol=2)
    figure.tight_layout()
    r.save(figure, "map_plateau_tau_c_phase")
    columns = np.meshgrid(tau_c, phases)
    r.write_data(
        "map_plateau_tau_c_phase",
        "the smoothed law's exact plateau over tau_C x phi_d, with the largest Floquet modulus",
        {
            "T [s]": r.gait().period,
            "theta_g [rad]": r.scenario.theta_g,
            "v_s [rad/s]": PAPER_V_S,
            "grid": f"{tau_c.size} tau_C (geometric) x {phases.size} phi_d",
        },
        {
            TAU_C: columns[0].ravel(),
            "phi_d [deg]": columns[1].ravel(),
            PHI_SS: phi_ss.ravel(),
            L_SS: grid.grid("L_ss").ravel(),
            "floquet_max": floquet.ravel(),
        },
    )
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
        f"{phases.size} phi_d in [{phases[0]:g}, {phases[-1]:g}] deg); {verdict}",
    )
    r.add(
        "largest Floquet modulus on the map",
        np.nanmax(floquet),
        "",
        "orbit",
        f"smallest {np.nanmin(floquet):.4f}",
    )
    r.add(f"time of the map, {phi_ss.size} orbits", grid.solve_s, "s", "timing")
