"""Servo commands (curvedswim.dynamics.commands): the gait at the servo rate through the layout's command
map, checked against the servo's range, the shape box and the motor limits; the CSV written and
replayed by --gait file:PATH; the shape path recovered for re-simulation."""

import math
import warnings
from importlib import resources

import numpy as np
import pytest

from curvedswim import Scenario, Swimmer, load_layout
from curvedswim.dynamics.commands import CommandError, CommandWarning, ServoCommands, servo_commands
from curvedswim.gaits import GaitError, Sampled, load_gait, paper_gait

PAPER_TEXT = (resources.files("curvedswim") / "layouts" / "paper2022.toml").read_text()
SERVO = {"command_per_rad": 651.9, "command_offset": 2048, "command_min": 0, "command_max": 4095}
RATE = 200.0  # Hz: the paper period 10.73 s is 2146 ticks
# the paper gait's peak speed A w and acceleration A w^2 (A = 0.35 rad, w = 2 pi / 10.73 s)
PEAK_SPEED = 0.35 * 2 * math.pi / 10.73
PEAK_ACCELERATION = 0.35 * (2 * math.pi / 10.73) ** 2


def servo_layout(tmp_path, name="servo.toml", **changes):
    """paper2022 with the motor keys SERVO (updated by ``changes``, a dict per variable or one
    value for both) on each shape variable, written to tmp_path."""
    text = PAPER_TEXT
    for variable, limit in (("theta_h", "max = 0.35\n"), ("theta_v", "max = 0.7\n")):
        keys = dict(SERVO)
        for key, value in changes.items():
            keys[key] = value[variable] if isinstance(value, dict) else value
        lines = "".join(f"{key} = {value!r}\n" for key, value in keys.items() if value is not None)
        head, tail = text.split(f"[shape.{variable}]", 1)
        text = head + f"[shape.{variable}]" + tail.replace(limit, limit + lines, 1)
    path = tmp_path / name
    path.write_text(text)
    return load_layout(path)


@pytest.fixture
def layout(tmp_path):
    return servo_layout(tmp_path)


def test_commands_are_the_command_map_of_the_gait_at_the_servo_ticks(layout):
    gait = Scenario().build_gait(layout)
    commands = servo_commands(gait, layout, RATE)
    assert isinstance(commands, ServoCommands) and commands.names == ("theta_h", "theta_v")
    assert commands.times.shape == (2146,) and commands.commands.shape == (2, 2146)
    assert np.array_equal(commands.times, np.arange(2146) / RATE)
    assert commands.stretch == 1.0 and commands.period == pytest.approx(10.73, abs=1e-12)
    expected = 2048 + 651.9 * gait(commands.times)[0]
    assert np.allclose(commands.commands, expected, rtol=0, atol=1e-9)
    assert commands.commands[1, 0] == pytest.approx(2048 + 651.9 * 0.7)  # theta_v(0) = 0.7 rad
    # the finite differences at 200 Hz are the gait's peak rates to O(1 / rate^2)
    assert commands.max_speed == pytest.approx([PEAK_SPEED] * 2, rel=1e-4)
    assert commands.max_acceleration == pytest.approx([PEAK_ACCELERATION] * 2, rel=1e-4)
    assert np.all(commands.max_speed <= PEAK_SPEED) and np.all(
        commands.max_acceleration <= PEAK_ACCELERATION
    )
    twice = servo_commands(gait, layout, RATE, cycles=2)
    assert twice.commands.shape == (2, 4292)
    assert np.allclose(twice.commands[:, 2146:], commands.commands, rtol=0, atol=1e-9)


def test_round_trip_commands_csv_shape_simulation(layout, tmp_path):
    """Gait -> commands at 200 Hz -> CSV -> --gait file: -> shape -> simulate, friction none,
    theta_g = 0: phi after 3 cycles is the original gait's to 1e-4 of it (the brief's bound).
    The spline through 2146 ticks differs from the sinusoid by O(h^4) ~ 1e-13 rad, so the runs
    agree to ~1e-12 (seen: 4e-13 relative); a lost offset, a wrong scale or swapped columns move
    phi by far more.  Without friction phi is geometric, the same for any timing of the path, so
    the run is repeated with smooth friction, which reads the timing: a tick 5 ms late moves
    that phi by 2e-3 of it."""
    scenario = Scenario(friction="none", theta_g=0.0, t_end=3 * 10.73)
    gait = scenario.build_gait(layout)
    commands = servo_commands(gait, layout, RATE)
    path = tmp_path / "commands.csv"
    commands.to_csv(path)
    lines = path.read_text().splitlines()
    assert lines[0].startswith("# servo commands of layout paper2022 at 200 Hz")
    assert lines[1] == "t,theta_h_command,theta_v_command"
    assert lines[2] == "0.0,2048.0,2504.33" and lines[3].startswith("0.005,2048.668")
    assert len(lines) == 2 + 2146
    replay = load_gait(f"file:{path}", layout)
    assert replay.content_hash == commands.shape_gait().content_hash
    assert replay.period == pytest.approx(10.73, abs=1e-12)
    # the dynamics do not read the motor keys: the shipped paper2022 swimmer runs both gaits
    swimmer = Swimmer.from_layout("paper2022")
    original = swimmer.simulate(gait, scenario).phi[-1]
    replayed = swimmer.simulate(replay, scenario).phi[-1]
    assert abs(original) > 0.05  # three cycles of the paper gait: about -0.0577 rad
    assert abs(replayed - original) <= 1e-4 * abs(original), (original, replayed)
    rubbing = scenario.replace(friction="smooth")
    original = swimmer.simulate(gait, rubbing).phi[-1]
    replayed = swimmer.simulate(replay, rubbing).phi[-1]
    assert abs(original) > 0.05  # about -0.0946 rad
    assert abs(replayed - original) <= 1e-4 * abs(original), (original, replayed)


def test_a_command_outside_the_servos_range_is_refused_naming_the_motor(tmp_path):
    narrow = servo_layout(tmp_path, command_max={"theta_h": 4095, "theta_v": 2400})
    with pytest.raises(CommandError) as caught:
        servo_commands(paper_gait(narrow), narrow, RATE)
    message = str(caught.value)
    assert (
        "motor theta_v: command 2504.33 at t = 0 s (theta_v = 0.7) is above the servo's command_max = 2400"
        in message
    )
    assert "motor theta_h" not in message, message
    low = servo_layout(tmp_path, "low.toml", command_offset=100, command_min=0)
    with pytest.raises(
        CommandError,
        match=r"motor theta_h: command -128.165 at t = 8.04[05] s .* below the servo's command_min = 0",
    ):
        servo_commands(paper_gait(low), low, RATE)


def test_the_shape_box_is_checked_on_the_ticks(layout):
    from curvedswim.gaits import Sinusoid

    wide = Sinusoid(
        ("theta_h", "theta_v"), 10.73, {"theta_h": 0.4, "theta_v": 0.1}, {"theta_v": 0.35}
    )
    with pytest.raises(
        CommandError,
        match=r"motor theta_h: theta_h = 0.4 at t = 2.68(5)? s is above its maximum 0.35 \(the layout's box\)",
    ):
        servo_commands(wide, layout, RATE)


def test_a_speed_or_acceleration_the_sampled_path_exceeds_is_refused(tmp_path):
    slow = servo_layout(tmp_path, v_max=0.2)
    with pytest.raises(CommandError) as caught:
        servo_commands(paper_gait(slow), slow, RATE)
    message = str(caught.value)
    for name in ("theta_h", "theta_v"):
        assert (
            f"motor {name}: the sampled speed 0.20495" in message
            and "above v_max = 0.2/s" in message
        )
    assert servo_commands(
        paper_gait(slow := servo_layout(tmp_path, "ok.toml", v_max=0.205)), slow, RATE
    )
    gentle = servo_layout(tmp_path, "gentle.toml", a_max={"theta_h": 0.11, "theta_v": 1.0})
    with pytest.raises(
        CommandError,
        match=r"motor theta_h: the sampled acceleration 0.120013/s\^2 \(78.23\d* commands/s\^2\) at t = .* above a_max = 0.11/s\^2",
    ):
        servo_commands(paper_gait(gentle), gentle, RATE)
    # a limit the path just meets passes: the tolerance is 1e-6 of the limit plus rounding
    exact = servo_layout(
        tmp_path, "exact.toml", v_max=float(PEAK_SPEED), a_max=float(PEAK_ACCELERATION)
    )
    servo_commands(paper_gait(exact), exact, RATE)


def test_an_optimal_gait_is_sent_on_its_exact_path_within_its_limits(tmp_path):
    from curvedswim.optimal import GaitProblem, optimize

    limited = servo_layout(tmp_path, v_max=0.3, a_max=0.3)
    best = optimize(
        Swimmer.from_layout("paper2022").numeric,
        GaitProblem(v_max=0.3, a_max=0.3, intervals=40),
        resimulate=False,
    )
    commands = servo_commands(best, limited, RATE)
    assert np.all(commands.max_acceleration <= 0.3 * (1 + 1e-6))
    assert np.max(commands.max_acceleration) > 0.29  # the optimum rides its acceleration limit
    exact = best.s[:, 0] * 651.9 + 2048
    assert np.allclose(commands.commands[:, 0], exact, rtol=0, atol=1e-9)
    tighter = servo_layout(tmp_path, "tighter.toml", a_max=0.28)
    with pytest.raises(CommandError, match="above a_max = 0.28"):
        servo_commands(best, tighter, RATE)


def test_a_period_that_is_not_whole_ticks_is_stretched_with_a_warning(layout):
    gait = paper_gait(layout)
    with pytest.warns(CommandWarning, match=r"354.090000 ticks at 33 Hz, not a whole number"):
        commands = servo_commands(gait, layout, 33.0)
    assert commands.times.size == 354 and np.array_equal(commands.times, np.arange(354) / 33.0)
    assert commands.stretch == pytest.approx(354 / 354.09)
    assert commands.period == pytest.approx(354 / 33.0)
    # the same path: tick k is the gait at k T / N, and the replay loops at N / rate
    assert np.allclose(commands.shape, gait(np.arange(354) * 10.73 / 354)[0], rtol=0, atol=1e-12)
    assert commands.shape_gait().period == pytest.approx(354 / 33.0, abs=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        servo_commands(gait, layout, 33.0, cycles=100)  # 35409 ticks: whole


@pytest.mark.parametrize(
    "arguments, words",
    [
        ({"rate": 0.0}, "rate (Hz) must be positive, not 0.0"),
        ({"rate": math.inf}, "rate (Hz) must be a finite number, not inf"),
        ({"rate": True}, "rate (Hz) must be a real number, not True"),
        ({"rate": 200.0, "cycles": 0}, "cycles must be a positive integer, not 0"),
        ({"rate": 200.0, "cycles": 1.5}, "cycles must be a positive integer"),
        ({"rate": 0.2}, "2.146 ticks; the replayed spline needs at least 4"),
        ({"rate": 1e6, "cycles": 1}, "at most 2000000 are written"),
    ],
)
def test_bad_arguments_are_refused(layout, arguments, words):
    with pytest.raises(CommandError) as caught:
        servo_commands(paper_gait(layout), layout, **arguments)
    assert words in str(caught.value)


def test_a_gait_of_other_shape_variables_is_refused(layout):
    other = load_layout("three_arms")
    with pytest.raises(CommandError, match="are not the layout paper2022's"):
        servo_commands(Scenario().build_gait(other), layout, RATE)
    with pytest.raises(CommandError, match="must be a Layout"):
        servo_commands(paper_gait(layout), "paper2022", RATE)


def test_a_gait_that_does_not_close_is_refused(layout):
    from curvedswim.gaits import Sequence

    null, swim = paper_gait(layout, phase_offset=0.0), paper_gait(layout)
    once = Sequence([(swim, 1.25), (null, 1)], blend=2.0)
    with pytest.raises(CommandError, match="does not return to its start after its period"):
        servo_commands(once, layout, RATE)


def written(layout, tmp_path, rate=20.0):
    """The lines of a commands CSV of the paper gait at ``rate`` (at 20 Hz a stretched loop of
    215 ticks, t = k / 20 s on line k + 3) and a writer of edited copies."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CommandWarning)
        commands = servo_commands(paper_gait(layout), layout, rate)
    path = tmp_path / "good.csv"
    commands.to_csv(path)
    lines = path.read_text().splitlines()

    def edited(change):
        copy = list(lines)
        change(copy)
        bad = tmp_path / "bad.csv"
        bad.write_text("\n".join(copy) + "\n")
        return bad

    return lines, edited


def replace_cell(lines, number, column, text):
    """Put ``text`` in cell ``column`` of file line ``number`` (1-based)."""
    cells = lines[number - 1].split(",")
    cells[column] = text
    lines[number - 1] = ",".join(cells)


@pytest.mark.parametrize(
    "change, words",
    [
        (
            lambda lines: replace_cell(lines, 7, 1, "abc"),
            "line 7, column 'theta_h_command': not a number",
        ),
        (
            lambda lines: replace_cell(lines, 9, 2, "inf"),
            "line 9, column 'theta_v_command': not a finite number",
        ),
        (
            lambda lines: replace_cell(lines, 12, 0, "0.1"),
            "line 12, column 't': time 0.1 s is not after the previous time 0.4 s (line 11)",
        ),
        (
            lambda lines: replace_cell(lines, 5, 0, "0.05"),
            "line 5, column 't': time 0.05 s is not after the previous time 0.05 s (line 4)",
        ),
        (
            lambda lines: replace_cell(lines, 3, 0, "0.05"),
            "line 3, column 't': the first time must be 0",
        ),
        (
            lambda lines: replace_cell(lines, 20, 2, "5000"),
            "line 20, column 'theta_v_command': the command 5000 is above the servo's command_max = 4095 of motor theta_v",
        ),
        (
            lambda lines: replace_cell(lines, 30, 1, "-1"),
            "line 30, column 'theta_h_command': the command -1 is below the servo's command_min = 0",
        ),
        (
            lambda lines: lines.__setitem__(1, "t,theta_h_command"),
            "line 2: no column 'theta_v_command' (the command of a motor of the gait)",
        ),
        (
            lambda lines: lines.__setitem__(1, "t,theta_h_command,theta_x_command"),
            "line 2: column 3 of the header is not the command of a motor of the gait (did you mean 'theta_v_command'?)",
        ),
        (
            lambda lines: lines.__setitem__(1, "t,theta_h_command,theta_v"),
            "line 2: column 2 of the header is not a shape variable of the gait",
        ),
        (
            lambda lines: lines.__setitem__(8, lines[8] + ",1"),
            "line 9: 4 cells, but the header has 3 columns",
        ),
    ],
)
def test_the_reader_refuses_a_malformed_commands_file_naming_the_line(
    layout, tmp_path, change, words
):
    _, edited = written(layout, tmp_path)
    bad = edited(change)
    with pytest.raises(GaitError) as caught:
        load_gait(f"file:{bad}", layout)
    message = str(caught.value)
    assert message.startswith(f"{bad}: "), message
    assert words in message, message


def test_the_replayed_shape_is_checked_against_the_box(layout, tmp_path):
    """A command in the servo's range whose shape leaves the layout's box (here theta_v
    = (2000 - 2048) / 651.9 < 0) is refused by load_gait's limit check."""
    _, edited = written(layout, tmp_path)
    bad = edited(lambda lines: replace_cell(lines, 40, 2, "2000"))
    with pytest.raises(
        GaitError, match=r"theta_v = -0.0736\d* rad at t = 1.85\d* s is below its minimum 0.0"
    ):
        load_gait(f"file:{bad}", layout)


def test_commands_need_the_layouts_command_map(layout, tmp_path):
    lines, _ = written(layout, tmp_path)
    with pytest.raises(
        GaitError, match="are servo commands, which are read through a layout's command map"
    ):
        Sampled.from_csv(tmp_path / "good.csv", names=("theta_h", "theta_v"))
    # a sampled TOML gait may name a commands CSV too, read through the layout
    (tmp_path / "gait.toml").write_text('kind = "sampled"\ncsv = "good.csv"\n')
    gait = load_gait(tmp_path / "gait.toml", layout)
    assert gait.times.size == len(lines) - 2 and gait.values[1, 0] == pytest.approx(0.7)
    # a commands CSV and its shape CSV replay the same gait
    commands = np.array([[float(cell) for cell in line.split(",")] for line in lines[2:]]).T
    shape = tmp_path / "shape.csv"
    shape.write_text(
        "t,theta_h,theta_v\n"
        + "\n".join(
            f"{t!r},{(h - 2048) / 651.9!r},{(v - 2048) / 651.9!r}"
            for t, h, v in commands.T.tolist()
        )
        + "\n"
    )
    assert load_gait(shape, layout).content_hash == gait.content_hash
