"""Gaits: exact derivatives, NumPy = CasADi, periodicity, the paper's gaits,
sequences that are continuous (or refused), limit checks and clear errors for
bad input, CSV and TOML files."""

import math

import casadi
import numpy as np
import pytest

from curvedswim.gaits import (
    Blend, Fourier, Gait, GaitError, Sampled, Segment, Sequence, Sinusoid, Strokes, horizontal_null_gait,
    load_gait, paper_gait, square_strokes)
from curvedswim.model.layout import load_layout

PAPER = load_layout("paper2022")
NAMES = ("theta_h", "theta_v")


def random_sampled(seed=3, count=9):
    rng = np.random.default_rng(seed)
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.4, 1.2, count - 1))])
    values = {"theta_h": rng.uniform(-0.2, 0.2, count), "theta_v": rng.uniform(0.2, 0.5, count)}
    return Sampled(NAMES, times, values, period=times[-1] + 0.8)


def blended_sequence():
    null, swim = paper_gait(PAPER, phase_offset=0.0), paper_gait(PAPER)
    return Sequence([(null, 2), Blend(3.0), (swim, 3), Segment(null, duration=15.0)], blend=2.5)


GAITS = {
    "sinusoid": lambda: Sinusoid(NAMES, 7.3, {"theta_h": 0.3, "theta_v": 0.2}, {"theta_v": 0.35},
                                 {"theta_h": 0.4, "theta_v": -1.1}),
    "paper": lambda: paper_gait(),
    "fourier": lambda: Fourier(NAMES, 6.0, {"theta_h": {"mean": 0.01, "cos": [0.1, -0.03], "sin": [0.05]},
                                            "theta_v": {"mean": 0.35, "sin": [0.1, 0.0, 0.04]}}),
    "strokes_cycloidal": lambda: square_strokes(durations=[2.0, 3.0, 2.5, 1.5], hold=0.7),
    "strokes_cosine": lambda: Strokes(NAMES, {"theta_h": [-0.3, 0.3, 0.1], "theta_v": [0.1, 0.1, 0.6]},
                                      [2.0, 1.0, 3.0], profile="cosine"),
    "sampled": random_sampled,
    "sequence": blended_sequence,
}
PERIODIC = [name for name in GAITS if name != "sequence"]


@pytest.fixture(scope="module", params=list(GAITS))
def gait(request):
    return GAITS[request.param]()


def random_times(gait, count=40, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-0.5 * gait.period, 2.5 * gait.period, count)


def test_shapes_of_the_results(gait):
    s, s_dot, s_ddot = gait(1.234)
    assert s.shape == s_dot.shape == s_ddot.shape == (2,)
    s, s_dot, s_ddot = gait(np.linspace(0, 3, 7))
    assert s.shape == s_dot.shape == s_ddot.shape == (2, 7)
    assert isinstance(gait, Gait) and gait.names == NAMES


def test_derivatives_match_central_differences(gait):
    step = 1e-5
    times = random_times(gait)
    s, s_dot, s_ddot = gait(times)
    plus, minus = gait(times + step), gait(times - step)
    np.testing.assert_allclose((plus[0] - minus[0]) / (2 * step), s_dot, rtol=0, atol=1e-8)
    np.testing.assert_allclose((plus[1] - minus[1]) / (2 * step), s_ddot, rtol=0, atol=1e-7)


def test_numpy_and_casadi_agree(gait):
    times = np.concatenate([random_times(gait, 200, seed=1), [0.0, gait.period, -gait.period, 1e-13]])
    function = gait.casadi_function().map(times.size)
    symbolic = [np.array(value) for value in function(casadi.DM(times).T)]
    for numeric, compiled in zip(gait(times), symbolic):
        assert compiled.shape == numeric.shape
        np.testing.assert_allclose(compiled, numeric, rtol=0, atol=1e-12)


def test_casadi_with_mx_and_numbers(gait):
    t = casadi.MX.sym("t")
    function = casadi.Function("g", [t], list(gait.casadi(t)))
    for time in (0.3, 4.1, 2.2 * gait.period):
        for numeric, compiled, number in zip(gait(time), function(time), gait.casadi(time)):
            np.testing.assert_allclose(np.array(compiled).ravel(), numeric, rtol=0, atol=1e-12)
            np.testing.assert_allclose(np.array(number).ravel(), numeric, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", PERIODIC)
def test_periodic(name):
    gait = GAITS[name]()
    times = random_times(gait, 50, seed=2)
    for shifted, base in zip(gait(times + gait.period), gait(times)):
        np.testing.assert_allclose(shifted, base, rtol=0, atol=1e-11)
    for shifted, base in zip(gait(times - 3 * gait.period), gait(times)):
        np.testing.assert_allclose(shifted, base, rtol=0, atol=1e-11)


# -- the paper's gaits ------------------------------------------------------------


def test_paper_gait_starts_as_in_design():
    gait = paper_gait(PAPER)
    s, s_dot, _ = gait(0.0)
    assert s[0] == pytest.approx(0.0, abs=1e-15) and s[1] == pytest.approx(0.7, abs=1e-15)
    omega = 2 * math.pi / 10.73
    assert s_dot[0] == pytest.approx(0.35 * omega, rel=1e-14) and s_dot[1] == pytest.approx(0.0, abs=1e-15)


def test_paper_gait_horizontal_acceleration_where_it_turns():
    gait = paper_gait()
    expected = 0.35 * (2 * math.pi / 10.73) ** 2
    assert expected == pytest.approx(0.12, abs=5e-5)  # the paper's |theta_h_ddot|, SI S7
    times = np.linspace(0, gait.period, 100001)
    _, s_dot, s_ddot = gait(times)
    turning = np.flatnonzero(np.sign(s_dot[0][1:]) != np.sign(s_dot[0][:-1]))
    assert len(turning) == 2  # twice per period
    for index in turning:  # refine the zero of theta_h_dot by one Newton step
        t = times[index] - s_dot[0][index] / s_ddot[0][index]
        _, velocity, acceleration = gait(t)
        assert abs(velocity[0]) < 1e-12
        assert abs(acceleration[0]) == pytest.approx(expected, rel=1e-12)


def test_null_gait_and_horizontal_null_gait():
    null = paper_gait(phase_offset=0.0)
    times = np.linspace(0, 10.73, 11)
    s = null(times)[0]
    np.testing.assert_allclose(s[1] - 0.35, s[0], atol=1e-15)  # a line in shape space: no area
    horizontal = horizontal_null_gait()
    s, s_dot, s_ddot = horizontal(times)
    np.testing.assert_allclose(s[0], 0.35 * np.sin(2 * np.pi * times / 10.73), atol=1e-15)
    assert np.all(s[1] == 0) and np.all(s_dot[1] == 0) and np.all(s_ddot[1] == 0)
    for each in (paper_gait(PAPER), null, horizontal, square_strokes(), square_strokes(hold=1.0)):
        each.check_limits(PAPER)
        each.check_limits(load_layout("cylinder2022"))


SYMBOLIC_VALUES = {"phase_offset": 0.83, "period": 9.1, "horizontal_amplitude": 0.21,
                   "vertical_amplitude": 0.27, "vertical_centre": 0.33}


@pytest.mark.parametrize("parameter", list(SYMBOLIC_VALUES))
def test_paper_gait_with_a_symbol_is_the_numeric_gait_of_each_value(parameter):
    symbol, t = casadi.SX.sym(parameter), casadi.SX.sym("t")
    gait = paper_gait(PAPER, **{parameter: symbol})
    assert isinstance(gait, Sinusoid) and gait.symbolic
    function = casadi.Function("g", [t, symbol], list(gait.casadi(t)))
    for value in (SYMBOLIC_VALUES[parameter], 1.1 * SYMBOLIC_VALUES[parameter]):
        numeric = paper_gait(PAPER, **{parameter: value})
        assert not numeric.symbolic
        for time in (0.0, 1.234, 17.9, -3.3):
            for from_symbol, expected in zip(function(time, value), numeric(time)):
                np.testing.assert_array_equal(np.array(from_symbol).ravel(), expected)


def test_a_symbolic_gait_is_used_only_through_casadi():
    gait = Sinusoid(NAMES, casadi.SX.sym("T"), {"theta_h": 0.3, "theta_v": casadi.SX.sym("a")})
    for use in (lambda: gait(0.0), lambda: gait.check_limits(PAPER), lambda: gait.content_hash):
        with pytest.raises(GaitError, match="CasADi symbols among its parameters"):
            use()
    assert "T" in repr(gait)
    with pytest.raises(GaitError, match="phase_offset \\(rad\\) must be a number or a scalar CasADi symbol"):
        paper_gait(PAPER, phase_offset=casadi.SX.sym("p", 2))
    with pytest.raises(GaitError, match="period \\(s\\) must be positive"):  # numbers are still checked
        paper_gait(PAPER, phase_offset=casadi.SX.sym("p"), period=-1.0)


def test_paper_gait_finds_roles_by_name():
    swapped = paper_gait(("theta_v", "theta_h"))
    s = swapped(0.0)[0]
    assert swapped.names == ("theta_v", "theta_h") and s[0] == pytest.approx(0.7) and s[1] == pytest.approx(0)
    with pytest.raises(GaitError, match="exactly two shape variables"):
        paper_gait(load_layout("three_arms"))


def signed_area(gait, count=20001):
    """The area enclosed in the (first, second) plane, counter-clockwise positive."""
    times = np.linspace(0, gait.period, count)
    s, s_dot, _ = gait(times)
    return np.trapezoid(s[0] * s_dot[1], times)


def test_square_strokes_go_round_like_the_paper_gait():
    clockwise, counter = square_strokes(), square_strokes(direction="counterclockwise")
    assert clockwise.period == pytest.approx(10.73)
    assert signed_area(clockwise) == pytest.approx(-0.7 * 0.7, rel=1e-6)
    assert signed_area(counter) == pytest.approx(0.7 * 0.7, rel=1e-6)
    assert np.sign(signed_area(paper_gait())) == np.sign(signed_area(clockwise))
    assert signed_area(paper_gait()) == pytest.approx(-math.pi * 0.35 ** 2, rel=1e-6)
    # the first stroke moves theta_h from -a to +a while theta_v holds at the top
    s = clockwise(np.linspace(0, 10.73 / 4, 50))[0]
    assert s[0][0] == pytest.approx(-0.35) and s[0][-1] == pytest.approx(0.35)
    np.testing.assert_allclose(s[1], 0.7, atol=1e-15)


# -- strokes ------------------------------------------------------------------------


def test_strokes_pass_their_corners_at_rest_and_hold():
    gait = square_strokes(durations=2.0, hold=0.5)
    assert gait.period == pytest.approx(4 * 2.5)
    starts = np.cumsum([0, 2.0, 0.5, 2.0, 0.5, 2.0, 0.5, 2.0])
    s, s_dot, s_ddot = gait(starts)
    np.testing.assert_allclose(s, gait.corners, atol=1e-15)
    np.testing.assert_allclose(s_dot, 0, atol=1e-15)
    np.testing.assert_allclose(s_ddot, 0, atol=1e-12)  # cycloidal: C2, at rest at each corner
    holding = gait(np.linspace(2.0, 2.5, 11))
    np.testing.assert_allclose(holding[0], np.array([[0.35], [0.7]]) * np.ones(11), atol=1e-15)
    assert np.all(holding[1] == 0)


def test_cycloidal_profile_is_c2_and_cosine_is_c1():
    corner, eps = 2.0, 1e-9
    for profile, c2 in (("cycloidal", True), ("cosine", False)):
        gait = Strokes(NAMES, {"theta_h": [0.0, 0.3], "theta_v": [0.2, 0.2]}, [corner, 3.0], profile=profile)
        before, after = gait(corner - eps), gait(corner + eps)
        assert abs(after[0][0] - before[0][0]) < 1e-8 and abs(after[1][0] - before[1][0]) < 1e-7
        jump = abs(after[2][0] - before[2][0])
        if c2:
            assert jump < 1e-6
        else:  # the stroke out ends at -pi^2/2 |Delta s|/D1^2, the one back starts at -pi^2/2 |Delta s|/D2^2
            assert jump == pytest.approx(math.pi ** 2 / 2 * 0.3 * (1 / corner ** 2 - 1 / 3.0 ** 2), rel=1e-6)


# -- sampled ------------------------------------------------------------------------


def test_sampled_passes_through_its_samples():
    gait = random_sampled()
    s = gait(gait.times)[0]
    np.testing.assert_allclose(s, gait.values, rtol=0, atol=1e-14)
    np.testing.assert_allclose(gait(gait.times + 2 * gait.period)[0], gait.values, rtol=0, atol=1e-13)


def test_sampled_is_c2_across_the_wrap_around():
    gait = random_sampled()
    for order in range(3):  # the last piece at its end against the first at its start
        np.testing.assert_allclose(gait.spline(gait.period, order), gait(0.0)[order], rtol=0, atol=1e-12)
    eps = 1e-9
    left, right = gait(gait.period - eps), gait(eps)
    np.testing.assert_allclose(left[0], right[0], atol=1e-8)
    np.testing.assert_allclose(left[1], right[1], atol=1e-7)
    np.testing.assert_allclose(left[2], right[2], atol=1e-6)
    assert np.abs(gait(np.linspace(0, gait.period, 50))[2]).max() > 0.01  # a real check, not all zero


def test_sampled_default_period_is_one_more_spacing():
    gait = Sampled(NAMES, [0, 1, 2, 3.5], np.array([[0, 0.1, 0, -0.1], [0.3, 0.4, 0.3, 0.2]]))
    assert gait.period == pytest.approx(5.0)


def test_fourier_with_one_harmonic_is_a_sinusoid():
    fourier = Fourier(NAMES, 8.0, {"theta_h": {"sin": [0.2]}, "theta_v": {"mean": 0.35, "cos": [0.3]}})
    sinusoid = Sinusoid(NAMES, 8.0, [0.2, 0.3], [0.0, 0.35], [0.0, math.pi / 2])
    times = np.linspace(-3, 20, 77)
    for a, b in zip(fourier(times), sinusoid(times)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-14)


# -- sequences ------------------------------------------------------------------------


def test_sequence_refuses_null_then_swim_without_a_blend():
    null, swim = paper_gait(phase_offset=0.0), paper_gait()
    with pytest.raises(GaitError) as caught:
        Sequence([(null, 2), (swim, 3), (null, 2)])
    message = str(caught.value)
    assert "t = 21.46 s" in message and "theta_v jumps by +0.35 rad" in message and "Blend" in message


def test_sequence_refuses_a_velocity_jump():
    slow = Sinusoid(NAMES, 10.0, [0.2, 0.0], [0.0, 0.3])
    fast = Sinusoid(NAMES, 5.0, [0.2, 0.0], [0.0, 0.3])
    with pytest.raises(GaitError, match=r"t = 10 s .*theta_h_dot jumps by \+0.125664 rad/s"):
        Sequence([(slow, 1), (fast, 2)])


def test_sequence_of_matching_gaits_needs_no_blend():
    swim = paper_gait()
    sequence = Sequence([(swim, 2), (swim, 1.0)])
    assert sequence.period == pytest.approx(3 * 10.73)
    times = np.linspace(0, 40, 101)
    for a, b in zip(sequence(times), swim(times)):
        np.testing.assert_allclose(a, b, atol=1e-12)


def test_null_swim_null_sequence_is_continuous():
    null, swim = paper_gait(phase_offset=0.0), paper_gait()
    sequence = Sequence([(null, 2), (swim, 3), (null, 2)], blend=4.0)
    T = 10.73
    assert sequence.period == pytest.approx(7 * T + 8.0)
    np.testing.assert_allclose(sequence.switch_times, [2 * T, 2 * T + 4, 5 * T + 4, 5 * T + 8])
    eps = 1e-9
    for switch in sequence.switch_times:
        before, after = sequence(switch - eps), sequence(switch + eps)
        np.testing.assert_allclose(before[0], after[0], atol=1e-8)
        np.testing.assert_allclose(before[1], after[1], atol=1e-7)
        np.testing.assert_allclose(before[2], after[2], atol=1e-6)  # the blend is C2 too
    # each gait plays whole cycles on its own clock, zero where its segment starts
    times = np.linspace(0, 3 * T, 31)
    for a, b in zip(sequence(2 * T + 4 + times), swim(times)):
        np.testing.assert_allclose(a, b, atol=1e-12)
    # beyond the end the last gait keeps running
    for a, b in zip(sequence(sequence.period + times), null(2 * T + times)):
        np.testing.assert_allclose(a, b, atol=1e-12)
    sequence.check_limits(PAPER)


def test_sequence_segments_and_errors():
    swim = paper_gait()
    sequence = Sequence([Segment(swim, duration=5.0), Blend(1.0), Segment(swim, cycles=1)])
    assert sequence.period == pytest.approx(16.73)
    with pytest.raises(GaitError, match="between two gaits"):
        Sequence([Blend(1.0), (swim, 1)])
    with pytest.raises(GaitError, match="either cycles or duration"):
        Sequence([Segment(swim)])
    with pytest.raises(GaitError, match="cycles must be positive"):
        Sequence([(swim, 0)])
    with pytest.raises(GaitError, match="segment 1 has shape variables"):
        Sequence([(swim, 1), (paper_gait(("a", "b")), 1)])


# -- limits ---------------------------------------------------------------------------


def test_limit_check_names_the_variable_the_time_and_the_value():
    gait = Sinusoid(PAPER, 10.0, {"theta_h": 0.5, "theta_v": 0.35}, {"theta_v": 0.35})
    with pytest.raises(GaitError) as caught:
        gait.check_limits(PAPER)
    message = str(caught.value)
    assert "theta_h = 0.5 rad at t = 2.5 s is above its maximum 0.35" in message
    assert "theta_v" not in message


def test_limit_check_of_a_sequence_covers_every_segment():
    wide = Sinusoid(PAPER, 10.0, {"theta_h": 0.5, "theta_v": 0.0}, {"theta_v": 0.2})
    calm = Sinusoid(PAPER, 10.0, {"theta_h": 0.1, "theta_v": 0.0}, {"theta_v": 0.2})
    sequence = Sequence([(calm, 3), (wide, 1)], blend=2.0)
    with pytest.raises(GaitError, match=r"theta_h = 0.5 rad at t = 34.5 s is above its maximum 0.35"):
        sequence.check_limits(PAPER)


def test_limit_check_needs_the_layout_variables():
    with pytest.raises(GaitError, match="three_arms"):
        paper_gait().check_limits(load_layout("three_arms"))


# -- constructor errors ----------------------------------------------------------------


@pytest.mark.parametrize("build, words", [
    (lambda: Sinusoid(NAMES, -1.0, 0.1), "period (s) must be positive"),
    (lambda: Sinusoid(NAMES, float("nan"), 0.1), "must be a finite number"),
    (lambda: Sinusoid(NAMES, 10.0, {"theta_h": 0.1, "theta_x": 0.2}), "unknown shape variable 'theta_x'"),
    (lambda: Sinusoid(NAMES, 10.0, {"theta_h": 0.1}), "amplitude (rad) has no value for theta_v"),
    (lambda: Sinusoid(NAMES, 10.0, [0.1, float("inf")]), "amplitude (rad) of theta_v must be a finite number"),
    (lambda: Sinusoid("theta_h", 10.0, 0.1), "sequence of shape variable names"),
    (lambda: Sinusoid(("a", "a"), 10.0, 0.1), "more than once"),
    (lambda: Fourier(NAMES, 10.0, {"theta_h": {"mean": 0.0}}), "no entry for theta_v"),
    (lambda: Fourier(NAMES, 10.0, {"theta_h": {"sine": [0.1]}, "theta_v": {}}), "did you mean 'sin'"),
    (lambda: Strokes(NAMES, {"theta_h": [0, 0.1], "theta_v": [0, 0.1, 0.2]}, 1.0), "same number of corners"),
    (lambda: Strokes(NAMES, {"theta_h": [0, 0.1], "theta_v": [0, 0.1]}, [1.0, 0.0]), "durations[1] (s) must be pos"),
    (lambda: Strokes(NAMES, {"theta_h": [0, 0.1], "theta_v": [0, 0.1]}, 1.0, profile="sine"), "profile must be"),
    (lambda: Sampled(NAMES, [0, 1, 1, 2], np.zeros((2, 4))), "strictly increasing: times[2]"),
    (lambda: Sampled(NAMES, [0.5, 1, 2, 3], np.zeros((2, 4))), "must start at 0"),
    (lambda: Sampled(NAMES, [0, 1, 2, 3], np.zeros((4, 2))), "transpose"),
    (lambda: Sampled(NAMES, [0, 1, 2, 3], np.zeros((2, 4)), period=3.0), "must be after the last sample"),
    (lambda: square_strokes(direction="left"), "direction must be"),
])
def test_constructors_refuse_bad_input(build, words):
    with pytest.raises(GaitError) as caught:
        build()
    assert words in str(caught.value)


def test_bad_time_argument():
    with pytest.raises(GaitError, match="finite"):
        paper_gait()(float("nan"))
    with pytest.raises(GaitError, match="shape"):
        paper_gait()(np.zeros((2, 2)))


# -- CSV -------------------------------------------------------------------------------

GOOD_CSV = "t,theta_h,theta_v\n0,0,0.6\n1,0.2,0.5\n2,0.1,0.3\n3,-0.2,0.4\n"


def test_good_csv(tmp_path):
    path = tmp_path / "commands.csv"
    path.write_text("theta_v , t, theta_h\n0.7,0,0\n\n0.5,1,0.2\n0.3,2,0.1\n0.4,3,-0.2\n\n")
    gait = Sampled.from_csv(path, names=PAPER)
    direct = Sampled(NAMES, [0, 1, 2, 3], {"theta_h": [0, 0.2, 0.1, -0.2], "theta_v": [0.7, 0.5, 0.3, 0.4]})
    assert gait.names == NAMES and gait.period == 4.0
    times = np.linspace(0, 9, 37)
    np.testing.assert_allclose(gait(times)[0], direct(times)[0], atol=1e-15)
    assert Sampled.from_csv(path).names == ("theta_v", "theta_h")  # without names: file order


def test_csv_comment_lines_are_skipped(tmp_path):
    path = tmp_path / "commented.csv"
    path.write_text("# written by curvedswim optimize\n" + GOOD_CSV.replace("\n2,", "\n  # a note\n2,"))
    plain = tmp_path / "plain.csv"
    plain.write_text(GOOD_CSV)
    gait = Sampled.from_csv(path, names=PAPER)
    assert gait.content_hash == Sampled.from_csv(plain, names=PAPER).content_hash
    assert load_gait(f"file:{path}", PAPER).content_hash == gait.content_hash
    path.write_text(GOOD_CSV.replace("\n3,", "\n#3,"))  # a commented-out row is not read
    with pytest.raises(GaitError, match="3 data row"):
        Sampled.from_csv(path, names=PAPER)


CSV_CASES = [
    # (what, file text or None for no file, names given, words in the message)
    ("missing file", None, NAMES, "no such file"),
    ("empty file", "", NAMES, "the file is empty"),
    ("blank file", "\n\n", None, "the file is empty"),
    ("no t column", "time,theta_h,theta_v\n0,0,0\n1,0,0\n2,0,0\n3,0,0\n", NAMES, "line 1: no column 't'"),
    ("unknown column", GOOD_CSV.replace("theta_v", "theta_w"), NAMES,
     "line 1: column 3 of the header is not a shape variable"),
    ("missing column", "t,theta_h\n0,0\n1,0\n2,0\n3,0\n", NAMES, "line 1: no column 'theta_v'"),
    ("duplicate column", "t,theta_h,theta_h\n0,0,0\n1,0,0\n2,0,0\n3,0,0\n", None,
     "columns 2 and 3 of the header have the same name"),
    ("non-numeric cell", GOOD_CSV.replace("0.2,0.5", "0.2,abc"), NAMES, "line 3, column 'theta_v': not a number"),
    ("NaN cell", GOOD_CSV.replace("0.1,0.3", "nan,0.3"), NAMES, "line 4, column 'theta_h': not a finite"),
    ("empty cell", GOOD_CSV.replace("0.1,0.3", ",0.3"), NAMES, "line 4, column 'theta_h': not a number"),
    ("short row", GOOD_CSV.replace("0.1,0.3", "0.1"), NAMES, "line 4: 2 cells, but the header has 3"),
    ("time going back", GOOD_CSV.replace("\n2,", "\n0.5,").replace("\n3,", "\n0.4,"), NAMES,
     "line 4, column 't': time 0.5 s is not after the previous time 1 s (line 3)"),
    ("repeated time", GOOD_CSV.replace("\n2,", "\n1,"), NAMES, "line 4, column 't': time 1 s is not after"),
    ("first time not 0", GOOD_CSV.replace("\n0,0,", "\n0.5,0,"), NAMES, "line 2, column 't': the first time must be 0"),
    ("too few rows", "t,theta_h,theta_v\n0,0,0\n1,0,0\n2,0,0\n", NAMES, "3 data row(s); a periodic cubic spline"),
    ("only t", "t\n0\n1\n2\n3\n", None, "no shape variable columns"),
]


@pytest.mark.parametrize("what, text, names, words", CSV_CASES, ids=[case[0] for case in CSV_CASES])
def test_bad_csv(tmp_path, what, text, names, words):
    path = tmp_path / "bad.csv"
    if text is not None:
        path.write_text(text)
    with pytest.raises(GaitError) as caught:
        Sampled.from_csv(path, names=names)
    message = str(caught.value)
    assert message.startswith(str(path) + ": "), message
    assert words in message, message


# -- gait files (TOML) -------------------------------------------------------------------

GAIT_FILE_EXAMPLE = """\
kind = "sinusoid"        # also "fourier", "strokes", "sampled" (with csv = "PATH")
period = 10.73           # s

[theta_h]
amplitude = 0.35         # rad
centre = 0.0
phase = 0.0              # rad, s = centre + amplitude * sin(2 pi t / period + phase)

[theta_v]
amplitude = 0.35
centre = 0.35
phase = 1.5707963267948966
"""


def same(first, second, period):
    times = np.linspace(-period, 2 * period, 61)
    for a, b in zip(first(times), second(times)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-14)


def test_the_design_example_is_the_paper_gait(tmp_path):
    path = tmp_path / "gait.toml"
    path.write_text(GAIT_FILE_EXAMPLE)
    same(load_gait(path, PAPER), paper_gait(PAPER), 10.73)
    same(load_gait(f"file:{path}", "paper2022"), paper_gait(PAPER), 10.73)


def test_toml_of_every_kind(tmp_path):
    (tmp_path / "fourier.toml").write_text(
        'kind = "fourier"\nperiod = 6.0\n[theta_h]\ncos = [0.1, -0.03]\nsin = [0.05]\nmean = 0.01\n'
        '[theta_v]\nmean = 0.35\nsin = [0.1, 0.0, 0.04]\n')
    same(load_gait(tmp_path / "fourier.toml", PAPER), GAITS["fourier"](), 6.0)
    (tmp_path / "strokes.toml").write_text(
        'kind = "strokes"\nprofile = "cosine"\ndurations = [2.0, 1.0, 3.0]\n'
        '[theta_h]\ncorners = [-0.3, 0.3, 0.1]\n[theta_v]\ncorners = [0.1, 0.1, 0.6]\n')
    same(load_gait(tmp_path / "strokes.toml", PAPER), GAITS["strokes_cosine"](), 6.0)
    (tmp_path / "commands").mkdir()
    (tmp_path / "commands" / "c.csv").write_text(GOOD_CSV)
    (tmp_path / "sampled.toml").write_text('kind = "sampled"\ncsv = "commands/c.csv"\nperiod = 5.0\n')
    gait = load_gait(tmp_path / "sampled.toml", PAPER)
    assert isinstance(gait, Sampled) and gait.period == 5.0
    same(load_gait(tmp_path / "commands" / "c.csv", PAPER), Sampled.from_csv(tmp_path / "commands" / "c.csv"), 4.0)


TOML_CASES = [
    # (what, replace this, with this, words in the message)
    ("unknown top-level key", "period = 10.73", "period = 10.73\nspeed = 2", "speed: unknown key"),
    ("key of another kind", "period = 10.73", "period = 10.73\ndurations = [1.0]", "another kind of gait"),
    ("unknown variable", "[theta_v]", "[theta_x]\namplitude = 0.1\n[theta_v]", "theta_x: unknown shape variable"),
    ("misspelt variable key", "centre = 0.35", "center = 0.35", "theta_v.center: unknown key (did you mean 'centre'?)"),
    ("missing variable", "[theta_v]\namplitude = 0.35\ncentre = 0.35\nphase = 1.5707963267948966\n", "",
     "theta_v: missing: a sinusoid gait needs a table [theta_v]"),
    ("unknown kind", 'kind = "sinusoid"', 'kind = "square"', "kind: must be one of"),
    ("missing period", "period = 10.73", "", "period: missing"),
    ("bad period", "period = 10.73", "period = -1.0", "period (s) must be positive"),
    ("text amplitude", "amplitude = 0.35         # rad", 'amplitude = "big"', "must be a real number"),
    ("outside the limits", "amplitude = 0.35         # rad", "amplitude = 0.5", "theta_h = 0.5 rad at t ="),
    ("not TOML", "period = 10.73", "period = = 3", "not a valid TOML file"),
]


@pytest.mark.parametrize("what, old, new, words", TOML_CASES, ids=[case[0] for case in TOML_CASES])
def test_bad_toml(tmp_path, what, old, new, words):
    assert old in GAIT_FILE_EXAMPLE
    path = tmp_path / "gait.toml"
    path.write_text(GAIT_FILE_EXAMPLE.replace(old, new))
    with pytest.raises(GaitError) as caught:
        load_gait(path, PAPER)
    message = str(caught.value)
    assert message.startswith(str(path) + ": "), message
    assert words in message, message


def test_missing_gait_files(tmp_path):
    with pytest.raises(GaitError, match="no such file"):
        load_gait(tmp_path / "absent.toml", PAPER)
    (tmp_path / "sampled.toml").write_text('kind = "sampled"\ncsv = "absent.csv"\n')
    with pytest.raises(GaitError, match=r"absent\.csv: no such file"):
        load_gait(tmp_path / "sampled.toml", PAPER)
    (tmp_path / "sampled.toml").write_text('kind = "sampled"\ncsv = "absent.csv"\n[theta_h]\namplitude = 1\n')
    with pytest.raises(GaitError, match="takes no shape variable tables"):
        load_gait(tmp_path / "sampled.toml", PAPER)


def test_limit_check_finds_extremes_between_samples():
    sinusoid = Sinusoid(PAPER, 10.0, {"theta_h": 0.36, "theta_v": 0.0}, {"theta_v": 0.3})
    with pytest.raises(GaitError, match=r"theta_h = 0.36 rad at t = 2.5 s"):
        sinusoid.check_limits(PAPER, samples=7)  # no sample near the peak at T / 4
    overshoot = Sampled(PAPER, [0, 1, 2, 3], {"theta_h": [0, 0.35, 0.35, 0], "theta_v": [0.3] * 4})
    assert overshoot(np.arange(4.0))[0][0].max() == pytest.approx(0.35)
    peak = overshoot(1.5)[0][0]
    assert peak > 0.35  # the spline overshoots between the samples at 0.35
    with pytest.raises(GaitError, match=rf"theta_h = {peak:.6g} rad at t = 1.5 s is above its maximum"):
        overshoot.check_limits(PAPER, samples=5)
