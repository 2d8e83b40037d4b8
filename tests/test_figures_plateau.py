"""Fig. 4a, Fig. 5a, SI S5 and SI S6 of the reproduction: each figure's CSV read back and its
physics checked against an independent computation (the exact periodic orbit, the averaged
theory's time-scale separation, a least-squares order), and no text outside any figure."""

import csv
import math

import numpy as np
import pytest

from curvedswim import Scenario, Swimmer
from curvedswim.reproduce import reproduce
from curvedswim.reproduce.claims import REPORTED
from curvedswim.orbits.steady import periodic_orbit

NAMES = {
    "fig4a": "fig4a_plateau",
    "fig5a": "fig5a_negative_momentum",
    "s5": "s5_tilt_from_envelope",
    "s6": "s6_euler_convergence",
}


def _make(short, tmp_path):
    """Make one figure; its CSV's path, after checking no text reaches outside it."""
    name = NAMES[short]
    r = reproduce(tmp_path, [short], progress=False)
    assert r.clipped[name] == []
    assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
    return tmp_path / f"{name}.csv"


def _read(path):
    """(header line's settings text, {column: array of floats or of labels})."""
    with open(path) as stream:
        first = stream.readline()
        rows = list(csv.DictReader(stream))
    assert first.startswith("#") and rows
    table = {}
    for name in rows[0]:
        values = [row[name] for row in rows]
        try:
            table[name] = np.array([float(value) for value in values])
        except ValueError:
            table[name] = np.array(values)
    return first, table


def _orbit(tau_c=None):
    swimmer = Swimmer.from_layout("paper2022")
    scenario = Scenario() if tau_c is None else Scenario(tau_c=tau_c)
    return periodic_orbit(
        swimmer, scenario.build_gait(swimmer.layout), swimmer.environment(scenario)
    )


def test_fig5a_opposite_signs_and_the_orbit(tmp_path):
    _, table = _read(_make("fig5a", tmp_path))
    T = Scenario().period
    for tau_c in REPORTED["fig5a_tau_c"]:
        mine = table["tau_C [kg m^2/s^2]"] == tau_c
        t, stage = table["t [s]"][mine], table["stage"][mine]
        phi_bar, L_bar = table["phi_bar [rad]"][mine], table["L_bar [kg m^2/s]"][mine]
        swim_start, swim_end = t[stage == "swim"].min(), t[stage == "swim"].max()
        # no cycle average straddles a switch: NaN for one period after each gait starts
        assert np.all(np.isnan(phi_bar[(t > swim_start) & (t < swim_start + T - 0.2)]))
        start = swim_end - REPORTED["steady_window"] * (swim_end - swim_start)
        window = (t >= start) & (t <= swim_end) & np.isfinite(L_bar)
        phi_ss, L_ss = np.mean(phi_bar[window]), np.mean(L_bar[window])
        assert phi_ss * L_ss < 0
        orbit = _orbit(tau_c)
        assert orbit.phi_ss * orbit.L_ss < 0
        if tau_c == REPORTED["fig5a_tau_c"][0]:
            # L_bar relaxes onto the orbit by the largest Floquet modulus rho per period, so the
            # window's mean differs from the orbit's L_ss by at most the deviation at its start
            # summed over the geometric tail, sum rho^k = 1 / (1 - rho), spread over its N periods
            rho = orbit.floquet_max
            periods = (swim_end - start) / T
            first = np.flatnonzero(window)[0]
            bound = abs(L_bar[first] - orbit.L_ss) / ((1 - rho) * periods)
            assert 0 < bound < 0.05 * abs(orbit.L_ss)  # a test that can tell
            assert abs(L_ss - orbit.L_ss) <= bound


def test_fig4a_settles_on_the_exact_orbit(tmp_path):
    _, table = _read(_make("fig4a", tmp_path))
    T = Scenario().period
    sphere = (table["robot"] == "sphere") & (table["phi_d [deg]"] == 90)
    t, phi_bar = table["t [s]"][sphere], table["phi_bar [rad]"][sphere]
    orbit = _orbit()
    # after n periods a transient of size |phi_ss| has shrunk to rho^n |phi_ss|
    periods = (t[-1] - T) / T
    tolerance = abs(orbit.phi_ss) * orbit.floquet_max**periods
    assert tolerance < 1e-3 * abs(orbit.phi_ss)
    assert phi_bar[-1] == pytest.approx(orbit.phi_ss, abs=tolerance)
    # the cylinder encloses no curvature: its phi_bar returns to the well's bottom
    cylinder = table["robot"] == "cylinder"
    assert abs(table["phi_bar [rad]"][cylinder][-1]) < 1e-3 * abs(orbit.phi_ss)


def _setting(first, key):
    settings = first.split("settings: ", 1)[1]
    for item in settings.split(", "):
        name, _, value = item.partition("=")
        if name == key:
            return float(value)
    raise KeyError(key)


def test_s5_tilt_near_the_true_one(tmp_path):
    first, table = _read(_make("s5", tmp_path))
    theta_g = _setting(first, "theta_g fit [rad]")
    low, high = _setting(first, "theta_g low [rad]"), _setting(first, "theta_g high [rad]")
    T, T_env = _setting(first, "T [s]"), _setting(first, "T_env fit [s]")
    true = Scenario().theta_g
    assert _setting(first, "theta_g true [rad]") == true
    assert low < theta_g < high
    # the fit's interval holds only the scatter of a noise-free run; the averaged model of the
    # envelope (a damped oscillator in phi_bar) is itself exact only to O((T / T_env)^2)
    assert abs(theta_g - true) <= max((high - low) / 2, (T / T_env) ** 2 * true)
    # the drawn curve is the fit: it passes through the averages and crosses zero every T_env / 2
    series = table["series"]
    data_t, data = table["t [s]"][series == "phi_bar"], table["phi [rad]"][series == "phi_bar"]
    fit_t, fit = table["t [s]"][series == "fit"], table["phi [rad]"][series == "fit"]
    assert np.max(np.abs(np.interp(data_t, fit_t, fit) - data)) < 0.01 * np.max(np.abs(data))
    centre = fit - np.mean(fit[fit_t > fit_t[-1] - T_env])  # about the late mean
    crossings = fit_t[np.flatnonzero(np.diff(np.sign(centre[fit_t < 3 * T_env])) != 0)]
    assert 2 * np.mean(np.diff(crossings)) == pytest.approx(T_env, rel=0.05)


def test_s6_first_order(tmp_path):
    _, table = _read(_make("s6", tmp_path))
    ours = (table["panel"] == "b") & (table["definition"] == "ours")
    h, error = table["h [s]"][ours], table["relative error"][ours]
    order, offset = np.polyfit(np.log(h), np.log(error), 1)
    assert order == pytest.approx(REPORTED["euler_order"], abs=0.05)
    # the drawn line is that least-squares line
    assert table["fitted relative error"][ours] == pytest.approx(np.exp(offset) * h**order)
    # panel (a): near 650 s the error at h = 6.1e-4 is (6.1 / 3.1) times that at 3.1e-4
    closeup = table["panel"] == "a close-up"
    small, large = REPORTED["s6_steps"]
    peak = {
        step: np.max(np.abs(table["phi - phi_ref [rad]"][closeup & (table["h [s]"] == step)]))
        for step in (small, large)
    }
    assert peak[large] / peak[small] == pytest.approx(large / small, rel=0.05)
    assert math.isfinite(peak[small]) and peak[small] > 0
