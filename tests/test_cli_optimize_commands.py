"""`curvedswim optimize` for every kind of layout: servo commands (--save-commands) replayed
through --gait file:, and the reorientation of free layouts (--objective reorient)."""

import json
import subprocess
import sys
from importlib import resources

import numpy as np
import pytest

from curvedswim import Swimmer
from curvedswim.dynamics.environment import Environment
from curvedswim.gaits import load_gait
from curvedswim.dynamics.simulate import simulate

SERVO = "command_per_rad = 651.9\ncommand_offset = 2048\ncommand_min = 0\ncommand_max = {top}\n"


def run(*arguments):
    return subprocess.run(
        [sys.executable, "-m", "curvedswim", *arguments], capture_output=True, text=True
    )


def servo_layout(tmp_path, top=4095):
    """paper2022 with a 12-bit servo on each motor (651.9 counts per rad about 2048)."""
    text = (resources.files("curvedswim") / "layouts" / "paper2022.toml").read_text()
    lines = text.splitlines(keepends=True)
    text = "".join(
        line + (SERVO.format(top=top) if line.startswith("[shape.") else "") for line in lines
    )
    path = tmp_path / "servo.toml"
    path.write_text(text)
    return path


def test_commands_replayed_give_the_optimum_s_displacement(tmp_path):
    """optimize --save-commands at 100 Hz, then the file read back as a gait (independently of
    the optimiser) and simulated force-free: the displacement per cycle is the optimum's."""
    layout, commands = servo_layout(tmp_path), tmp_path / "commands.csv"
    done = run(
        "optimize", str(layout), "--v-max", "0.3", "--a-max", "0.3", "--intervals", "40",
        "--save-commands", str(commands), "--rate", "100", "--json",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["commands"]["ticks"] == 1073 and summary["commands"]["rate"] == 100.0
    header = commands.read_text().splitlines()[1]
    assert header == "t,theta_h_command,theta_v_command"
    table = np.loadtxt(commands, delimiter=",", skiprows=2)
    assert table[:, 1:].min() >= 0 and table[:, 1:].max() <= 4095  # counts, not radians
    swimmer = Swimmer.from_layout(layout)
    gait = load_gait(str(commands), swimmer.layout)
    replay = simulate(swimmer.numeric, gait, Environment(), gait.period, gait.period / 8000, "rk4")
    displacement = replay.phi[-1] - replay.phi[0]
    assert displacement == pytest.approx(summary["displacement"], rel=1e-4)
    assert summary["commands"]["replayed"]["relative_gap"] < 1e-4


def test_a_command_outside_the_servo_range_is_refused(tmp_path):
    layout = servo_layout(tmp_path, top=2400)  # the loop reaches ~2504 counts in theta_v
    done = run(
        "optimize", str(layout), "--v-max", "0.3", "--a-max", "0.3", "--intervals", "40",
        "--save-commands", str(tmp_path / "c.csv"),
    )  # fmt: skip
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "theta_v" in done.stderr and "2400" in done.stderr
    assert not (tmp_path / "c.csv").exists()


def test_reorient_reaches_the_target_and_its_commands_replay_it(tmp_path):
    commands = tmp_path / "turn.csv"
    done = run(
        "optimize", "paper2022_free", "--objective", "reorient", "--target-rotation", "0,0,0.05",
        "--v-max", "0.3", "--a-max", "0.3", "--intervals", "60", "--json",
        "--save-commands", str(commands), "--rate", "50",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["target_rotation"] == [0.0, 0.0, 0.05]
    np.testing.assert_allclose(summary["resimulated_rotation"], [0, 0, 0.05], atol=1e-6)
    assert summary["period"] > 0 and summary["objective"] == "reorient"
    np.testing.assert_allclose(summary["commands"]["replayed"]["rotation"], [0, 0, 0.05], atol=1e-4)


@pytest.mark.parametrize(
    "arguments, words",
    [
        (("paper2022", "--objective", "reorient", "--target-rotation", "0,0,0.05"), "so3"),
        (("paper2022_free", "--objective", "reorient"), "needs --target-rotation"),
        (("paper2022_free",), "its objective is reorient"),
        (("paper2022", "--target-rotation", "0,0,1"), "is for --objective reorient"),
        (("paper2022_free", "--objective", "reorient", "--target-rotation", "0,0"), "three"),
    ],
)
def test_what_optimize_cannot_do_exits_2(arguments, words):
    done = run("optimize", *arguments)
    assert done.returncode == 2 and words in done.stderr and "Traceback" not in done.stderr
