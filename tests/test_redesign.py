"""The shape of the package: one swimmer protocol, one home of the defaults, small modules, a
command line that starts without the science, and verbs that take only the flags they use."""

from __future__ import annotations

import ast
import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest

from curvedswim import Scenario, Swimmer
from curvedswim.cli import build_parser, main
from curvedswim.swimmer import FreeSwimmer, PlanarSwimmer, SwimmerError

SOURCE = Path(__file__).resolve().parents[1] / "src" / "curvedswim"
PAPER_NUMBERS = (10.73, 3.4e-3, 1.2e-4, 3.1e-4)  # T, tau_C, theta_g, the paper's Euler step
PROTOCOL = ("symbolic", "numeric", "summary", "describe", "latex", "simulate", "theory", "turning_model",
            "write_generated")


def source_files():
    return sorted(SOURCE.rglob("*.py"))


def test_every_module_names_its_one_concept_in_its_docstrings_first_line():
    """A module is one concept, split by concept and never by length (the 650-line cap this
    replaces split files by length): its docstring's first line says which, as a phrase or a
    sentence, not a list of unrelated things."""
    unnamed = []
    for path in source_files():
        docstring = ast.get_docstring(ast.parse(path.read_text()))
        first = docstring.strip().splitlines()[0] if docstring and docstring.strip() else ""
        if len(first.split()) < 2:
            unnamed.append(str(path.relative_to(SOURCE)))
    assert not unnamed, f"modules whose docstring does not open by naming their concept: {unnamed}"


def test_the_papers_numbers_are_written_only_in_the_defaults_home():
    """As numbers in code (docstrings and help texts may quote them)."""
    found = []
    for path in source_files():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, float) and node.value in PAPER_NUMBERS:
                found.append(f"{path.relative_to(SOURCE)}:{node.lineno} {node.value}")
    assert found and all(entry.startswith("paper.py:") for entry in found), found


def test_nothing_outside_the_models_asks_which_motion_a_layout_has():
    """The command line and the run settings ask the swimmer, which implements one protocol."""
    for path in [*sorted((SOURCE / "cli").glob("*.py")), SOURCE / "scenario.py"]:
        text = path.read_text()
        assert ".motion" not in text and '"so3"' not in text and '"rotation_z"' not in text, path


@pytest.mark.parametrize("kind", [PlanarSwimmer, FreeSwimmer])
def test_both_swimmers_implement_the_protocol(kind):
    for name in PROTOCOL:
        assert name in vars(kind) or name in vars(kind.__mro__[1]), (kind.__name__, name)


def test_a_swimmer_is_built_once_per_layout_content(tmp_path):
    assert Swimmer.from_layout("paper2022") is Swimmer.from_layout("paper2022")
    text = (SOURCE / "layouts" / "paper2022.toml").read_text()
    copy = tmp_path / "copy.toml"
    copy.write_text(text)
    assert Swimmer.from_layout(copy) is not Swimmer.from_layout("paper2022")  # another source
    assert Swimmer.from_layout(copy).layout.content_hash == Swimmer.from_layout("paper2022").layout.content_hash


def test_a_free_swimmer_refuses_what_only_a_turning_body_has():
    free = Swimmer.from_layout("three_tracks_free")
    assert isinstance(free, FreeSwimmer)
    with pytest.raises(SwimmerError, match="rotation_z"):
        free.theory(None, Scenario())
    with pytest.raises(SwimmerError, match="optimize works on rotation_z"):
        free.turning_model("optimize")


def test_scenario_run_is_simulate_of_the_swimmer():
    scenario = Scenario(t_end=30.0)
    swimmer = Swimmer.from_layout("paper2022")
    by_scenario = scenario.run("paper2022")
    by_swimmer = swimmer.simulate(scenario.build_gait(swimmer.layout), scenario)
    assert by_scenario.method == "rk4" and by_scenario.dt == pytest.approx(0.01)
    assert (by_scenario.phi == by_swimmer.phi).all()


def test_every_verb_defaults_to_rk4_and_euler_alone_is_the_papers_step():
    assert (Scenario().method, Scenario().dt) == ("rk4", 0.01)
    assert Scenario(method="euler").dt == 3.1e-4
    assert Scenario(method="euler", dt=1e-3).dt == 1e-3
    parser = build_parser()
    for verb in ("simulate", "sweep", "animate"):
        options = parser.parse_args([verb, "paper2022", *(["--parameter", "tau_c", "--values", "1"] if verb == "sweep"
                                                           else [])])
        assert (options.method, options.dt) == ("rk4", None), verb


def test_the_flags_are_the_scenarios_fields_and_theory_takes_only_what_it_uses(capsys):
    simulate_flags = _flags("simulate")
    for setting in dataclasses.fields(Scenario):
        if setting.name == "law_parameters":  # a later law's parameters: a flag each (--eta2)
            continue
        assert f"--{setting.name.replace('_', '-')}" in simulate_flags, setting.name
    theory_flags = _flags("theory")
    for unused in ("--t-end", "--method", "--dt", "--rtol", "--atol"):
        assert unused not in theory_flags
        assert main(["theory", "paper2022", unused, "1"]) == 2
    assert "unrecognized arguments" in capsys.readouterr().err


def test_the_help_names_every_figure_reproduce_draws():
    from curvedswim.cli.reproduce import FIGURE_NAMES
    from curvedswim.reproduce import FIGURES

    assert FIGURE_NAMES == tuple(FIGURES)


def test_help_imports_none_of_the_science():
    code = ("import sys, contextlib, io\nfrom curvedswim.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    for verb in ([], ['simulate'], ['sweep'], ['optimize'], ['derive'], ['identify']):\n"
            "        try:\n            main([*verb, '--help'])\n        except SystemExit:\n            pass\n"
            "import json; print(json.dumps(sorted(m for m in ('sympy', 'casadi', 'numpy', 'scipy', 'matplotlib')"
            " if m in sys.modules)))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.strip().splitlines()[-1]) == []


def _flags(verb) -> set:
    parser = build_parser()
    commands = next(action for action in parser._actions if action.dest == "command")
    return {flag for action in commands.choices[verb]._actions for flag in action.option_strings}
