"""Identifying friction and tilt (SI S4, S5, issue 7) on synthetic recordings with known
truth: free decays (sharp Coulomb with stick, an asymmetric table), the envelope of a
null-gait run, the joint least-squares fit of the full model, and bad files."""

import math
from pathlib import Path

import numpy as np
import pytest

import curvedswim
from curvedswim import ShapeDynamics, load_layout
from curvedswim.dynamics.environment import Coulomb, Environment, GravityWell, SmoothCoulomb, Tabulated
from curvedswim.gaits import Sequence, Sinusoid, horizontal_null_gait, paper_gait
from curvedswim.identify import (IdentificationError, Recording, RecordingModel, coulomb_from_decay,
                                 decay_from_recording, fit_trajectory, held_inertia, read_recording,
                                 tilt_from_envelope)
from curvedswim.model.numeric import NumericModel
from curvedswim.dynamics.simulate import simulate
from curvedswim.theory.averaged import Theory

HELD = [0.0, 0.35]  # theta_h, theta_v of the free decays
TAU_C, THETA_G = 3.4e-3, 1.2e-4  # the paper's
NOISE = 1e-3  # rad: tracking noise on phi in the fits and the envelope (0.46 mm at R = 0.46 m)


@pytest.fixture(scope="module")
def paper_numeric():
    return NumericModel(ShapeDynamics(load_layout("paper2022")))


@pytest.fixture(scope="module")
def still(paper_numeric):
    return Sinusoid(paper_numeric.layout, 10.0, 0.0, centre=HELD)


@pytest.fixture(scope="module")
def inertia(paper_numeric):
    return held_inertia(paper_numeric, HELD)


def _decays(numeric, still, inertia, friction, speed=0.25, t_end=15.0):
    """Two free decays from phi_dot = +speed and -speed (rad/s), sampled at 100 Hz."""
    return [simulate(numeric, still, Environment(friction), t_end, 0.01, "rk4", L0=sign * speed * inertia,
                     output_dt=0.01) for sign in (1, -1)]


# -- S4: friction from a free decay ------------------------------------------------------


def test_a_sharp_coulomb_decay_gives_tau_c_in_both_directions(paper_numeric, still, inertia):
    runs = _decays(paper_numeric, still, inertia, Coulomb(TAU_C))
    assert all(run.events and run.events[-1][2] == 0 for run in runs)  # each slides to rest and sticks
    rng = np.random.default_rng(3)
    noisy = [run.phi + 2e-4 * rng.standard_normal(run.t.size) for run in runs]
    fit = coulomb_from_decay([run.t for run in runs], noisy, inertia)
    # measured: tau_C 0.23 % high, interval [-0.6 %, +0.5 %], asymmetry -0.17 %
    assert fit.tau_c == pytest.approx(TAU_C, rel=0.01)
    assert fit.interval[0] <= TAU_C <= fit.interval[1]
    assert fit.interval[1] - fit.interval[0] < 0.05 * TAU_C
    assert fit.tau_c_ccw == pytest.approx(TAU_C, rel=0.02) and fit.tau_c_cw == pytest.approx(TAU_C, rel=0.02)
    assert abs(fit.asymmetry) < 0.03 and fit.symmetric
    assert fit.counts[0] > 500 and fit.counts[1] > 500
    # the binned medians follow -tau_C sgn(phi_dot) / I at every speed, as in the paper's Fig. S2b
    assert len(fit.bins) == 16
    for entry in fit.bins:
        expected = -math.copysign(TAU_C / inertia, entry.low + entry.high)
        assert entry.median == pytest.approx(expected, rel=0.05)
        assert entry.q25 <= entry.median <= entry.q75
    # noise-free, a quadratic Savitzky-Golay filter is exact on a constant deceleration
    exact = coulomb_from_decay(runs[0].t, runs[0].phi, inertia)
    assert exact.tau_c == pytest.approx(TAU_C, rel=1e-8)
    assert math.isnan(exact.tau_c_cw) and math.isnan(exact.asymmetry) and not exact.symmetric


def test_an_asymmetric_friction_is_reported(paper_numeric, still, inertia):
    ccw, cw = 3.4e-3, 2.8e-3  # friction for phi_dot > 0 and phi_dot < 0
    table = Tabulated((-1.0, -0.005, 0.0, 0.005, 1.0), (cw, cw, 0.0, -ccw, -ccw))
    runs = _decays(paper_numeric, still, inertia, table)
    rng = np.random.default_rng(4)
    fit = coulomb_from_decay([run.t for run in runs], [run.phi + 2e-4 * rng.standard_normal(run.t.size)
                                                       for run in runs], inertia)
    # measured: ccw 0.13 % low, cw 0.02 % high, asymmetry 0.192 (0.194 true)
    assert fit.tau_c_ccw == pytest.approx(ccw, rel=0.02)
    assert fit.tau_c_cw == pytest.approx(cw, rel=0.02)
    assert fit.interval_ccw[0] <= ccw <= fit.interval_ccw[1] and fit.interval_cw[0] <= cw <= fit.interval_cw[1]
    assert fit.ratio == pytest.approx(ccw / cw, rel=0.03)
    assert fit.asymmetry == pytest.approx((ccw - cw) / ((ccw + cw) / 2), abs=0.02)
    assert not fit.symmetric and "NOT symmetric" in str(fit)


def test_a_decay_recording_gives_the_inertia_of_its_held_shape(paper_numeric, still, inertia, tmp_path):
    run = _decays(paper_numeric, still, inertia, Coulomb(TAU_C))[0]
    run.to_csv(tmp_path / "decay.csv")  # t, phi, phi_bar (NaN in the first period), L, phi_dot, theta_h, theta_v
    fit = decay_from_recording(paper_numeric, tmp_path / "decay.csv")
    assert fit.inertia == pytest.approx(float(paper_numeric.inertia_zz(HELD)), rel=1e-12)
    assert fit.tau_c == pytest.approx(TAU_C, rel=1e-6)
    moving = simulate(paper_numeric, paper_gait(paper_numeric.layout), Environment(), 5.0, 0.01, "rk4")
    with pytest.raises(IdentificationError, match="not held still: theta_h spans"):
        decay_from_recording(paper_numeric, Recording.from_trajectory(moving))


# -- S5: tilt from the envelope of a null gait ----------------------------------------------


def test_the_envelope_of_a_null_gait_gives_the_tilt(paper_numeric):
    gait = horizontal_null_gait(layout_or_names=paper_numeric.layout)
    environment = Environment(SmoothCoulomb(1e-4), GravityWell(THETA_G, paper_numeric.total_mass,
                                                              paper_numeric.radius))
    theory = Theory(paper_numeric, gait, environment)
    m_s, R = paper_numeric.total_mass, paper_numeric.radius
    assert theory.I0 == pytest.approx(m_s * R ** 2, rel=1e-12)  # theta_v = 0 holds I at m_s R^2
    run = simulate(paper_numeric, gait, environment, 300.0, 0.02, "rk4", phi0=0.05, output_dt=gait.period / 32)
    rng = np.random.default_rng(5)
    fit = tilt_from_envelope(run.t, run.phi + NOISE * rng.standard_normal(run.t.size), gait.period, theory.I0,
                             m_s, R)
    # measured: T_env 0.2 % above theory's 2 pi sqrt(<I0>/tau_g) (the damping, gamma = 3.1e-3 /s:
    # (gamma/omega)^2 / 2 = 0.19 %); theta_g 0.05 % low, +-0.2 %; the paper's formula 0.4 % low
    assert fit.envelope_period == pytest.approx(theory.envelope_period, rel=0.005)
    assert fit.envelope_period_crossings == pytest.approx(theory.envelope_period, rel=0.02)
    assert fit.theta_g == pytest.approx(THETA_G, rel=0.005)
    assert fit.interval[0] <= THETA_G <= fit.interval[1]
    assert fit.interval[1] - fit.interval[0] < 0.02 * THETA_G
    assert fit.theta_g_paper == pytest.approx(THETA_G, rel=0.01)
    assert fit.decay_rate > 0
    with pytest.raises(IdentificationError, match="fewer than three times"):
        short = run.t < 100.0
        tilt_from_envelope(run.t[short], run.phi[short], gait.period, theory.I0, m_s, R)


# -- the joint fit ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def swimming_run(paper_numeric):
    """250 s of the paper gait from rest with the paper's friction and tilt, at 20 Hz."""
    environment = Environment(SmoothCoulomb(TAU_C, 0.01), GravityWell(THETA_G, paper_numeric.total_mass,
                                                                      paper_numeric.radius))
    return simulate(paper_numeric, paper_gait(paper_numeric.layout), environment, 250.0, 0.005, "rk4",
                    output_dt=0.05)


def _noisy(run, seed):
    rng = np.random.default_rng(seed)
    return Recording.from_arrays(run.t, run.phi + NOISE * rng.standard_normal(run.t.size), run.shape, run.names)


def test_the_casadi_model_of_a_recording_is_the_simulator(paper_numeric, swimming_run):
    model = RecordingModel(paper_numeric, Recording.from_trajectory(swimming_run), max_dt=0.02)
    assert model.substeps == 3  # 0.05 s intervals, h = 0.0167 s, not the simulator's 0.005 s
    phi = model.phi({"tau_c": TAU_C, "theta_g": THETA_G, "phi0": 0.0})
    assert np.abs(phi - swimming_run.phi).max() < 1e-8  # measured 1.1e-10 rad


def test_the_fit_recovers_friction_and_tilt(paper_numeric, swimming_run):
    fit = fit_trajectory(paper_numeric, _noisy(swimming_run, 1), initial={"tau_c": 4.4e-3, "theta_g": 0.9e-4})
    assert fit.converged and fit.fitted == ("tau_c", "theta_g", "phi0")
    # measured: tau_C 0.007 % and theta_g 0.02 % low, 95 % half-widths 0.06 % and 0.08 %, 5 iterations
    for name, truth in (("tau_c", TAU_C), ("theta_g", THETA_G), ("phi0", 0.0)):
        low, high = fit.interval[name]
        assert low <= truth <= high, (name, truth, low, high)
    assert fit.values["tau_c"] == pytest.approx(TAU_C, rel=0.01)
    assert fit.values["theta_g"] == pytest.approx(THETA_G, rel=0.01)
    assert fit.residual_rms == pytest.approx(NOISE, rel=0.05)
    assert fit.values["v_s"] == 0.01 and fit.values["L0"] == 0.0  # held


def test_the_fit_intervals_are_calibrated(paper_numeric, swimming_run):
    # (estimate - truth) / stderr over 8 noise draws: its rms is 1 if sigma^2 (J^T J)^-1 is
    # right; 24 values put the rms in [0.72, 1.28] 95 % of the time (measured 1.09)
    truth = {"tau_c": TAU_C, "theta_g": THETA_G, "phi0": 0.0}
    scores = []
    for seed in range(10, 18):
        fit = fit_trajectory(paper_numeric, _noisy(swimming_run, seed), initial=truth)
        scores += [(fit.values[name] - value) / fit.stderr[name] for name, value in truth.items()]
    assert 0.65 < math.sqrt(np.mean(np.square(scores))) < 1.4


def test_the_fit_finds_v_s_a_heavier_track_and_the_initial_state_on_a_recording_that_is_not_periodic(
        paper_numeric, tmp_path):
    # the truth: a robot whose track has 10 % more inertia than the model's, played a
    # null -> swim -> null sequence (not periodic), started displaced in the well
    text = (Path(curvedswim.__file__).parent / "layouts" / "paper2022.toml").read_text()
    text = text.replace('name = "paper2022"', 'name = "heavy_track"')
    text = text.replace('inertia_zz = "m_track * R**2"', 'inertia_zz = "1.1 * m_track * R**2"')
    (tmp_path / "heavy_track.toml").write_text(text)
    heavy = NumericModel(ShapeDynamics(load_layout(str(tmp_path / "heavy_track.toml"))))
    swim, null = paper_gait(heavy.layout), paper_gait(heavy.layout, phase_offset=0.0)
    gait = Sequence([(null, 2), (swim, 12), (null, 6)], blend=2.0)
    environment = Environment(SmoothCoulomb(3.0e-3, 0.015), GravityWell(1.5e-4, heavy.total_mass, heavy.radius))
    run = simulate(heavy, gait, environment, gait.period, 0.005, "rk4", phi0=0.02, output_dt=0.05)
    truth = {"tau_c": 3.0e-3, "theta_g": 1.5e-4, "v_s": 0.015, "I_track": 0.1 * 0.388 * 0.46 ** 2,
             "phi0": 0.02, "L0": 0.0}
    fit = fit_trajectory(paper_numeric, _noisy(run, 0), fit=tuple(truth),
                         initial={"tau_c": 3.6e-3, "theta_g": 1.2e-4, "v_s": 0.01, "I_track": 0.0})
    assert fit.converged
    # measured here: all within 0.75 % (I_track), half-widths 0.16 % (tau_C) to 1.2 % (I_track);
    # over 20 other noise draws 3 of the 120 intervals missed the truth (6 expected at 95 %)
    for name, value in truth.items():
        low, high = fit.interval[name]
        assert low <= value <= high, (name, value, low, high)
    for name in ("tau_c", "theta_g", "v_s", "I_track"):
        assert fit.values[name] == pytest.approx(truth[name], rel=0.03)


def test_a_csv_recording_fits_as_its_arrays(paper_numeric, swimming_run, tmp_path):
    recording = _noisy(swimming_run, 1)
    short = recording.t <= 120.0
    lines = ["t,theta_h,theta_v,phi,comment"] + [
        f"{t:.17g},{h:.17g},{v:.17g},{p:.17g},ok" for t, h, v, p in zip(recording.t[short], recording["theta_h"][short],
                                                           recording["theta_v"][short], recording.phi[short])]
    (tmp_path / "run.csv").write_text("# a recording\n" + "\n".join(lines) + "\n")
    from_file = fit_trajectory(paper_numeric, tmp_path / "run.csv")
    from_arrays = fit_trajectory(paper_numeric, Recording.from_arrays(
        recording.t[short], recording.phi[short], recording.shape(("theta_h", "theta_v"))[:, short]))
    for name in from_file.fitted:
        assert from_file.values[name] == pytest.approx(from_arrays.values[name], rel=1e-9)
    assert "tau_c" in str(from_file) and "(held)" in str(from_file)


def test_fit_settings_that_cannot_work(paper_numeric, swimming_run):
    recording = Recording.from_trajectory(swimming_run)
    with pytest.raises(IdentificationError, match="fit must name distinct parameters"):
        fit_trajectory(paper_numeric, recording, fit=("tau_c", "friction"))
    with pytest.raises(IdentificationError, match="v_s must be positive"):
        fit_trajectory(paper_numeric, recording, v_s=0.0)
    with pytest.raises(IdentificationError, match="no column"):
        fit_trajectory(paper_numeric, Recording.from_arrays(recording.t, recording.phi))
    at_rest = Recording.from_arrays(recording.t, np.zeros_like(recording.t), np.array([[0.0], [0.35]]) *
                                    np.ones_like(recording.t))  # at the bottom of the well: no tilt to see
    with pytest.raises(IdentificationError, match="cannot all be identified"):
        fit_trajectory(paper_numeric, at_rest, fit=("tau_c", "theta_g"))


# -- bad files ----------------------------------------------------------------------------

GOOD_ROWS = "\n".join(f"{0.1 * k:.1f},0.0,0.35,{0.01 * k}" for k in range(12))


@pytest.mark.parametrize("text, words", [
    ("", ["the file is empty"]),
    ("# only a comment\n\n", ["the file is empty"]),
    ("t,theta_h,phi\n0,0,0\n", ["line 1", "missing column(s) 'theta_v' among the header's 3"]),
    ("time,theta_h,theta_v,angle\n" + GOOD_ROWS, ["missing column(s) 't', 'phi'"]),
    ("t,theta_h,theta_v,phi\n0,0,0.35,0\n0.1,0,0.35,0\n0.2,0,0.35,0\n",
     ["3 data row(s)", "at least 10"]),
    ("t,theta_h,theta_v,phi\n" + GOOD_ROWS.replace("0.3,0.0,0.35,0.03", "0.3,0.0,0.35,abc"),
     ["line 5 (data row 4), column 'phi'", "not a number"]),
    ("t,theta_h,theta_v,phi\n" + GOOD_ROWS.replace("0.2,0.0,0.35,0.02", "0.2,nan,0.35,0.02"),
     ["line 4 (data row 3), column 'theta_h'", "not a finite number"]),
    ("t,theta_h,theta_v,phi\n" + GOOD_ROWS.replace("0.6,0.0,0.35", "0.5,0.0,0.35"),
     ["line 8 (data row 7), column 't'", "time 0.5 s is not after the previous time 0.5 s (line 7)"]),
    ("t,theta_h,theta_v,phi\n" + GOOD_ROWS.replace("0.4,0.0,0.35,0.04", "0.4,0.0,0.35"),
     ["line 6 (data row 5)", "3 cells, but the header has 4 columns"]),
    ("t,theta_h,theta_v,phi,phi\n" + GOOD_ROWS, ["column 'phi' appears more than once"]),
])
def test_a_bad_recording_gets_one_clear_error(tmp_path, text, words):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(IdentificationError) as caught:
        read_recording(path)
    message = str(caught.value)
    assert message.startswith(str(path))
    for word in words:
        assert word in message, (word, message)
    assert isinstance(caught.value, ValueError)


def test_a_good_recording_and_a_missing_file(tmp_path):
    path = tmp_path / "good.csv"
    path.write_text("# from the tracker\nt,theta_h,theta_v,phi,note\n" + GOOD_ROWS.replace("\n", ",x\n") + ",x\n")
    recording = read_recording(path)
    assert len(recording) == 12 and recording.phi[3] == pytest.approx(0.03)
    assert np.all(np.isnan(recording["note"]))  # a text column that is not required is kept as NaN
    with pytest.raises(IdentificationError, match="no such file"):
        read_recording(tmp_path / "absent.csv")
