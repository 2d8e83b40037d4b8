"""The public API that the README and the notebooks use has numpydoc docstrings: every
function and method below has a ``Parameters`` section naming each of its parameters (a class:
those of its constructor) and a ``Returns`` section (a class: none, it is its instance)."""

import importlib
import inspect
import re

import pytest

# module -> the names in it that the README's "API" section and notebooks/*.ipynb use
API = {
    "curvedswim.swimmer": [
        "Swimmer.from_layout",
        "Swimmer.summary",
        "Swimmer.describe",
        "Swimmer.latex",
        "Swimmer.write_generated",
        "Swimmer.turning_model",
        "PlanarSwimmer.theory",
        "PlanarSwimmer.steady",
        "PlanarSwimmer.environment",
        "PlanarSwimmer.simulate",
        "FreeSwimmer.simulate",
    ],
    "curvedswim.gaits.base": [
        "Gait.__call__",
        "Gait.casadi",
        "Gait.casadi_function",
        "Gait.check_limits",
    ],
    "curvedswim.gaits.periodic": ["Sinusoid", "Fourier"],
    "curvedswim.gaits.strokes": ["Strokes"],
    "curvedswim.gaits.sampled": ["Sampled", "Sampled.from_csv", "read_samples_csv"],
    "curvedswim.gaits.sequence": ["Segment", "Blend", "Sequence"],
    "curvedswim.gaits.paper": ["paper_gait", "horizontal_null_gait", "square_strokes"],
    "curvedswim.gaits.files": ["load_gait"],
    "curvedswim.scenario": [
        "Scenario",
        "Scenario.from_options",
        "Scenario.run",
        "Scenario.replace",
        "Scenario.as_dict",
        "Scenario.check_gait_parameters",
        "Scenario.ignored_gait_fields",
        "Scenario.build_gait",
        "Scenario.gait_casadi",
        "Scenario.build_environment",
    ],
    "curvedswim.theory.averaged": [
        "Theory",
        "Theory.averaged_friction",
        "Theory.assumptions",
        "Theory.summary",
        "Theory.comparison_lines",
        "Theory.averaged_start",
        "Theory.averaged_trajectory",
    ],
    "curvedswim.orbits.continuation": [
        "continuable",
        "steady_curve",
        "steady_map",
        "SteadyCurve.notes_of",
        "SteadyGrid.grid",
    ],
    "curvedswim.viz.animate": [
        "prepare",
        "frame_times",
        "check_output",
        "save_animation",
        "animate",
        "animate_scenario",
    ],
    "curvedswim.model.layout": ["load_layout", "read_layout_text"],
    "curvedswim.model.geometry": [
        "height_function",
        "curvature_map",
        "stokes_bound",
        "region_centre",
        "curvature_functions",
        "pair_name",
        "projection_bounds",
    ],
}
CASES = [(module, name) for module, names in API.items() for name in names]


def sections(doc: str) -> dict:
    """numpydoc section title -> its lines, of a cleaned docstring."""
    lines = doc.splitlines()
    found, current = {}, None
    for line, underline in zip(lines, lines[1:] + [""]):
        if re.fullmatch(r"-{3,}", underline.strip()) and line.strip():
            current = line.strip()
            found[current] = []
        elif current is not None and not re.fullmatch(r"-{3,}", line.strip()):
            found[current].append(line)
    return found


def documented_parameters(lines: list) -> set:
    """The names of the entries ``name : type`` (or ``a, b : type``) of a Parameters section."""
    names = set()
    for line in lines:
        entry = re.match(r"^(\*{0,2}\w+(?:\s*,\s*\*{0,2}\w+)*)\s*(?::|$)", line)
        if entry and not line.startswith(" "):
            names.update(name.strip().lstrip("*") for name in entry.group(1).split(","))
    return names


def resolve(module: str, name: str):
    value = importlib.import_module(module)
    for part in name.split("."):
        value = getattr(value, part)
    return value


def signature_parameters(value) -> set:
    target = value.__init__ if inspect.isclass(value) else value
    return {
        name
        for name, parameter in inspect.signature(target).parameters.items()
        if name not in ("self", "cls")
    }


@pytest.mark.parametrize("module, name", CASES, ids=[f"{m}.{n}" for m, n in CASES])
def test_api_docstring_has_parameters_and_returns(module, name):
    value = resolve(module, name)
    doc = inspect.getdoc(value) if inspect.isclass(value) else inspect.cleandoc(value.__doc__ or "")
    assert doc, f"{module}.{name} has no docstring"
    found = sections(doc)
    wanted = signature_parameters(value)
    if wanted:
        assert "Parameters" in found, f"{module}.{name}: no Parameters section"
        missing = wanted - documented_parameters(found["Parameters"])
        assert not missing, f"{module}.{name}: Parameters does not list {sorted(missing)}"
    if not inspect.isclass(value):
        assert "Returns" in found or "Yields" in found, f"{module}.{name}: no Returns section"


def test_the_section_reader_sees_a_missing_parameter():
    def sample(alpha, beta):
        """Something.

        Parameters
        ----------
        alpha : float
            The first (rad).

        Returns
        -------
        float
        """

    found = sections(inspect.cleandoc(sample.__doc__))
    assert set(found) == {"Parameters", "Returns"}
    assert documented_parameters(found["Parameters"]) == {"alpha"}
    assert signature_parameters(sample) - documented_parameters(found["Parameters"]) == {"beta"}
