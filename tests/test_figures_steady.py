"""Fig. 4b, 5b, S7 and the map, read back from their CSVs and checked against independent
computations: an orbit solved on its own, the averaged theory, the robot's symmetry."""

import csv

import numpy as np
import pytest

from curvedswim import Scenario, Swimmer
from curvedswim.reproduce import core, reproduce
from curvedswim.reproduce import steady_figures as steady
from curvedswim.paper import PAPER_TAU_C
from curvedswim.orbits.steady import periodic_orbit
from curvedswim.theory.averaged import Theory

TAU_C, PHI_SS, L_SS = "tau_C [kg m^2/s^2]", "phi_ss [rad]", "L_ss [kg m^2/s]"
RATIO = "-phi_ss/L_ss [rad s/(kg m^2)]"
NAMES = ("fig4b_plateau_vs_friction", "fig5b_ratio", "s7_momentum_vs_friction")


def _read(path):
    """(header line, {series: {column: array}}) of a tidy CSV (no series: under None)."""
    with open(path) as stream:
        header = stream.readline()
        rows = list(csv.DictReader(stream))
    table = {}
    for row in rows:
        part = table.setdefault(row.pop("series", None), {})
        for name, value in row.items():
            part.setdefault(name, []).append(value)
    return header, {
        series: {name: _numbers(values) for name, values in part.items()}
        for series, part in table.items()
    }


def _numbers(values):
    try:
        return np.array([float(value) for value in values])
    except ValueError:
        return np.array(values)


def _settings(header):
    described = header.split("; settings: ", 1)[1].strip()
    return dict(item.split("=", 1) for item in described.split(", "))


def _capture(monkeypatch):
    """Keep every figure r.save is given (name -> Figure) besides writing it."""
    figures, save = {}, core.Reproduction.save

    def keeping(self, figure, name):
        figures[name] = figure
        save(self, figure, name)

    monkeypatch.setattr(core.Reproduction, "save", keeping)
    return figures


@pytest.fixture(scope="module")
def friction(tmp_path_factory):
    out = tmp_path_factory.mktemp("friction")
    with pytest.MonkeyPatch.context() as monkeypatch:
        figures = _capture(monkeypatch)
        r = reproduce(out, ["fig4b", "fig5b", "s7"], progress=False)
    return r, figures, {name: _read(out / f"{name}.csv") for name in NAMES}


@pytest.fixture(scope="module")
def plateau_map(tmp_path_factory):
    """On a coarser grid than the figure's (test_every_figure draws that)."""
    out = tmp_path_factory.mktemp("map")
    with pytest.MonkeyPatch.context() as monkeypatch:
        monkeypatch.setattr(steady, "MAP_TAU_C", (1e-4, 2e-2, 8))
        monkeypatch.setattr(steady, "MAP_PHASE_DEG", (5.0, 175.0, 6))
        figures = _capture(monkeypatch)
        r = reproduce(out, ["map"], progress=False)
    return r, figures, _read(out / "map_plateau_tau_c_phase.csv")


def _paper():
    swimmer = Swimmer.from_layout("paper2022")
    return swimmer, Scenario()


def _theory(tau_c, sharp):
    swimmer, scenario = _paper()
    scenario = scenario.replace(tau_c=tau_c, friction="coulomb" if sharp else "smooth")
    gait = scenario.build_gait(swimmer.layout)
    return Theory(swimmer.numeric, gait, scenario.build_environment(swimmer.numeric), samples=2048)


def test_each_csv_names_its_figure_and_settings_and_no_text_is_clipped(friction, plateau_map):
    r, _, data = friction
    for name in NAMES:
        header, _ = data[name]
        assert header.startswith(f"# {name}: ") and "|alpha_ddot| [kg m^2/s^2]=" in header
        assert r.clipped[name] == []
    assert plateau_map[0].clipped["map_plateau_tau_c_phase"] == []
    assert plateau_map[2][0].startswith("# map_plateau_tau_c_phase: ")


def test_the_csvs_hold_what_is_drawn(friction):
    _, figures, data = friction
    for name, column, sign in (
        ("fig4b_plateau_vs_friction", PHI_SS, -1),
        ("fig5b_ratio", RATIO, 1),
        ("s7_momentum_vs_friction", L_SS, 1),
    ):
        lines = {line.get_label(): line for line in figures[name].axes[0].get_lines()}
        for law in ("smoothed law", "sharp Coulomb"):
            x, y = lines[f"orbits, {law}"].get_data()
            part = data[name][1][f"orbit, {law}"]
            assert np.array_equal(x, part[TAU_C])
            assert np.array_equal(y, sign * part[column], equal_nan=True)


def test_fig4b_smoothed_plateau_at_the_papers_friction_is_an_independent_orbit(friction):
    smooth = friction[2]["fig4b_plateau_vs_friction"][1]["orbit, smoothed law"]
    swimmer, scenario = _paper()
    orbit = periodic_orbit(
        swimmer, scenario.build_gait(swimmer.layout), swimmer.environment(scenario)
    )
    assert smooth[PHI_SS][smooth[TAU_C] == PAPER_TAU_C][0] == pytest.approx(orbit.phi_ss, abs=1e-9)
    assert len(smooth[TAU_C]) > 90 and np.all(np.isfinite(smooth[PHI_SS]))


def test_fig4b_first_order_slope(friction):
    """d(-phi_ss)/d tau_C from the two smallest tau_C of each law against the averaged theory.

    The sharp law's is the paper's Eq. 4 (its first-order theory): Eq. 4 is within 0.6 % of
    the sharp orbits up to tau_C = 0.1 |alpha_ddot| (the summary's rows), so a secant over
    [0.02, 0.1] |alpha_ddot| is within 2 %.  The smoothed law (v_s = 0.01 rad/s, comparable
    to phi_dot) is not sign-like: its slope is the averaged smoothed law's, 30 % below Eq. 4's.
    """
    parts = friction[2]["fig4b_plateau_vs_friction"][1]
    slopes = {}
    for law in ("smoothed law", "sharp Coulomb"):
        part = parts[f"orbit, {law}"]
        slopes[law] = -np.diff(part[PHI_SS][:2])[0] / np.diff(part[TAU_C][:2])[0]
    smallest = parts["orbit, sharp Coulomb"][TAU_C][0]
    eq4 = -_theory(smallest, sharp=True).phi_ss / smallest
    averaged_smooth = -_theory(smallest, sharp=False).phi_ss_general / smallest
    assert slopes["sharp Coulomb"] == pytest.approx(eq4, rel=0.02)
    assert slopes["smoothed law"] == pytest.approx(averaged_smooth, rel=0.02)
    assert slopes["smoothed law"] < 0.8 * eq4


def test_fig4b_sharp_curve_stops_at_the_stuck_region_past_the_cutoff(friction):
    header, parts = friction[2]["fig4b_plateau_vs_friction"]
    alpha_ddot = float(_settings(header)["|alpha_ddot| [kg m^2/s^2]"])
    assert alpha_ddot == pytest.approx(_theory(PAPER_TAU_C, sharp=True).alpha_ddot, rel=1e-12)
    sharp = parts["orbit, sharp Coulomb"]
    stuck = parts["sharp Coulomb, no isolated orbit"][TAU_C]
    assert np.all(sharp[TAU_C] < alpha_ddot) and len(stuck) == 1 and stuck[0] > alpha_ddot
    peak = sharp[TAU_C][np.argmax(-sharp[PHI_SS])]
    assert 0.3 < peak / alpha_ddot < 1  # linear, then it levels off below the cutoff


def test_fig5b_ratio_against_the_formula(friction):
    header, parts = friction[2]["fig5b_ratio"]
    fraction = float(_settings(header)["mask_fraction"])
    for law in ("smoothed law", "sharp Coulomb"):
        part = parts[f"orbit, {law}"]
        tiny = np.abs(part[L_SS]) < fraction * np.max(np.abs(part[L_SS]))
        assert np.array_equal(part["masked"] == "True", tiny)
        assert np.all(np.isnan(part[RATIO][tiny]))
        assert np.allclose(part[RATIO][~tiny], -part[PHI_SS][~tiny] / part[L_SS][~tiny])
    # the formula 4 tau_C / (T |alpha_ddot| tau_g), from the model's own tau_g
    swimmer, scenario = _paper()
    tau_g = swimmer.environment(scenario).potential.tau_g
    alpha_ddot, period = _theory(PAPER_TAU_C, True).alpha_ddot, scenario.period
    theory = parts["theory 4 tau_C/(T |alpha_ddot| tau_g)"]
    formula = 4 * theory[TAU_C] / (period * alpha_ddot * tau_g)
    assert np.allclose(theory[RATIO], formula, rtol=1e-10)
    # the sharp orbits follow it at small tau_C (first order: 0.6 % at 0.1 |alpha_ddot|) ...
    sharp = parts["orbit, sharp Coulomb"]
    small = sharp[TAU_C] <= 0.1 * alpha_ddot
    expected = 4 * sharp[TAU_C][small] / (period * alpha_ddot * tau_g)
    assert np.allclose(sharp[RATIO][small], expected, rtol=0.02)
    # ... and not at the paper's tau_C (0.58 |alpha_ddot|), where the orbit's is about twice
    at = sharp[RATIO][sharp[TAU_C] == PAPER_TAU_C][0]
    assert at / (4 * PAPER_TAU_C / (period * alpha_ddot * tau_g)) > 1.5


def test_s7_momentum_at_small_friction_is_minus_I0_omega_g(friction):
    """L_ss -> -<I0> omega_g as tau_C -> 0; the averaging itself is good to about 1 %
    (0.7-0.8 % here, the same at 0.005 and 0.02 |alpha_ddot|: not a friction effect)."""
    parts = friction[2]["s7_momentum_vs_friction"][1]
    expected = _theory(PAPER_TAU_C, sharp=True)
    expected = -expected.I0 * expected.omega_g
    for law in ("smoothed law", "sharp Coulomb"):
        assert parts[f"orbit, {law}"][L_SS][0] == pytest.approx(expected, rel=0.015)
    assert np.allclose(parts["theory -<I0> omega_g"][L_SS], expected, rtol=1e-10)


def test_the_map_is_antisymmetric_under_half_a_turn_of_phi_d(plateau_map):
    """phi_d -> phi_d + 180 deg is theta_h -> -theta_h: the mirror image of the motion, so
    phi_ss -> -phi_ss, tilt included (the well is symmetric about phi_well = 0).  The map
    (phi_d in [5, 175] deg) is checked against orbits solved at phi_d + 180 deg."""
    _, parts = plateau_map[2]
    grid = parts[None]
    assert len(np.unique(grid[TAU_C])) * len(np.unique(grid["phi_d [deg]"])) == len(grid[TAU_C])
    swimmer, scenario = _paper()
    for index in (3, 20, len(grid[TAU_C]) - 5):
        tau_c, phase = float(grid[TAU_C][index]), float(grid["phi_d [deg]"][index])
        mirrored = scenario.replace(tau_c=tau_c, phase_offset_deg=phase + 180.0)
        orbit = periodic_orbit(
            swimmer, mirrored.build_gait(swimmer.layout), swimmer.environment(mirrored)
        )
        assert orbit.phi_ss == pytest.approx(-grid[PHI_SS][index], abs=1e-9)
        assert orbit.L_ss == pytest.approx(-grid[L_SS][index], rel=1e-6)


def test_masked_ratio_masks_vanishing_momentum_and_nan():
    ratio, masked = steady.masked_ratio([-0.1, -0.1, np.nan], [1e-3, 1e-9, 1e-3])
    assert ratio[0] == pytest.approx(100) and np.isnan(ratio[1]) and np.isnan(ratio[2])
    assert list(masked) == [False, True, False]
