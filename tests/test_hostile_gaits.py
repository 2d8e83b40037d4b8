"""Hostile gait files: a TOML's csv confined to its folder, only regular files read (no device,
FIFO or /proc file leaks or hangs), no message quoting a file's text, a row limit checked before
anything is compiled, absurd numbers refused by row and column, a BOM accepted, and a tilt
theta_g outside [0, pi/2] refused."""

import math
import os
import subprocess
import sys
import time

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from curvedswim.dynamics.commands import CommandError, servo_commands
from curvedswim.dynamics.environment import EnvironmentSettingError, GravityWell
from curvedswim.gaits import GaitError, Sampled, Sinusoid, load_gait
from curvedswim.model.layout import load_layout
from curvedswim.limits import DEFAULT_LIMITS, LimitError

SECRET = "secretline:topsecret-7f3a9"
GOOD_CSV = "t,theta_h,theta_v\n0,0,0.6\n1,0.2,0.5\n2,0.1,0.3\n3,-0.2,0.4\n"


@pytest.fixture(scope="module")
def layout():
    return load_layout("paper2022")


def cli(*arguments, env=None, timeout=60, cwd=None):
    """curvedswim run in a subprocess: (exit status, stdout, stderr); a hang fails the test."""
    environment = dict(os.environ, **(env or {}))
    done = subprocess.run(
        [sys.executable, "-m", "curvedswim", *arguments],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=environment,
        cwd=cwd,
    )
    return done.returncode, done.stdout, done.stderr


def one_error_line(stderr):
    """The single 'curvedswim: error:' line of stderr (warnings aside), asserting there is one
    and no traceback."""
    assert "Traceback" not in stderr, stderr
    errors = [line for line in stderr.splitlines() if line.startswith("curvedswim: error:")]
    assert len(errors) == 1, stderr
    return errors[0]


# -- item 13: a TOML's csv stays inside its folder ----------------------------------------


def sampled_toml(folder, csv_value):
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "gait.toml"
    path.write_text(f'kind = "sampled"\ncsv = "{csv_value}"\n')
    return path


@pytest.mark.parametrize("how", ["dotdot", "absolute", "symlink"])
def test_a_csv_outside_the_toml_folder_is_refused_without_its_text(tmp_path, layout, how):
    secret = tmp_path / "secret.csv"
    secret.write_text(SECRET + "\n" + GOOD_CSV)  # readable as a CSV: only confinement stops it
    folder = tmp_path / "a" / "b"
    if how == "dotdot":
        toml = sampled_toml(folder, "../../secret.csv")
    elif how == "absolute":
        toml = sampled_toml(folder, str(secret))
    else:
        folder.mkdir(parents=True)
        (folder / "inside.csv").symlink_to(secret)
        toml = sampled_toml(folder, "inside.csv")
    with pytest.raises(GaitError) as caught:
        load_gait(toml, layout)
    message = str(caught.value)
    assert "topsecret" not in message and "secretline" not in message, message
    assert message.startswith(f"{toml}: csv: "), message
    assert "copy the CSV beside the TOML" in message
    assert "\n" not in message


def test_a_csv_inside_the_toml_folder_still_loads(tmp_path, layout):
    folder = tmp_path / "gaits"
    (folder / "data").mkdir(parents=True)
    (folder / "data" / "c.csv").write_text(GOOD_CSV)
    gait = load_gait(sampled_toml(folder, "data/../data/c.csv"), layout, check=False)
    np.testing.assert_array_equal(gait.times, [0, 1, 2, 3])


def test_a_nul_in_a_gait_path_is_one_error(tmp_path, layout):
    toml = tmp_path / "nul.toml"
    toml.write_text('kind = "sampled"\ncsv = "a\\u0000b.csv"\n')
    with pytest.raises(GaitError, match="csv: the path holds a NUL character"):
        load_gait(toml, layout)
    with pytest.raises(GaitError, match="NUL character"):
        load_gait(str(tmp_path / "a\0b.toml"), layout)


def test_proc_self_environ_is_refused_from_a_toml_and_never_echoed(tmp_path):
    toml = sampled_toml(tmp_path, "/proc/self/environ")
    marker = "envmarker-91c2e6b0"
    status, _, stderr = cli(
        "simulate", "paper2022", "--gait", f"file:{toml}", "--t-end", "1", env={"HOSTILE": marker}
    )
    assert status == 2
    line = one_error_line(stderr)
    assert "csv: the path leaves the folder" in line
    assert marker not in stderr


def test_proc_self_environ_as_a_gait_csv_is_never_echoed(tmp_path):
    link = tmp_path / "environ.csv"
    link.symlink_to("/proc/self/environ")
    marker = "envmarker-5d0e44aa"
    status, _, stderr = cli(
        "simulate", "paper2022", "--gait", f"file:{link}", "--t-end", "1", env={"HOSTILE": marker}
    )
    assert status == 2
    one_error_line(stderr)
    assert marker not in stderr and "PATH=" not in stderr and "HOME=" not in stderr


def test_a_header_that_is_not_ours_is_not_printed(tmp_path, layout):
    path = tmp_path / "passwd.csv"
    path.write_text("root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1:daemon:/usr/sbin\n")
    with pytest.raises(GaitError) as caught:
        load_gait(path, layout)
    message = str(caught.value)
    assert "root" not in message.replace(str(tmp_path), "") and "/bin/bash" not in message
    assert "expected t and theta_h, theta_v" in message


def test_a_header_read_without_names_is_not_printed(tmp_path):
    path = tmp_path / "g.csv"
    path.write_text("t,root:x:0:0,b\n0,0,0\n1,1,1\n2,0,0\n3,1,1\n")
    with pytest.raises(GaitError, match="column 2 of the header is not a shape variable name") as caught:
        Sampled.from_csv(path)
    assert "root" not in str(caught.value).replace(str(tmp_path), "")


def test_a_bad_cell_is_named_by_line_and_column_not_quoted(tmp_path, layout):
    path = tmp_path / "g.csv"
    path.write_text(GOOD_CSV.replace("0.2,0.5", f"0.2,{SECRET}"))
    with pytest.raises(GaitError) as caught:
        load_gait(path, layout)
    message = str(caught.value)
    assert "line 3, column 'theta_v': not a number" in message
    assert "topsecret" not in message


def test_a_gait_csv_that_is_not_utf8_is_one_line_without_its_bytes(tmp_path, layout):
    path = tmp_path / "g.csv"
    path.write_bytes(GOOD_CSV.encode() + b"4,\xff\xfesecretbytes,0.1\n")
    with pytest.raises(GaitError, match="is not UTF-8 text") as caught:
        load_gait(path, layout)
    assert "secretbytes" not in str(caught.value)


# -- item 13: only regular files, without blocking ---------------------------------------


@pytest.mark.parametrize("kind", ["device csv", "fifo csv", "fifo toml", "device in toml"])
def test_devices_and_fifos_are_refused_at_once(tmp_path, kind):
    if kind == "device csv":
        target = tmp_path / "zero.csv"
        target.symlink_to("/dev/zero")
        words = "is a character device, not a regular file"
    elif kind == "fifo csv":
        target = tmp_path / "pipe.csv"
        os.mkfifo(target)
        words = "is a named pipe (FIFO), not a regular file"
    elif kind == "fifo toml":
        target = tmp_path / "pipe.toml"
        os.mkfifo(target)
        words = "is a named pipe (FIFO), not a regular file"
    else:  # a FIFO beside the TOML: inside the folder, so only the file check refuses it
        os.mkfifo(tmp_path / "pipe.csv")
        target = sampled_toml(tmp_path, "pipe.csv")
        words = "is a named pipe (FIFO), not a regular file"
    started = time.monotonic()
    status, _, stderr = cli(
        "simulate", "paper2022", "--gait", f"file:{target}", "--t-end", "1", timeout=60
    )
    assert time.monotonic() - started < 60
    assert status == 2
    assert words in one_error_line(stderr)


def test_a_gait_file_over_the_size_limit_is_refused_before_it_is_read(tmp_path, layout, monkeypatch):
    monkeypatch.setenv("CURVEDSWIM_MAX_GAIT_FILE_BYTES", "100")
    path = tmp_path / "g.csv"
    path.write_text(GOOD_CSV + "# " + "x" * 200 + "\n")
    with pytest.raises(GaitError, match="larger than the 100 bytes allowed .set CURVEDSWIM_MAX_GAIT_FILE_BYTES"):
        load_gait(path, layout)


# -- item 11: the row limit, before anything is built ------------------------------------


def long_csv(path, rows, period=10.0):
    t = np.arange(rows) * (period / rows)
    h = 0.3 * np.sin(2 * np.pi * t / period)
    v = 0.35 + 0.3 * np.cos(2 * np.pi * t / period)
    lines = ["t,theta_h,theta_v"] + [f"{a!r},{b!r},{c!r}" for a, b, c in zip(t.tolist(), h.tolist(), v.tolist())]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_the_default_row_limit_refuses_a_long_csv_fast(tmp_path, layout):
    path = long_csv(tmp_path / "long.csv", int(DEFAULT_LIMITS["gait_samples"]) + 1)
    started = time.monotonic()
    with pytest.raises(LimitError, match="CURVEDSWIM_MAX_GAIT_SAMPLES") as caught:
        load_gait(path, layout)
    assert time.monotonic() - started < 10
    assert str(path) in str(caught.value)


def test_over_the_row_limit_nothing_is_compiled(tmp_path):
    path = long_csv(tmp_path / "long.csv", 60)
    cache = tmp_path / "cache"
    env = {"CURVEDSWIM_MAX_GAIT_SAMPLES": "50", "CURVEDSWIM_CACHE": str(cache)}
    status, _, stderr = cli("simulate", "paper2022", "--gait", f"file:{path}", "--t-end", "2", env=env)
    assert status == 2
    line = one_error_line(stderr)
    assert "above the limit of 50 gait_samples" in line
    assert not list(cache.rglob("*.so")) and not list(cache.rglob("*.c"))
    # and lifted, the same file runs
    env["CURVEDSWIM_MAX_GAIT_SAMPLES"] = "60"
    status, _, stderr = cli("simulate", "paper2022", "--gait", f"file:{path}", "--t-end", "2", env=env)
    assert status == 0, stderr


def test_a_sampled_gait_built_in_code_has_the_row_limit_too(monkeypatch):
    monkeypatch.setenv("CURVEDSWIM_MAX_GAIT_SAMPLES", "10")
    t = np.arange(11) / 11
    with pytest.raises(LimitError, match="11 samples"):
        Sampled(("a",), t, [np.sin(2 * np.pi * t)])
    Sampled(("a",), t[:10], [np.sin(2 * np.pi * t[:10])])  # at the limit: allowed


def test_servo_commands_the_replay_cannot_read_are_refused(layout, monkeypatch):
    gait = Sinusoid(("theta_h", "theta_v"), 10.0, {"theta_h": 0.2, "theta_v": 0.2},
                    {"theta_v": 0.4})
    monkeypatch.setenv("CURVEDSWIM_MAX_GAIT_SAMPLES", "400")
    with pytest.raises(CommandError, match="CURVEDSWIM_MAX_GAIT_SAMPLES"):
        servo_commands(gait, layout, rate=50.0)  # 500 ticks
    assert servo_commands(gait, layout, rate=40.0).times.size == 400


# -- item 15: absurd numbers, huge fields ------------------------------------------------


@pytest.mark.parametrize(
    "old, new, where",
    [
        ("1,0.2,0.5", "1,1e308,0.5", "line 3, column 'theta_h'"),
        ("1,0.2,0.5", "1,0.2,-1e300", "line 3, column 'theta_v'"),
        ("\n3,", "\n1e308,", "line 5, column 't'"),
        ("1,0.2,0.5", "1,0.2,1e999", "line 3, column 'theta_v': not a finite number"),
    ],
)
def test_absurd_values_and_times_are_one_line_naming_row_and_column(tmp_path, old, new, where):
    path = tmp_path / "g.csv"
    path.write_text(GOOD_CSV.replace(old, new))
    status, _, stderr = cli("simulate", "paper2022", "--gait", f"file:{path}", "--t-end", "1")
    assert status == 2
    assert where in one_error_line(stderr)


def test_absurd_samples_in_code_are_gait_errors():
    t = [0.0, 1.0, 2.0, 3.0]
    with pytest.raises(GaitError, match="at sample 1 is 1e\\+308"):
        Sampled(("a",), t, [[0.0, 1e308, 0.0, 1.0]])
    with pytest.raises(GaitError, match="times\\[3\\]"):
        Sampled(("a",), [0.0, 1.0, 2.0, 1e308], [[0.0, 1.0, 0.0, 1.0]])
    with pytest.raises(GaitError, match="period"):
        Sampled(("a",), t, [[0.0, 1.0, 0.0, 1.0]], period=1e308)


def test_a_field_over_128_kib_is_one_line(tmp_path):
    path = tmp_path / "g.csv"
    path.write_text(GOOD_CSV.replace("1,0.2,0.5", "1,0.2," + "7" * 200_000))
    status, _, stderr = cli("simulate", "paper2022", "--gait", f"file:{path}", "--t-end", "1")
    assert status == 2
    assert "line 3: cannot be read as CSV" in one_error_line(stderr)


def test_a_deeply_nested_toml_is_one_line(tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text('kind = "sinusoid"\nx = ' + "[" * 5000 + "]" * 5000 + "\n")
    status, _, stderr = cli("simulate", "paper2022", "--gait", f"file:{path}", "--t-end", "1")
    assert status == 2
    assert "nested too deeply" in one_error_line(stderr)


# -- item 17: a UTF-8 BOM is accepted ----------------------------------------------------


def test_a_bom_csv_is_the_same_gait(tmp_path, layout):
    plain, bom = tmp_path / "plain.csv", tmp_path / "bom.csv"
    plain.write_text(GOOD_CSV)
    bom.write_bytes(b"\xef\xbb\xbf" + GOOD_CSV.encode())
    a, b = load_gait(plain, layout, check=False), load_gait(bom, layout, check=False)
    np.testing.assert_array_equal(b.times, [0, 1, 2, 3])
    np.testing.assert_array_equal(b.values, [[0, 0.2, 0.1, -0.2], [0.6, 0.5, 0.3, 0.4]])
    assert a.content_hash == b.content_hash


def test_a_bom_toml_is_the_same_gait(tmp_path, layout):
    text = (
        'kind = "sinusoid"\nperiod = 8.0\n[theta_h]\namplitude = 0.3\n'
        "[theta_v]\namplitude = 0.2\ncentre = 0.4\nphase = 1.0\n"
    )
    plain, bom = tmp_path / "plain.toml", tmp_path / "bom.toml"
    plain.write_text(text)
    bom.write_bytes(b"\xef\xbb\xbf" + text.encode())
    gait = load_gait(bom, layout)
    t = np.linspace(0, 8, 17)
    expected_h = 0.3 * np.sin(2 * np.pi * t / 8.0)
    np.testing.assert_allclose(gait(t)[0][0], expected_h, atol=1e-15)
    assert gait.content_hash == load_gait(plain, layout).content_hash


def test_a_bom_csv_from_a_bom_toml(tmp_path, layout):
    (tmp_path / "c.csv").write_bytes(b"\xef\xbb\xbf" + GOOD_CSV.encode())
    (tmp_path / "g.toml").write_bytes(b'\xef\xbb\xbfkind = "sampled"\ncsv = "c.csv"\n')
    gait = load_gait(tmp_path / "g.toml", layout, check=False)
    spline = CubicSpline([0, 1, 2, 3, 4], [0, 0.2, 0.1, -0.2, 0], bc_type="periodic")
    t = np.linspace(0, 4, 33)
    np.testing.assert_allclose(gait(t)[0][0], spline(t), atol=1e-14)


# -- item 17: the tilt theta_g -----------------------------------------------------------


@pytest.mark.parametrize("theta_g", ["3.2", "-0.001", "2"])
def test_a_tilt_outside_0_to_half_pi_is_refused(theta_g):
    status, stdout, stderr = cli("simulate", "paper2022", "--theta-g", theta_g, "--t-end", "1")
    assert status == 2
    line = one_error_line(stderr)
    assert f"theta_g = {float(theta_g):g} rad is outside [0, pi/2]" in line
    assert stdout == ""


def test_the_tilt_range_in_code():
    for bad in (-1e-9, math.pi / 2 + 1e-9, 3.2, -math.pi):
        with pytest.raises(EnvironmentSettingError, match="outside \\[0, pi/2\\]"):
            GravityWell(bad, total_mass=1.0, radius=1.0)
    for good in (0.0, 1.2e-4, math.pi / 2):
        well = GravityWell(good, total_mass=1.0, radius=1.0, gravity=10.0)
        assert well.tau_g == pytest.approx(10.0 * math.sin(good), abs=1e-15)
        assert well.tau_g >= 0  # a well, never a hill
